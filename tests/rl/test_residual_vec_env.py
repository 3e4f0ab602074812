"""ResidualVecEnv: N arms of the residual rule in one batch, each arm what ResidualWrapper gives one env."""

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import puma_gym  # noqa: F401  (registers the envs)
from puma_gym.baselines import make_policy
from puma_gym.rl.residual_vec_env import ResidualVecEnv
from puma_gym.rl.train_config import TrainConfig, wrap
from puma_gym.vector import as_sb3_vec_env, make_vector_env

KWARGS = {"friction_scale": 1.0, "reset_noise_scale": 0.01, "laps": 0.2}  # 500-step episodes


def arms(count, repeat):
    venv = make_vector_env("PumaCircle-v0", count, autoreset_mode="same_step", **KWARGS)
    env = ResidualVecEnv(as_sb3_vec_env(venv), make_policy("osc", venv), 0.2, repeat)
    env.seed(5)
    return env, env.reset()


def single(seed, repeat):
    env = wrap(gym.make("PumaCircle-v0", **KWARGS), "osc", 0.2, repeat)
    return env, env.reset(seed=seed)[0]


def test_each_arm_is_the_residual_wrapper_on_its_own_env():
    rng = np.random.default_rng(0)
    residuals = rng.uniform(-1, 1, (50, 3, 3)).astype(np.float32)
    env, observations = arms(3, 10)
    singles = [single(5 + i, 10) for i in range(3)]
    for i, (_, first) in enumerate(singles):
        np.testing.assert_allclose(observations[i], first, atol=1e-12)
    for k in range(50):  # 500 control steps: the 50th agent step ends every arm's episode
        observations, rewards, dones, infos = env.step(residuals[k])
        for i, (one, _) in enumerate(singles):
            observation, reward, terminated, truncated, _ = one.step(residuals[k, i])
            ended = terminated or truncated
            assert dones[i] == ended == (k == 49)
            seen = infos[i]["terminal_observation"] if ended else observations[i]
            np.testing.assert_allclose(seen, observation, atol=1e-9)
            assert rewards[i] == pytest.approx(reward, rel=1e-6)  # (SB3's rewards are float32)


def test_an_episode_that_ends_inside_a_repeat_ends_at_that_agent_step():
    # 500 control steps with a repeat of 7: the 72nd agent step ends the episode after 3 of its 7 steps.
    env, _ = arms(2, 7)
    one, _ = single(5, 7)
    zero = np.zeros((2, 3), dtype=np.float32)
    for _ in range(71):
        _, _, dones, _ = env.step(zero)
        one.step(zero[0])
        assert not dones.any()
    observations, rewards, dones, infos = env.step(zero)
    final, reward, _, truncated, info = one.step(zero[0])
    assert dones.all() and truncated and info["control_steps"] == 3
    np.testing.assert_allclose(infos[0]["terminal_observation"], final, atol=1e-9)
    assert rewards[0] == pytest.approx(reward, rel=1e-6)  # the mean over its 3 steps
    assert infos[0]["time"] == pytest.approx(500 * 0.002)  # the info of the ended episode's last step
    # The arm was reset and is in its new episode (4 base-only steps into it): not where the old one ended.
    assert np.linalg.norm(observations[0][:3] - final[:3]) > 1e-3


def test_training_on_the_vector_env_runs_and_is_refused_for_min_time(tmp_path):
    from puma_gym.rl.training import train

    config = TrainConfig(base="osc", friction_scale=1.0, n_envs=4, gradient_steps=4, timesteps=80, eval_every=40,
                         eval_seeds=(1000,), out=str(tmp_path), progress=False)  # fmt: skip
    result = train(config)
    assert config.run_name.endswith("_osc_4arms_4gs_seed0")
    with open(result["learning_curve"]) as handle:
        assert [line.split(",")[0] for line in handle.read().splitlines()[1:]] == ["0", "40", "80"]
    assert result["untrained"]["steps"] == 0 and result["best"]["score"] > 0
    with pytest.raises(ValueError, match="n_envs > 1 is for the tracking tasks"):
        TrainConfig(env_id="PumaReachMinTime-v0", base="time_optimal", n_envs=4)
