"""The minimum-time task's policies: their plans, the zero-order-hold feedforward, the gap, the limits."""

import gymnasium as gym
import numpy as np
import pytest
from conftest import plant_optimum

import puma_gym  # noqa: F401  (registers the ids)
from puma_gym import Puma
from puma_gym.baselines import POLICIES, make_policy
from puma_gym.baselines.goal_policies import (
    TRACKING_HEADROOM,
    computetf_cubic,
    fastest_cubic,
    min_time_goal_motion,
)
from puma_gym.planning import cubic_peak_torque, min_time_point_to_point
from puma_gym.trajectories import cubic, min_duration

ENV_ID = "PumaReachMinTime-v0"
HOME, READY = np.zeros(3), np.array([0.096, 0.967, -1.061])
DT = 0.002
MIN_TIME_POLICIES = sorted(name for name, spec in POLICIES.items() if spec.objective == "min_time")


def episode(policy_name, seed=0, **kwargs):
    """(last info, applied torques, demanded torques, steps) of one episode."""
    env = gym.make(ENV_ID, **kwargs)
    policy = make_policy(policy_name, env)
    observation, _ = env.reset(seed=seed)
    applied, demanded = [], []
    while True:
        action, _, torque = policy.predict_torque(observation)
        demanded.append(torque)
        observation, _, terminated, truncated, info = env.step(action)
        applied.append(info["torque"])
        if terminated or truncated:
            return info, np.array(applied), np.array(demanded), len(applied)


def open_loop(torques, kwargs=None):
    """Where MuJoCo takes the arm from home at rest under the torques (K, 3) N m, one per control step."""
    env = gym.make(ENV_ID, **(kwargs or {}))
    env.reset(seed=0)
    limits = env.unwrapped.robot.torque_limits
    for tau in torques:
        env.step((tau / limits).astype(np.float32))
    return env.unwrapped.data.qpos.copy(), env.unwrapped.data.qvel.copy()


def test_time_optimal_gap_is_within_three_percent_and_it_never_asks_for_more_than_the_limits():
    info, applied, demanded, _ = episode("time_optimal")
    limits = Puma().torque_limits
    assert info["is_success"] and 0.0 < info["optimality_gap"] <= 0.03  # 1.7 % at 98 % of the limits
    assert np.all(np.abs(demanded) <= limits) and np.all(np.abs(applied) <= limits)
    assert np.max(np.abs(applied) / limits) > 0.97  # and it does use the torque it has


def test_the_zero_order_hold_feedforward_alone_lands_on_the_goal():
    # Open loop, on MuJoCo: the interval means reach the goal to about a mrad, the plan's torque at
    # the start of each interval (what ignoring the hold gives) misses it by tens of mrad.
    motion = min_time_goal_motion(Puma(), HOME, READY, DT)
    assert np.max(np.abs(motion.feedforward) / Puma().torque_limits) <= 1.0
    q, qd = open_loop(motion.feedforward)
    assert np.max(np.abs(q - READY)) < 3e-3 and np.max(np.abs(qd)) < 0.05
    robot = Puma()
    naive = np.array([robot.inverse_dynamics(*state) for state in zip(motion.q[:-1], motion.qd[:-1], motion.qdd[:-1])])
    q_naive, _ = open_loop(naive)
    assert np.max(np.abs(q_naive - READY)) > 10 * np.max(np.abs(q - READY))


def test_the_time_optimal_motion_is_the_planners_at_the_headroom():
    motion = min_time_goal_motion(Puma(), HOME, READY, DT)
    plan = min_time_point_to_point(Puma(), HOME, READY, torque_margin=TRACKING_HEADROOM, velocity_limits=False)
    assert motion.duration == plan.duration
    grid = np.arange(len(motion.q)) * DT
    np.testing.assert_allclose(motion.q, plan.trajectory().at(grid).q, rtol=0, atol=1e-12)
    assert len(motion.feedforward) == len(motion.q) - 1 and grid[-1] >= plan.duration > grid[-2]


def test_the_cubics_are_the_seeds_and_the_fastest_within_the_headroom():
    robot = Puma()
    seed = computetf_cubic(robot, HOME, READY, DT)
    assert seed.duration == min_duration(HOME, READY, robot.velocity_limits, robot.acceleration_limits)
    fastest = fastest_cubic(robot, HOME, READY, DT)
    assert np.max(cubic_peak_torque(robot, HOME, READY, fastest.duration)) <= TRACKING_HEADROOM
    assert np.max(cubic_peak_torque(robot, HOME, READY, 0.999 * fastest.duration)) > TRACKING_HEADROOM
    grid = np.arange(len(fastest.q)) * DT
    np.testing.assert_allclose(fastest.q, cubic(HOME, READY, fastest.duration).at(grid).q, rtol=0, atol=1e-15)
    # The optimum is faster than the fastest cubic, which is faster than the course's.
    assert min_time_goal_motion(robot, HOME, READY, DT).duration < fastest.duration < seed.duration


def test_policies_plan_from_the_start_they_observe():
    env = gym.make(ENV_ID, reset_noise_scale=0.01)
    policy = make_policy("computed_torque_fastest_cubic", env)
    observation, _ = env.reset(seed=4)
    policy.predict(observation)
    motion = policy._motions[0][0]
    np.testing.assert_array_equal(motion.q[0], env.unwrapped.episode.start)
    np.testing.assert_allclose(motion.q[-1], READY, rtol=0, atol=1e-15)


@pytest.mark.parametrize("name", MIN_TIME_POLICIES)
def test_every_min_time_policy_runs_batched_like_one_by_one(name):
    envs = [gym.make(ENV_ID, reset_noise_scale=0.01) for _ in range(2)]
    single = [make_policy(name, env) for env in envs]
    batched = make_policy(name, envs[0])
    observations = np.array([env.reset(seed=s)[0] for s, env in enumerate(envs)])
    for _ in range(30):
        one = np.array([p.predict(o)[0] for p, o in zip(single, observations)])
        many, _ = batched.predict(observations)
        if name.startswith("residual_"):
            # The agent's float32 network: torch's kernel for a batch differs from its one-row
            # kernel in the last float32 bit (6e-8 of an action), the analytic parts do not.
            np.testing.assert_allclose(many, one, rtol=0, atol=1e-6)
        else:
            np.testing.assert_array_equal(many, one)
        observations = np.array([env.step(a)[0] for env, a in zip(envs, one)])


def test_goal_policies_and_tasks_refuse_each_other_clearly():
    with pytest.raises(ValueError, match=r"policy 'time_optimal' is for the min_time tasks, not a tracking one"):
        make_policy("time_optimal", gym.make("PumaCircle-v0"))
    with pytest.raises(ValueError, match=r"policy 'osc' is for the tracking tasks, not a min_time one: use one of"):
        make_policy("osc", gym.make(ENV_ID))
    policy = make_policy("time_optimal", gym.make(ENV_ID))
    with pytest.raises(ValueError, match=r"observation must have shape \(16,\)"):
        policy.predict(np.zeros(37))
    bad = np.zeros(16)
    bad[3] = np.nan
    with pytest.raises(ValueError, match="observation must be finite"):
        policy.predict(bad)


def test_a_failed_plan_falls_back_to_the_computetf_cubic_without_a_traceback():
    from puma_gym.baselines.goal_policies import GoalPolicy

    def no_plan(robot, start, goal, dt):
        raise ValueError("no minimum-time motion: INFEASIBLE")

    env = gym.make(ENV_ID)
    policy = GoalPolicy(Puma(), DT, no_plan)
    observation, _ = env.reset(seed=0)
    demanded = []
    while True:
        action, _, torque = policy.predict_torque(observation)
        demanded.append(torque)
        observation, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            break
    assert policy.plan_failure == "no minimum-time motion: INFEASIBLE"
    motion = policy._motions[0][0]
    assert motion.feedforward is None and motion.duration == computetf_cubic(Puma(), HOME, READY, DT).duration
    assert np.all(np.abs(demanded) <= Puma().torque_limits)  # still clipped to the limits


def test_a_tracked_cubic_demands_joint_pds_unclipped_torque_on_the_cubic():
    # Independent of the policy's code: the cubic from the trajectory generator, gravity from MuJoCo.
    import mujoco

    from puma_gym.models import load_model

    env = gym.make(ENV_ID)
    policy = make_policy("joint_pd_fastest_cubic", env)
    reference = cubic(HOME, READY, fastest_cubic(Puma(), HOME, READY, DT).duration)
    model = load_model(scene=False)
    data = mujoco.MjData(model)
    limits = Puma().torque_limits
    observation, _ = env.reset(seed=0)
    for k in range(80):
        action, _, demanded = policy.predict_torque(observation)
        point = reference.at(np.array([k * DT]))
        q, qd = observation[0:3], observation[3:6]
        data.qpos[:], data.qvel[:] = q, 0.0
        mujoco.mj_forward(model, data)
        expected = (
            data.qfrc_bias
            - np.array([750, 450, 250]) * (q - point.q[0])
            - np.array([300, 150, 50]) * (qd - point.qd[0])
        )
        np.testing.assert_allclose(demanded, expected, rtol=1e-9, atol=1e-8)
        np.testing.assert_allclose(action, np.clip(expected / limits, -1, 1), rtol=0, atol=1e-6)
        observation, *_ = env.step(action)


def oracle_and_time_optimal_gaps(**env_kwargs):
    """Each policy's settled arrival (inf if it never settled) on the default move against the plant's
    optimum, computed by ``plant_min_time_motion`` for the env's plant (the env's info holds the nominal one)."""
    gaps, arrivals = {}, {}
    for name in ("time_optimal_oracle", "time_optimal"):
        env = gym.make(ENV_ID, **env_kwargs)
        info = episode_on(env, name)
        assert info["is_success"] == np.isfinite(info["time_to_goal"])
        arrivals[name], gaps[name] = info["time_to_goal"], info["time_to_goal"] / plant_optimum(env, HOME, READY) - 1
    return gaps, arrivals


def episode_on(env, policy_name):
    policy = make_policy(policy_name, env)
    observation, _ = env.reset(seed=0)
    while True:
        observation, _, terminated, truncated, info = env.step(policy.predict(observation)[0])
        if terminated or truncated:
            return info


def test_the_oracle_is_within_three_percent_of_the_friction_plants_optimum_where_time_optimal_is_not():
    gaps, _ = oracle_and_time_optimal_gaps(friction_scale=1.0)
    assert 0.0 < gaps["time_optimal_oracle"] <= 0.03  # +1.0 %
    assert gaps["time_optimal"] > 0.4  # +50.8 %: the nominal plan's feedforward misses the friction


def test_the_oracle_is_within_three_percent_of_the_plants_optimum_with_a_payload_and_weaker_motors():
    gaps, _ = oracle_and_time_optimal_gaps(friction_scale=1.0, payload=2.0, torque_limit_scale=0.8)
    assert 0.0 < gaps["time_optimal_oracle"] <= 0.03
    assert gaps["time_optimal"] == np.inf  # planned for motors it does not have, it never settles


def test_the_oracle_is_time_optimal_on_the_nominal_plant():
    gaps, arrivals = oracle_and_time_optimal_gaps()
    assert gaps["time_optimal"] == gaps["time_optimal_oracle"] < 0.03  # +1.7 %
    assert arrivals["time_optimal_oracle"] == arrivals["time_optimal"]
    env = gym.make(ENV_ID)
    oracle, nominal = make_policy("time_optimal_oracle", env), make_policy("time_optimal", env)
    observation, _ = env.reset(seed=0)
    for _ in range(200):
        action = nominal.predict(observation)[0]
        np.testing.assert_array_equal(oracle.predict(observation)[0], action)
        observation, *_ = env.step(action)
