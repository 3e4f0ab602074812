"""The plant's own optimum: friction, payload, weaker motors and an action delay in the minimum-time
motion, checked against MuJoCo's dynamics and executed on MuJoCo's friction plant."""

import dataclasses

import mujoco
import numpy as np
import pytest

from puma_gym import Puma
from puma_gym.baselines.goal_policies import FEEDBACK_KP, FEEDBACK_KV, min_time_goal_motion, plant_min_time_goal_motion
from puma_gym.models import load_model
from puma_gym.planning import PlanStatus, PointToPointOptions, PointToPointPlanner
from puma_gym.planning.point_to_point import FRICTION_SMOOTHING
from puma_gym.planning.references import min_time_motion, plant_min_time_motion

HOME, READY = np.zeros(3), np.array([0.096, 0.967, -1.061])
RISING = np.array([-1.0, 0.99, -0.36])  # the shoulder lifts the arm: friction and gravity both resist
DT = 0.002  # the envs' control period: 2 physics steps of 1 ms
# The minimum-time task's success band and settle window.
POSITION_BAND, SPEED_BAND, WINDOW_STEPS = 0.005, 0.05, 50


def friction_plan(goal=READY, **kwargs):
    plan = plant_min_time_motion(Puma(), HOME, goal, friction_scale=1.0, **kwargs)
    assert plan.status is PlanStatus.SOLVED, plan.message
    return plan


def mujoco_inverse(model, q, qd, qdd):
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:], data.qacc[:] = q, qd, qdd
    mujoco.mj_inverse(model, data)
    return data.qfrc_inverse.copy()


def test_the_friction_values_are_the_friction_models():
    model = load_model(scene=False, friction_scale=1.0)
    params = Puma().params
    np.testing.assert_array_equal(params.friction_viscous, model.dof_damping)
    np.testing.assert_array_equal(params.friction_coulomb, model.dof_frictionloss)
    # A friction plant's Puma reads the same file's numbers: one source, whichever model it came from.
    assert Puma.from_model(model).params == params


def test_the_friction_plans_torques_are_mujocos_with_damping_plus_the_smoothed_coulomb_friction():
    # MuJoCo's inverse dynamics of the plant with its joint damping (the viscous friction, which
    # mj_inverse includes), frictionloss set aside: what remains is coulomb * tanh(qd / eps).
    plan = friction_plan()
    model = load_model(scene=False, friction_scale=1.0)
    coulomb = model.dof_frictionloss.copy()
    model.dof_frictionloss[:] = 0.0
    for q, qd, qdd, tau in zip(plan.q[:-1], plan.qd[:-1], plan.qdd[:-1], plan.tau[:-1]):
        expected = mujoco_inverse(model, q, qd, qdd) + coulomb * np.tanh(qd / FRICTION_SMOOTHING)
        np.testing.assert_allclose(tau, expected, rtol=0, atol=1e-8)
    # It uses the motors it has: on a torque limit at almost every node, never beyond.
    limits = Puma().torque_limits
    assert np.all(np.abs(plan.tau) <= limits * (1 + 1e-6))
    assert np.mean(np.any(np.abs(plan.tau) >= 0.98 * limits, axis=1)) > 0.9


def test_without_friction_or_delay_the_plant_optimum_is_the_nominal_one():
    assert plant_min_time_motion(Puma(), HOME, READY) is min_time_motion(Puma(), HOME, READY)
    assert plant_min_time_motion(Puma(), HOME, READY, torque_limit_scale=0.9) is min_time_motion(
        Puma(), HOME, READY, 0.9
    )


def test_the_plant_optimum_uses_the_plants_payload_and_weaker_motors():
    heavy = Puma.from_model(load_model(scene=False, payload=2.0, friction_scale=1.0))
    plan = plant_min_time_motion(heavy, HOME, READY, friction_scale=1.0, torque_limit_scale=0.8)
    assert plan.success, plan.message
    model = load_model(scene=False, payload=2.0, friction_scale=1.0)
    coulomb = model.dof_frictionloss.copy()
    model.dof_frictionloss[:] = 0.0
    for q, qd, qdd, tau in zip(plan.q[:-1:7], plan.qd[:-1:7], plan.qdd[:-1:7], plan.tau[:-1:7]):
        expected = mujoco_inverse(model, q, qd, qdd) + coulomb * np.tanh(qd / FRICTION_SMOOTHING)
        np.testing.assert_allclose(tau, expected, rtol=0, atol=1e-8)
    limits = heavy.torque_limits
    assert np.all(np.abs(plan.tau) <= 0.8 * limits * (1 + 1e-6)) and np.max(np.abs(plan.tau) / limits) > 0.79
    assert plan.duration > friction_plan().duration * 1.1  # 2 kg at the tool and 80 % of the torque


def test_the_smoothing_of_the_coulomb_sign_moves_the_optimum_by_under_2e_4_of_it():
    # eps = 0.01 rad/s (the default) against ten times sharper: the optimum converges, its change
    # is within the solver's own scatter (1e-4 of the duration between local optima), and a tenth
    # of what the whole Coulomb friction moves it.
    for goal in (READY, RISING):
        default, sharp = friction_plan(goal), friction_plan(goal, friction_smoothing=FRICTION_SMOOTHING / 10)
        assert abs(sharp.duration / default.duration - 1) < 2e-4
    no_coulomb = Puma.from_parameters(dataclasses.replace(Puma().params, friction_coulomb=(0.0, 0.0, 0.0)))
    viscous_only = plant_min_time_motion(no_coulomb, HOME, READY, friction_scale=1.0)
    assert abs(viscous_only.duration / friction_plan().duration - 1) > 1e-3


def test_any_coulomb_law_within_mujocos_frictionloss_bounds_has_its_optimum_in_a_bracket_of_1_percent():
    # MuJoCo's frictionloss is no function of qd but a constraint force within [-c, c]. Whatever
    # friction within those bounds the plant has, a motion the motors can make at the limits minus
    # c (with viscous friction only) they can make against it, and any they make against it needs
    # at most the limits plus c: its optimum lies between those two, which bracket the smoothed one.
    params = Puma().params
    coulomb = np.array(params.friction_coulomb)

    def viscous_only(limits):
        robot = Puma.from_parameters(
            dataclasses.replace(params, friction_coulomb=(0.0, 0.0, 0.0), torque_limits=tuple(limits.tolist()))
        )
        return plant_min_time_motion(robot, HOME, READY, friction_scale=1.0).duration

    smoothed = friction_plan().duration
    fastest, slowest = viscous_only(Puma().torque_limits + coulomb), viscous_only(Puma().torque_limits - coulomb)
    assert fastest < smoothed < slowest
    assert smoothed / fastest - 1 < 0.01 and slowest / smoothed - 1 < 0.01  # -0.9 % and +0.6 %


def test_friction_slows_a_lifting_move_but_hardly_changes_home_to_ready():
    # Friction resists the acceleration but helps the braking. Lifting the arm against gravity
    # (shoulder to -1 rad) it costs 3 %; home -> ready lowers it, and the optimum moves by 0.2 %
    # (0.4 ms, under a control step), shorter.
    # That it is the plant's own is verified in MuJoCo below; at twice the friction, home -> ready
    # is slower too.
    nominal, friction = min_time_motion(Puma(), HOME, RISING), friction_plan(RISING)
    assert friction.duration > 1.02 * nominal.duration
    nominal, friction = min_time_motion(Puma(), HOME, READY), friction_plan()
    assert abs(friction.duration - nominal.duration) < 0.005 * nominal.duration
    assert plant_min_time_motion(Puma(), HOME, READY, friction_scale=2.0).duration > 1.02 * nominal.duration


def run_on_the_friction_plant(motion, steps, feedback=True):
    """MuJoCo's friction plant from home at rest under ``motion``'s zero-order-hold feedforward,
    plus (``feedback``) the minimum-time tracker's M(q) (KP e + KV e') on the motion, then
    computed torque holding its end; torques clipped to the limits. Written here against MuJoCo's
    mass matrix and bias, not the policy's code. Returns q and qd after each step, (steps, 3)."""
    model = load_model(scene=False, friction_scale=1.0)
    data = mujoco.MjData(model)
    limits, gear = Puma().torque_limits, model.actuator_gear[:, 0]
    mass = np.zeros((3, 3))
    q_log, qd_log = [], []
    for k in range(steps):
        mujoco.mj_forward(model, data)
        mujoco.mj_fullM(model, data, mass)
        j = min(k, len(motion.q) - 1)
        speed = motion.qd[j] if j < len(motion.q) - 1 else np.zeros(3)
        command = -FEEDBACK_KP * (data.qpos - motion.q[j]) - FEEDBACK_KV * (data.qvel - speed)
        if k < len(motion.feedforward):
            tau = motion.feedforward[k] + (mass @ command if feedback else 0.0)
        else:
            tau = mass @ command + data.qfrc_bias
        data.ctrl[:] = np.clip(tau, -limits, limits) / gear
        mujoco.mj_step(model, data, nstep=2)
        q_log.append(data.qpos.copy())
        qd_log.append(data.qvel.copy())
    return np.array(q_log), np.array(qd_log)


def settling_time(q, qd, goal):
    """When the arm entered the band it then stayed in for the window (inf if it never did), s; row k
    of q and qd is the state at (k + 1) dt."""
    inside = np.all(np.abs(q - goal) <= POSITION_BAND, axis=1) & np.all(np.abs(qd) <= SPEED_BAND, axis=1)
    for k in range(len(inside) - WINDOW_STEPS + 1):
        if inside[k : k + WINDOW_STEPS].all():
            return (k + 1) * DT
    return np.inf


def test_the_friction_plan_executed_on_mujocos_friction_plant_arrives_and_settles_within_2_percent():
    optimum = friction_plan().duration
    motion = plant_min_time_goal_motion(Puma(), HOME, READY, DT, friction_scale=1.0)  # at 98 % of the limits
    # Open loop, the plan's feedforward lands on the goal in MuJoCo's friction plant (frictionloss, not
    # tanh) to a mrad; the nominal plan's misses it by 0.4 rad.
    q, qd = run_on_the_friction_plant(motion, len(motion.feedforward), feedback=False)
    assert np.max(np.abs(q[-1] - READY)) < 2e-3 and np.max(np.abs(qd[-1])) < 0.1
    nominal = min_time_goal_motion(Puma(), HOME, READY, DT)
    q_nominal, _ = run_on_the_friction_plant(nominal, len(nominal.feedforward), feedback=False)
    assert np.max(np.abs(q_nominal[-1] - READY)) > 0.1
    # With the tracker's feedback it stays within 3 mrad of the plan and settles 1 % after the optimum.
    q, qd = run_on_the_friction_plant(motion, 400)
    steps = len(motion.feedforward)
    assert np.max(np.abs(q[:steps] - motion.q[1 : steps + 1])) < 3e-3
    arrival = settling_time(q, qd, READY)
    assert 0.99 * optimum < arrival < 1.02 * optimum
    q_nominal, qd_nominal = run_on_the_friction_plant(nominal, 400)
    assert settling_time(q_nominal, qd_nominal, READY) > 1.3 * optimum


def test_an_action_delay_shifts_the_optimum_by_its_steps():
    undelayed = friction_plan()
    for delay in (1, 5):
        plan = friction_plan(action_delay=delay, dt=DT)
        assert plan.duration == pytest.approx(undelayed.duration + delay * DT, rel=0, abs=1e-15)
        moving = plan.trajectory().at(np.linspace(0.0, undelayed.duration, 40) + delay * DT)
        np.testing.assert_allclose(
            moving.q, undelayed.trajectory().at(np.linspace(0.0, undelayed.duration, 40)).q, rtol=0, atol=1e-12
        )
        held = plan.trajectory().at(np.linspace(0.0, delay * DT, 5))
        np.testing.assert_array_equal(held.q, np.tile(HOME, (5, 1)))
        np.testing.assert_array_equal(held.qd, 0.0)


def test_the_delay_shift_is_within_0_2_percent_of_the_optimum_from_the_envs_sag():
    # The envs' motors are off until the first action arrives: the arm sags under gravity for the
    # delay's steps (simulated by MuJoCo here) and the fastest motion starts from that moving state.
    planner = PointToPointPlanner(
        Puma(), PointToPointOptions(torque_margin=1.0, velocity_limits=False, friction_scale=1.0)
    )
    model = load_model(scene=False, friction_scale=1.0)
    for delay in (1, 5):
        data = mujoco.MjData(model)
        mujoco.mj_step(model, data, nstep=2 * delay)
        assert np.max(np.abs(data.qvel)) > 1e-3  # it did sag
        from_sag = planner.solve(data.qpos.copy(), READY, qd0=data.qvel.copy())
        assert from_sag.success, from_sag.message
        np.testing.assert_allclose(from_sag.qd[0], data.qvel, rtol=0, atol=1e-12)
        exact, shifted = delay * DT + from_sag.duration, friction_plan(action_delay=delay, dt=DT).duration
        # Home -> ready lowers the arm: the sag goes its way, so the shift is the longer one.
        assert 0.0 < shifted - exact < 0.002 * shifted


def test_the_plant_optimum_never_raises_from_the_solver_and_refuses_bad_arguments():
    weak = plant_min_time_motion(Puma(), HOME, READY, friction_scale=1.0, torque_limit_scale=0.2)
    assert weak.status is PlanStatus.INFEASIBLE and "cannot hold the arm" in weak.message
    for kwargs, match in (
        ({"friction_scale": -1.0}, "friction_scale must be a number in"),
        ({"torque_limit_scale": 1.5}, "torque_limit_scale must be a number in"),
        ({"action_delay": 2}, "action_delay needs the control period dt"),
        ({"action_delay": -1, "dt": DT}, "action_delay must be an integer >= 0"),
        ({"action_delay": 1, "dt": 0.0}, "dt must be > 0"),
        ({"friction_smoothing": 0.0}, "friction_smoothing must be > 0"),
    ):
        with pytest.raises(ValueError, match=match):
            plant_min_time_motion(Puma(), HOME, READY, **kwargs)
    with pytest.raises(ValueError, match="goal"):
        plant_min_time_motion(Puma(), HOME, np.array([0.0, 9.0, 0.0]))
