"""The task-space circle of course report part C, run by any time law of its path angle.

With z up and x to the right (the view of the scene's ``side`` camera), counter-clockwise is
x_d = c + r (cos phi, sin phi), phi = start_angle + beta(t), so at beta = pi/2 from a start at
angle 0 the target is at the top (the course report drew it the other way: errata item 2). The hand angle
alpha is held constant.
"""

from __future__ import annotations

import math

import numpy as np

from puma_gym.robot import Puma
from puma_gym.trajectories.base import PATH, TASK, Trajectory
from puma_gym.trajectories.joint_space import check_reachable
from puma_gym.trajectories.polynomial import PiecewisePolynomial, parabolic_blend
from puma_gym.validation import check_finite, check_positive, check_vector

DIRECTIONS = ("counterclockwise", "clockwise")
# Points per lap at which `circle(robot=...)` checks that the circle stays reachable.
_REACH_CHECK_POINTS_PER_LAP = 360


class CircleTrajectory(Trajectory):
    """Tool pose (x, z, alpha) on a circle, as a function of time through a path law beta(t).

    Attributes:
        center: (x, z) of the centre, m.
        radius: m.
        start_angle: polar angle of the start point about the centre, rad (0 = right of centre).
        direction: +1 counter-clockwise, -1 clockwise.
        alpha: the constant hand angle, rad.
        path: the time law beta(t) (rad, a ``PATH`` trajectory), 0 at t = 0.
    """

    def __init__(
        self,
        center: tuple[float, float],
        radius: float,
        path: Trajectory,
        *,
        start_angle: float = 0.0,
        direction: int = 1,
        alpha: float = 0.0,
    ) -> None:
        if path.space is not PATH:
            raise ValueError(f"path must be a path-parameter trajectory (space 'path'), got {path.space.name!r}")
        super().__init__(path.duration, TASK)
        self.center = (float(center[0]), float(center[1]))
        self.radius = float(radius)
        self.path = path
        self.start_angle = float(start_angle)
        self.direction = int(direction)
        self.alpha = float(alpha)

    @property
    def sweep(self) -> float:
        """Total path angle travelled, rad (2 pi per lap)."""
        return float(self.path.end[0])

    def _evaluate_one(self, t: float) -> tuple[list[float], list[float], list[float]]:
        (beta,), (rate,), (acceleration,) = self.path._evaluate_one(t)
        phi = self.start_angle + self.direction * beta
        c, s = math.cos(phi), math.sin(phi)
        r, d = self.radius, self.direction
        return (
            [self.center[0] + r * c, self.center[1] + r * s, self.alpha],
            [-r * d * rate * s, r * d * rate * c, 0.0],
            [-r * (d * acceleration * s + rate * rate * c), r * (d * acceleration * c - rate * rate * s), 0.0],
        )

    def _evaluate_many(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        beta, rate, acceleration = (value[:, 0] for value in self.path._evaluate_many(t))
        phi = self.start_angle + self.direction * beta
        c, s = np.cos(phi), np.sin(phi)
        r, d = self.radius, self.direction
        zeros, alpha = np.zeros_like(phi), np.full_like(phi, self.alpha)
        return (
            np.stack([self.center[0] + r * c, self.center[1] + r * s, alpha], axis=1),
            np.stack([-r * d * rate * s, r * d * rate * c, zeros], axis=1),
            np.stack(
                [-r * (d * acceleration * s + rate**2 * c), r * (d * acceleration * c - rate**2 * s), zeros], axis=1
            ),
        )

    def points(self, count: int) -> np.ndarray:
        """``count`` poses (count, 3) evenly spread over the swept arc, start and end included."""
        return self._poses(np.linspace(0.0, self.sweep, count))

    def outline(self, count: int = 121) -> np.ndarray:
        """``count`` poses (count, 3) over the first lap (or the whole arc if shorter): what to draw."""
        return self._poses(np.linspace(0.0, min(self.sweep, 2.0 * math.pi), count))

    def _poses(self, swept: np.ndarray) -> np.ndarray:
        phi = self.start_angle + self.direction * swept
        x, z = self.center[0] + self.radius * np.cos(phi), self.center[1] + self.radius * np.sin(phi)
        return np.stack([x, z, np.full_like(phi, self.alpha)], axis=1)


def circle(
    center: tuple[float, float],
    radius: float,
    *,
    period: float | None = None,
    angular_speed: float | None = None,
    laps: float = 1.0,
    start_angle: float = 0.0,
    direction: str = "counterclockwise",
    alpha: float = 0.0,
    acceleration: float | None = None,
    path: Trajectory | None = None,
    robot: Puma | None = None,
    elbow: str = "down",
) -> CircleTrajectory:
    """A circle in the x-z plane traversed ``laps`` times, with the hand angle held at ``alpha``.

    The time law is, in order of precedence:
    - ``path``: any path-parameter trajectory beta(t) (rad) starting at 0, e.g. a minimum-time one;
    - ``acceleration`` (rad/s^2): a parabolic blend that accelerates to the cruise speed, cruises and
      decelerates to rest at the end (course part C3);
    - otherwise constant speed from t = 0 (course part C1: the speed steps from 0 at the start).
    The cruise speed is ``angular_speed`` (rad/s) or 2 pi / ``period`` (s); give exactly one unless
    ``path`` sets the time law.

    Args:
        center: (x, z) in m.
        radius: m, > 0.
        laps: number of laps (> 0; fractions give an arc).
        start_angle: polar angle of the first point about the centre, rad (0 = right of centre).
        direction: "counterclockwise" (default, with z up) or "clockwise".
        alpha: hand angle, rad.
        robot: a ``Puma``; if given, every point of the circle must be reachable on the ``elbow``
            branch within the joint limits, else ValueError naming the first point out of reach.
    """
    center = tuple(check_vector(center, "center", 2))
    radius = check_positive(radius, "radius")
    laps = check_positive(laps, "laps")
    start_angle = check_finite(start_angle, "start_angle")
    alpha = check_finite(alpha, "alpha")
    if direction not in DIRECTIONS:
        raise ValueError(f"direction must be one of {DIRECTIONS}, got {direction!r}")
    sweep = 2.0 * math.pi * laps
    if path is None:
        speed = _cruise_speed(period, angular_speed)
        if acceleration is None:
            path = PiecewisePolynomial([0.0, sweep / speed], [[[0.0], [speed]]], PATH)
        else:
            path = parabolic_blend(sweep, speed, check_positive(acceleration, "acceleration"))
    elif not isinstance(path, Trajectory) or path.space is not PATH:
        raise ValueError("path must be a path-parameter Trajectory (e.g. from parabolic_blend)")
    elif period is not None or angular_speed is not None or acceleration is not None:
        raise ValueError("give either path or period/angular_speed/acceleration, not both")
    elif path.start[0] != 0.0 or not math.isclose(path.end[0], sweep, rel_tol=1e-9, abs_tol=1e-12):
        raise ValueError(f"path must run from 0 to 2 pi laps = {sweep} rad, runs {path.start[0]} to {path.end[0]}")
    trajectory = CircleTrajectory(
        center, radius, path, start_angle=start_angle, direction=1 if direction == DIRECTIONS[0] else -1, alpha=alpha
    )
    if robot is not None:
        count = max(2, math.ceil(laps * _REACH_CHECK_POINTS_PER_LAP) + 1)
        check_reachable(robot, trajectory.points(count), elbow, what="the circle")
    return trajectory


def _cruise_speed(period: float | None, angular_speed: float | None) -> float:
    if (period is None) == (angular_speed is None):
        raise ValueError("give exactly one of period (s per lap) and angular_speed (rad/s)")
    if period is not None:
        return 2.0 * math.pi / check_positive(period, "period")
    return check_positive(angular_speed, "angular_speed")
