"""The plan residual: what it observes against MuJoCo, its untrained agent is time_optimal, its env's
reward and consistency with the policy, its training and loading."""

import json

import gymnasium as gym
import numpy as np
import pytest
from conftest import measured_motion, plant_optimum

import puma_gym  # noqa: F401  (registers the ids)
from puma_gym.baselines import make_policy
from puma_gym.baselines.goal_policies import min_time_goal_motion
from puma_gym.rl.plan_residual import (
    FEATURE_SIZE,
    PLAN_SCALE_MAX,
    PlanResidualEnv,
    PlanResidualPolicy,
    plan_friction_scale,
    plan_residual_from,
    window_features,
)
from puma_gym.tasks.goal_bank import load_bank

pytest.importorskip("stable_baselines3")
from puma_gym.rl.plan_training import PlanTrainConfig, train_plan_residual
from puma_gym.rl.registry import residual_policy
from puma_gym.rl.residual_agent import load_agent, make_agent
from puma_gym.rl.training import evaluate

ENV_ID = "PumaReachMinTime-v0"
HOME, READY = np.zeros(3), np.array([0.096, 0.967, -1.061])


class Constant:
    """An agent whose action is always ``action``; it keeps what it was shown."""

    def __init__(self, action):
        self.action, self.seen = np.array([[action]], dtype=np.float32), []

    def predict(self, observation, deterministic=True):
        self.seen.append(np.array(observation))
        return self.action, None


def rollout(policy, env, **reset):
    """(the last info, the actions) of one episode of ``policy`` on ``env``."""
    observation, _ = env.reset(seed=0, **reset)
    actions = []
    while True:
        action = policy.predict(observation)[0]
        actions.append(action)
        observation, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            return info, np.array(actions)


def policy_for(env, agent):
    unwrapped = env.unwrapped
    return PlanResidualPolicy(unwrapped.nominal_robot, unwrapped.dt, unwrapped.model.opt.timestep, agent)


@pytest.mark.parametrize("scale", [0.5, 2.0])
def test_its_features_are_the_moments_whose_ratio_is_the_plants_friction(scale):
    # From MuJoCo's record of time_optimal's window: sum(r f) / sum(f f) over the joints is the scale of
    # MuJoCo's damping and frictionloss (the fit's -0.5 to -1 %).
    features = window_features(*measured_motion(friction_scale=scale))
    assert features.shape == (FEATURE_SIZE,) and features.dtype == np.float32
    assert np.all(features[3:] > 0)  # every joint moves in the window from home to ready
    np.testing.assert_allclose(features[:3] / features[3:], scale, rtol=0.03)  # each joint's own fit


def test_an_action_is_a_friction_scale_by_its_magnitude():
    assert [plan_friction_scale(a) for a in (0.0, 0.25, -0.25, 1.0, -3.0)] == [0.0, 1.0, 1.0, PLAN_SCALE_MAX, 4.0]
    with pytest.raises(ValueError, match="finite"):
        plan_friction_scale(np.nan)


def test_the_untrained_agent_is_time_optimal():
    env = gym.make(ENV_ID, friction_scale=1.0)
    agent = make_agent(PlanResidualEnv(gym.make(ENV_ID, friction_scale=1.0)), seed=0)
    untrained = policy_for(env, agent)
    _, actions = rollout(untrained, env)
    _, fixed = rollout(make_policy("time_optimal", env), env)
    np.testing.assert_array_equal(actions, fixed)
    assert untrained.scales == [0.0] and untrained.replanned == [False]


def test_the_plants_friction_replans_to_within_three_percent_of_its_optimum():
    env = gym.make(ENV_ID, friction_scale=1.0)
    agent = Constant(0.25)  # a friction scale of 1: the plant's
    policy = policy_for(env, agent)
    info, _ = rollout(policy, env)
    fixed, _ = rollout(make_policy("time_optimal", env), env)
    optimum = plant_optimum(env, HOME, READY)
    assert info["is_success"] and info["time_to_goal"] / optimum - 1 <= 0.03 < 0.3 < fixed["time_to_goal"] / optimum - 1
    assert policy.scales == [1.0] and policy.replanned == [True] and len(agent.seen) == 1
    # what it was shown is the window of MuJoCo's record
    np.testing.assert_allclose(agent.seen[0][0], window_features(*measured_motion(friction_scale=1.0)), rtol=1e-5)


def test_the_env_shows_the_agent_what_the_policy_decides_on_and_rewards_the_time():
    inner = gym.make(ENV_ID, friction_scale=1.0, bank="validation")
    env = PlanResidualEnv(inner)
    env._agent = env.policy.agent = shown = Constant(0.0)  # keeps the features the policy decides on
    observation, reset_info = env.reset(seed=0, options={"pair": 3})
    assert "optimal_time" in reset_info and observation.shape == env.observation_space.shape
    _, reward, terminated, truncated, info = env.step(np.array([0.25]))
    np.testing.assert_array_equal(shown.seen[0][0], observation)
    assert terminated and not truncated and info["inner_terminated"] and info["friction_scale"] == 1.0
    # minus the time to the goal over the first plan's duration, that plan solved here for the pair
    pair = load_bank("validation")[3]
    first = min_time_goal_motion(env.policy.robot, pair.start, pair.goal, inner.unwrapped.dt)
    assert info["is_success"] and reward == pytest.approx(-info["time_to_goal"] / first.duration, rel=1e-9)


def test_an_episode_that_never_arrives_is_rewarded_at_its_time_limit():
    inner = gym.make(ENV_ID, friction_scale=1.0, time_limit_factor=1.05)
    env = PlanResidualEnv(inner)
    env.reset(seed=0)
    _, reward, terminated, _, info = env.step(np.array([1.0]))  # 4x the friction: it overshoots
    assert terminated and info["inner_truncated"] and not info["is_success"]
    limit = inner.unwrapped.episode_steps * inner.unwrapped.dt
    first = min_time_goal_motion(env.policy.robot, HOME, READY, inner.unwrapped.dt)  # the default move
    assert reward == pytest.approx(-limit / first.duration, rel=1e-9)


def test_an_episode_over_within_the_window_ends_at_the_first_step_whatever_the_action():
    env = PlanResidualEnv(gym.make(ENV_ID, friction_scale=1.0, max_episode_steps=3))
    observation, _ = env.reset(seed=0)
    assert np.all(np.isfinite(observation))
    _, _, terminated, _, info = env.step(np.array([0.25]))
    assert terminated and info["inner_truncated"] and info["control_steps"] == 3 and info["friction_scale"] is None
    with pytest.raises(ValueError, match="action must hold one number"):
        env.step(np.zeros(3))


def test_with_several_plants_a_seeded_env_repeats_its_plants_and_their_episodes():
    def episodes():
        plants = [gym.make(ENV_ID, friction_scale=s, bank="train") for s in (0.0, 1.0)]
        env = PlanResidualEnv(plants[0], plants=plants[1:])
        drawn = []
        for k in range(12):
            _, info = env.reset(seed=7) if k == 0 else env.reset()
            drawn.append((env.unwrapped.settings.friction_scale, info["optimal_time"]))
        env.close()
        return drawn

    first = episodes()
    assert first == episodes() and {plant for plant, _ in first} == {0.0, 1.0}
    with pytest.raises(ValueError, match="same task"):
        PlanResidualEnv(gym.make(ENV_ID, bank="train"), plants=[gym.make("PumaReach-v0")])
    with pytest.raises(ValueError, match="same bank split"):
        PlanResidualEnv(gym.make(ENV_ID, bank="train"), plants=[gym.make(ENV_ID, bank="validation")])


def test_a_trained_run_saves_the_checkpoint_chosen_on_validation_and_loads_as_the_policy(tmp_path):
    config = PlanTrainConfig(seed=0, timesteps=2, eval_every=1, eval_pairs=1, out=str(tmp_path))
    result = train_plan_residual(config)
    sidecar = json.loads((tmp_path / "plan_residual_seed0" / "best_model.json").read_text())
    curve = (tmp_path / "plan_residual_seed0" / "learning_curve.csv").read_text().splitlines()
    assert curve[0] == "steps,minutes,score,gap,success,mean_scale" and len(curve) == 1 + 3
    scores = [float(line.split(",")[2]) for line in curve[1:]]
    assert result["best"] == {"steps": [0, 1, 2][int(np.argmin(scores))], "score": min(scores)}
    assert sidecar["chosen_at"] == result["best"]["steps"] and sidecar["acts_on"] == "plan"
    # the zip is the chosen checkpoint: scored afresh on the validation pair, its row's score
    validation = PlanResidualEnv(gym.make(ENV_ID, friction_scale=1.0, bank="validation"))
    rescored = evaluate(load_agent(result["model"])[0], validation, [{"seed": 0, "options": {"pair": 0}}])
    assert rescored["score"] == pytest.approx(sidecar["validation_score"], rel=1e-9)
    env = gym.make(ENV_ID, friction_scale=1.0)
    policy = residual_policy(result["model"], env)
    assert isinstance(policy, PlanResidualPolicy)
    info, _ = rollout(policy, env)
    assert info["is_success"] and policy.scales[0] == plan_friction_scale(
        policy.agent.predict(policy.features(policy._measured[0])[None], deterministic=True)[0]
    )
    with pytest.raises(ValueError, match=r"trained on PumaReachMinTime-v0 .*, not for the circle task"):
        residual_policy(result["model"], gym.make("PumaCircle-v0"))
    with pytest.raises(ValueError, match="acts on the minimum-time task, not the circle task"):
        plan_residual_from(policy.agent, sidecar, gym.make("PumaCircle-v0").unwrapped)
    with pytest.raises(ValueError, match="friction scales up to 2"):
        plan_residual_from(policy.agent, {**sidecar, "plan_scale_max": 2}, env.unwrapped)
    with pytest.raises(ValueError, match="estimate_steps"):
        plan_residual_from(policy.agent, {**sidecar, "estimate_steps": 5.7}, env.unwrapped)


def test_bad_training_arguments_name_themselves():
    with pytest.raises(ValueError, match="timesteps"):
        PlanTrainConfig(timesteps=0)
    with pytest.raises(ValueError, match="friction_scales"):
        PlanTrainConfig(friction_scales=())
    with pytest.raises(ValueError, match="friction_scales"):
        PlanTrainConfig(friction_scales=(-1.0,))
    with pytest.raises(ValueError, match="each plant once"):
        PlanTrainConfig(friction_scales=(1.0, 1.0))
