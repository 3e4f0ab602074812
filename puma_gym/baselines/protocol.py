"""What a policy is here: stable-baselines3's ``predict``, on one observation or a batch.

``action, state = policy.predict(observation, state=None, episode_start=None, deterministic=True)``
serves analytic and learned policies alike: an SB3 model is a ``Policy`` as it is. A
``TorquePolicy`` also returns, from ``predict_torque``, the joint torques it asked for before the
motors clipped them, which the comparison's saturation figures need.

A policy's memory has one convention. A policy that holds something between control steps (an
online estimate, a held residual, a disturbance observer's sums, a plan) keeps it inside the
object, one memory per row of the batch it is called on (one observation is a batch of one), and
starts a row afresh when that row begins an episode: where ``episode_start`` marks it, and where
the row's clock says so (the objective's ``puma_gym.tasks.objectives.Clock``: the minimum-time
task's time elapsed reads 0, the tracking tasks' time left jumps up; ``episode_starts``). A call
on a batch of another size starts every row afresh. So the plain loop that drops ``state``
(the README's), SB3's ``evaluate_policy`` (which passes ``state`` and ``episode_start`` back) and
``puma_gym.rollout`` give the same actions. A policy whose memory is arrays (``osc_adaptive``,
the residuals) also returns it as ``state``, SB3's recurrent way: given back, it is the memory
the call continues from, so one object can serve several streams of observations in turn; None
continues the object's own. A planning policy (``goal_policies.GoalPolicy``) keeps its plans in
the object and returns the ``state`` it was given.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np

from puma_gym.tasks.objectives import OBJECTIVES, Clock


@runtime_checkable
class Policy(Protocol):
    """SB3's calling convention.

    ``observation`` is one observation (37,) or a batch (n, 37); the action has the matching
    shape, (3,) or (n, 3), float32 in [-1, 1] (torque over its limit). A policy with memory keeps
    it per row and starts the rows marked in ``episode_start`` (n,) bools, or whose clock says an
    episode began, afresh (the module's convention); ``state`` is what it returned, or None.
    """

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]: ...


@runtime_checkable
class TorquePolicy(Policy, Protocol):
    """A ``Policy`` that knows its demand: ``predict_torque`` is ``predict`` that also returns the
    joint torques it asked for before the motors clip them, (3,) or (n, 3) N m, as the action is
    one observation's or a batch's. ``predict`` is ``predict_torque`` without the torque."""

    def predict_torque(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any, np.ndarray]: ...


@runtime_checkable
class ReportsFallbacks(Protocol):
    """A policy that solves a problem at each control step and can fail to (the MPC's QP): per row of
    its last batch, the control steps since the row's episode began at which it fell back on its
    fallback law instead of the solver's answer, (n,) ints. The rollout puts it in the episode's
    record as ``fallbacks``."""

    def fallback_counts(self) -> np.ndarray: ...


class PredictsTorque:
    """What a ``TorquePolicy`` class inherits: ``predict`` is its ``predict_torque`` with the torque
    dropped, SB3's signature and calling convention (one observation or a batch)."""

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """The action, float32 in [-1, 1] (torque over its limit), and the policy's state."""
        action, state, _ = self.predict_torque(observation, state, episode_start, deterministic)
        return action, state


def observation_clock(size: int) -> Clock | None:
    """The clock of the built-in objective whose observations have ``size`` entries (None if none has)."""
    return next((o.clock for o in OBJECTIVES.values() if o.observation_size == size), None)


def clock_readings(clock: Clock | None, batch: np.ndarray) -> np.ndarray:
    """(n,) each row's time as ``clock`` reads it in ``batch`` (n, size), s; NaN without a clock."""
    if clock is None:
        return np.full(len(batch), np.nan)
    return np.asarray(batch, dtype=np.float64)[:, clock.entry].copy()


def episode_starts(
    clock: Clock | None, batch: np.ndarray, last: np.ndarray, episode_start: np.ndarray | None = None
) -> np.ndarray:
    """(n,) bools: the rows of ``batch`` (n, size) that begin an episode at this call, those that
    ``episode_start`` ((n,) bools or one bool; None: not given) marks and those whose ``clock`` says
    so against ``last`` (n,), each row's reading at its previous call (``clock_readings``; NaN: none)."""
    count = len(batch)
    starting = np.zeros(count, dtype=bool) if clock is None else clock.starts(last, batch)
    if episode_start is not None:
        marked = np.asarray(episode_start, dtype=bool).reshape(-1)
        if marked.size not in (1, count):
            raise ValueError(f"episode_start must hold one bool or {count} (one per observation), got {marked.size}")
        starting |= np.broadcast_to(marked, (count,))
    return starting


class RowMemory:
    """What a policy whose memory is arrays inherits: that memory kept in the object, one row per
    observation of a batch, restarted by the module's convention.

    The memory is a ``memory_type``, a NamedTuple of (n, ...) arrays (or nested NamedTuples of
    them, or None) with a ``clock`` field, each row's clock reading at its last call. A class sets
    ``memory_type`` and ``clock`` (a ``Clock`` or None) and defines ``initial_state(count)``; its
    ``predict`` calls ``_recall`` first and ``_remember`` with the new memory last.
    """

    memory_type: type = tuple
    clock: Clock | None = None
    _memory: Any = None

    def initial_state(self, count: int) -> Any:
        """The memory of ``count`` rows at the start of their episodes."""
        raise NotImplementedError

    def _rows(self, memory: Any) -> int:
        return len(memory.clock)

    def _recall(self, batch: np.ndarray, state: Any, episode_start: np.ndarray | None) -> Any:
        """The memory of ``batch``'s rows to continue from: ``state`` if given (it must be this
        policy's, for as many rows), else the object's own (afresh for a batch of another size);
        with the rows that begin an episode (``episode_starts``) afresh."""
        count, kind = len(batch), self.memory_type
        if state is not None:
            if not isinstance(state, kind) or self._rows(state) != count:
                raise ValueError(
                    f"state must be the {kind.__name__} that predict returned for these {count} observations"
                )
            memory = state
        elif isinstance(self._memory, kind) and self._rows(self._memory) == count:
            memory = self._memory
        else:
            memory = self.initial_state(count)
        starting = episode_starts(self.clock, batch, memory.clock, episode_start)
        if starting.any():
            memory = _restarted(memory, self.initial_state(count), starting)
        return memory

    def _remember(self, memory: Any) -> Any:
        self._memory = memory
        return memory


def _restarted(old: Any, new: Any, rows: np.ndarray) -> Any:
    """``old`` with ``rows`` (n,) bools taken from ``new``, field by field (NamedTuples, arrays, None)."""
    if old is None:
        return None
    if isinstance(old, tuple):
        return type(old)(*(_restarted(o, n, rows) for o, n in zip(old, new)))
    return np.where(rows.reshape((-1,) + (1,) * (np.ndim(old) - 1)), new, old)
