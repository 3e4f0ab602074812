"""Polynomial references: cubic segments, via-point splines, limit-driven durations, parabolic blends.

Course report part B (and the time law of part C3), without the report's mistakes (errata items 1, 3,
4 and 9): the via-point heuristic divides each slope by its own segment's duration, a zero-length
move yields a trajectory that simply holds, and the blend's deceleration mirrors its acceleration.
"""

from __future__ import annotations

import math
from bisect import bisect_right

import numpy as np

from puma_gym.trajectories.base import PATH, Space, Trajectory, space_for
from puma_gym.validation import check_finite, check_positive, check_rows, check_vector


class PiecewisePolynomial(Trajectory):
    """Polynomial segments in local time: on [knots[s], knots[s+1]] the position is
    ``sum_k coefficients[s, k] * (t - knots[s]) ** k``.

    Attributes:
        knots: (S + 1,) segment boundaries, s; knots[0] = 0.
        coefficients: (S, degree + 1, n) coefficients a0, a1, ... of each segment (the course's
            Table 2 is ``coefficients[0]`` (a) and ``coefficients[1]`` (b) of the via spline).
    """

    def __init__(self, knots: np.ndarray, coefficients: np.ndarray, space: Space) -> None:
        knots = np.array(knots, dtype=np.float64)
        coefficients = np.array(coefficients, dtype=np.float64)
        if knots.ndim != 1 or knots.size < 2 or knots[0] != 0.0:
            raise ValueError(f"knots must be a 1-D array starting at 0 with at least 2 entries, got {knots}")
        if coefficients.ndim != 3 or coefficients.shape[0] != knots.size - 1 or coefficients.shape[2] != space.dim:
            raise ValueError(
                f"coefficients must have shape (segments={knots.size - 1}, degree + 1, {space.dim}), "
                f"got {coefficients.shape}"
            )
        is_hold = knots.size == 2 and knots[1] == 0.0
        if not is_hold and not np.all(np.diff(knots) > 0.0):
            raise ValueError(f"knots must be strictly increasing, got {knots}")
        if not np.all(np.isfinite(coefficients)):
            raise ValueError("coefficients must be finite")
        super().__init__(knots[-1], space)
        self._knots = knots
        self._coefficients = coefficients
        degree = coefficients.shape[1] - 1
        self._derivative = coefficients[:, 1:, :] * np.arange(1, degree + 1)[None, :, None]
        self._second = self._derivative[:, 1:, :] * np.arange(1, degree)[None, :, None]
        # Python lists for the one-time fast path (indexing lists beats indexing small arrays);
        # up to cubic, padded to four coefficients so one unrolled Horner step serves them all.
        self._knot_list = knots.tolist()
        padded = np.zeros((coefficients.shape[0], max(4, degree + 1), coefficients.shape[2]))
        padded[:, : degree + 1] = coefficients
        self._lists = [c.T.tolist() for c in padded]  # [segment][coordinate][power]
        self._is_cubic = padded.shape[1] == 4

    @property
    def knots(self) -> np.ndarray:
        return self._knots.copy()

    @property
    def coefficients(self) -> np.ndarray:
        return self._coefficients.copy()

    @property
    def degree(self) -> int:
        return self._coefficients.shape[1] - 1

    def _segment(self, t: float) -> int:
        return min(max(bisect_right(self._knot_list, t) - 1, 0), len(self._lists) - 1)

    def _evaluate_one(self, t: float) -> tuple[list[float], list[float], list[float]]:
        s = self._segment(t)
        tau = t - self._knot_list[s]
        if self._is_cubic:
            q, qd, qdd = [], [], []
            for c0, c1, c2, c3 in self._lists[s]:
                q.append(c0 + tau * (c1 + tau * (c2 + tau * c3)))
                qd.append(c1 + tau * (2.0 * c2 + 3.0 * tau * c3))
                qdd.append(2.0 * c2 + 6.0 * tau * c3)
            return q, qd, qdd
        q, qd, qdd = [], [], []
        for c in self._lists[s]:
            value, rate, curvature = 0.0, 0.0, 0.0
            for k in range(len(c) - 1, -1, -1):  # Horner on the value and its two derivatives
                curvature = curvature * tau + 2.0 * rate
                rate = rate * tau + value
                value = value * tau + c[k]
            q.append(value)
            qd.append(rate)
            qdd.append(curvature)
        return q, qd, qdd

    def _evaluate_many(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        index = np.clip(np.searchsorted(self._knots, t, side="right") - 1, 0, len(self._lists) - 1)
        tau = (t - self._knots[index])[:, None]
        return (
            horner(self._coefficients[index], tau),
            horner(self._derivative[index], tau),
            horner(self._second[index], tau),
        )


def horner(coefficients: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """sum_k coefficients[:, k, :] tau^k by Horner's rule: N polynomials at once.

    Args:
        coefficients: (N, K, n) coefficients a0 ... a(K-1) of N polynomials with n coordinates.
        tau: (N, 1) local time of each (one per polynomial, shared by its coordinates).

    Returns:
        (N, n) values; row i is polynomial i at tau[i].
    """
    result = np.zeros((coefficients.shape[0], coefficients.shape[2]))
    for k in range(coefficients.shape[1] - 1, -1, -1):
        result = result * tau + coefficients[:, k, :]
    return result


def _hermite_cubic(p0: np.ndarray, p1: np.ndarray, v0: np.ndarray, v1: np.ndarray, h: float) -> np.ndarray:
    """(4, n) coefficients of the cubic from (p0, v0) to (p1, v1) over duration h (Craig eq. 7.11)."""
    step = p1 - p0
    return np.stack([p0, v0, 3.0 * step / h**2 - (2.0 * v0 + v1) / h, -2.0 * step / h**3 + (v0 + v1) / h**2])


def cubic(
    q0: np.ndarray,
    qf: np.ndarray,
    duration: float,
    qd0: np.ndarray | float = 0.0,
    qdf: np.ndarray | float = 0.0,
    *,
    space: Space | None = None,
) -> PiecewisePolynomial:
    """One cubic per coordinate from (q0, qd0) at t = 0 to (qf, qdf) at t = duration.

    Args:
        q0, qf: start and goal positions, (n,).
        duration: s; 0 is accepted only for a zero-length move at rest, which just holds q0.
        qd0, qdf: start and end velocities, (n,) or 0 (default: rest to rest).
        space: the coordinates' names and units (default: joint space for n = 3).
    """
    start = check_vector(q0, "q0")
    goal = check_vector(qf, "qf", start.size)
    v0 = np.zeros(start.size) if np.isscalar(qd0) and qd0 == 0.0 else check_vector(qd0, "qd0", start.size)
    v1 = np.zeros(start.size) if np.isscalar(qdf) and qdf == 0.0 else check_vector(qdf, "qdf", start.size)
    space = space_for(start.size, space, "q0")
    duration = check_finite(duration, "duration")
    if duration == 0.0 and np.array_equal(start, goal) and not v0.any() and not v1.any():
        return hold(start, space=space)
    if duration <= 0.0:
        raise ValueError(f"duration must be > 0 s for a move, got {duration}")
    return PiecewisePolynomial([0.0, duration], _hermite_cubic(start, goal, v0, v1, duration)[None], space)


def hold(q: np.ndarray, *, space: Space | None = None) -> PiecewisePolynomial:
    """A zero-duration trajectory that rests at ``q`` (n,) forever."""
    position = check_vector(q, "q")
    coefficients = np.zeros((1, 4, position.size))
    coefficients[0, 0] = position
    return PiecewisePolynomial([0.0, 0.0], coefficients, space_for(position.size, space, "q"))


def heuristic_via_velocities(points: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Craig's via-point velocities for interior points, (K - 2, n).

    Zero where a coordinate reverses or rests on either side of the via point; otherwise the mean
    of the two adjacent segment slopes, each divided by ITS OWN duration (errata item 1).
    """
    slopes = np.diff(points, axis=0) / np.diff(times)[:, None]
    before, after = slopes[:-1], slopes[1:]
    mean = 0.5 * (before + after)
    return np.where(np.sign(before) * np.sign(after) > 0.0, mean, 0.0)


def cubic_via(
    points: np.ndarray,
    times: np.ndarray,
    via_velocity: str | np.ndarray = "heuristic",
    *,
    space: Space | None = None,
) -> PiecewisePolynomial:
    """Piecewise cubic through via points, at rest at the first and last, C1 at the via points.

    Args:
        points: (K, n) positions, K >= 2.
        times: (K,) strictly increasing times in s, starting at 0.
        via_velocity: "heuristic" (``heuristic_via_velocities``) or a (K - 2, n) array of the
            velocities at the interior points.
        space: the coordinates' names and units (default: joint space for n = 3).
    """
    points = np.asarray(points)
    if points.ndim != 2 or points.shape[0] < 2:
        raise ValueError(f"points must have shape (K >= 2, n), got {points.shape}")
    points = np.stack([check_vector(p, f"points[{k}]", points.shape[1]) for k, p in enumerate(points)])
    times = check_vector(times, "times", points.shape[0])
    if times[0] != 0.0:
        raise ValueError(f"times must start at 0 s, got {times[0]}")
    if not np.all(np.diff(times) > 0.0):
        raise ValueError(f"times must be strictly increasing, got {times}")
    if isinstance(via_velocity, str):
        if via_velocity != "heuristic":
            raise ValueError(f"via_velocity must be 'heuristic' or an array, got {via_velocity!r}")
        interior = heuristic_via_velocities(points, times)
    else:
        expected = (points.shape[0] - 2, points.shape[1])
        if np.shape(via_velocity) != expected:
            raise ValueError(f"via_velocity must be a finite array of shape {expected}, got {np.shape(via_velocity)}")
        interior = check_rows(via_velocity, "via_velocity", points.shape[1])[0]
    rest = np.zeros((1, points.shape[1]))
    velocities = np.concatenate([rest, interior, rest])
    coefficients = [
        _hermite_cubic(points[k], points[k + 1], velocities[k], velocities[k + 1], times[k + 1] - times[k])
        for k in range(points.shape[0] - 1)
    ]
    return PiecewisePolynomial(times, np.stack(coefficients), space_for(points.shape[1], space, "points"))


def min_duration(q0: np.ndarray, qf: np.ndarray, velocity_limits: np.ndarray, acceleration_limits: np.ndarray) -> float:
    """Shortest duration (s) of a rest-to-rest cubic from q0 to qf within the limits (the course's computeTf).

    A rest-to-rest cubic over D = qf - q0 peaks at |qd| = 1.5 |D| / tf (at tf / 2) and
    |qdd| = 6 |D| / tf^2 (at both ends), so tf = max_i max(1.5 |D_i| / qd_max_i,
    sqrt(6 |D_i| / qdd_max_i)); all coordinates then arrive together. A zero-length move gives 0.
    """
    start = check_vector(q0, "q0")
    distance = np.abs(check_vector(qf, "qf", start.size) - start)
    speed = check_vector(velocity_limits, "velocity_limits", start.size)
    acceleration = check_vector(acceleration_limits, "acceleration_limits", start.size)
    for name, limit in (("velocity_limits", speed), ("acceleration_limits", acceleration)):
        if np.any(limit <= 0.0):
            raise ValueError(f"{name} must be > 0, got {limit}")
    return float(np.max(np.maximum(1.5 * distance / speed, np.sqrt(6.0 * distance / acceleration))))


def min_duration_cubic(
    q0: np.ndarray,
    qf: np.ndarray,
    velocity_limits: np.ndarray,
    acceleration_limits: np.ndarray,
    *,
    space: Space | None = None,
) -> PiecewisePolynomial:
    """The rest-to-rest cubic from q0 to qf of duration ``min_duration`` (a hold if q0 == qf)."""
    duration = min_duration(q0, qf, velocity_limits, acceleration_limits)
    return cubic(q0, qf, duration, space=space)


def parabolic_blend(distance: float, speed: float, acceleration: float) -> PiecewisePolynomial:
    """Trapezoidal-speed time law of a scalar path parameter beta from 0 to ``distance``.

    Accelerates at ``acceleration`` (rad/s^2) to the cruise ``speed`` (rad/s), cruises, decelerates
    at the same rate to rest at ``distance`` (rad), then holds. When the distance is too short to
    reach the cruise speed the profile is triangular (peak speed sqrt(acceleration * distance)),
    so it never overshoots. The deceleration is beta = distance - a (T - t)^2 / 2 (errata item 3).
    """
    distance = check_finite(distance, "distance")
    if distance < 0.0:
        raise ValueError(f"distance must be >= 0 rad, got {distance}")
    speed = check_positive(speed, "speed")
    acceleration = check_positive(acceleration, "acceleration")
    if distance == 0.0:
        return hold([0.0], space=PATH)
    half_a = 0.5 * acceleration
    if distance > speed * speed / acceleration:
        blend = speed / acceleration
        cruise_end = distance / speed  # = blend + cruise time
        knots = [0.0, blend, cruise_end, cruise_end + blend]
        coefficients = [
            [0.0, 0.0, half_a],
            [half_a * blend**2, speed, 0.0],
            [distance - half_a * blend**2, speed, -half_a],
        ]
    else:
        blend = math.sqrt(distance / acceleration)
        knots = [0.0, blend, 2.0 * blend]
        coefficients = [[0.0, 0.0, half_a], [0.5 * distance, acceleration * blend, -half_a]]
    return PiecewisePolynomial(knots, np.array(coefficients)[:, :, None], PATH)
