"""time_optimal_adaptive: the friction it fits against MuJoCo's, when it replans, the gap, what it is told."""

import gymnasium as gym
import numpy as np
import pytest
from conftest import measured_motion, plant_optimum

import puma_gym  # noqa: F401  (registers the ids)
from puma_gym.baselines import make_policy
from puma_gym.baselines.adaptive import COULOMB_WIDTH, model_torque
from puma_gym.baselines.adaptive_planning import ESTIMATE_STEPS, AdaptivePlanPolicy, friction_fit
from puma_gym.planning import PlanResult, PlanStatus, PointToPointOptions, PointToPointPlanner
from puma_gym.robot import Puma

ENV_ID = "PumaReachMinTime-v0"
HOME, READY = np.zeros(3), np.array([0.096, 0.967, -1.061])


@pytest.mark.parametrize("scale", [0.5, 1.0, 2.0, 4.0])
def test_the_friction_it_fits_is_the_plants(scale):
    # MuJoCo's plant has damping and frictionloss of the model file's coefficients times the scale;
    # the fit reads only the states and the applied torque, through the nominal model.
    fit = friction_fit(*measured_motion(friction_scale=scale))
    assert fit.scale == pytest.approx(scale, rel=0.015) and fit.explained > 0.999 and fit.usable  # -0.5 to -1 %


def test_the_fit_pairs_each_torque_with_the_step_it_was_applied_over():
    # Exactly consistent data: each step's torque is the nominal model at the step's midpoint plus 1.7
    # times the friction at the damped speed. The fit recovers 1.7; the torques one step late do not.
    robot, dt, physics_step = Puma(), 0.002, 0.001
    times = np.arange(9)[:, None] * dt
    q = np.array([0.3, -0.2, 0.1]) * np.sin(40 * times) + np.array([1.0, 0.5, -0.5]) * times
    qd = np.array([0.3, -0.2, 0.1]) * 40 * np.cos(40 * times) + np.array([1.0, 0.5, -0.5])
    qd_mid, qdd = (qd[1:] + qd[:-1]) / 2, np.diff(qd, axis=0) / dt
    friction = np.array(robot.params.friction_viscous) * (qd_mid + physics_step / 2 * qdd) + np.array(
        robot.params.friction_coulomb
    ) * np.tanh(qd_mid / COULOMB_WIDTH)
    torque = model_torque(robot, (q[1:] + q[:-1]) / 2, qd_mid, qdd) + 1.7 * friction
    fit = friction_fit(robot, q, qd, torque, dt, physics_step)
    assert fit.scale == pytest.approx(1.7, rel=1e-9) and fit.explained == pytest.approx(1.0, abs=1e-9)
    late = friction_fit(robot, q[1:], qd[1:], torque[:-1], dt, physics_step)
    assert abs(late.scale - 1.7) > 0.5


def test_a_joint_at_rest_gives_no_fit_and_a_negative_fit_is_not_used():
    robot = Puma()
    still = np.zeros((4, 3))
    assert friction_fit(robot, still, still, np.zeros((3, 3)), 0.002, 0.001).samples == 0
    robot, q, qd, torque, dt, physics_step = measured_motion(friction_scale=1.0)
    # Less torque than the nominal model needs for the measured motion, shaped like friction: s < 0.
    fit = friction_fit(robot, q, qd, torque - 3.0 * (torque - model_torque_mid(robot, q, qd, dt)), dt, physics_step)
    assert fit.scale < 0 and fit.explained > 0.99 and not fit.usable


def model_torque_mid(robot, q, qd, dt):
    return model_torque(robot, (q[1:] + q[:-1]) / 2, (qd[1:] + qd[:-1]) / 2, np.diff(qd, axis=0) / dt)


def run(name, episodes=1, **env_kwargs):
    """(settled arrival / the plant's optimum - 1 of the last episode, the actions of each, the policy)."""
    env = gym.make(ENV_ID, **env_kwargs)
    policy = make_policy(name, env)
    actions = []
    for _ in range(episodes):
        observation, _ = env.reset(seed=0)
        actions.append([])
        while True:
            action = policy.predict(observation)[0]
            actions[-1].append(action)
            observation, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                break
    gap = info["time_to_goal"] / plant_optimum(env, HOME, READY) - 1.0 if info["is_success"] else np.inf
    return gap, [np.array(a) for a in actions], policy


@pytest.mark.parametrize("scale", [1.0, 2.0])
def test_replanning_with_the_fitted_friction_arrives_within_three_percent_of_the_plants_optimum(scale):
    adaptive, _, policy = run("time_optimal_adaptive", friction_scale=scale)
    fixed, _, _ = run("time_optimal", friction_scale=scale)
    assert 0.0 < adaptive <= 0.03 < 0.3 < fixed  # +1.0 % against time_optimal's +50.8 % at scale 1
    assert policy.replanned == [True] and policy.plan_failure is None
    # Its bookkeeping is MuJoCo's record: the states and torques of its window, fitted alike (its
    # float32 observations round the states to 1e-7 of themselves).
    mujoco = friction_fit(*measured_motion(friction_scale=scale))
    assert policy.fits[0].samples == mujoco.samples
    assert policy.fits[0].scale == pytest.approx(mujoco.scale, rel=1e-6)


@pytest.mark.parametrize(
    "plant",
    [
        {},
        {"friction_scale": 1.0, "payload": 2.0},
        {"friction_scale": 1.0, "torque_limit_scale": 0.8},
        {"friction_scale": 1.0, "action_delay": 2},
    ],
    ids=["nominal", "payload", "weaker motors", "delay"],
)
def test_where_friction_does_not_explain_the_torque_it_is_time_optimal(plant):
    # Nothing to explain (nominal), or a mismatch that is not friction: no replan, time_optimal's actions.
    _, adaptive, policy = run("time_optimal_adaptive", **plant)
    _, fixed, _ = run("time_optimal", **plant)
    assert policy.replanned == [False] and not policy.fits[0].usable
    np.testing.assert_array_equal(adaptive[0], fixed[0])


def test_each_episode_fits_and_replans_anew():
    _, actions, policy = run("time_optimal_adaptive", episodes=2, friction_scale=1.0)
    assert policy.replanned == [True]
    np.testing.assert_array_equal(actions[0], actions[1])


def test_a_motion_shorter_than_the_window_is_left_to_its_plan():
    env = gym.make(ENV_ID, friction_scale=1.0)
    long_window = AdaptivePlanPolicy(env.unwrapped.nominal_robot, env.unwrapped.dt, 0.001, estimate_steps=400)
    fixed = make_policy("time_optimal", env)
    observation, _ = env.reset(seed=0)
    for _ in range(420):
        action = long_window.predict(observation)[0]
        np.testing.assert_array_equal(action, fixed.predict(observation)[0])
        observation, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            break
    assert long_window.fits == [None] and long_window.replanned == [False]


def test_it_is_never_told_the_friction():
    # Built for a plant with friction it is the policy built for the nominal one: the nominal model,
    # and the same actions on the same observations (it is told nothing the observation does not hold).
    policies = [make_policy("time_optimal_adaptive", gym.make(ENV_ID, friction_scale=s)) for s in (0.0, 3.0)]
    assert policies[1].robot.params == gym.make(ENV_ID).unwrapped.nominal_robot.params
    env = gym.make(ENV_ID, friction_scale=3.0)
    observation, _ = env.reset(seed=0)
    for _ in range(ESTIMATE_STEPS + 5):
        actions = [p.predict(observation)[0] for p in policies]
        np.testing.assert_array_equal(actions[0], actions[1])
        observation, *_ = env.step(actions[0])
    assert policies[0].fits == policies[1].fits and policies[0].fits[0].scale == pytest.approx(3.0, rel=0.015)


def test_a_failed_replan_keeps_the_first_plan_and_says_why():
    env = gym.make(ENV_ID, friction_scale=1.0)
    adaptive, fixed = make_policy("time_optimal_adaptive", env), make_policy("time_optimal", env)
    adaptive._planner = PointToPointPlanner(Puma())  # a planner of its own, to break
    adaptive._planner.solve = lambda *args, **kwargs: PlanResult.failure(PlanStatus.FAILED, "the solver gave up")
    observation, _ = env.reset(seed=0)
    for _ in range(3 * ESTIMATE_STEPS):
        action = adaptive.predict(observation)[0]
        np.testing.assert_array_equal(action, fixed.predict(observation)[0])
        observation, *_ = env.step(action)
    assert "the solver gave up" in adaptive.plan_failure and adaptive.replanned == [False]


def test_a_solve_with_its_own_friction_is_the_plan_of_a_planner_built_with_it():
    robot = Puma()
    options = {"torque_margin": 0.98, "velocity_limits": False}
    moving = np.array([1.0, -0.5, 0.3])
    planner = PointToPointPlanner(robot, PointToPointOptions(**options))
    shared = planner.solve(HOME, READY, qd0=moving, friction_scale=1.5)
    own = PointToPointPlanner(robot, PointToPointOptions(**options, friction_scale=1.5)).solve(HOME, READY, qd0=moving)
    assert shared.success and own.success
    np.testing.assert_array_equal(shared.q, own.q)
    np.testing.assert_array_equal(shared.tau, own.tau)
    np.testing.assert_array_equal(shared.qd[0], moving)
    # and the next solve without one is the options' friction again
    np.testing.assert_array_equal(
        planner.solve(HOME, READY).tau,
        PointToPointPlanner(robot, PointToPointOptions(**options)).solve(HOME, READY).tau,
    )


def test_bad_arguments_name_themselves():
    with pytest.raises(ValueError, match=r"estimate_steps must be an integer >= 1, got 0"):
        AdaptivePlanPolicy(Puma(), 0.002, 0.001, estimate_steps=0)
    with pytest.raises(ValueError, match="physics_step"):
        AdaptivePlanPolicy(Puma(), 0.002, 0.0)
    with pytest.raises(ValueError, match="friction_scale"):
        PointToPointPlanner(Puma()).solve(HOME, READY, friction_scale=-1.0)
