"""`puma-gym evaluate --protocol min_time`: the goal bank's split, scored against the env's own figures."""

import json

import gymnasium as gym
import numpy as np
import pytest

from puma_gym.baselines import make_policy
from puma_gym.cli import main
from puma_gym.evaluate import PROTOCOLS, EvaluateConfig, evaluate, validate
from puma_gym.evaluate.scorecard import read_number
from puma_gym.evaluation.protocols import CONDITIONS
from puma_gym.tasks.goal_bank import BANK_SHA256, load_bank

MIN_TIME = PROTOCOLS["min_time"]


def test_the_min_time_protocol_v1_is_every_pair_of_the_banks_split_nominal_and_with_friction():
    assert MIN_TIME.version == 1 and MIN_TIME.tasks == ("PumaReachMinTime-v0",)
    for split in ("validation", "test"):
        pairs = load_bank(split).pairs
        episodes = MIN_TIME.episodes(split)
        assert [(e.condition, e.index) for e in episodes] == [
            (c, p.index) for c in ("nominal", "friction") for p in pairs
        ]
        assert all(e.env_kwargs == {"bank": split, **CONDITIONS[e.condition]} for e in episodes)
        assert all(e.options == {"pair": e.index} and e.seed == 0 for e in episodes)
        assert MIN_TIME.source(split) == {
            "goal_bank": {"split": split, "version": 1, "sha256": BANK_SHA256, "pairs": len(pairs)}
        }
    assert len(MIN_TIME.episodes("test")) == 2 * 250


def hand_episode(condition_kwargs, pair):
    """The env's own figures for one bank pair, rolled out here without the rollout module."""
    env = gym.make("PumaReachMinTime-v0", bank="test", **condition_kwargs)
    policy = make_policy("time_optimal", env)
    observation, reset_info = env.reset(seed=0, options={"pair": pair})
    steps = 0
    while True:
        observation, _, terminated, truncated, info = env.step(policy.predict(observation, deterministic=True)[0])
        steps += 1
        if terminated or truncated:
            break
    env.close()
    return reset_info, info, steps


@pytest.fixture(scope="module")
def scored(tmp_path_factory):
    out = tmp_path_factory.mktemp("min_time")
    config = EvaluateConfig(policy="time_optimal", protocol="min_time", episodes=3, out=str(out), jobs=2)
    return evaluate(config)


def test_a_registered_policy_is_scored_on_the_test_pairs_with_the_envs_own_figures(scored):
    card = json.loads(scored.files["json"].read_text())
    validate(card)
    assert card["protocol"]["name"] == "min_time" and card["protocol"]["episodes_per_group"] == 3
    assert card["protocol"]["source"]["goal_bank"]["sha256"] == BANK_SHA256 and not card["protocol"]["complete"]
    assert [(r["condition"], r["index"]) for r in card["episodes"]] == [
        (c, k) for c in ("nominal", "friction") for k in range(3)
    ]
    bank = load_bank("test")
    for row in card["episodes"]:
        reset_info, info, steps = hand_episode(MIN_TIME.conditions[row["condition"]], row["index"])
        stored = bank.pairs[row["index"]].optimal_time
        assert row["optimal_time"] == reset_info["optimal_time"] == stored[row["condition"]]
        assert row["nominal_optimal_time"] == reset_info["nominal_optimal_time"] == stored["nominal"]
        assert row["success"] == info["is_success"] and row["steps"] == steps
        assert read_number(row["time_to_goal"]) == info["time_to_goal"]
        assert read_number(row["gap"]) == pytest.approx(info["optimality_gap"], rel=1e-12, abs=1e-15)
        assert read_number(row["nominal_gap"]) == pytest.approx(info["nominal_optimality_gap"], rel=1e-12, abs=1e-15)
        # The normalised score T*/T: 0 for a pair not reached, at most 1.
        expected = min(1.0, row["optimal_time"] / read_number(row["time_to_goal"])) if row["success"] else 0.0
        assert row["score"] == pytest.approx(expected, rel=1e-12) and 0 <= row["score"] <= 1
    # The aggregates from the rows, by hand: a pair not reached counts as an infinite gap.
    for aggregate in card["aggregates"]:
        rows = [r for r in card["episodes"] if r["condition"] == aggregate["condition"]]
        for key in ("gap", "nominal_gap"):
            gaps = np.array([read_number(r[key]) for r in rows])
            expected = {"mean": gaps.mean(), "median": np.median(gaps), "worst": gaps.max()}
            expected["arrived_mean"] = gaps[np.isfinite(gaps)].mean()
            assert {k: read_number(v) for k, v in aggregate[key].items()} == pytest.approx(expected, rel=1e-12)
        assert aggregate["success_rate"] == np.mean([r["success"] for r in rows])
        score = aggregate["statistics"]["score"]
        assert score["mean"] == pytest.approx(np.mean([r["score"] for r in rows]), rel=1e-12) and score["count"] == 3
        arrived = [read_number(r["time_to_goal"]) for r in rows if r["success"]]
        assert aggregate["mean_time_to_goal"] == pytest.approx(np.mean(arrived), rel=1e-12)


def test_the_references_are_the_oracle_beside_time_optimal(scored):
    card = scored.card
    assert [r["policy"]["label"] for r in card["references"]] == ["time_optimal_oracle"]
    friction = next(a for a in card["references"][0]["aggregates"] if a["condition"] == "friction")
    ours = next(a for a in card["aggregates"] if a["condition"] == "friction")
    # The oracle knows the friction: it is closer to the plant's optimum than time_optimal.
    assert read_number(friction["gap"]["worst"]) < read_number(ours["gap"]["mean"])
    text = scored.files["md"].read_text()
    assert "| time_optimal_oracle (reference) | PumaReachMinTime-v0 | friction | 3 | 3 / 3 |" in text
    assert scored.files["png"].read_bytes()[:4] == b"\x89PNG"


def test_the_figure_draws_every_pairs_gap_sorted_per_policy(scored):
    from puma_gym.evaluate.plots import scorecard_figure
    from puma_gym.evaluate.scorecard import scorecard

    protocol = MIN_TIME
    entry = {"spec": "time_optimal_oracle", "kind": "registered", "algo": None, "label": "time_optimal_oracle",
             "sha256": None, "seeds": None}  # fmt: skip
    oracle = scorecard(protocol, "test", 3, False, entry, scored.references["time_optimal_oracle"])
    figure = scorecard_figure(scored.card, [oracle])
    for ax, condition in zip(figure.axes, ("nominal", "friction")):
        curves = {line.get_label(): line.get_ydata() for line in ax.get_lines() if line.get_label()[0] != "_"}
        for label, rows in (("time_optimal", scored.card["episodes"]), ("time_optimal_oracle", oracle["episodes"])):
            gaps = sorted(100 * read_number(r["gap"]) for r in rows if r["condition"] == condition)
            np.testing.assert_allclose(curves[label], gaps, rtol=1e-12)
    # A scorecard of another protocol or schema version is refused beside it.
    with pytest.raises(ValueError, match="scorecards of different protocols cannot be compared"):
        scorecard_figure(scored.card, [oracle | {"protocol": oracle["protocol"] | {"version": 2}}])
    with pytest.raises(ValueError, match="a scorecard of schema version 1 cannot be compared"):
        scorecard_figure(scored.card, [oracle | {"scorecard_version": 1}])


def test_a_scorecard_read_back_must_be_of_this_schema_version(scored, tmp_path):
    import json

    from puma_gym.evaluate import load_scorecard

    assert load_scorecard(scored.files["json"]) == json.loads(json.dumps(scored.card))
    old = tmp_path / "old.json"
    old.write_text(json.dumps(scored.card | {"scorecard_version": 1}))
    with pytest.raises(ValueError, match=r"old.json' is of schema version 1, this version reads 2"):
        load_scorecard(old)
    other = tmp_path / "other.json"
    other.write_text(json.dumps(scored.card | {"protocol": scored.card["protocol"] | {"split": "validation"}}))
    config = EvaluateConfig(policy="time_optimal", protocol="min_time", episodes=1, references=False,
                            beside=[str(other)], out=str(tmp_path / "out"), jobs=1)  # fmt: skip
    with pytest.raises(ValueError, match=r"min_time v1 \(test split\) against min_time v1 \(validation split\)"):
        evaluate(config)
    assert not (tmp_path / "out").exists()


def test_a_tracking_policy_and_the_train_split_are_refused(tmp_path, capsys):
    assert main(["evaluate", "--policy", "joint_pd", "--protocol", "min_time", "--out", str(tmp_path / "a")]) == 2
    assert "policy 'joint_pd' is a tracking policy, not for PumaReachMinTime-v0" in capsys.readouterr().err
    flags = ["evaluate", "--policy", "time_optimal", "--protocol", "min_time", "--split", "train"]
    assert main([*flags, "--out", str(tmp_path / "b")]) == 2
    assert (
        "split must be one of ['validation', 'test'] for the min_time protocol, got 'train'" in capsys.readouterr().err
    )
    assert main([*flags[:5], "--episodes", "251", "--out", str(tmp_path / "c")]) == 2
    assert "episodes must be an integer in [1, 250] for the min_time protocol" in capsys.readouterr().err
    assert not any((tmp_path / name).exists() for name in "abc")
