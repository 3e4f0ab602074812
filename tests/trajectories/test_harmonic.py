"""Harmonic paths against differences, their closed forms (circle, figure-eight) and their phase's ends at rest."""

import math

import numpy as np
import pytest

from puma_gym.trajectories import JOINT, TASK, figure_eight, harmonic_circle, harmonic_path
from puma_gym.trajectories.harmonic import smooth_phase, smooth_phase_many

DURATION, RAMP = 4.0, 0.5
FD_STEP = 1e-6
RNG = np.random.default_rng(7)
# Times inside the ramps, across their ends and in the cruise (none within FD_STEP of a knot).
TIMES = np.concatenate([RNG.uniform(0.0 + 1e-4, DURATION - 1e-4, 200), [0.25, 0.4999, 0.5001, 3.4999, 3.5001, 3.9]])


def random_path(space=TASK, seed=0):
    rng = np.random.default_rng(seed)
    harmonics = [
        [[rng.uniform(0.0, 0.2), rng.uniform(-6.0, 6.0), rng.uniform(-math.pi, math.pi)] for _ in range(3)]
        for _ in range(space.dim)
    ]
    return harmonic_path(rng.uniform(-0.5, 0.5, 3).tolist(), harmonics, duration=DURATION, ramp=RAMP, space=space)


def derivative(f, times):
    return (f(times + FD_STEP) - f(times - FD_STEP)) / (2 * FD_STEP)


def test_the_phase_starts_and_ends_at_rest_and_is_smooth_across_its_ramps():
    assert smooth_phase(0.0, DURATION, RAMP) == (0.0, 0.0, 0.0)
    end = smooth_phase(DURATION, DURATION, RAMP)
    assert end[0] == pytest.approx(DURATION - RAMP, abs=1e-15) and end[1:] == (0.0, 0.0)
    assert smooth_phase(2.0, DURATION, RAMP) == (2.0 - RAMP / 2, 1.0, 0.0)  # the cruise runs like the clock
    for knot in (RAMP, DURATION - RAMP):  # phase, rate and acceleration continuous at the ramps' ends
        before, after = smooth_phase(knot - 1e-9, DURATION, RAMP), smooth_phase(knot + 1e-9, DURATION, RAMP)
        np.testing.assert_allclose(before, after, rtol=0, atol=1e-7)
    phase = lambda t: smooth_phase_many(t, DURATION, RAMP)  # noqa: E731
    phi, rate, acceleration = phase(TIMES)
    np.testing.assert_allclose(rate, derivative(lambda t: phase(t)[0], TIMES), rtol=0, atol=1e-8)
    np.testing.assert_allclose(acceleration, derivative(lambda t: phase(t)[1], TIMES), rtol=0, atol=1e-7)
    one = np.array([smooth_phase(float(t), DURATION, RAMP) for t in TIMES])
    np.testing.assert_allclose(np.stack([phi, rate, acceleration], axis=1), one, rtol=0, atol=1e-14)
    assert np.all(np.diff(phase(np.linspace(0, DURATION, 4001))[0]) >= 0)  # the path never runs back


@pytest.mark.parametrize("space", [TASK, JOINT])
def test_velocity_and_acceleration_are_the_derivatives_and_both_evaluations_agree(space):
    path = random_path(space, seed=3)
    point = path.at(TIMES)
    np.testing.assert_allclose(point.qd, derivative(lambda t: path.at(t).q, TIMES), rtol=0, atol=1e-7)
    np.testing.assert_allclose(point.qdd, derivative(lambda t: path.at(t).qd, TIMES), rtol=0, atol=1e-6)
    for k, t in enumerate(TIMES):
        one = path.at(float(t))
        for got, want in zip(one, point):
            np.testing.assert_allclose(got, want[k], rtol=0, atol=1e-14)


def test_it_starts_and_ends_at_rest_and_holds_its_end():
    path = random_path(TASK, seed=1)
    start, end, later = path.at(0.0), path.at(DURATION), path.at(DURATION + 2.0)
    center = np.array(path.center)
    sines = [sum(a * math.sin(p) for a, _, p in row) for row in path.harmonics]
    np.testing.assert_allclose(start.q, center + sines, rtol=0, atol=1e-15)
    assert not start.qd.any() and not start.qdd.any() and not end.qd.any() and not end.qdd.any()
    np.testing.assert_array_equal(later.q, end.q)
    assert not later.qd.any() and path.duration == DURATION


def test_a_circle_is_a_circle_at_its_period_in_its_direction():
    center, radius, period = (0.5, 0.4), 0.12, 2.5
    for clockwise in (False, True):
        ring = harmonic_circle(
            center, radius, period, clockwise=clockwise, start_angle=0.7, alpha=0.2, duration=DURATION, ramp=RAMP
        )
        x, xd, _ = ring.at(TIMES)
        offset = x[:, :2] - center
        np.testing.assert_allclose(np.hypot(*offset.T), radius, rtol=0, atol=1e-15)
        np.testing.assert_allclose(x[:, 2], 0.2, rtol=0, atol=0)
        turning = offset[:, 0] * xd[:, 1] - offset[:, 1] * xd[:, 0]  # z up: > 0 counter-clockwise
        moving = np.hypot(*xd[:, :2].T) > 1e-9
        assert np.all(np.sign(turning[moving]) == (-1 if clockwise else 1))
        np.testing.assert_allclose(
            ring.at(0.0).q[:2], np.add(center, radius * np.array([math.cos(0.7), math.sin(0.7)]))
        )
        cruise = ring.at(np.array([1.0, 2.0, 3.0])).qd[:, :2]
        np.testing.assert_allclose(np.hypot(*cruise.T), 2 * math.pi * radius / period, rtol=1e-12)


def test_a_figure_eight_is_the_turned_lissajous_curve():
    center, width, height, period, turn, phase = (0.3, 0.5), 0.2, 0.08, 3.0, 0.6, 0.4
    eight = figure_eight(
        center, width, height, period, orientation=turn, start_phase=phase, duration=DURATION, ramp=RAMP
    )
    times = np.linspace(RAMP, DURATION - RAMP, 50)  # the cruise: the angle is known in closed form
    theta = phase + 2 * math.pi * (times - RAMP / 2) / period
    u, v = width * np.sin(theta), height * np.sin(2 * theta)
    expected = np.stack(
        [center[0] + math.cos(turn) * u - math.sin(turn) * v, center[1] + math.sin(turn) * u + math.cos(turn) * v],
        axis=1,
    )
    np.testing.assert_allclose(eight.at(times).q[:, :2], expected, rtol=0, atol=1e-14)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"ramp": 2.5}, r"ramp must be at most half the duration \(2 s\), got 2.5 s"),
        ({"ramp": 0.0}, "ramp must be > 0"),
        ({"duration": -1.0}, "duration must be > 0"),
        ({"center": [0.0, 0.0]}, "needs 3 centres and 3 harmonic lists, got 2 and 3"),
        ({"harmonics": [[[0.1, 1.0]], [], []]}, r"each harmonic of x must be \(amplitude, frequency, phase\)"),
        ({"harmonics": [[[0.1, math.nan, 0.0]], [], []]}, "a harmonic of x must be finite"),
    ],
)
def test_bad_paths_are_refused(kwargs, message):
    arguments = {"center": [0.0, 0.0, 0.0], "harmonics": [[], [], []], "duration": DURATION, "ramp": RAMP, **kwargs}
    center, harmonics = arguments.pop("center"), arguments.pop("harmonics")
    with pytest.raises(ValueError, match=message):
        harmonic_path(center, harmonics, **arguments)
