"""Puma's analytic model against MuJoCo, finite differences and the closed forms of docs/robot.md."""

import math
import pickle

import mujoco
import numpy as np
import pytest
from conftest import MUJOCO_TOL

from puma_gym import Puma

# The robot table of docs/robot.md, written out here independently of the MJCF.
L1, L2, OFFSET, L3 = 0.4318, 0.4331, 0.0203, 0.16
DELTA = math.atan2(OFFSET, L2)  # forearm-offset angle
FD_STEP = 1e-6
FD_TOL = 1e-8  # central differences: truncation ~ h^2, round-off ~ eps / h
READY = np.array([0.096, 0.967, -1.061])


def mujoco_state(model, data, q, qd=None):
    data.qpos[:] = q
    data.qvel[:] = 0.0 if qd is None else qd
    mujoco.mj_forward(model, data)
    return data


def tool_id(model):
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "tool")


def closed_form_pose(q):
    q1, q2, q3 = q
    x = L1 * math.cos(q1) + L2 * math.sin(q1 + q2) - OFFSET * math.cos(q1 + q2) + L3 * math.sin(q1 + q2 + q3)
    z = -L1 * math.sin(q1) + L2 * math.cos(q1 + q2) + OFFSET * math.sin(q1 + q2) + L3 * math.cos(q1 + q2 + q3)
    return np.array([x, z, q1 + q2 + q3])


# ---------------------------------------------------------------- kinematics vs MuJoCo
def test_pose_and_fk_equal_the_mujoco_tool_site(robot, mj_model, mj_data, random_states):
    site = tool_id(mj_model)
    for q, _, _ in random_states:
        mujoco_state(mj_model, mj_data, q)
        x, _, z = mj_data.site_xpos[site]
        rotation = mj_data.site_xmat[site].reshape(3, 3)
        alpha = math.atan2(rotation[0, 2], rotation[0, 0])
        pose = robot.pose(q)
        np.testing.assert_allclose(pose[:2], [x, z], rtol=0, atol=MUJOCO_TOL)
        assert abs(math.remainder(pose[2] - alpha, 2 * math.pi)) < MUJOCO_TOL
        fk = robot.fk(q)
        np.testing.assert_allclose(fk[:3, :3], rotation, rtol=0, atol=MUJOCO_TOL)
        np.testing.assert_allclose(fk[:3, 3], mj_data.site_xpos[site], rtol=0, atol=MUJOCO_TOL)
        np.testing.assert_array_equal(fk[3], [0, 0, 0, 1])


def test_the_envs_tool_pose_and_rate_equal_mujocos_site_and_jacobian(robot, mj_model, mj_data, random_states):
    """formulas.tool_pose_and_rate, what both envs measure every step: the tool site's position and
    mj_jacSite's rows times qd; one arm (floats) and a batch (numpy) give the same numbers."""
    from puma_gym import formulas

    site = tool_id(mj_model)
    jacp, jacr = np.zeros((3, 3)), np.zeros((3, 3))
    qs, qds = [], []
    for q, qd, _ in random_states:
        mujoco_state(mj_model, mj_data, q)
        mujoco.mj_jacSite(mj_model, mj_data, jacp, jacr, site)
        pose, rate = formulas.tool_pose_and_rate(robot.params, q.tolist(), qd.tolist(), formulas.MATH)
        x, _, z = mj_data.site_xpos[site]
        np.testing.assert_allclose(pose[:2], [x, z], rtol=0, atol=MUJOCO_TOL)
        np.testing.assert_allclose(pose[2], robot.pose(q)[2], rtol=0, atol=1e-15)
        np.testing.assert_allclose(rate, np.vstack([jacp[0], jacp[2], jacr[1]]) @ qd, rtol=0, atol=MUJOCO_TOL)
        qs.append(q)
        qds.append(qd)
    qs, qds = np.array(qs), np.array(qds)
    batch_pose, batch_rate = formulas.tool_pose_and_rate(robot.params, list(qs.T), list(qds.T), formulas.NUMPY)
    for i in range(len(qs)):
        pose, rate = formulas.tool_pose_and_rate(robot.params, qs[i].tolist(), qds[i].tolist(), formulas.MATH)
        np.testing.assert_array_equal([v[i] for v in batch_pose], pose)  # bit for bit on this numpy
        np.testing.assert_array_equal([v[i] for v in batch_rate], rate)


def test_pose_is_the_closed_form_of_design_md(robot, random_states):
    for q, _, _ in random_states:
        np.testing.assert_allclose(robot.pose(q), closed_form_pose(q), rtol=0, atol=MUJOCO_TOL)


def test_jacobian_equals_mj_jac_site_rows(robot, mj_model, mj_data, random_states):
    site = tool_id(mj_model)
    jacp, jacr = np.zeros((3, 3)), np.zeros((3, 3))
    for q, _, _ in random_states:
        mujoco_state(mj_model, mj_data, q)
        mujoco.mj_jacSite(mj_model, mj_data, jacp, jacr, site)
        expected = np.vstack([jacp[0], jacp[2], jacr[1]])
        np.testing.assert_allclose(robot.jacobian(q), expected, rtol=0, atol=MUJOCO_TOL)


def central_difference(f, x, step=FD_STEP):
    columns = []
    for i in range(len(x)):
        dx = np.zeros(len(x))
        dx[i] = step
        columns.append((f(x + dx) - f(x - dx)) / (2 * step))
    return np.stack(columns, axis=-1)


def test_jacobian_equals_central_differences_of_pose(robot, random_states):
    for q, _, _ in random_states:
        np.testing.assert_allclose(robot.jacobian(q), central_difference(robot.pose, q), rtol=0, atol=FD_TOL)


def test_jacobian_dot_is_the_time_derivative_of_the_jacobian(robot, mj_model, mj_data, random_states):
    site = tool_id(mj_model)
    jacp, jacr = np.zeros((3, 3)), np.zeros((3, 3))
    for q, qd, _ in random_states:
        # d/dt J(q(t)) at q(t) = q + t qd, by central differences in t.
        numeric = (robot.jacobian(q + FD_STEP * qd) - robot.jacobian(q - FD_STEP * qd)) / (2 * FD_STEP)
        jdot = robot.jacobian_dot(q, qd)
        np.testing.assert_allclose(jdot, numeric, rtol=0, atol=10 * FD_TOL)
        mujoco_state(mj_model, mj_data, q, qd)
        mujoco.mj_jacDot(mj_model, mj_data, jacp, jacr, mj_data.site_xpos[site], mj_model.site_bodyid[site])
        np.testing.assert_allclose(jdot, np.vstack([jacp[0], jacp[2], jacr[1]]), rtol=0, atol=MUJOCO_TOL)
        np.testing.assert_allclose(robot.jacobian_dot_qd(q, qd), jdot @ qd, rtol=0, atol=MUJOCO_TOL)


# ---------------------------------------------------------------- dynamics vs MuJoCo
def test_mass_matrix_equals_mj_full_m(robot, mj_model, mj_data, random_states):
    full = np.zeros((3, 3))
    for q, _, _ in random_states:
        mujoco_state(mj_model, mj_data, q)
        mujoco.mj_fullM(mj_model, mj_data, full)
        np.testing.assert_allclose(robot.mass_matrix(q), full, rtol=0, atol=MUJOCO_TOL)


def test_bias_and_gravity_equal_qfrc_bias(robot, mj_model, mj_data, random_states):
    for q, qd, _ in random_states:
        mujoco_state(mj_model, mj_data, q, qd)
        np.testing.assert_allclose(robot.bias(q, qd), mj_data.qfrc_bias, rtol=0, atol=MUJOCO_TOL)
        mujoco_state(mj_model, mj_data, q)
        np.testing.assert_allclose(robot.gravity(q), mj_data.qfrc_bias, rtol=0, atol=MUJOCO_TOL)


def test_inverse_dynamics_equals_mj_inverse(robot, mj_model, mj_data, random_states):
    for q, qd, qdd in random_states:
        mujoco_state(mj_model, mj_data, q, qd)
        mj_data.qacc[:] = qdd
        mujoco.mj_inverse(mj_model, mj_data)
        np.testing.assert_allclose(robot.inverse_dynamics(q, qd, qdd), mj_data.qfrc_inverse, rtol=0, atol=MUJOCO_TOL)


def test_forward_dynamics_equals_mujoco_and_inverts_inverse_dynamics(robot, mj_model, mj_data, random_states):
    for q, qd, qdd in random_states:
        tau = robot.inverse_dynamics(q, qd, qdd)
        np.testing.assert_allclose(robot.forward_dynamics(q, qd, tau), qdd, rtol=0, atol=MUJOCO_TOL)
        mj_data.qfrc_applied[:] = tau  # bypasses the actuators' ctrlrange
        mujoco_state(mj_model, mj_data, q, qd)
        np.testing.assert_allclose(robot.forward_dynamics(q, qd, tau), mj_data.qacc, rtol=0, atol=MUJOCO_TOL)


# ---------------------------------------------------------------- named configurations
def test_ready_lands_on_the_circle_start(robot):
    x, z, alpha = robot.pose(READY)
    assert math.hypot(x - 0.8, z - 0.35) < 0.004
    assert abs(alpha) < 0.003
    # docs/errata.md: (0.7987, 0.3469) with alpha = 0.002.
    assert round(x, 4) == 0.7987 and round(z, 4) == 0.3469 and round(alpha, 3) == 0.002


def test_home_pose(robot):
    np.testing.assert_allclose(robot.pose(np.zeros(3)), [L1 - OFFSET, L2 + L3, 0.0], rtol=0, atol=MUJOCO_TOL)


def test_gravity_at_zero_is_the_course_figure(robot, mj_model, mj_data):
    # The course's gravity model (its Assignment 1): at q = 0 the upper arm's COM is 0.068 m out,
    # the forearm's COM and the hand (both on the forearm line through the wrist, 0.0203 m behind
    # the elbow axis) are at L1 - OFFSET = 0.4115 m, and the forearm COM is 0.0203 m behind the
    # elbow. Masses 17.4, 7.2, 0.09 kg, g = 9.81; a positive angle lowers the arm.
    g, m1, m2, m3 = 9.81, 17.4, 7.2, 0.09
    expected = np.array([-g * (m1 * 0.068 + (m2 + m3) * (L1 - OFFSET)), g * (m2 + m3) * OFFSET, 0.0])
    np.testing.assert_allclose(expected, [-41.03557335, 1.45175247, 0.0], rtol=0, atol=1e-8)  # the written-out sum
    np.testing.assert_allclose(robot.gravity(np.zeros(3)), expected, rtol=0, atol=MUJOCO_TOL)
    assert round(float(robot.gravity(np.zeros(3))[0]), 3) == -41.036
    mujoco_state(mj_model, mj_data, np.zeros(3))
    np.testing.assert_allclose(mj_data.qfrc_bias, expected, rtol=0, atol=MUJOCO_TOL)


def test_gravity_compensation_holds_the_arm_at_ready(robot, mj_model):
    data = mujoco.MjData(mj_model)
    mujoco.mj_resetDataKeyframe(mj_model, data, mj_model.key("ready").id)
    np.testing.assert_array_equal(data.qpos, READY)
    steps = round(2.0 / mj_model.opt.timestep)
    for _ in range(steps):
        data.ctrl[:] = robot.gravity(data.qpos)
        mujoco.mj_step(mj_model, data)
    assert np.max(np.abs(data.qpos - READY)) < 1e-6
    assert data.time == pytest.approx(2.0)


def test_without_gravity_compensation_the_arm_falls(mj_model):
    # The counterpart of the test above: it is the torque, not the integrator, that holds the arm.
    data = mujoco.MjData(mj_model)
    mujoco.mj_resetDataKeyframe(mj_model, data, mj_model.key("ready").id)
    for _ in range(200):
        mujoco.mj_step(mj_model, data)
    assert np.max(np.abs(data.qpos - READY)) > 1e-3


# ---------------------------------------------------------------- inverse kinematics
def elbow_branch(q):
    """Geometric branch: the elbow axis above ("up") or below the shoulder-to-wrist line."""
    elbow = np.array([L1 * math.cos(q[0]), -L1 * math.sin(q[0])])
    wrist = closed_form_pose(q)[:2] - L3 * np.array([math.sin(q.sum()), math.cos(q.sum())])
    cross = wrist[0] * elbow[1] - wrist[1] * elbow[0]  # > 0: elbow counter-clockwise of the wrist ray
    return "up" if cross > 0 else "down"


def test_ik_round_trips_pose_on_both_branches(robot, random_states):
    seen = set()
    for q, _, _ in random_states:
        branch = elbow_branch(q)
        seen.add(branch)
        np.testing.assert_allclose(robot.ik(robot.pose(q), elbow=branch), q, rtol=0, atol=1e-9)
        other = "down" if branch == "up" else "up"
        try:
            mirrored = robot.ik(robot.pose(q), elbow=other)
        except ValueError as error:
            assert "outside its limits" in str(error)
        else:
            difference = robot.pose(mirrored) - robot.pose(q)
            difference[2] = math.remainder(difference[2], 2 * math.pi)  # q3 is wrapped into its limits
            np.testing.assert_allclose(difference, 0.0, rtol=0, atol=1e-9)
            assert elbow_branch(mirrored) == other
    assert seen == {"up", "down"}


def test_home_and_ready_are_elbow_down(robot):
    for q in (np.zeros(3), READY):
        assert elbow_branch(q) == "down"
        np.testing.assert_allclose(robot.ik(robot.pose(q)), q, rtol=0, atol=1e-12)


def test_ik_returns_the_in_limits_turn_and_matches_alpha_modulo_2_pi(robot, random_states):
    rng = np.random.default_rng(5)
    limits = robot.joint_limits
    for q, _, _ in random_states:
        target = robot.pose(q)
        target[2] += 2 * math.pi * rng.integers(-3, 4)  # the same hand orientation, another turn
        solution = robot.ik(target, elbow=elbow_branch(q))
        assert np.all(solution >= limits[:, 0]) and np.all(solution <= limits[:, 1])
        reached = closed_form_pose(solution)
        np.testing.assert_allclose(reached[:2], target[:2], rtol=0, atol=1e-9)
        assert abs(math.remainder(reached[2] - target[2], 2 * math.pi)) < 1e-9
    upright = robot.ik([0.8, 0.35, 2 * math.pi])
    assert robot.pose(upright)[2] == pytest.approx(0.0, abs=1e-12)  # the in-limits turn of alpha = 2 pi


def test_ik_of_an_unreachable_pose_reports_the_distance(robot):
    with pytest.raises(ValueError, match=r"unreachable: its wrist point is 1\.200000 m from the shoulder"):
        robot.ik([1.2, 0.16, 0.0])
    with pytest.raises(ValueError, match="unreachable"):
        robot.ik([0.0, 0.16, 0.0])  # the wrist would sit on the shoulder axis


def test_ik_rejects_a_bad_branch_name(robot):
    with pytest.raises(ValueError, match="elbow must be one of"):
        robot.ik(robot.pose(READY), elbow="left")


# ---------------------------------------------------------------- singularities
SEED_CONFIGURATIONS = {
    "q_a": np.array([0.0, 0.0, -math.pi / 2]),
    "q_b": np.array([-math.pi / 2, math.pi / 3, 0.1]),
    "q_c": np.array([-math.pi / 2, math.pi / 2, 0.0]),
}


def closed_form_det(q):
    """det J = L1 (L2 cos q2 + d sin q2): zero only at q2 = pi/2 + atan(d / L2) inside the limits."""
    return L1 * (L2 * math.cos(q[1]) + OFFSET * math.sin(q[1]))


def test_det_jacobian_closed_form(robot, random_states):
    for q, _, _ in random_states:
        assert robot.singularity_report(q).det_jacobian == pytest.approx(closed_form_det(q), abs=MUJOCO_TOL)
        assert robot.manipulability(q) == pytest.approx(abs(closed_form_det(q)), abs=MUJOCO_TOL)


def test_seed_singularity_configurations_for_this_geometry(robot):
    max_det = L1 * math.hypot(L2, OFFSET)
    reports = {name: robot.singularity_report(q) for name, q in SEED_CONFIGURATIONS.items()}
    # q_a: far from singular by both measures.
    assert abs(reports["q_a"].det_jacobian) > 0.99 * max_det
    assert reports["q_a"].condition_position < 3
    # q_b: the course's "close to singular" holds only for the 2x3 position Jacobian (errata item 8);
    # the full J keeps about half the maximum |det|.
    assert 0.45 * max_det < abs(reports["q_b"].det_jacobian) < 0.6 * max_det
    assert 8 < reports["q_b"].condition_position < 12
    # q_c: singular in the course's offset-free geometry, only NEAR-singular here: the forearm offset
    # leaves det J = L1 * 0.0203 (5 % of the maximum) and the position Jacobian a condition ~ 144.
    assert reports["q_c"].det_jacobian == pytest.approx(L1 * OFFSET, abs=MUJOCO_TOL)
    assert 0.005 < reports["q_c"].sigma_min_position < 0.01
    assert 100 < reports["q_c"].condition_position < 200


def test_the_straight_arm_is_the_singularity(robot):
    q2 = math.pi / 2 + DELTA
    assert robot.stretched_elbow == pytest.approx(q2, abs=1e-15)
    for q1, q3 in [(0.0, 0.3), (-1.0, -1.2), (0.5, 1.5)]:
        assert abs(robot.singularity_report([q1, q2, q3]).det_jacobian) < MUJOCO_TOL
    # With the hand also in line (q3 = -delta) even the position Jacobian loses rank.
    report = robot.singularity_report([-0.4, q2, -DELTA])
    assert report.sigma_min_position < 1e-12
    assert report.condition_position > 1e10


# ---------------------------------------------------------------- DH table
def test_dh_product_reproduces_fk(robot, random_states):
    dh = robot.dh
    for q, _, _ in random_states:
        np.testing.assert_allclose(dh.transform(q), robot.fk(q), rtol=0, atol=MUJOCO_TOL)


def test_dh_table_holds_the_offset_geometry(robot):
    rows = robot.dh.rows
    assert [row.a for row in rows] == pytest.approx([0.0, L1, math.hypot(L2, OFFSET), L3], abs=1e-15)
    assert [row.theta_offset for row in rows] == pytest.approx([0.0, -math.pi / 2 - DELTA, DELTA, 0.0], abs=1e-15)
    assert all(row.alpha == 0.0 and row.d == 0.0 for row in rows)
    assert [row.joint for row in rows] == ["shoulder", "elbow", "wrist", None]


# ---------------------------------------------------------------- limits
def test_limits_are_the_design_values(robot):
    np.testing.assert_array_equal(robot.torque_limits, [156.4, 89.4, 20.1])
    np.testing.assert_array_equal(robot.joint_limits, [[-3.8921, 1.0], [-0.6981, 4.1888], [-1.7453, 1.7453]])
    assert robot.velocity_limits.shape == robot.acceleration_limits.shape == (3,)


# ---------------------------------------------------------------- purity and bad input
def test_results_are_fresh_float64_arrays(robot):
    q = READY.copy()
    first = robot.pose(q)
    first[:] = 99.0
    assert robot.pose(q)[0] != 99.0
    limits = robot.torque_limits
    limits[:] = 0.0
    assert robot.torque_limits[0] == 156.4
    for value, shape in [
        (robot.pose(q), (3,)),
        (robot.fk(q), (4, 4)),
        (robot.jacobian(q), (3, 3)),
        (robot.jacobian_dot(q, q), (3, 3)),
        (robot.jacobian_dot_qd(q, q), (3,)),
        (robot.mass_matrix(q), (3, 3)),
        (robot.gravity(q), (3,)),
        (robot.bias(q, q), (3,)),
        (robot.inverse_dynamics(q, q, q), (3,)),
        (robot.forward_dynamics(q, q, q), (3,)),
        (robot.ik(robot.pose(q)), (3,)),
    ]:
        assert value.dtype == np.float64 and value.shape == shape
    np.testing.assert_array_equal(q, READY)  # inputs are not modified


def test_puma_is_immutable_and_pickles(robot):
    with pytest.raises(AttributeError):
        robot.params = None
    clone = pickle.loads(pickle.dumps(robot))
    assert clone.params == robot.params
    np.testing.assert_array_equal(clone.mass_matrix(READY), robot.mass_matrix(READY))


@pytest.mark.parametrize(
    ("bad", "message"),
    [
        (np.zeros(2), r"q must have shape \(3,\), got shape \(2,\)"),
        (np.zeros((3, 1)), r"q must have shape \(3,\), got shape \(3, 1\)"),
        (np.zeros((1, 3)), r"q must have shape \(3,\)"),
        (0.0, r"q must have shape \(3,\), got shape \(\)"),
        ([0.0, np.nan, 0.0], "q must be finite"),
        ([0.0, 0.0, np.inf], "q must be finite"),
        (["a", "b", "c"], "q must be real numbers"),
        (np.array([1j, 0, 0]), "q must be real numbers"),
    ],
)
def test_bad_joint_vectors_raise_value_errors_naming_the_argument(robot, bad, message):
    with pytest.raises(ValueError, match=message):
        robot.pose(bad)
    with pytest.raises(ValueError, match=message):
        robot.mass_matrix(bad)


def test_every_argument_is_validated_by_name(robot):
    good, bad = np.zeros(3), np.array([0.0, np.nan, 0.0])
    with pytest.raises(ValueError, match="qd must be finite"):
        robot.bias(good, bad)
    with pytest.raises(ValueError, match="qdd must be finite"):
        robot.inverse_dynamics(good, good, bad)
    with pytest.raises(ValueError, match="tau must be finite"):
        robot.forward_dynamics(good, good, bad)
    with pytest.raises(ValueError, match=r"qd must have shape \(3,\)"):
        robot.jacobian_dot(good, np.zeros(4))
    with pytest.raises(ValueError, match="pose must be finite"):
        robot.ik([0.8, np.inf, 0.0])


def test_integer_and_list_inputs_are_accepted(robot):
    np.testing.assert_array_equal(robot.pose([0, 0, 0]), robot.pose(np.zeros(3)))


def test_puma_reads_its_parameters_from_the_given_file(tmp_path):
    from puma_gym.models import ROBOT_XML

    heavier = ROBOT_XML.read_text().replace('mass="7.2"', 'mass="8.0"')
    path = tmp_path / "heavier.xml"
    path.write_text(heavier)
    assert Puma(path).params.mass == (17.4, 8.0, 0.09)


def test_the_conditioning_docs_robot_states_for_the_reports_configurations(robot):
    """docs/robot.md's figures for the report's configurations, computed from the analytic Jacobian."""
    ill = robot.jacobian(np.array([-np.pi / 2, np.pi / 3, 0.1]))
    near = robot.jacobian(np.array([-np.pi / 2, np.pi / 2, 0.0]))
    # |det J| depends on q2 alone: its maximum over the elbow angle.
    best = max(abs(np.linalg.det(robot.jacobian(np.array([0.0, a, 0.0])))) for a in np.linspace(0, np.pi, 3601))
    assert round(np.linalg.cond(ill[:2]), 1) == 10.2
    assert round(100 * abs(np.linalg.det(ill)) / best) == 54
    assert round(np.linalg.cond(near[:2])) == 144
    assert abs(np.linalg.det(near)) == pytest.approx(0.4318 * 0.0203, rel=1e-9)
