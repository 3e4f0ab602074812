"""The residual agent's disturbance observation: the torque the nominal model does not explain."""

import gymnasium as gym
import numpy as np
import pytest

import puma_gym  # noqa: F401  (registers the envs)
from puma_gym import Puma
from puma_gym.baselines import make_policy
from puma_gym.rl.disturbance import DISTURBANCE_SIZE, FEATURE_BOUND, DisturbanceObserver
from puma_gym.rl.residual_wrapper import ResidualWrapper
from puma_gym.rl.train_config import TrainConfig, wrap


def _features_beside_the_documented_friction(friction_scale: float, agent_steps: int = 100, repeat: int = 10):
    """Run osc on PumaCircle-v0 with the observer beside it: each agent step's feature, and the
    documented friction b v + c sign(v) at each control step's mid-step speed, averaged the same way
    (over the torque limits). The friction comes from the robot's parameters, not from the observer."""
    env = gym.make("PumaCircle-v0", friction_scale=friction_scale)
    observation, _ = env.reset(seed=0)
    base = make_policy("osc", env)
    robot = Puma()
    params, limits = robot.params, robot.torque_limits
    viscous = friction_scale * np.array(params.friction_viscous)
    coulomb = friction_scale * np.array(params.friction_coulomb)
    observer = DisturbanceObserver(robot, env.unwrapped.dt)
    state = observer.initial_state(1)
    features, documented = [], []
    for _ in range(agent_steps):
        friction = []
        for _ in range(repeat):
            action = base.predict(observation)[0]
            state = observer.act(state, observation[None], action.astype(np.float64)[None] * limits)
            following, *_ = env.step(action)
            state = observer.observe(state, following[None])
            speed = 0.5 * (observation[3:6] + following[3:6])
            friction.append((viscous * speed + coulomb * np.sign(speed)) / limits)
            observation = following
        feature, state = observer.take(state)
        features.append(feature[0])
        documented.append(np.mean(friction, axis=0))
    return np.array(features)[5:], np.array(documented)[5:]  # after the first agent steps' start


def test_with_friction_the_feature_is_the_plants_friction_over_the_torque_limits():
    features, documented = _features_beside_the_documented_friction(1.0)
    error = np.abs(features - documented)
    # Away from a velocity reversal (where MuJoCo's friction loss is a soft constraint, not a sign) it
    # is the friction to 1 %; everywhere within a tenth of the largest friction.
    relative = np.median(error / np.abs(documented), axis=0)
    assert np.all(relative < 0.01), relative
    assert np.all(np.percentile(error, 95, axis=0) < 0.1 * np.abs(documented).max(axis=0))


def test_on_the_nominal_plant_the_feature_is_nothing():
    features, _ = _features_beside_the_documented_friction(0.0, agent_steps=40)
    documented = _features_beside_the_documented_friction(1.0, agent_steps=40)[1]
    # The finite difference's and MuJoCo's integrator's share: under 0.5 % of the friction it would see.
    assert np.abs(features).max() < 0.005 * np.abs(documented).max()


def test_the_first_decision_sees_zeros_and_a_diverging_step_is_bounded():
    robot = Puma()
    observer = DisturbanceObserver(robot, 0.002)
    state = observer.initial_state(2)
    feature, state = observer.take(state)
    np.testing.assert_array_equal(feature, np.zeros((2, 3)))
    observation = np.zeros((2, 37))
    state = observer.act(state, observation, np.zeros((2, 3)))
    exploded = observation.copy()
    exploded[:, 3:6] = 1e9  # a step that diverged: a speed no arm reaches
    feature, state = observer.take(observer.observe(state, exploded))
    assert np.all(np.abs(feature) == FEATURE_BOUND) and np.all(np.isfinite(feature))
    assert state.count.tolist() == [0, 0]  # the sums start again at each decision


def test_the_wrapper_shows_the_agent_the_feature_and_the_env_its_own_observation():
    env = wrap(gym.make("PumaCircle-v0", friction_scale=1.0), "osc", 0.2, 10, observe_disturbance=True)
    assert env.observation_space.shape == (37 + DISTURBANCE_SIZE,)
    observation, _ = env.reset(seed=0)
    np.testing.assert_array_equal(observation[37:], np.zeros(3))  # no step yet
    for _ in range(20):
        observation, _, _, _, info = env.step(np.zeros(3))
    np.testing.assert_array_equal(observation[37:], info["disturbance"])
    assert env.observer.scale == 1.0  # over the torque limits, as the actions
    assert np.all(np.abs(observation[37:]) > 1e-3)  # the friction seen while the arm moves on its circle
    plain = wrap(gym.make("PumaCircle-v0"), "osc", 0.2, 10)
    assert plain.observation_space.shape == (37,)


def test_the_disturbance_observation_trains_on_one_env_and_names_its_run():
    config = TrainConfig(base="osc", friction_range=(0.0, 2.0), observe_disturbance=True)
    assert config.run_name.endswith("_residual_osc_disturbance_seed0")
    assert config.make_env().observation_space.shape == (40,)
    with pytest.raises(ValueError, match="observe_disturbance trains on one env"):
        TrainConfig(base="osc", observe_disturbance=True, n_envs=4)


def test_the_feature_is_in_the_agents_action_units():
    robot = Puma()
    observation = np.zeros((1, 37))
    following = observation.copy()
    following[0, 3:6] = [0.01, -0.02, 0.03]  # some acceleration over the step
    features = []
    for scale in (1.0, 0.2):
        observer = DisturbanceObserver(robot, 0.002, scale)
        state = observer.act(observer.initial_state(1), observation, np.array([[10.0, -5.0, 1.0]]))
        features.append(observer.take(observer.observe(state, following))[0])
    np.testing.assert_allclose(features[1], 5.0 * features[0], rtol=1e-12)
    with pytest.raises(ValueError, match="scale"):
        DisturbanceObserver(robot, 0.002, 0.0)


def test_the_minimum_time_task_trains_with_it_on_the_plain_wrapper():
    config = TrainConfig(
        env_id="PumaReachMinTime-v0", base="time_optimal", friction_scale=1.0, observe_disturbance=True
    )
    env = config.make_env()  # the ResidualWrapper itself: the task's 16 entries, then the feature
    assert type(env) is ResidualWrapper and env.observation_space.shape == (19,)
    observation, _ = env.reset(seed=0)
    assert observation.shape == (19,) and np.all(observation[16:] == 0.0)
    for _ in range(3):
        observation, reward, *_, info = env.step(np.zeros(3))
    # The env's own reward, its mean over the repeat: -dt per control step.
    assert info["control_steps"] == config.action_repeat
    assert np.isfinite(reward) and reward == pytest.approx(-env.unwrapped.dt, rel=1e-12)
    np.testing.assert_array_equal(observation[16:], info["disturbance"])
    assert np.abs(observation[16:]).max() > 0.0  # the arm moves against the friction
