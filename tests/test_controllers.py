"""The analytic controllers against independent computations (MuJoCo), their policies, and their floors."""

import math

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import puma_gym  # noqa: F401  (registers the envs)
from puma_gym import Puma
from puma_gym.baselines import (
    ComputedTorque,
    ControllerPolicy,
    JointPD,
    OperationalSpace,
    TaskPD,
)
from puma_gym.controllers import SEED_TASK_KP, SEED_TASK_KV
from puma_gym.models import load_model
from puma_gym.rollout import run_episode
from puma_gym.trajectories import circle, to_joint_space

TOL = 1e-9
ANALYTIC = ("joint_pd", "task_pd", "osc", "computed_torque")


@pytest.fixture(scope="module")
def model():
    return load_model(scene=False)


def mujoco_terms(model, q, qd):
    """MuJoCo's own M, qfrc_bias, gravity and the tool's pose Jacobian and its derivative."""
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:] = q, qd
    mujoco.mj_forward(model, data)
    site = model.site("tool").id
    jacp, jacr, dp, dr = (np.zeros((3, 3)) for _ in range(4))
    mujoco.mj_jacSite(model, data, jacp, jacr, site)
    mujoco.mj_jacDot(model, data, dp, dr, data.site_xpos[site], model.site_bodyid[site])
    bias = data.qfrc_bias.copy()
    data.qvel[:] = 0
    mujoco.mj_forward(model, data)
    rotation = data.site_xmat[site].reshape(3, 3)
    x, _, z = data.site_xpos[site]
    pose = np.array([x, z, q.sum()])
    assert abs(math.remainder(pose[2] - math.atan2(rotation[0, 2], rotation[0, 0]), 2 * math.pi)) < 1e-12
    jacobian, jacobian_dot = np.vstack([jacp[0], jacp[2], jacr[1]]), np.vstack([dp[0], dp[2], dr[1]])
    return pose, jacobian, jacobian_dot, bias, data.qfrc_bias.copy()


def mujoco_acceleration(model, q, qd, tau):
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:], data.qfrc_applied[:] = q, qd, tau
    mujoco.mj_forward(model, data)
    return data.qacc.copy()


@pytest.fixture(scope="module")
def states(robot):
    """Random states away from the joint limits and the stretched arm, with random references."""
    rng = np.random.default_rng(17)
    limits = robot.joint_limits
    out = []
    while len(out) < 40:
        q = rng.uniform(limits[:, 0] + 0.2, limits[:, 1] - 0.2)
        if abs(robot.singularity_report(q).det_jacobian) < 0.05:
            continue
        qd = rng.uniform(-1, 1, 3)
        reference = tuple(rng.uniform(-0.2, 0.2, 3) + offset for offset in (robot.pose(q), 0, 0))
        joint_reference = (q + rng.uniform(-0.1, 0.1, 3), rng.uniform(-1, 1, 3), rng.uniform(-2, 2, 3))
        out.append((q, qd, reference, joint_reference))
    return out


# ---------------------------------------------------------------- the control laws
def test_joint_pd_is_gravity_minus_pd(robot, model, states):
    controller = JointPD(robot)
    kp, kv = np.array([750, 450, 250]), np.array([300, 150, 50])
    for q, qd, _, (q_ref, qd_ref, qdd_ref) in states:
        gravity = mujoco_terms(model, q, qd)[4]
        expected = gravity - kp * (q - q_ref) - kv * (qd - qd_ref)
        np.testing.assert_allclose(controller.torque(q, qd, (q_ref, qd_ref, qdd_ref)), expected, atol=TOL)


def test_task_pd_is_gravity_plus_jacobian_transpose_force(robot, model, states):
    controller = TaskPD(robot, kp=SEED_TASK_KP, kv=SEED_TASK_KV)
    for q, qd, (x_ref, xd_ref, xdd_ref), _ in states:
        pose, jacobian, _, _, gravity = mujoco_terms(model, q, qd)
        force = -np.array(SEED_TASK_KP) * (pose - x_ref) - np.array(SEED_TASK_KV) * (jacobian @ qd - xd_ref)
        np.testing.assert_allclose(
            controller.torque(q, qd, (x_ref, xd_ref, xdd_ref)), gravity + jacobian.T @ force, atol=TOL
        )


def test_task_pd_defaults_are_the_seed_gains_but_the_wrist_damping(robot):
    controller = TaskPD(robot)
    assert controller.kp == (4000, 2000, 500) and controller.kv == (500, 250, 100)
    assert SEED_TASK_KV == (500, 250, 150)


def test_operational_space_tool_acceleration_is_the_commanded_one(robot, model, states):
    controller = OperationalSpace(robot)
    for q, qd, (x_ref, xd_ref, xdd_ref), _ in states:
        tau = controller.torque(q, qd, (x_ref, xd_ref, xdd_ref))
        pose, jacobian, jacobian_dot, _, _ = mujoco_terms(model, q, qd)
        command = xdd_ref - 900 * (pose - x_ref) - 60 * (jacobian @ qd - xd_ref)
        qdd = mujoco_acceleration(model, q, qd, tau)  # MuJoCo's forward dynamics
        np.testing.assert_allclose(jacobian @ qdd + jacobian_dot @ qd, command, rtol=1e-9, atol=1e-7)


def test_operational_space_explicit_lambda_form_equals_its_fast_form(robot, states):
    fast = OperationalSpace(robot)
    explicit = OperationalSpace(robot, singular_margin=1.0, damping=0.0)  # always Lambda, undamped
    for q, qd, reference, _ in states:
        np.testing.assert_allclose(
            explicit.torque(q, qd, reference), fast.torque(q, qd, reference), rtol=1e-9, atol=1e-8
        )


def test_operational_space_stays_bounded_and_continuous_near_the_stretched_arm(robot):
    controller = OperationalSpace(robot)
    offset = np.array([0.01, -0.01, 0.02])  # the reference 1 cm and 0.02 rad away, at rest
    worst = 0.0
    for side in (1.0, -1.0):
        for distance in np.concatenate([[0.0], np.logspace(-9, -0.5, 60)]):
            q = np.array([-0.3, robot.stretched_elbow + side * distance, 0.2])
            tau = controller.torque(q, np.zeros(3), (robot.pose(q) + offset, np.zeros(3), np.zeros(3)))
            assert np.all(np.isfinite(tau))
            worst = max(worst, float(np.max(np.abs(tau) / robot.torque_limits)))
    assert worst < 4.0  # the undamped law asks for 10x the limits here, and infinitely much at it
    # No jump where the damping starts: |det J| / max = cos(q2 - delta) = singular_margin.
    delta = np.arctan2(0.0203, 0.4331)
    edge = delta + np.arccos(controller.singular_margin)
    inside, outside = (np.array([-0.3, edge + e, 0.2]) for e in (1e-9, -1e-9))
    reference = (robot.pose(outside) + offset, np.zeros(3), np.zeros(3))
    np.testing.assert_allclose(
        controller.torque(inside, np.zeros(3), reference), controller.torque(outside, np.zeros(3), reference), atol=1e-4
    )


def test_computed_torque_imposes_the_error_dynamics(robot, model, states):
    controller = ComputedTorque(robot)
    for q, qd, _, (q_ref, qd_ref, qdd_ref) in states:
        tau = controller.torque(q, qd, (q_ref, qd_ref, qdd_ref))
        qdd = mujoco_acceleration(model, q, qd, tau)
        np.testing.assert_allclose(qdd, qdd_ref - 900 * (q - q_ref) - 60 * (qd - qd_ref), rtol=1e-9, atol=1e-7)


@pytest.mark.parametrize(
    ("build", "message"),
    [
        (lambda r: JointPD(r, kp=(1, 2)), r"kp must have shape \(3,\)"),
        (lambda r: TaskPD(r, kv=(1, -2, 3)), "kv must be finite numbers >= 0"),
        (lambda r: OperationalSpace(r, damping=math.nan), "damping must be a finite number >= 0"),
        (lambda r: ComputedTorque("robot"), "robot must be a Puma"),
    ],
)
def test_bad_gains_are_refused(robot, build, message):
    with pytest.raises(ValueError, match=message):
        build(robot)


def test_controller_inputs_are_checked(robot):
    with pytest.raises(ValueError, match="q must be finite"):
        JointPD(robot).torque([0, np.nan, 0], np.zeros(3), (np.zeros(3),) * 3)
    with pytest.raises(ValueError, match="reference must be"):
        JointPD(robot).torque(np.zeros(3), np.zeros(3), (np.zeros(3),))


# ---------------------------------------------------------------- floors on the nominal model
def rms(values):
    return float(np.sqrt(np.mean(np.square(values))))


def test_joint_pd_reaches_ready():
    episode = run_episode("PumaReach-v0", "joint_pd", seed=0)
    assert episode.success
    np.testing.assert_allclose(episode.q[-1], [0.096, 0.967, -1.061], atol=0.01)


def test_computed_torque_tracks_the_reach_reference_within_one_milliradian():
    episode = run_episode("PumaReach-v0", "computed_torque", seed=0)
    assert rms(episode.error) < 1e-3 and episode.success


def test_operational_space_tracks_the_circle_within_one_millimetre_after_the_start():
    episode = run_episode("PumaCircle-v0", "osc", seed=0)
    assert rms(episode.error[episode.time >= 0.2]) < 1e-3


def test_task_pd_stays_within_the_torque_limits_on_the_blended_circle():
    episode = run_episode("PumaCircleBlend-v0", "task_pd", seed=0)
    assert np.all(np.abs(episode.demanded_torque) <= episode.torque_limits)
    assert not episode.diverged


def seed_task_pd_peak(frame_skip):
    """Peak demanded |tau| / limit of TaskPD with the course's exact gains on PumaCircleBlend-v0."""
    env = gym.make("PumaCircleBlend-v0", frame_skip=frame_skip)
    policy = ControllerPolicy(TaskPD(Puma(), kp=SEED_TASK_KP, kv=SEED_TASK_KV))
    observation, _ = env.reset(seed=0)
    peak = np.zeros(3)
    for _ in range(env.unwrapped.episode_steps // 4):
        peak = np.maximum(peak, np.abs(policy.torque(observation)) / policy.torque_limits)
        observation, *_ = env.step(policy.predict(observation)[0])
    return peak


def test_the_seed_task_pd_gains_need_one_kilohertz():
    # At the simulator's 500 Hz the course's wrist damping oscillates between the torque limits;
    # controlled at 1 kHz the same gains stay far inside them.
    assert seed_task_pd_peak(frame_skip=2)[2] > 1.0
    assert np.all(seed_task_pd_peak(frame_skip=1) < 0.5)


def test_sampled_damping_bound_explains_it(robot):
    """Discrete velocity feedback held over T is stable only while T max eig(M^-1 J^T Kv J) < 2."""
    path = to_joint_space(circle((0.6, 0.35), 0.2, period=5.0), robot).q[::25]

    def fastest_mode(kv):
        return max(
            np.linalg.eigvals(
                np.linalg.solve(robot.mass_matrix(q), robot.jacobian(q).T @ np.diag(kv) @ robot.jacobian(q))
            ).real.max()
            for q in path
        )

    assert 0.002 * fastest_mode(SEED_TASK_KV) > 2.0
    assert 0.002 * fastest_mode(TaskPD(robot).kv) < 1.7
