"""osc_adaptive: the online friction estimate is least squares, converges to the plant's friction
without being told it, and cuts osc's tracking error with friction to the level of knowing it."""

import gymnasium as gym
import numpy as np
import pytest

import puma_gym  # noqa: F401  (registers the envs)
from puma_gym.baselines import make_policy
from puma_gym.baselines.adaptive import (
    COULOMB_WIDTH,
    INITIAL_COVARIANCE,
    AdaptiveFriction,
    AdaptiveState,
    estimates,
    friction_regressor,
    model_torque,
    rls_update,
)
from puma_gym.models import load_model
from puma_gym.robot import Puma
from puma_gym.rollout import run_episode


def test_rls_without_forgetting_is_the_least_squares_fit_of_everything_seen():
    rng = np.random.default_rng(0)
    speeds = rng.uniform(-2, 2, 400)
    regressor = friction_regressor(speeds[:, None])[:, 0]  # (400, 2)
    target = regressor @ np.array([3.0, 0.7]) + rng.normal(0, 0.05, 400)
    estimate, covariance = np.zeros(2), 1e9 * np.eye(2)  # (almost) no prior
    for row, value in zip(regressor, target):
        estimate, covariance = rls_update(estimate, covariance, row, value, 1.0)
    fitted, *_ = np.linalg.lstsq(regressor, target, rcond=None)  # the batch fit, computed independently
    np.testing.assert_allclose(estimate, fitted, rtol=1e-6)
    np.testing.assert_allclose(np.linalg.inv(covariance), regressor.T @ regressor, rtol=1e-5)  # a 1e9 prior


def test_the_model_torque_is_the_robots_inverse_dynamics_row_by_row():
    robot = Puma()
    rng = np.random.default_rng(1)
    q, qd, qdd = (rng.uniform(-1, 1, (5, 3)) for _ in range(3))
    expected = np.array([robot.inverse_dynamics(*row) for row in zip(q, qd, qdd)])
    np.testing.assert_allclose(model_torque(robot, q, qd, qdd), expected, rtol=1e-12, atol=1e-12)


def test_it_is_never_told_the_friction_it_gets_the_nominal_model_and_starts_from_zero():
    policies = [make_policy("osc_adaptive", gym.make("PumaCircle-v0", friction_scale=s)) for s in (0.0, 2.0)]
    assert all(isinstance(p, AdaptiveFriction) for p in policies)
    nominal = Puma.from_model(load_model(scene=False))  # the model file, no friction applied
    for policy in policies:
        assert policy.robot.params == nominal.params == policy.base.controller.robot.params
        assert np.all(policy.initial_state(2).estimate == 0.0)
        assert np.all(policy.initial_state(2).covariance == INITIAL_COVARIANCE * np.eye(2))


def _estimate_after_a_lap(friction_scale):
    env = gym.make("PumaCircle-v0", friction_scale=friction_scale)
    policy = make_policy("osc_adaptive", env)
    observation, _ = env.reset(seed=0)
    state = None
    while True:
        action, state = policy.predict(observation, state)
        observation, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            return estimates(state)


@pytest.mark.parametrize("friction_scale", [0.0, 1.0, 2.0])
def test_the_estimate_converges_to_the_plants_friction_over_a_lap(friction_scale):
    params = Puma().params  # the documented friction: what MuJoCo runs at friction_scale 1
    found = _estimate_after_a_lap(friction_scale)
    viscous, coulomb = (
        friction_scale * np.array(params.friction_viscous),
        friction_scale * np.array(params.friction_coulomb),
    )
    np.testing.assert_allclose(found["viscous"][0], viscous, rtol=0.01, atol=0.01)
    np.testing.assert_allclose(found["coulomb"][0], coulomb, rtol=0.02, atol=0.01)


def test_with_friction_it_tracks_as_osc_does_without_and_the_nominal_case_is_unchanged():
    def after_start(name, condition):  # RMS after the first 0.2 s (the start transient is every policy's)
        episode = run_episode("PumaCircle-v0", name, 0, condition=condition)
        return np.sqrt(np.mean(episode.error[episode.time > 0.2] ** 2))

    assert after_start("osc", "friction") > 1e-3  # osc: 1.6 mm with the unmodelled friction
    assert after_start("osc_adaptive", "friction") < 0.05e-3  # 0.03 mm: the friction learnt
    assert after_start("osc_adaptive", "nominal") == pytest.approx(after_start("osc", "nominal"), abs=1e-6)


def test_a_batch_is_its_rows_and_episode_start_forgets_a_rows_estimate():
    env = gym.make("PumaCircle-v0", friction_scale=1.0)
    policy = make_policy("osc_adaptive", env)
    observations = []
    observation, _ = env.reset(seed=0)
    for _ in range(50):
        observations.append(observation)
        observation, *_ = env.step(policy.predict(observation, None)[0])
    # Two rows fed the same observations (one shifted by a step) keep two estimates, each equal to the row alone.
    # (One observation takes the float path, a batch the numpy one: the same arithmetic.)
    single, batch = None, None
    for k in range(1, 50):
        action, single = policy.predict(observations[k], single)
        actions, batch = policy.predict(np.stack([observations[k], observations[k - 1]]), batch)
        np.testing.assert_allclose(actions[0], action, rtol=1e-6)  # float32 actions
    np.testing.assert_allclose(batch.estimate[0], single.estimate[0], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(batch.covariance[0], single.covariance[0], rtol=1e-9, atol=1e-9)
    assert np.any(single.estimate != 0.0)
    # Both rows go on (row 0 a step, row 1 to row 0's last observation): episode_start restarts row 1 alone.
    following = np.stack([observation, observations[49]])
    _, restarted = policy.predict(following, batch, episode_start=np.array([False, True]))
    assert np.all(restarted.estimate[1] == 0.0)  # row 1 starts again from no estimate
    continued = policy.predict(observation, single)[1]  # row 0 goes on learning, as the row alone does
    np.testing.assert_allclose(restarted.estimate[0], continued.estimate[0], rtol=1e-9, atol=1e-12)
    # Without episode_start, the clock: row 1 shown a reset's observation (the time left jumps up) starts again.
    _, restarted = policy.predict(np.stack([observation, observations[0]]), batch)
    assert np.all(restarted.estimate[1] == 0.0) and np.any(restarted.estimate[0] != 0.0)
    with pytest.raises(ValueError, match="state must be the AdaptiveState"):
        policy.predict(observations[0], AdaptiveState(*batch))  # two rows for one observation
    with pytest.raises(ValueError, match="forgetting must be in"):
        AdaptiveFriction(policy.base, policy.robot, 0.002, forgetting=1.5)


def test_the_regressor_is_the_speed_and_its_smooth_sign():
    speeds = np.array([[-1.0, 0.0, 2 * COULOMB_WIDTH]])
    np.testing.assert_allclose(friction_regressor(speeds)[0, :, 0], speeds[0])
    np.testing.assert_allclose(friction_regressor(speeds)[0, :, 1], [np.tanh(-100.0), 0.0, np.tanh(2.0)])
