"""The CasADi minimum-time planners: dynamics, limits, execution in MuJoCo, agreement with toppra."""

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import puma_gym  # noqa: F401  (registers the envs)
from puma_gym import Puma
from puma_gym.models import load_model
from puma_gym.planning import (
    JointPath,
    PlanStatus,
    PointToPointOptions,
    PointToPointPlanner,
    fastest_feasible_cubic,
    min_time_path,
    min_time_point_to_point,
)
from puma_gym.trajectories import circle, min_duration, to_joint_space

HOME, READY = np.zeros(3), np.array([0.096, 0.967, -1.061])
MARGIN = 0.95


@pytest.fixture(scope="module")
def plan(robot):
    result = min_time_point_to_point(robot, HOME, READY)
    assert result.status is PlanStatus.SOLVED, result.message
    return result


def mujoco_inverse(model, q, qd, qdd):
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:], data.qacc[:] = q, qd, qdd
    mujoco.mj_inverse(model, data)
    return data.qfrc_inverse.copy()


# ---------------------------------------------------------------- point to point
def test_plan_satisfies_the_dynamics_and_the_limits(robot, plan):
    model = load_model(scene=False)
    for q, qd, qdd, tau in zip(plan.q, plan.qd, plan.qdd, plan.tau):
        np.testing.assert_allclose(mujoco_inverse(model, q, qd, qdd), tau, atol=1e-8)  # MuJoCo's own dynamics
    assert np.all(np.abs(plan.tau) <= MARGIN * robot.torque_limits * (1 + 1e-6))
    assert np.all(np.abs(plan.qd) <= robot.velocity_limits * (1 + 1e-6))
    limits = robot.joint_limits
    assert np.all(plan.q >= limits[:, 0]) and np.all(plan.q <= limits[:, 1])
    np.testing.assert_allclose(plan.q[[0, -1]], [HOME, READY], atol=1e-9)
    np.testing.assert_allclose(plan.qd[[0, -1]], 0.0, atol=1e-9)
    assert plan.times[0] == 0.0 and plan.times[-1] == pytest.approx(plan.duration)


def test_plan_is_bang_bang_and_its_trajectory_is_exact_between_nodes(robot, plan):
    # Minimum time: at almost every node some joint rides a limit, its torque limit while it
    # accelerates and brakes, its velocity limit while it cruises in between.
    on_torque = np.any(np.abs(plan.tau) >= 0.99 * MARGIN * robot.torque_limits, axis=1)
    on_speed = np.any(np.abs(plan.qd) >= 0.99 * robot.velocity_limits, axis=1)
    assert np.mean(on_torque | on_speed) > 0.9 and on_torque.any() and on_speed.any()
    trajectory = plan.trajectory()
    point = trajectory.at(plan.times)
    np.testing.assert_allclose(point.q, plan.q, atol=1e-9)
    np.testing.assert_allclose(point.qd[:-1], plan.qd[:-1], atol=1e-9)
    # Between nodes the torque is not constrained; it stays within the transcription's accuracy.
    middle = 0.5 * (plan.times[1:] + plan.times[:-1])
    state = trajectory.at(middle)
    tau = np.array([robot.inverse_dynamics(*s) for s in zip(state.q, state.qd, state.qdd)])
    assert np.all(np.abs(tau) <= MARGIN * robot.torque_limits * 1.02)
    # After the last node it holds the goal (to IPOPT's constraint residual, ~1e-12 rad).
    np.testing.assert_allclose(trajectory.at(plan.duration + 1.0).q, plan.q[-1], rtol=0, atol=1e-10)


def test_optimum_beats_the_fastest_feasible_cubic_and_refinement_converges(robot, plan):
    cubic_duration = fastest_feasible_cubic(robot, HOME, READY, torque_margin=MARGIN)
    computetf = min_duration(HOME, READY, robot.velocity_limits, robot.acceleration_limits)
    assert plan.duration < 0.8 * cubic_duration < computetf  # 0.51 s against 0.73 s and 0.85 s
    finer = min_time_point_to_point(robot, HOME, READY, intervals=200)
    assert abs(finer.duration - plan.duration) / plan.duration < 0.01


def test_fastest_feasible_cubic_is_feasible_and_tight(robot):
    from puma_gym.planning import cubic_peak_torque

    # At margin 0.45 the torque binds (at 0.95 the velocity limits do: 1.5 |D| / v_max = 0.725 s).
    duration = fastest_feasible_cubic(robot, HOME, READY, torque_margin=0.45)
    assert duration > 0.725
    assert np.max(cubic_peak_torque(robot, HOME, READY, duration)) <= 0.45
    assert np.max(cubic_peak_torque(robot, HOME, READY, duration * 0.999)) > 0.45
    assert fastest_feasible_cubic(robot, HOME, READY, torque_margin=MARGIN) == pytest.approx(1.5 * 0.967 / 2.0)


def test_planner_is_reused_and_fast_when_warm(robot):
    planner = PointToPointPlanner(robot)
    first, second = planner.solve(HOME, READY), planner.solve(np.array([0.2, 0.5, 0.0]), READY)
    assert first.success and second.success and second.duration < first.duration


def test_zero_length_move_holds(robot):
    result = min_time_point_to_point(robot, READY, READY)
    assert result.success and result.duration == 0.0
    np.testing.assert_array_equal(result.trajectory().at(1.0).q, READY)


def test_infeasible_requests_give_a_status_or_a_clear_error(robot):
    with pytest.raises(ValueError, match=r"qf .* must lie within the joint limits"):
        min_time_point_to_point(robot, HOME, np.array([0.0, 5.0, 0.0]))
    with pytest.raises(ValueError, match="q0 must be finite"):
        min_time_point_to_point(robot, np.array([0.0, np.nan, 0.0]), READY)
    weak = min_time_point_to_point(robot, HOME, READY, torque_margin=0.2)
    assert weak.status is PlanStatus.INFEASIBLE and "cannot hold the arm" in weak.message
    with pytest.raises(ValueError, match="status INFEASIBLE"):
        weak.trajectory()
    cut = min_time_point_to_point(robot, HOME, READY, max_iterations=2)
    assert cut.status is PlanStatus.MAX_ITERATIONS and cut.duration == 0.0
    assert np.all(np.isfinite(cut.q))


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"intervals": 1}, "intervals must be an integer >= 2"),
        ({"torque_margin": 1.5}, r"torque_margin must be in \(0, 1\]"),
        ({"torque_rate_weight": -1.0}, "torque_rate_weight must be"),
        ({"max_iterations": 0}, "max_iterations must be"),
    ],
)
def test_bad_options_are_refused(options, message):
    with pytest.raises(ValueError, match=message):
        PointToPointOptions(**options)


def test_torque_rate_penalty_smooths_without_slowing_much(robot, plan):
    smooth = min_time_point_to_point(robot, HOME, READY, torque_rate_weight=1e-2)
    assert smooth.success and smooth.duration < 1.05 * plan.duration

    def roughness(result):
        return np.sum(np.diff(result.tau / robot.torque_limits, axis=0) ** 2)

    assert roughness(smooth) < roughness(plan)


# ---------------------------------------------------------------- executed in MuJoCo
def test_time_optimal_reach_executes_in_mujoco_within_the_limits(robot):
    env = gym.make("PumaReach-v0", reference="min_time", reset_noise_scale=0.0)
    observation, _ = env.reset(seed=0)
    plan, dt = env.unwrapped.joint_reference, env.unwrapped.dt
    kp, kv = np.array([750.0, 450.0, 250.0]), np.array([300.0, 150.0, 50.0])  # JointPD's seed gains
    peak = np.zeros(3)
    while True:
        q, qd = observation[:3], observation[3:6]
        now, coming = plan.at(env.unwrapped.data.time), plan.at(env.unwrapped.data.time + dt)
        # Feedforward: the plan's inverse dynamics with the acceleration the held torque must give
        # over the coming control period (the plan switches at its own nodes, not at the env's);
        # feedback: a tracking PD inside the 5 % the plan leaves free.
        feedforward = robot.inverse_dynamics(now.q, now.qd, (coming.qd - now.qd) / dt)
        tau = feedforward + kp * (now.q - q) + kv * (now.qd - qd)
        peak = np.maximum(peak, np.abs(tau) / robot.torque_limits)
        observation, _, terminated, truncated, info = env.step((tau / robot.torque_limits).astype(np.float32))
        if terminated or truncated:
            break
    assert np.max(np.abs(observation[:3] - READY)) < 0.01 and info["is_success"]
    assert np.all(peak <= 1.0)


def test_reach_plans_are_cached_per_start_and_goal():
    from puma_gym.planning.references import _min_time_reference_plan

    env = gym.make("PumaReach-v0", reference="min_time", reset_noise_scale=0.0)
    env.reset(seed=0)
    hits = _min_time_reference_plan.cache_info().hits
    env.reset(seed=1)
    assert _min_time_reference_plan.cache_info().hits == hits + 1


# ---------------------------------------------------------------- path parameterisation
def toppra_duration(robot, path, grid):
    pytest.importorskip("toppra")
    from puma_gym.planning.toppra_reference import toppra_duration as reference

    return reference(robot, path, grid, torque_margin=MARGIN)[0]


def circle_waypoints(robot, laps=3):
    geometry = circle((0.6, 0.35), 0.2, angular_speed=1.0, laps=laps)
    return to_joint_space(geometry, robot).at(np.linspace(0, geometry.duration, 120 * laps + 1)).q


@pytest.mark.parametrize("which", ["straight line", "circle, 3 laps"])
def test_path_parameterisation_equals_toppra(robot, which):
    waypoints = np.linspace(HOME, READY, 5) if which == "straight line" else circle_waypoints(robot)
    grid = np.linspace(0.0, 1.0, 601)
    result = min_time_path(robot, waypoints, gridpoints=len(grid))
    assert result.success
    reference = toppra_duration(robot, JointPath(waypoints), grid)
    assert abs(result.duration - reference) / reference < 0.005


def test_free_path_optimum_is_no_longer_than_the_straight_joint_line(robot, plan):
    grid = np.linspace(0.0, 1.0, 401)
    line = toppra_duration(robot, JointPath(np.linspace(HOME, READY, 5)), grid)
    assert plan.duration <= line
    ours = min_time_path(robot, np.linspace(HOME, READY, 5), gridpoints=len(grid))
    assert plan.duration <= ours.duration


def test_path_plan_respects_the_limits_and_follows_the_path(robot):
    result = min_time_path(robot, circle_waypoints(robot, laps=1), gridpoints=301)
    assert np.all(np.abs(result.tau) <= MARGIN * robot.torque_limits * (1 + 1e-6))
    assert np.all(np.abs(result.qd) <= robot.velocity_limits * (1 + 1e-6))
    model = load_model(scene=False)
    for q, qd, qdd, tau in list(zip(result.q, result.qd, result.qdd, result.tau))[::10]:
        np.testing.assert_allclose(mujoco_inverse(model, q, qd, qdd), tau, atol=1e-8)
    law = result.path_parameter()
    assert law.start[0] == 0.0 and law.end[0] == pytest.approx(1.0, abs=1e-9)
    trajectory = result.trajectory()
    np.testing.assert_allclose(trajectory.at(result.times).q, result.q, atol=1e-9)


def test_path_requests_that_cannot_be_planned(robot):
    outside = np.array([[0.0, 0.0, 0.0], [0.0, 4.5, 0.0]])
    with pytest.raises(ValueError, match=r"path_q\[1\] = .* lies outside the joint limits"):
        min_time_path(robot, outside)
    with pytest.raises(ValueError, match=r"path_q must be \(N >= 2, 3\)"):
        min_time_path(robot, np.zeros((1, 3)))
    with pytest.raises(ValueError, match="must not repeat a waypoint"):
        min_time_path(robot, np.zeros((3, 3)))
    weak = min_time_path(robot, np.linspace(HOME, READY, 4), torque_margin=0.2)
    assert weak.status is PlanStatus.INFEASIBLE and "against gravity" in weak.message


def test_time_optimal_circle_env_runs_faster_than_the_blend_within_the_limits():
    env = gym.make("PumaCircle-v0", profile="min_time", laps=3)
    env.reset(seed=0)
    ring = env.unwrapped.task_reference
    assert ring.duration < 10.0  # the blend takes 20 s, the constant-speed laps 15 s
    robot = Puma()
    joint = env.unwrapped.joint_reference
    _, point = joint.sample(0.01)
    tau = np.array([robot.inverse_dynamics(*s) for s in zip(point.q, point.qd, point.qdd)])
    assert np.all(np.abs(tau) <= MARGIN * robot.torque_limits * 1.03)  # the grid's accuracy: 2 %
    np.testing.assert_allclose(ring.at(ring.duration).q, ring.at(0.0).q, atol=1e-9)  # back at the start
    np.testing.assert_allclose(ring.at(0.0).qd, 0.0, atol=1e-12)


def test_a_plan_ipopt_converged_on_is_not_refused_for_a_micro_violation():
    """The goal bank's test pair 229 at 98 % of the torque limits: IPOPT converges with a torque bound
    missed by about 1e-6 N m, within its own feasibility tolerance; the plan is kept, and it is
    feasible to that tolerance (checked here on its own torques and end points)."""
    from puma_gym.tasks.goal_bank import load_bank

    pair = load_bank("test")[229]
    robot = Puma()
    plan = min_time_point_to_point(robot, pair.start, pair.goal, torque_margin=0.98, velocity_limits=False)
    assert plan.success, plan.message
    assert np.all(np.abs(plan.tau) <= 0.98 * robot.torque_limits * (1 + 1e-5))  # the bound, to 1e-5 of itself
    np.testing.assert_array_equal(plan.q[0], pair.start)
    np.testing.assert_array_equal(plan.q[-1], pair.goal)
    assert plan.duration >= pair.optimal_time["nominal"]  # slower motors, no faster motion
