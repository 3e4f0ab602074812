"""osc on a declared model: the model's payload in its dynamics, its friction as a feedforward; the
plant's own model is osc_oracle."""

import gymnasium as gym
import numpy as np

import puma_gym  # noqa: F401  (registers the envs)
from puma_gym.baselines import make_policy


def test_osc_told_the_plant_is_its_oracle_action_for_action_and_tracks_the_friction_away():
    plant = {"friction_scale": 1.0, "payload": 1.0}
    env = gym.make("PumaCircle-v0", **plant)
    oracle, told = make_policy("osc_oracle", env), make_policy("osc", env, model=plant)
    nominal = make_policy("osc", env)
    observation, _ = env.reset(seed=0)
    errors = {"oracle": [], "nominal": []}
    nominal_env = gym.make("PumaCircle-v0", **plant)
    nominal_observation, _ = nominal_env.reset(seed=0)
    for _ in range(600):
        action = oracle.predict(observation)[0]
        np.testing.assert_array_equal(told.predict(observation)[0], action)
        observation, _, _, _, info = env.step(action)
        nominal_observation, _, _, _, nominal_info = nominal_env.step(nominal.predict(nominal_observation)[0])
        if info["time"] > 0.2:
            errors["oracle"].append(info["position_error"])
            errors["nominal"].append(nominal_info["position_error"])
    rms = {name: np.sqrt(np.mean(np.square(values))) for name, values in errors.items()}
    assert rms["oracle"] < 0.05 * rms["nominal"]


def test_osc_on_the_nominal_model_is_the_plain_controller():
    from puma_gym.baselines import ControllerPolicy

    env = gym.make("PumaCircle-v0")
    assert isinstance(make_policy("osc", env), ControllerPolicy)
    assert make_policy("osc", env, model={}).predict(env.reset(seed=0)[0])[0].shape == (3,)


def test_time_optimal_told_the_plant_is_its_oracle_action_for_action_and_arrives_sooner_than_on_the_nominal_model():
    plant = {"friction_scale": 1.0, "payload": 2.0, "torque_limit_scale": 0.8}
    env, nominal_env = gym.make("PumaReachMinTime-v0", **plant), gym.make("PumaReachMinTime-v0", **plant)
    oracle, told = make_policy("time_optimal_oracle", env), make_policy("time_optimal", env, model=plant)
    nominal = make_policy("time_optimal", nominal_env)
    observation, _ = env.reset(seed=0)
    nominal_observation, _ = nominal_env.reset(seed=0)
    arrived = {}
    for step in range(env.unwrapped.episode_steps):
        action = oracle.predict(observation)[0]
        np.testing.assert_array_equal(told.predict(observation)[0], action)
        observation, _, terminated, _, _ = env.step(action)
        if terminated and "oracle" not in arrived:
            arrived["oracle"] = step
        if "nominal" not in arrived:
            nominal_observation, _, done, _, _ = nominal_env.step(nominal.predict(nominal_observation)[0])
            if done:
                arrived["nominal"] = step
        if len(arrived) == 2:
            break
    assert arrived["oracle"] < arrived.get("nominal", env.unwrapped.episode_steps)


def test_time_optimal_on_the_nominal_model_and_a_bad_declared_model():
    import pytest

    env = gym.make("PumaReachMinTime-v0")
    observation, _ = env.reset(seed=0)
    np.testing.assert_array_equal(
        make_policy("time_optimal", env, model={}).predict(observation)[0],
        make_policy("time_optimal", env).predict(observation)[0],
    )
    with pytest.raises(ValueError, match=r"model\['payload'\] must be a number in \[0, 10\]"):
        make_policy("time_optimal", env, model={"payload": -1.0})
