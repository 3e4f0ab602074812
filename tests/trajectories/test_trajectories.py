"""The trajectory library against the course's exact numbers (docs/errata.md), closed forms and differences."""

import math

import numpy as np
import pytest

from puma_gym import Puma
from puma_gym.trajectories import (
    JOINT,
    PATH,
    TASK,
    circle,
    course,
    cubic,
    cubic_via,
    heuristic_via_velocities,
    hold,
    min_duration,
    min_duration_cubic,
    parabolic_blend,
    to_joint_space,
)
from puma_gym.trajectories.polynomial import horner

PI = math.pi
EXACT = 1e-9  # "exact fractions of pi": agreement up to floating-point round-off
FD_STEP = 1e-6
READY = np.array([0.096, 0.967, -1.061])


def derivative(f, times, step=FD_STEP):
    """Central differences of f: (N,) times -> (N, n) values."""
    return (f(times + step) - f(times - step)) / (2 * step)


def assert_derivatives_consistent(trajectory, times, atol=1e-6):
    """qd is the derivative of q and qdd that of qd at ``times`` (no interval straddles a kink)."""
    point = trajectory.at(times)
    np.testing.assert_allclose(point.qd, derivative(lambda t: trajectory.at(t).q, times), rtol=0, atol=atol)
    np.testing.assert_allclose(point.qdd, derivative(lambda t: trajectory.at(t).qd, times), rtol=0, atol=atol)


def away_from(times, knots, gap=1e-5):
    """``times`` without those within ``gap`` of a knot (where a one-sided quantity jumps)."""
    return times[np.min(np.abs(times[:, None] - np.asarray(knots)[None, :]), axis=1) > gap]


def around(knots, offset=1e-4):
    """Times just before and just after each knot: finite differences there stay on one segment."""
    knots = np.asarray(knots)
    return np.concatenate([knots[knots > offset] - offset, knots + offset])


# ---------------------------------------------------------------- the via spline (course Table 2)
@pytest.fixture
def via_spline():
    return cubic_via([[0, 0, 0], [-PI / 4, PI / 2, 0], [-PI / 2, PI / 4, 0]], [0, 2.5, 5])


def test_table_2_coefficients_are_the_exact_fractions_of_pi(via_spline):
    a, b = via_spline.coefficients
    np.testing.assert_allclose(a[0], [0, 0, 0], atol=EXACT)
    np.testing.assert_allclose(a[1], [0, 0, 0], atol=EXACT)
    np.testing.assert_allclose(a[2], [-2 * PI / 25, 6 * PI / 25, 0], atol=EXACT)
    np.testing.assert_allclose(a[3], [2 * PI / 125, -8 * PI / 125, 0], atol=EXACT)
    np.testing.assert_allclose(b[0], [-PI / 4, PI / 2, 0], atol=EXACT)
    np.testing.assert_allclose(b[1], [-PI / 10, 0, 0], atol=EXACT)
    np.testing.assert_allclose(b[2], [-PI / 25, -3 * PI / 25, 0], atol=EXACT)
    np.testing.assert_allclose(b[3], [2 * PI / 125, 4 * PI / 125, 0], atol=EXACT)
    np.testing.assert_array_equal(via_spline.knots, [0, 2.5, 5])


def test_table_2_rounds_to_the_seed_table(via_spline):
    seed = np.array(
        [[0, 0, 0], [0, 0, 0], [-0.25, 0.75, 0], [0.05, -0.2, 0], [-0.79, 1.57, 0], [-0.31, 0, 0], [-0.13, -0.38, 0]]
    )
    ours = np.concatenate(via_spline.coefficients)[:7]
    np.testing.assert_allclose(ours, seed, atol=0.006)


def test_via_spline_is_c1_at_the_via_point_and_jumps_in_acceleration(via_spline):
    a, b = via_spline.coefficients
    h = 2.5
    end_of_a = [
        a[0] + a[1] * h + a[2] * h**2 + a[3] * h**3,
        a[1] + 2 * a[2] * h + 3 * a[3] * h**2,
        2 * a[2] + 6 * a[3] * h,
    ]
    np.testing.assert_allclose(end_of_a[0], b[0], atol=EXACT)
    np.testing.assert_allclose(end_of_a[1], b[1], atol=EXACT)
    # The heuristic only guarantees C1: the acceleration jumps from +2pi/25 to -2pi/25 (joint 1) and
    # from -12pi/25 to -6pi/25 (joint 2).
    np.testing.assert_allclose(end_of_a[2], [2 * PI / 25, -12 * PI / 25, 0], atol=EXACT)
    np.testing.assert_allclose(2 * b[2], [-2 * PI / 25, -6 * PI / 25, 0], atol=EXACT)
    left, right = via_spline.at(np.array([2.5 - 1e-9])), via_spline.at(np.array([2.5 + 1e-9]))
    np.testing.assert_allclose(left.q, right.q, atol=1e-8)
    np.testing.assert_allclose(left.qd, right.qd, atol=1e-8)
    assert np.max(np.abs(left.qdd - right.qdd)) > 0.1


def test_via_spline_passes_its_points_at_rest_at_the_ends(via_spline):
    np.testing.assert_allclose(via_spline.at(2.5).q, [-PI / 4, PI / 2, 0], atol=EXACT)
    np.testing.assert_allclose(via_spline.at(5.0).q, [-PI / 2, PI / 4, 0], atol=EXACT)
    np.testing.assert_allclose(via_spline.at(0.0).qd, 0, atol=EXACT)
    np.testing.assert_allclose(via_spline.at(5.0).qd, 0, atol=EXACT)


def test_via_heuristic_divides_each_slope_by_its_own_duration():
    # errata item 1: slopes 1/1 and 1/3 average to 2/3 (the course report's formula would give 1).
    velocity = heuristic_via_velocities(np.array([[0.0], [1.0], [2.0]]), np.array([0.0, 1.0, 4.0]))
    assert velocity[0, 0] == pytest.approx(2 / 3, abs=EXACT)


def test_via_heuristic_is_zero_where_a_coordinate_reverses_or_rests():
    points = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [0.5, 2.0, 1.0]])
    velocity = heuristic_via_velocities(points, np.array([0.0, 1.0, 2.0]))
    np.testing.assert_allclose(velocity, [[0.0, 1.0, 0.0]], atol=EXACT)


def test_explicit_via_velocities_are_used():
    spline = cubic_via([[0.0], [1.0], [0.0]], [0, 1, 2], via_velocity=np.array([[0.5]]))
    assert spline.at(1.0).qd[0] == pytest.approx(0.5, abs=EXACT)


def test_via_spline_derivatives_match_finite_differences(via_spline):
    times = np.concatenate([away_from(np.linspace(0, 6, 601), via_spline.knots), around(via_spline.knots)])
    assert_derivatives_consistent(via_spline, times)


# ---------------------------------------------------------------- rest-to-rest cubics and computeTf
def test_rest_to_rest_cubic_peaks_where_the_seed_says():
    q0, qf, tf = np.array([0.2, -0.5, 1.0]), np.array([1.2, 0.5, -1.0]), 2.0
    times = np.linspace(0, tf, 20001)
    point = cubic(q0, qf, tf).at(times)
    distance = np.abs(qf - q0)
    np.testing.assert_allclose(np.max(np.abs(point.qd), axis=0), 1.5 * distance / tf, rtol=1e-12)
    np.testing.assert_allclose(times[np.argmax(np.abs(point.qd), axis=0)], tf / 2, atol=1e-12)
    np.testing.assert_allclose(np.max(np.abs(point.qdd), axis=0), 6 * distance / tf**2, rtol=1e-12)
    np.testing.assert_allclose(np.abs(point.qdd[0]), 6 * distance / tf**2, rtol=1e-12)
    np.testing.assert_allclose(np.abs(point.qdd[-1]), 6 * distance / tf**2, rtol=1e-12)


def test_min_duration_respects_both_limits_with_equality_on_the_binding_joint(robot):
    rng = np.random.default_rng(5)
    limits = robot.joint_limits
    velocity_limits, acceleration_limits = robot.velocity_limits, robot.acceleration_limits
    bound_by = set()
    for _ in range(50):
        q0, qf = rng.uniform(limits[:, 0], limits[:, 1], size=(2, 3))
        trajectory = min_duration_cubic(q0, qf, velocity_limits, acceleration_limits)
        tf = trajectory.duration
        # Independent peaks from the closed forms.
        peak_speed = 1.5 * np.abs(qf - q0) / tf
        peak_acceleration = 6 * np.abs(qf - q0) / tf**2
        assert np.all(peak_speed <= velocity_limits * (1 + 1e-12))
        assert np.all(peak_acceleration <= acceleration_limits * (1 + 1e-12))
        speed_ratio, acceleration_ratio = peak_speed / velocity_limits, peak_acceleration / acceleration_limits
        assert max(speed_ratio.max(), acceleration_ratio.max()) == pytest.approx(1.0, abs=1e-12)
        bound_by.add("velocity" if speed_ratio.max() > acceleration_ratio.max() else "acceleration")
        # ... and the sampled trajectory agrees with them.
        _, point = trajectory.sample(tf / 2000)
        assert np.all(np.max(np.abs(point.qd), axis=0) <= velocity_limits * (1 + 1e-9))
        assert np.all(np.max(np.abs(point.qdd), axis=0) <= acceleration_limits * (1 + 1e-9))
        np.testing.assert_allclose(trajectory.end, qf, atol=EXACT)
    assert bound_by == {"velocity", "acceleration"}


def test_min_duration_home_to_ready(robot):
    # The elbow's acceleration binds: sqrt(6 * 0.967 / 8) = 0.851616 s (its speed bound gives 0.725 s).
    np.testing.assert_array_equal(robot.velocity_limits, [2, 2, 4])
    np.testing.assert_array_equal(robot.acceleration_limits, [4, 8, 16])
    tf = min_duration(np.zeros(3), READY, robot.velocity_limits, robot.acceleration_limits)
    assert tf == pytest.approx(math.sqrt(6 * 0.967 / 8), rel=1e-15)
    assert round(tf, 6) == 0.851616


def test_zero_length_move_gives_duration_zero_and_holds(robot):
    assert min_duration(READY, READY, robot.velocity_limits, robot.acceleration_limits) == 0.0
    trajectory = min_duration_cubic(READY, READY, robot.velocity_limits, robot.acceleration_limits)
    assert trajectory.duration == 0.0
    for t in (0.0, 0.7, 100.0):
        point = trajectory.at(t)
        np.testing.assert_array_equal(point.q, READY)
        np.testing.assert_array_equal(point.qd, 0.0)
        np.testing.assert_array_equal(point.qdd, 0.0)
    np.testing.assert_array_equal(hold(READY).at(3.0).q, READY)


def test_partial_zero_move_keeps_the_resting_joint_still(robot):
    goal = np.array([0.0, 0.5, 0.0])
    trajectory = min_duration_cubic(np.zeros(3), goal, robot.velocity_limits, robot.acceleration_limits)
    point = trajectory.at(np.linspace(0, trajectory.duration, 50))
    np.testing.assert_array_equal(point.q[:, [0, 2]], 0.0)


def test_cubic_with_boundary_velocities_matches_them():
    trajectory = cubic([0.0, 1.0], [1.0, 0.0], 2.0, qd0=np.array([0.5, 0.0]), qdf=np.array([0.0, -1.0]))
    np.testing.assert_allclose(trajectory.at(0.0).qd, [0.5, 0.0], atol=EXACT)
    np.testing.assert_allclose(trajectory.at(2.0).qd, [0.0, -1.0], atol=EXACT)
    assert_derivatives_consistent(trajectory, np.linspace(0.01, 1.99, 50))


# ---------------------------------------------------------------- the circle (course C1)
@pytest.fixture
def course_circle():
    return circle((0.6, 0.35), 0.2, period=5.0)


def test_seed_circle_start_and_quarter_point(course_circle):
    np.testing.assert_allclose(course_circle.at(0.0).q, [0.8, 0.35, 0.0], atol=EXACT)
    np.testing.assert_allclose(course_circle.at(1.25).q, [0.6, 0.55, 0.0], atol=EXACT)  # the TOP (errata item 2)
    assert course_circle.duration == pytest.approx(5.0, abs=EXACT)


def test_circle_radius_speed_and_direction(course_circle):
    times = np.linspace(0, 5, 1001)
    point = course_circle.at(times)
    offset = point.q[:, :2] - [0.6, 0.35]
    np.testing.assert_allclose(np.hypot(*offset.T), 0.2, atol=EXACT)
    np.testing.assert_allclose(np.hypot(*point.qd[:, :2].T), 0.2 * 2 * PI / 5, atol=EXACT)
    cross = offset[:, 0] * point.qd[:, 1] - offset[:, 1] * point.qd[:, 0]
    assert np.all(cross > 0)  # counter-clockwise with z up
    np.testing.assert_array_equal(point.q[:, 2], 0.0)  # alpha held
    np.testing.assert_array_equal(point.qd[:, 2], 0.0)
    clockwise = circle((0.6, 0.35), 0.2, period=5.0, direction="clockwise")
    np.testing.assert_allclose(clockwise.at(1.25).q, [0.6, 0.15, 0.0], atol=EXACT)


def test_circle_derivatives_match_finite_differences(course_circle):
    assert_derivatives_consistent(course_circle, np.linspace(0.001, 4.999, 300))


def test_circle_options():
    arc = circle((0.0, 0.0), 1.0, angular_speed=1.0, laps=0.25, start_angle=PI / 2, alpha=0.3)
    assert arc.duration == pytest.approx(PI / 2, abs=EXACT)
    np.testing.assert_allclose(arc.start, [0.0, 1.0, 0.3], atol=EXACT)
    np.testing.assert_allclose(arc.end, [-1.0, 0.0, 0.3], atol=EXACT)


def test_constant_speed_circle_holds_its_end_at_rest(course_circle):
    point = course_circle.at(7.0)
    np.testing.assert_allclose(point.q, [0.8, 0.35, 0.0], atol=EXACT)
    np.testing.assert_array_equal(point.qd, 0.0)
    np.testing.assert_array_equal(point.qdd, 0.0)


# ---------------------------------------------------------------- the parabolic blend (course C3)
@pytest.fixture
def course_blend():
    return parabolic_blend(6 * PI, 2 * PI / 5, 2 * PI / 25)


def test_seed_blend_values(course_blend):
    expected = {2.5: PI / 4, 5.0: PI, 10.0: 3 * PI, 15.0: 5 * PI, 17.5: 5.75 * PI, 20.0: 6 * PI}
    for t, beta in expected.items():
        assert course_blend.at(t).q[0] == pytest.approx(beta, abs=EXACT), t
    assert course_blend.duration == pytest.approx(20.0, abs=EXACT)
    assert course_blend.at(20.0).qd[0] == pytest.approx(0.0, abs=EXACT)
    assert course_blend.at(10.0).qd[0] == pytest.approx(2 * PI / 5, abs=EXACT)
    np.testing.assert_allclose(course_blend.knots, [0, 5, 15, 20], atol=EXACT)
    # errata item 3: the correct deceleration law.
    for t in (15.0, 16.3, 18.0, 19.9):
        assert course_blend.at(t).q[0] == pytest.approx(6 * PI - 0.5 * (2 * PI / 25) * (20 - t) ** 2, abs=EXACT)
        assert course_blend.at(t).qd[0] == pytest.approx((2 * PI / 25) * (20 - t), abs=EXACT)


def test_seed_blend_never_exceeds_its_acceleration_bound(course_blend):
    _, point = course_blend.sample(0.001)
    assert np.max(np.abs(point.qdd)) <= 2 * PI / 25 * (1 + 1e-12)
    assert np.max(point.qd) <= 2 * PI / 5 * (1 + 1e-12)
    assert np.all(np.diff(point.q[:, 0]) >= 0)  # monotone: never runs backwards or overshoots
    assert course_blend.at(25.0).q[0] == pytest.approx(6 * PI, abs=EXACT)


def test_blend_derivatives_match_finite_differences(course_blend):
    times = np.concatenate([away_from(np.linspace(0, 22, 441), course_blend.knots), around(course_blend.knots)])
    assert_derivatives_consistent(course_blend, times)
    for knot in course_blend.knots[1:-1]:  # continuous position and speed across the inner knots
        left, right = course_blend.at(np.array([knot - 1e-9])), course_blend.at(np.array([knot + 1e-9]))
        np.testing.assert_allclose(left.q, right.q, atol=1e-8)
        np.testing.assert_allclose(left.qd, right.qd, atol=1e-8)


def test_short_blend_becomes_triangular_instead_of_overshooting():
    distance, speed, acceleration = 1.0, 2.0, 1.0  # reaching 2 rad/s would need 4 rad
    profile = parabolic_blend(distance, speed, acceleration)
    assert profile.duration == pytest.approx(2 * math.sqrt(distance / acceleration), abs=EXACT)
    _, point = profile.sample(0.001)
    assert np.max(point.qd) == pytest.approx(math.sqrt(acceleration * distance), abs=1e-6)
    assert np.max(point.q) == pytest.approx(distance, abs=EXACT)
    assert np.max(np.abs(point.qdd)) <= acceleration * (1 + 1e-12)
    assert profile.end[0] == pytest.approx(distance, abs=EXACT)


def test_blended_circle_starts_and_ends_at_rest():
    blended = circle((0.6, 0.35), 0.2, period=5.0, laps=3, acceleration=2 * PI / 25)
    assert blended.duration == pytest.approx(20.0, abs=EXACT)
    np.testing.assert_allclose(blended.at(0.0).qd, 0.0, atol=EXACT)
    np.testing.assert_allclose(blended.at(20.0).qd, 0.0, atol=EXACT)
    np.testing.assert_allclose(blended.at(20.0).q, [0.8, 0.35, 0.0], atol=EXACT)
    np.testing.assert_allclose(blended.at(10.0).q, [0.4, 0.35, 0.0], atol=EXACT)  # beta = 3 pi
    assert_derivatives_consistent(blended, np.concatenate([np.linspace(0.01, 19.99, 200), around([5.0, 15.0])]))


def test_task_factories_build_the_seed_references():
    # course.course_circle / course_blend_circle must equal the course's C1 and C3 written out here.
    written_out = {
        course.course_circle: circle((0.6, 0.35), 0.2, period=5.0),
        course.course_blend_circle: circle((0.6, 0.35), 0.2, period=5.0, laps=3, acceleration=2 * PI / 25),
        course.course_blend_law: parabolic_blend(6 * PI, 2 * PI / 5, 2 * PI / 25),
    }
    for factory, expected in written_out.items():
        built = factory() if factory is course.course_blend_law else factory(Puma())
        assert built.duration == pytest.approx(expected.duration, abs=EXACT)
        for t in np.linspace(0.0, expected.duration, 41):
            for ours, theirs in zip(built.at(t), expected.at(t), strict=True):
                np.testing.assert_allclose(ours, theirs, atol=EXACT)


# ---------------------------------------------------------------- joint-space references through IK
@pytest.fixture(scope="module")
def joint_circle():
    from puma_gym import Puma

    robot = Puma()
    task = circle((0.6, 0.35), 0.2, period=5.0, laps=3, acceleration=2 * PI / 25, robot=robot)
    return robot, task, to_joint_space(task, robot)


def test_joint_circle_maps_onto_the_task_circle(joint_circle):
    robot, task, joint = joint_circle
    for t in np.linspace(0, 21, 211):
        q, qd, qdd = joint.at(float(t))
        x, xd, xdd = task.at(float(t))
        np.testing.assert_allclose(robot.pose(q), x, atol=1e-12)
        np.testing.assert_allclose(robot.jacobian(q) @ qd, xd, atol=1e-12)
        np.testing.assert_allclose(robot.jacobian(q) @ qdd + robot.jacobian_dot_qd(q, qd), xdd, atol=1e-12)


def test_joint_circle_is_continuous_elbow_down_and_differentiable(joint_circle):
    robot, _, joint = joint_circle
    assert joint.space is JOINT
    q = joint.q
    assert np.max(np.abs(np.diff(q, axis=0))) < 0.01  # no branch switch or 2 pi jump at 2 ms spacing
    assert np.all(q[:, 1] < robot.stretched_elbow)  # elbow-down throughout
    np.testing.assert_allclose(joint.at(0.0).q, robot.ik([0.8, 0.35, 0.0]), atol=1e-12)
    assert np.max(np.abs(joint.at(0.0).q - READY)) < 0.02  # ready is (almost) the circle start
    assert_derivatives_consistent(joint, np.concatenate([np.linspace(0.01, 19.99, 150), around([5.0, 15.0])]))


def test_scalar_and_array_evaluation_agree(joint_circle, via_spline, course_blend):
    _, task, joint = joint_circle
    times = np.array([0.0, 0.3, 2.5, 4.999, 5.0, 12.0, 20.0, 30.0])
    for trajectory in (task, joint, via_spline, course_blend):
        many = trajectory.at(times)
        for k, t in enumerate(times):
            one = trajectory.at(float(t))
            for a, b in zip(one, many):
                np.testing.assert_allclose(a, b[k], atol=1e-12)


# ---------------------------------------------------------------- the container
def test_horner_evaluates_each_row_at_its_own_time():
    rng = np.random.default_rng(3)
    coefficients = rng.normal(size=(5, 4, 3))  # 5 cubics in 3 coordinates
    tau = rng.uniform(0.0, 2.0, size=(5, 1))
    expected = [[np.polynomial.polynomial.polyval(t, c[:, j]) for j in range(3)] for c, (t,) in zip(coefficients, tau)]
    np.testing.assert_allclose(horner(coefficients, tau), expected, rtol=1e-14, atol=0)


def test_container_shapes_and_rows(via_spline, course_circle, course_blend):
    for trajectory, space in ((via_spline, JOINT), (course_circle, TASK), (course_blend, PATH)):
        assert trajectory.space is space
        n = len(trajectory.t)
        assert trajectory.t[0] == 0.0 and trajectory.t[-1] == pytest.approx(trajectory.duration)
        assert np.allclose(np.diff(trajectory.t), 0.002)
        for values in (trajectory.q, trajectory.qd, trajectory.qdd):
            assert values.shape == (n, space.dim) and values.dtype == np.float64
        np.testing.assert_allclose(trajectory.q[-1], trajectory.end, atol=EXACT)
        times, point = trajectory.sample(0.1)
        assert point.q.shape == (len(times), space.dim)


def test_samples_are_fresh_copies(via_spline):
    q = via_spline.q
    q[:] = 99.0
    assert via_spline.q[0, 0] == 0.0
    point = via_spline.at(1.0)
    point.q[:] = 99.0
    assert via_spline.at(1.0).q[0] != 99.0


def test_hold_after_the_end(via_spline):
    for t in (5.0 + 1e-9, 6.0, 1e6):
        point = via_spline.at(t)
        np.testing.assert_allclose(point.q, [-PI / 2, PI / 4, 0], atol=EXACT)
        np.testing.assert_array_equal(point.qd, 0.0)
        np.testing.assert_array_equal(point.qdd, 0.0)


@pytest.mark.parametrize("bad", [-0.1, math.nan, math.inf, np.array([0.0, -1.0]), np.array([[0.0]]), "1"])
def test_bad_times_are_refused(via_spline, bad):
    with pytest.raises(ValueError, match="t must"):
        via_spline.at(bad)


# ---------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    ("build", "message"),
    [
        (lambda: cubic([0, 0, 0], [1, 0, 0], 0.0), "duration must be > 0 s for a move"),
        (lambda: cubic([0, 0, 0], [1, 0, 0], -1.0), "duration must be > 0 s"),
        (lambda: cubic([0, 0, 0], [1, 0], 1.0), r"qf must have shape \(3,\)"),
        (lambda: cubic([0, math.nan, 0], [1, 0, 0], 1.0), "q0 must be finite"),
        (lambda: cubic([0, 0, 0], [1, 0, 0], math.inf), "duration must be finite"),
        (lambda: cubic([0, 0, 0], [1, 0, 0], 1.0, qd0=np.zeros(2)), r"qd0 must have shape \(3,\)"),
        (lambda: cubic_via([[0, 0, 0], [1, 1, 1]], [0, 0]), "times must be strictly increasing"),
        (lambda: cubic_via([[0, 0, 0], [1, 1, 1], [2, 2, 2]], [0, 2, 1]), "times must be strictly increasing"),
        (lambda: cubic_via([[0, 0, 0], [1, 1, 1]], [1, 2]), "times must start at 0"),
        (lambda: cubic_via([[0, 0, 0], [1, 1, 1]], [0, 1, 2]), r"times must have shape \(2,\)"),
        (lambda: cubic_via([[0, 0, 0]], [0]), r"points must have shape \(K >= 2, n\)"),
        (lambda: cubic_via([[0, 0, 0], [1, 1, 1], [0, 0, 0]], [0, 1, 2], via_velocity=np.zeros(3)), "via_velocity"),
        (lambda: cubic_via([[0, 0, 0], [1, 1, 1], [0, 0, 0]], [0, 1, 2], via_velocity="mean"), "via_velocity"),
        (lambda: min_duration([0, 0, 0], [1, 1, 1], [1, 0, 1], [1, 1, 1]), "velocity_limits must be > 0"),
        (lambda: min_duration([0, 0, 0], [1, 1, 1], [1, 1, 1], [1, 1]), "acceleration_limits must have shape"),
        (lambda: circle((0.6, 0.35), 0.0, period=5.0), "radius must be > 0"),
        (lambda: circle((0.6, 0.35), -0.2, period=5.0), "radius must be > 0"),
        (lambda: circle((0.6, math.nan), 0.2, period=5.0), "center must be finite"),
        (lambda: circle((0.6, 0.35), 0.2), "give exactly one of period"),
        (lambda: circle((0.6, 0.35), 0.2, period=5.0, angular_speed=1.0), "give exactly one of period"),
        (lambda: circle((0.6, 0.35), 0.2, period=-5.0), "period must be > 0"),
        (lambda: circle((0.6, 0.35), 0.2, period=5.0, laps=0), "laps must be > 0"),
        (lambda: circle((0.6, 0.35), 0.2, period=5.0, direction="ccw"), "direction must be one of"),
        (lambda: circle((0.6, 0.35), 0.2, period=5.0, acceleration=0.0), "acceleration must be > 0"),
        (lambda: parabolic_blend(-1.0, 1.0, 1.0), "distance must be >= 0"),
        (lambda: parabolic_blend(1.0, 0.0, 1.0), "speed must be > 0"),
        (lambda: parabolic_blend(1.0, 1.0, math.nan), "acceleration must be finite"),
    ],
)
def test_bad_input_raises_value_error_naming_the_argument(build, message):
    with pytest.raises(ValueError, match=message):
        build()


def test_circle_out_of_reach_names_the_point(robot):
    with pytest.raises(ValueError, match=r"the circle leaves the workspace: the point \(x, z\) = \(1\.1000, 0\.3500\)"):
        circle((0.6, 0.35), 0.5, period=5.0, robot=robot)
    with pytest.raises(ValueError, match="outside its joint limits"):
        circle((0.2, -0.5), 0.1, period=5.0, robot=robot)  # within reach, but not within the shoulder's range
    circle((0.6, 0.35), 0.2, period=5.0, robot=robot)  # the course's circle is fine


def test_joint_space_refuses_what_it_cannot_map(robot, via_spline):
    with pytest.raises(ValueError, match="task must be a task-space Trajectory"):
        to_joint_space(via_spline, robot)
    with pytest.raises(ValueError, match="leaves the workspace"):
        to_joint_space(circle((0.6, 0.35), 0.5, period=5.0), robot)
    # A small circle whose wrist point touches the edge of the reach at the stretched arm.
    stretched_pose = robot.pose([-0.5, robot.stretched_elbow, 0.2])
    wrist = stretched_pose[:2] - 0.16 * np.array([math.sin(stretched_pose[2]), math.cos(stretched_pose[2])])
    outward = wrist / np.linalg.norm(wrist)
    radius = 0.05
    tangent = circle(
        stretched_pose[:2] - radius * outward,
        radius,
        angular_speed=0.5,
        laps=0.25,
        start_angle=math.atan2(outward[1], outward[0]) - math.pi / 4,
        alpha=stretched_pose[2],
    )
    with pytest.raises(ValueError, match="passes the stretched-arm singularity"):
        to_joint_space(tangent, robot)
    with pytest.raises(ValueError, match="elbow must be one of"):
        to_joint_space(circle((0.6, 0.35), 0.2, period=5.0), robot, elbow="sideways")
