"""Learning on the minimum-time task: the training env, a training run, the residual on it."""

import csv
import json
import math

import gymnasium as gym
import numpy as np
import pytest

import puma_gym  # noqa: F401  (registers the envs)
from puma_gym.baselines import make_policy
from puma_gym.rl.residual_wrapper import ResidualWrapper
from puma_gym.rl.train_config import TrainConfig, wrap
from puma_gym.rollout import run_episode
from puma_gym.tasks.goal_bank import load_bank

ENV_ID = "PumaReachMinTime-v0"
DT = 0.002


def test_the_training_env_and_the_evaluation_env_both_have_the_envs_own_reward():
    config = TrainConfig(env_id=ENV_ID, base="time_optimal", timesteps=10, progress=False)
    assert config.min_time and config.run_name == f"{ENV_ID}_nominal_residual_time_optimal_seed0"
    train_env, eval_env = config.make_env(), config.evaluation_env()
    assert isinstance(train_env, ResidualWrapper) and isinstance(eval_env, ResidualWrapper)
    for env in (train_env, eval_env):
        env.reset(seed=3)
        _, reward, terminated, truncated, info = env.step(np.zeros(3, dtype=np.float32))
        # Minus the time: -dt per control step, the mean over the agent step's 10.
        assert not (terminated or truncated) and info["control_steps"] == 10
        assert reward == pytest.approx(-DT, rel=1e-12)


def test_a_short_training_run_scores_by_the_gap_and_its_model_runs_on_the_env(tmp_path, capsys):
    pytest.importorskip("stable_baselines3")
    from puma_gym.cli import main
    from puma_gym.rl.registry import residual_policy

    argv = ["train", "--env", ENV_ID, "--base", "time_optimal", "--timesteps", "60", "--eval-every", "30",
            "--eval-seeds", "1000", "--out", str(tmp_path), "--no-progress"]  # fmt: skip
    assert main(argv) == 0
    assert "optimality gap" in capsys.readouterr().out
    run = tmp_path / f"{ENV_ID}_nominal_residual_time_optimal_seed0"
    sidecar = json.loads((run / "best_model.json").read_text())
    assert (sidecar["env_id"], sidecar["base_policy"], sidecar["action_repeat"]) == (ENV_ID, "time_optimal", 10)
    with (run / "learning_curve.csv").open() as handle:
        curve = list(csv.DictReader(handle))
    assert [int(row["steps"]) for row in curve] == [0, 30, 60]
    # The untrained agent is its base: its score is time_optimal's gap from the evaluation start.
    env = gym.make(ENV_ID, reset_noise_scale=0.01)
    base = make_policy("time_optimal", env)
    observation, _ = env.reset(seed=1000)
    while True:
        observation, _, terminated, truncated, info = env.step(base.predict(observation)[0])
        if terminated or truncated:
            break
    assert float(curve[0]["score"]) == pytest.approx(info["optimality_gap"], rel=1e-12)
    assert float(curve[0]["success"]) == 1.0
    policy = residual_policy(run / "best_model.zip", gym.make(ENV_ID))
    episode = run_episode(ENV_ID, "residual", 0, policy=policy)
    assert episode.success and math.isfinite(episode.optimality_gap)


def test_a_bank_run_trains_on_the_train_split_and_is_chosen_on_the_validation_pairs():
    config = TrainConfig(env_id=ENV_ID, base="time_optimal", bank=True, eval_episodes=3, friction_scale=1.0)
    assert config.run_name == f"{ENV_ID}_friction_bank_residual_time_optimal_seed0"
    assert config.evaluation_episodes() == [{"seed": 0, "options": {"pair": k}} for k in range(3)]
    train_env, eval_env = config.make_env(), config.evaluation_env()
    assert train_env.unwrapped.spec.kwargs["bank"] == "train" and eval_env.unwrapped.spec.kwargs["bank"] == "validation"
    validation = load_bank("validation")
    observation, info = eval_env.reset(seed=0, options={"pair": 2})
    np.testing.assert_array_equal(observation[:3], validation.pairs[2].start)
    assert info["optimal_time"] == validation.pairs[2].optimal_time["friction"]
    # The train split's pairs, none of the validation's, are what training draws.
    validation_starts = {tuple(p.start) for p in validation.pairs}
    for seed in range(20):
        observation, _ = train_env.reset(seed=seed)
        assert tuple(observation[:3].astype(float)) not in validation_starts
    for bad, message in (
        ({"env_id": "PumaCircle-v0", "bank": True}, "bank is for the ids with a bank"),
        ({"env_id": ENV_ID, "bank": True, "env_kwargs": {"bank": "test"}}, "not both"),
        ({"env_id": ENV_ID, "bank": True, "eval_episodes": 0}, "eval_episodes"),
    ):
        with pytest.raises(ValueError, match=message):
            TrainConfig(**bad)


class _Constant:
    """A model whose every action is ``action``: SB3's predict, for ``training.evaluate``."""

    def __init__(self, action):
        self.action = np.asarray(action, dtype=np.float32)

    def predict(self, observation, deterministic=True):
        return self.action, None


def test_a_failed_or_diverged_episode_scores_at_its_time_limit_whenever_it_ended():
    from puma_gym.rl.training import evaluate

    limit = gym.make(ENV_ID).unwrapped
    optimum = limit.reset(seed=0)[1]["optimal_time"]
    at_the_limit = limit.episode_steps * DT / optimum - 1.0  # the episode's own limit, set at reset
    # No torque at all (SAC from scratch's zero): the arm falls and never arrives, truncated at the limit.
    fails = evaluate(_Constant(np.zeros(3)), wrap(gym.make(ENV_ID), "none", 1.0, 10), [{"seed": 0}])
    assert fails["success"] == 0.0 and fails["score"] == pytest.approx(at_the_limit, rel=1e-12)
    assert fails["gap"] == math.inf
    # A model that makes the simulation diverge at its third step (an infinite joint speed): the
    # episode ends there, and is scored at its time limit too.
    env = wrap(gym.make(ENV_ID), "none", 1.0, 1)

    class Diverging(_Constant):
        calls = 0

        def predict(self, observation, deterministic=True):
            Diverging.calls += 1
            if Diverging.calls == 3:
                env.unwrapped.data.qvel[0] = np.inf
            return super().predict(observation, deterministic)

    diverged = evaluate(Diverging(np.zeros(3)), env, [{"seed": 0}])
    assert Diverging.calls == 3  # it did end at the divergence, long before its time limit
    assert diverged["success"] == 0.0 and diverged["score"] == pytest.approx(at_the_limit, rel=1e-12)
