"""The course report's references: the one place their numbers live.

The tasks, the reports and the benchmarks read them from here; the tests write the course's
numbers out themselves, so that a wrong value here fails them. ``course_circle``,
``course_blend_circle`` and ``course_blend_law`` build the course's circle references from these numbers.
"""

from __future__ import annotations

import math

from puma_gym.robot import Puma
from puma_gym.trajectories.circle import CircleTrajectory, circle
from puma_gym.trajectories.polynomial import PiecewisePolynomial, parabolic_blend

# Part B: the via-point spline of Table 2 (rad, s).
VIA_POINTS = ((0.0, 0.0, 0.0), (-math.pi / 4, math.pi / 2, 0.0), (-math.pi / 2, math.pi / 4, 0.0))
VIA_TIMES = (0.0, 2.5, 5.0)

# Part C: the circle of Table 3 (m, s) and its parabolic-blend variant (proj3).
CIRCLE_CENTER = (0.6, 0.35)
CIRCLE_RADIUS = 0.2
CIRCLE_PERIOD = 5.0  # s per lap, i.e. a cruise speed of 2 pi / 5 rad/s
BLEND_LAPS = 3
BLEND_ACCELERATION = 2 * math.pi / 25  # rad/s^2, the bound on the path angle's acceleration


def course_blend_law() -> PiecewisePolynomial:
    """The path angle beta(t) of part C3 (rad): ``BLEND_LAPS`` laps, cruise 2 pi / ``CIRCLE_PERIOD``."""
    return parabolic_blend(2 * math.pi * BLEND_LAPS, 2 * math.pi / CIRCLE_PERIOD, BLEND_ACCELERATION)


def course_circle(robot: Puma | None = None) -> CircleTrajectory:
    """The circle of part C1: one lap in ``CIRCLE_PERIOD`` s at constant speed (task space, m, rad).

    Args:
        robot: if given, every point is checked to be reachable within its joint limits.
    """
    return circle(CIRCLE_CENTER, CIRCLE_RADIUS, period=CIRCLE_PERIOD, robot=robot)


def course_blend_circle(robot: Puma | None = None) -> CircleTrajectory:
    """The circle of part C3: ``BLEND_LAPS`` laps under the parabolic blend, from rest to rest.

    Args:
        robot: if given, every point is checked to be reachable within its joint limits.
    """
    return circle(
        CIRCLE_CENTER,
        CIRCLE_RADIUS,
        period=CIRCLE_PERIOD,
        laps=BLEND_LAPS,
        acceleration=BLEND_ACCELERATION,
        robot=robot,
    )
