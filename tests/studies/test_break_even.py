"""studies/break_even: the break-even point against hand computations, and a tiny run end to end."""

import json

import numpy as np
import pytest
from script_runs import ROOT, page, run_main

from studies.break_even.axes import GRID, TRAINING_RANGES, conditions
from studies.break_even.report import NEVER, break_even, crossing, describe_break_even, plot_all


def test_the_crossing_is_linear_between_the_grid_points_and_nominal_or_never_at_the_ends():
    values = [0.0, 1.0, 2.0, 4.0]
    differences = np.array([[1.0, 0.5, -0.5, -1.0], [-0.1, 1.0, 1.0, 1.0], [1.0, 1.0, 1.0, 0.0], [3.0, 1.0, 1.0, -1.0]])
    # 1 + 0.5 / (0.5 + 0.5); negative at nominal; zero is not better; 2 + 2 * 1 / (1 + 1)
    np.testing.assert_array_equal(crossing(values, differences), [1.5, 0.0, np.nan, 3.0])


def _tables(axis, other_means, learned=1.0, seeds=3, references=4):
    out = {}
    for value, mean in zip(GRID[axis], other_means):
        condition = "nominal" if value == GRID[axis][0] else f"{axis}={value:g}"
        out["other", condition] = np.full(references, mean), None
        out["learned", condition] = np.full((seeds, references), learned), list(range(seeds))
    return out


@pytest.mark.parametrize(("axis", "expected"), [("payload", 1.25), ("torque_limit_scale", 0.65)])
def test_the_break_even_point_of_constant_errors_is_the_hand_computed_one_with_a_point_interval(axis, expected):
    # learned 1.0 everywhere, the other 0.5, 0.9, 1.3: differences 0.5, 0.1, -0.3, a quarter of the way
    # from the second point to the third (payload 1 -> 2 kg; motor strength 0.7 -> 0.5, downwards).
    result = break_even(_tables(axis, [0.5, 0.9, 1.3]), "learned", "other", axis)
    assert result["point"] == pytest.approx(expected)
    assert result["interval"] == pytest.approx([expected, expected]) and result["crossing_share"] == 1.0


def test_a_learned_policy_that_never_gets_better_is_never_on_this_grid():
    result = break_even(_tables("payload", [0.5, 0.6, 0.7]), "learned", "other", "payload")
    assert result["point"] is None and result["crossing_share"] == 0.0
    assert describe_break_even(result, "payload") == NEVER


def test_the_interval_reflects_the_references_spread():
    tables = _tables("payload", [0.5, 0.9, 1.3])
    tables["other", "payload=2"] = np.array([0.2, 0.2, 2.4, 2.4]), None  # the same mean, 1.3, spread out
    result = break_even(tables, "learned", "other", "payload")
    assert result["point"] == pytest.approx(1.25)
    low, high = result["interval"]
    # A replicate crosses between 1 and 2 kg (1 + 0.1 / (0.1 + 1.4) at the least), or never: no longer a point.
    assert 1.0 + 0.1 / 1.5 - 1e-12 <= low < 1.25 and high is None
    assert 0.0 < result["crossing_share"] < 1.0


def test_the_training_ranges_span_every_axis_grid_and_the_conditions_hold_each_point_once():
    assert {axis: (min(v), max(v)) for axis, v in GRID.items()} == TRAINING_RANGES
    points = conditions()
    assert len(points) == 1 + sum(len(v) - 1 for v in GRID.values()) and points["nominal"] == {}
    assert points["action_delay=3"] == {"action_delay": 3}
    with pytest.raises(ValueError, match="axes must be among"):
        conditions(["wind"])


def test_the_published_page_scores_every_policy_at_every_point_on_test_references_with_three_seeds():
    from puma_gym.tasks.reference_bank import load_references

    records = json.loads((ROOT / "docs" / "results" / "break_even.json").read_text())["records"]
    assert records["bank_sha256"] == load_references("test").sha256
    rows = [dict(zip(records["columns"], row)) for row in records["episodes"]]
    references = {r["index"] for r in rows}
    seeds = {r["policy_seed"] for r in rows if r["policy_seed"] is not None}
    assert len(seeds) >= 3 and {r["seed"] for r in records["runs"]} == seeds
    cells = {(r["policy"], r["policy_seed"], r["condition"], r["index"]) for r in rows}
    policies = {(r["policy"], r["policy_seed"]) for r in rows}
    assert len(cells) == len(rows) == len(policies) * len(conditions()) * len(references)
    assert set(records["model_based"]) <= {p for p, s in policies if s is None}


def test_the_published_figures_are_drawn_from_the_page_records(tmp_path):
    document = json.loads((ROOT / "docs" / "results" / "break_even.json").read_text())
    for path in plot_all(document["records"], tmp_path):
        assert path.read_bytes() == (ROOT / "docs" / "results" / path.name).read_bytes(), path.name


@pytest.mark.heavy  # two script runs end to end, seconds
def test_break_even(tmp_path):
    out = str(tmp_path / "runs")
    run_main("studies.break_even", "train", "--seeds", "0", "--jobs", "1", "--timesteps", "20", "--eval-every", "20",
             "--eval-episodes", "1", "--out", out)  # fmt: skip
    run_main("studies.break_even", "report", "--references", "1", "--jobs", "1", "--axes", "action_delay",
             "--points", "2", "--model-based", "osc", "--out", out, "--page-dir", str(tmp_path))  # fmt: skip
    text = page(tmp_path, "break_even")
    assert "| residual_sac_osc_plant | osc |" in text and (tmp_path / "break_even_action_delay.png").is_file()
    records = json.loads((tmp_path / "break_even.json").read_text())["records"]
    assert {row[2] for row in records["episodes"]} == {"nominal", "action_delay=1"}


def test_on_a_discrete_axis_the_break_even_point_is_the_first_grid_point_where_the_learned_policy_is_better():
    result = break_even(_tables("action_delay", [0.5, 0.9, 1.3]), "learned", "other", "action_delay")
    assert result["point"] == 2 and result["interval"] == [2, 2]  # no delay of 1.25 steps exists
