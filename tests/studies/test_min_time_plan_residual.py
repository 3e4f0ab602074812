"""studies/min_time_plan_residual trains and reports end to end on a tiny budget (its figures are not tested)."""

import json

import pytest
from script_runs import page, run_main

from benchmarks import pages

pytestmark = pytest.mark.heavy  # scripts run end to end, seconds each


def test_plan_residual_study(tmp_path):
    pytest.importorskip("stable_baselines3")
    # Two seeds of 2 episodes on both of the bank's plants, chosen on one validation pair of each, scored
    # on one test pair, in this process (--jobs 1: seconds, not minutes of spawning); then the page from the runs.
    args = ["--timesteps", "2", "--eval-every", "1", "--eval-pairs", "1", "--test-pairs", "1", "--seeds", "0", "1",
            "--jobs", "1", "--out", str(tmp_path / "runs"), "--docs", str(tmp_path)]  # fmt: skip
    run_main("studies.min_time_plan_residual", "train", *args)
    sidecar = json.loads((tmp_path / "runs" / "plan_residual_seed1" / "best_model.json").read_text())
    assert sidecar["friction_scales"] == [0.0, 1.0] and sidecar["acts_on"] == "plan"
    run_main("studies.min_time_plan_residual", "report", *args)
    text = page(tmp_path, "min_time_plan_residual")  # the render of its records
    for row in ("| friction | time_optimal_adaptive |", "| nominal | plan residual SAC on time_optimal |"):
        assert row in text
    assert "drawn from 0x, 1x of the documented" in text and "seed 0: " in text and "seed 1: " in text
    records = pages.read_document(tmp_path / "min_time_plan_residual.md")["records"]
    # Every seed's gap on the one test pair under each condition, and the references'.
    assert [len(run["test"]["friction"]) for run in records["runs"]] == [1, 1]
    assert set(records["references"]) == {"time_optimal", "time_optimal_adaptive", "time_optimal_oracle"}
    assert (tmp_path / "min_time_plan_residual_curves.png").stat().st_size > 10_000
