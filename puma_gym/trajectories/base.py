"""The ``Trajectory`` container shared by every reference: joint space, task space, path parameter."""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

import numpy as np

from puma_gym.models import JOINT_NAMES
from puma_gym.validation import check_positive, is_real

# Default spacing of a trajectory's samples (its t, q, qd, qdd arrays): the envs' control period.
SAMPLE_PERIOD = 0.002  # s


@dataclass(frozen=True)
class Space:
    """What a trajectory's coordinates are: their names and position units."""

    name: str
    coordinates: tuple[str, ...]
    units: tuple[str, ...]

    @property
    def dim(self) -> int:
        return len(self.coordinates)


JOINT = Space("joint", JOINT_NAMES, ("rad", "rad", "rad"))
TASK = Space("task", ("x", "z", "alpha"), ("m", "m", "rad"))
PATH = Space("path", ("beta",), ("rad",))


class TrajectoryPoint(NamedTuple):
    """Position, velocity and acceleration at one time (each (n,)) or at N times (each (N, n))."""

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray


class Trajectory(ABC):
    """A reference q(t), qd(t), qdd(t) on [0, duration] that rests at its end afterwards.

    ``traj.at(t)`` (or ``traj(t)``) evaluates it exactly at any time t >= 0: a float gives
    ``TrajectoryPoint`` arrays of shape (n,), an array of N times gives (N, n) arrays. For
    t > duration it holds the final position with zero velocity and acceleration, so a controller
    can keep tracking the goal (errata item 9). ``t``, ``q``, ``qd``, ``qdd`` are samples every
    ``SAMPLE_PERIOD`` (end included), rows = time; ``sample(period)`` samples at another spacing.

    Units: positions in ``space.units`` (rad or m), velocities per s, accelerations per s^2.
    """

    def __init__(self, duration: float, space: Space) -> None:
        self._duration = float(duration)
        self._space = space

    # ------------------------------------------------------------ what subclasses provide
    @abstractmethod
    def _evaluate_one(self, t: float) -> tuple[list[float], list[float], list[float]]:
        """Exact values at 0 <= t <= duration, as lists of n floats (the fast path)."""

    @abstractmethod
    def _evaluate_many(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Exact values at times 0 <= t <= duration (N,), as (N, n) arrays."""

    # ------------------------------------------------------------ the public container
    @property
    def duration(self) -> float:
        """Time at which the trajectory reaches its end, s."""
        return self._duration

    @property
    def space(self) -> Space:
        return self._space

    @property
    def dim(self) -> int:
        return self._space.dim

    def at(self, t: float | np.ndarray) -> TrajectoryPoint:
        """Exact position, velocity and acceleration at time(s) ``t`` >= 0 (s)."""
        if type(t) is not float:  # the envs pass floats: keep their path short
            if not is_real(t):
                return self._at_many(t)
            t = float(t)
        q, qd, qdd = self.values_at(t)
        return TrajectoryPoint(np.array(q), np.array(qd), np.array(qdd))

    def values_at(self, t: float) -> tuple[list[float], list[float], list[float]]:
        """``at`` for one time as lists of floats: the allocation-free path the envs use every step."""
        if t > self._duration:
            if t == math.inf:
                raise ValueError(f"t must be a finite time >= 0 s, got {t}")
            q = self._evaluate_one(self._duration)[0]
            return q, [0.0] * len(q), [0.0] * len(q)
        if not t >= 0.0:  # also refuses NaN
            raise ValueError(f"t must be a finite time >= 0 s, got {t}")
        return self._evaluate_one(t)

    def _at_many(self, t: object) -> TrajectoryPoint:
        times = np.asarray(t)
        if times.dtype.kind not in "iuf" or times.ndim != 1:
            raise ValueError(f"t must be a time or a 1-D array of times in s, got shape {times.shape} {times.dtype}")
        times = times.astype(np.float64)
        if not np.all(np.isfinite(times)) or np.any(times < 0.0):
            raise ValueError("t must hold finite times >= 0 s")
        q, qd, qdd = self._evaluate_many(np.minimum(times, self._duration))
        after = times > self._duration
        qd[after] = 0.0
        qdd[after] = 0.0
        return TrajectoryPoint(q, qd, qdd)

    __call__ = at

    def sample(self, period: float = SAMPLE_PERIOD) -> tuple[np.ndarray, TrajectoryPoint]:
        """Times every ``period`` s from 0 to the end (end included) and the values there."""
        period = check_positive(period, "period")
        count = math.floor(self._duration / period + 1e-9)
        times = np.arange(count + 1) * period
        if times[-1] < self._duration - 1e-12:
            times = np.append(times, self._duration)
        return times, self.at(times)

    @cached_property
    def _samples(self) -> tuple[np.ndarray, TrajectoryPoint]:
        return self.sample()

    @property
    def t(self) -> np.ndarray:
        """Sample times (N,), s."""
        return self._samples[0].copy()

    @property
    def q(self) -> np.ndarray:
        """Positions at ``t``, (N, n)."""
        return self._samples[1].q.copy()

    @property
    def qd(self) -> np.ndarray:
        """Velocities at ``t``, (N, n)."""
        return self._samples[1].qd.copy()

    @property
    def qdd(self) -> np.ndarray:
        """Accelerations at ``t``, (N, n)."""
        return self._samples[1].qdd.copy()

    @property
    def start(self) -> np.ndarray:
        """Position at t = 0, (n,)."""
        return self.at(0.0).q

    @property
    def end(self) -> np.ndarray:
        """Position held after the end, (n,)."""
        return self.at(self._duration).q

    def __repr__(self) -> str:
        return f"{type(self).__name__}(space={self._space.name}, duration={self._duration:.6g} s)"


def space_for(dim: int, space: Space | None, name: str) -> Space:
    """The ``Space`` of a ``dim``-dimensional trajectory: the given one, or joint space for 3."""
    if space is None:
        if dim == JOINT.dim:
            return JOINT
        return Space("generic", tuple(f"coordinate {i}" for i in range(dim)), ("",) * dim)
    if space.dim != dim:
        raise ValueError(f"{name} has {dim} coordinates but space {space.name!r} has {space.dim}")
    return space
