"""The bundled tracking residuals are the seeds their study chose on validation references, and they
reproduce the study's records on its test references (the records the README's figures are computed from)."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import puma_gym  # noqa: F401  (registers the ids)
from puma_gym.baselines import POLICIES, make_policy
from puma_gym.rl.registry import PRETRAINED

pytest.importorskip("stable_baselines3")

RECORDS = Path(__file__).resolve().parents[2] / "docs" / "results" / "tracking_residuals.json"
LEARNED = ("residual_sac", "residual_sac_osc")


def study():
    return json.loads(RECORDS.read_text())["records"]


@pytest.mark.parametrize("name", LEARNED)
def test_the_bundled_model_is_the_seed_chosen_on_validation(name):
    runs = [r for r in study()["runs"] if r["policy"] == name]
    assert len(runs) >= 3  # every learned figure has at least three seeds
    chosen = min(runs, key=lambda r: r["validation_score"])
    assert [r["seed"] for r in runs if r["bundled"]] == [chosen["seed"]]
    sidecar = json.loads(PRETRAINED[name].path.with_suffix(".json").read_text())
    assert sidecar["seed"] == chosen["seed"] and sidecar["env_id"] == "PumaTrack-v0"
    assert sidecar["best_at_step"] == chosen["chosen_at"]
    assert sidecar["bank"] == {"trained_on": "train", "chosen_on": "validation", "validation_episodes": 12}


@pytest.mark.heavy
@pytest.mark.parametrize("name", LEARNED)
@pytest.mark.parametrize("condition", ["nominal", "friction"])
def test_the_bundled_model_reproduces_its_test_records(name, condition):
    records = study()
    seed = next(r["seed"] for r in records["runs"] if r["policy"] == name and r["bundled"])
    index = 3
    (recorded,) = [
        e
        for e in records["episodes"]
        if e["policy"] == name and e["seed"] == seed and e["condition"] == condition and e["index"] == index
    ]
    env = gym.make("PumaTrack-v0", split="test", friction_scale=1.0 if condition == "friction" else 0.0)
    policy = make_policy(name, env)
    observation, _ = env.reset(seed=0, options={"index": index})
    errors = []
    for _ in range(env.unwrapped.episode_steps):  # the README's plain loop
        action, _ = policy.predict(observation, deterministic=True)
        observation, _, terminated, truncated, info = env.step(action)
        errors.append(info["position_error"])
        if terminated or truncated:
            break
    env.close()
    # The study ran the 256 references as one batch: the agent's float32 network rounds a batch's last
    # bits differently from one row, and the closed loop carries that (residual_sac_osc acts on the
    # error in mm): held to 5e-3, as the batch-equals-rows test of the policies is.
    assert 1e3 * np.sqrt(np.mean(np.square(errors))) == pytest.approx(recorded["rms_error"], rel=5e-3)


@pytest.mark.parametrize("name", LEARNED)
def test_a_residual_trained_on_the_task_space_bank_runs_on_the_course_circles_and_not_in_joint_space(name):
    assert POLICIES[name].runs_on("PumaCircle-v0") and POLICIES[name].runs_on("PumaTrack-v0")
    assert not POLICIES[name].runs_on("PumaReach-v0") and not POLICIES[name].runs_on("PumaTrackJoint-v0")
    make_policy(name, gym.make("PumaCircle-v0"))
    with pytest.raises(ValueError, match="is for"):
        make_policy(name, gym.make("PumaTrackJoint-v0"))


PLAN_RECORDS = RECORDS.with_name("min_time_plan_residual.json")


def plan_study():
    return json.loads(PLAN_RECORDS.read_text())["records"]


def test_the_bundled_plan_residual_is_the_seed_chosen_on_validation():
    runs = plan_study()["runs"]
    assert len(runs) >= 3  # every learned figure has at least three seeds
    chosen = min(runs, key=lambda r: r["validation"])
    assert [r["seed"] for r in runs if r["bundled"]] == [chosen["seed"]]
    sidecar = json.loads(PRETRAINED["residual_sac_plan"].path.with_suffix(".json").read_text())
    assert sidecar["seed"] == chosen["seed"] and sidecar["acts_on"] == "plan"
    assert sidecar["friction_scales"] == [0.0, 1.0]  # trained on both plants the protocol scores


@pytest.mark.heavy
@pytest.mark.parametrize("condition", ["nominal", "friction"])
def test_the_bundled_plan_residual_reproduces_its_test_records(condition):
    from puma_gym.evaluate.scorecard import read_number
    from puma_gym.tasks.goal_bank import load_bank

    records = plan_study()
    run = next(r for r in records["runs"] if r["bundled"])
    position = 5
    pair = load_bank("test").pairs[position]
    env = gym.make("PumaReachMinTime-v0", bank="test", friction_scale=1.0 if condition == "friction" else 0.0)
    policy = make_policy("residual_sac_plan", env)
    observation, info = env.reset(seed=0, options={"pair": pair.index})
    while True:  # the README's plain loop
        action, _ = policy.predict(observation, deterministic=True)
        observation, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
    assert info["optimality_gap"] == pytest.approx(read_number(run["test"][condition][position]), rel=1e-9)
