"""Harmonic paths: a few sines per coordinate, run under a phase that starts and ends at rest.

x_i(t) = c_i + sum_k a_ik sin(w_ik phi(t) + p_ik), where the phase phi(t) (s) advances like the
clock except in a ramp of ``ramp`` s at each end: there its rate follows the quintic smoothstep
s(u) = 10 u^3 - 15 u^4 + 6 u^5 from 0 to 1 (and back), so the reference starts and ends at rest
with zero acceleration and a continuous jerk: an arm placed at rest on its start has no velocity
or acceleration step to follow. Circles and 1:2 figure-eights are harmonic paths too (each is
two or three sines), and so are random smooth curves (a few random harmonics per coordinate).
Every derivative is exact (the chain rule through the phase).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from puma_gym.trajectories.base import TASK, Space, Trajectory
from puma_gym.validation import check_finite, check_positive

Harmonic = tuple[float, float, float]  # amplitude (position unit), angular frequency of the phase (rad/s), phase (rad)


def smooth_phase(t: float, duration: float, ramp: float) -> tuple[float, float, float]:
    """The phase phi(t) (s), its rate (1) and its acceleration (1/s) at 0 <= t <= duration.

    phi' rises from 0 to 1 over [0, ramp] as the quintic smoothstep, is 1 until duration - ramp,
    and falls back to 0 symmetrically; phi(0) = 0 and phi(duration) = duration - ramp.
    """
    if t < ramp:
        return _ramp_up(t / ramp, ramp)
    if t > duration - ramp:
        phi, rate, acceleration = _ramp_up((duration - t) / ramp, ramp)
        return duration - ramp - phi, rate, -acceleration
    return t - 0.5 * ramp, 1.0, 0.0


def _ramp_up(u: float, ramp: float) -> tuple[float, float, float]:
    u2 = u * u
    return (
        ramp * u2 * u2 * (2.5 - u * (3.0 - u)),
        u2 * u * (10.0 - u * (15.0 - 6.0 * u)),
        u2 * (30.0 - u * (60.0 - 30.0 * u)) / ramp,
    )


def smooth_phase_many(t: np.ndarray, duration: float, ramp: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``smooth_phase`` at times 0 <= t <= duration (N,), as three (N,) arrays."""
    start, end = t < ramp, t > duration - ramp
    u = np.where(start, t, np.where(end, duration - t, 0.0)) / ramp
    u2 = u * u
    phi = ramp * u2 * u2 * (2.5 - u * (3.0 - u))
    rate = u2 * u * (10.0 - u * (15.0 - 6.0 * u))
    acceleration = u2 * (30.0 - u * (60.0 - 30.0 * u)) / ramp
    cruise = ~(start | end)
    phi = np.where(end, duration - ramp - phi, np.where(cruise, t - 0.5 * ramp, phi))
    rate = np.where(cruise, 1.0, rate)
    acceleration = np.where(end, -acceleration, np.where(cruise, 0.0, acceleration))
    return phi, rate, acceleration


class HarmonicTrajectory(Trajectory):
    """x_i(t) = center_i + sum_k a_ik sin(w_ik phi(t) + p_ik) under ``smooth_phase``.

    Attributes:
        center: (n,) the offset c of each coordinate, in its position unit.
        harmonics: per coordinate, a tuple of (amplitude, angular frequency rad/s, phase rad).
        ramp: s, the length of the start and end ramps of the phase.
    """

    def __init__(
        self,
        center: Sequence[float],
        harmonics: Sequence[Sequence[Harmonic]],
        duration: float,
        ramp: float,
        space: Space = TASK,
    ) -> None:
        duration = check_positive(duration, "duration")
        ramp = check_positive(ramp, "ramp")
        if 2.0 * ramp > duration:
            raise ValueError(f"ramp must be at most half the duration ({duration / 2:g} s), got {ramp:g} s")
        center = [check_finite(c, "center") for c in center]
        if len(center) != space.dim or len(harmonics) != space.dim:
            raise ValueError(
                f"a {space.name}-space harmonic path needs {space.dim} centres and {space.dim} harmonic lists, "
                f"got {len(center)} and {len(harmonics)}"
            )
        terms = []
        for coordinate, row in zip(space.coordinates, harmonics):
            checked = []
            for term in row:
                if len(term) != 3:
                    raise ValueError(
                        f"each harmonic of {coordinate} must be (amplitude, frequency, phase), got {term!r}"
                    )
                checked.append(tuple(check_finite(v, f"a harmonic of {coordinate}") for v in term))
            terms.append(tuple(checked))
        super().__init__(duration, space)
        self.center = tuple(center)
        self.harmonics = tuple(terms)
        self.ramp = ramp
        # The batched path: every term's a, w, p in one array, coordinate by coordinate.
        flat = [term for row in terms for term in row]
        self._a, self._w, self._p = (np.array([f[k] for f in flat], dtype=np.float64) for k in range(3))
        ends = np.cumsum([len(row) for row in terms]).tolist()
        self._slices = [slice(start, end) for start, end in zip([0, *ends[:-1]], ends)]

    def _evaluate_one(self, t: float) -> tuple[list[float], list[float], list[float]]:
        phi, rate, acceleration = smooth_phase(t, self._duration, self.ramp)
        q, qd, qdd = list(self.center), [], []
        for i, row in enumerate(self.harmonics):
            curvature = slope = 0.0
            for a, w, p in row:
                angle = w * phi + p
                s, c = math.sin(angle), math.cos(angle)
                q[i] += a * s
                slope += a * w * c
                curvature -= a * w * w * s
            qd.append(slope * rate)
            qdd.append(curvature * rate * rate + slope * acceleration)
        return q, qd, qdd

    def _evaluate_many(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        phi, rate, acceleration = smooth_phase_many(t, self._duration, self.ramp)
        angle = phi[:, None] * self._w + self._p  # (N, terms)
        s, c = np.sin(angle), np.cos(angle)
        a, w = self._a, self._w
        position, slope, curvature = s * a, c * (a * w), s * (-(a * w * w))
        q, dq, ddq = (np.empty((len(t), self.dim)) for _ in range(3))
        for i, (center, terms) in enumerate(zip(self.center, self._slices)):
            q[:, i] = center + position[:, terms].sum(axis=1)
            dq[:, i] = slope[:, terms].sum(axis=1)
            ddq[:, i] = curvature[:, terms].sum(axis=1)
        rate = rate[:, None]
        return q, dq * rate, ddq * (rate * rate) + dq * acceleration[:, None]

    def __repr__(self) -> str:
        terms = sum(len(row) for row in self.harmonics)
        return f"HarmonicTrajectory(space={self._space.name}, {terms} harmonics, duration={self._duration:.6g} s)"


def harmonic_path(
    center: Sequence[float],
    harmonics: Sequence[Sequence[Harmonic]],
    *,
    duration: float,
    ramp: float,
    space: Space = TASK,
) -> HarmonicTrajectory:
    """The harmonic path with these terms (see ``HarmonicTrajectory``), e.g. a random smooth curve."""
    return HarmonicTrajectory(center, harmonics, duration, ramp, space)


def harmonic_circle(
    center: tuple[float, float],
    radius: float,
    period: float,
    *,
    clockwise: bool = False,
    start_angle: float = 0.0,
    alpha: float = 0.0,
    duration: float,
    ramp: float,
) -> HarmonicTrajectory:
    """A circle in the x-z plane, one lap per ``period`` s at cruise, starting at ``start_angle`` (rad
    about the centre, 0 = right of it), counter-clockwise with z up unless ``clockwise``; hand angle
    ``alpha`` held. x = cx + r cos(theta), z = cz + r sin(theta), theta = start_angle +- 2 pi phi / period."""
    radius, period = check_positive(radius, "radius"), check_positive(period, "period")
    w = (-1.0 if clockwise else 1.0) * 2.0 * math.pi / period
    harmonics = (((radius, w, start_angle + 0.5 * math.pi),), ((radius, w, start_angle),), ())
    return HarmonicTrajectory((center[0], center[1], alpha), harmonics, duration, ramp, TASK)


def figure_eight(
    center: tuple[float, float],
    width: float,
    height: float,
    period: float,
    *,
    orientation: float = 0.0,
    start_phase: float = 0.0,
    alpha: float = 0.0,
    duration: float,
    ramp: float,
) -> HarmonicTrajectory:
    """A 1:2 Lissajous figure-eight in the x-z plane: in its own axes u = width sin(theta),
    v = height sin(2 theta), theta = start_phase + 2 pi phi / period (one figure per ``period`` s),
    turned by ``orientation`` rad (counter-clockwise, z up) about ``center``; hand angle ``alpha`` held.
    ``width`` and ``height`` are half-extents (m)."""
    width, height = check_positive(width, "width"), check_positive(height, "height")
    period = check_positive(period, "period")
    w = 2.0 * math.pi / period
    c, s = math.cos(orientation), math.sin(orientation)
    # x = c u - s v, z = s u + c v; a negative coefficient is a sine half a turn on.
    u, v = (w, start_phase), (2.0 * w, 2.0 * start_phase)
    harmonics = (
        ((c * width, *u), (-s * height, *v)),
        ((s * width, *u), (c * height, *v)),
        (),
    )
    return HarmonicTrajectory((center[0], center[1], alpha), harmonics, duration, ramp, TASK)
