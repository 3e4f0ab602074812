"""An episode's references on the control grid, for one env and for many, equal bit for bit.

An env steps on a fixed grid of times (MuJoCo's clock after each control step), so the references
of an episode are known at reset for every step it will take. ``reference_table`` evaluates them
all at once with numpy (a few milliseconds for the longest episode, and once per episode object:
seed-independent tasks reuse theirs), so that a step only looks a row up. ``ReferenceBatch``
serves n envs: envs with their own polynomial references (the reach task's cubics) are evaluated
as one stacked polynomial at their times; any other episode gets its table once, at its reset,
computed as the single env computes it (on the grid of its length, so the same numbers to the last
bit), and envs that share an episode's references look rows of one table up. When the envs' own
tables would take more than ``TABLE_BUDGET`` bytes (some 3,700 envs of 4 s episodes), each such
episode is evaluated at its step instead. Every path runs the same numpy expressions element by
element, so an env of the batch sees the single env's numbers.
"""

from __future__ import annotations

import numpy as np

from puma_gym import formulas
from puma_gym.tasks.base import EpisodeReferences
from puma_gym.trajectories import PiecewisePolynomial
from puma_gym.trajectories.joint_space import JointSpaceTrajectory
from puma_gym.trajectories.polynomial import horner
from puma_gym.trajectories.task_space import TaskSpaceTrajectory

Block = tuple[np.ndarray, np.ndarray, np.ndarray]  # position, velocity, acceleration, each (n, 3)
TABLE_WIDTH = 18  # joint q, qd, qdd, then task x, xd, xdd, three entries each
TABLE_BUDGET = 2**30  # bytes of reference tables a batch holds at most


def control_times(timestep: float, frame_skip: int, steps: int) -> np.ndarray:
    """MuJoCo's clock at reset and after each of ``steps`` control steps, (steps + 1,) s.

    Accumulated as ``mj_step`` does (time += timestep, ``frame_skip`` times per control step), so
    the grid equals ``data.time`` bit for bit.
    """
    times = np.empty(steps + 1)
    t = 0.0
    for k in range(steps + 1):
        times[k] = t
        for _ in range(frame_skip):
            t += timestep
    return times


def reference_table(episode: EpisodeReferences, times: np.ndarray) -> np.ndarray:
    """The episode's joint and task references at ``times`` (T,) s as rows of ``TABLE_WIDTH``:
    q, qd, qdd (rad, rad/s, rad/s^2), then x, xd, xdd (m m rad, and their rates)."""
    if _stack_key(episode) is not None:
        joint, task = StackedReach([episode]).values_at(times, np.zeros(len(times), dtype=np.int64))
    else:
        joint, task = _shared_values(episode, times)
    return np.concatenate([*joint, *task], axis=1)


class ReferenceBatch:
    """The references of ``count`` envs, each set at its reset, evaluated together on their step.

    ``grid``: the control grid's times (``control_times``), at least as long as any episode; an
    episode of its own length (``EpisodeReferences.steps``) has its table on the grid's first
    steps + 1 times, as its single env has. An env whose episode no other env shares keeps its
    table in its row of one (count, len(grid), ``TABLE_WIDTH``) array, so that a step looks every
    such env's row up at once.
    """

    def __init__(self, count: int, grid: np.ndarray) -> None:
        self.episodes: list[EpisodeReferences | None] = [None] * count
        self._grid = grid
        self._tables: dict[tuple[int, int, int], tuple[EpisodeReferences, np.ndarray]] = {}
        self._own: np.ndarray | None = None  # each env's own table, allocated when first needed
        # What each env's own table was computed for: the references' identity and the episode
        # (held, so that the identity cannot be reused while the table is).
        self._own_keys: list[tuple[tuple, EpisodeReferences] | None] = [None] * count
        self._plan: list[tuple[str, object, np.ndarray]] | None = None

    def set(self, index: int, episode: EpisodeReferences) -> None:
        self.episodes[index] = episode
        self._plan = None

    def values_at(self, times: np.ndarray, steps: np.ndarray) -> np.ndarray:
        """Every env's references at its time ``times[i]`` (s), which is its step ``steps[i]`` of the
        grid, as (n, ``TABLE_WIDTH``) rows (``reference_table``'s layout)."""
        if self._plan is None:
            self._plan = self._group()
        values = np.empty((len(self.episodes), TABLE_WIDTH))
        for kind, source, rows in self._plan:
            if kind == "shared":
                values[rows] = source[steps[rows]]
            elif kind == "own":
                values[rows] = source[rows, steps[rows]]
            elif kind == "stacked":
                joint, task = source.values_at(times[rows], np.arange(len(rows)))
                values[rows] = np.concatenate([*joint, *task], axis=1)
            else:
                values[rows] = reference_table(source, times[rows])
        return values

    def _group(self) -> list[tuple[str, object, np.ndarray]]:
        if any(e is None for e in self.episodes):
            raise RuntimeError("every env needs its episode (reset) before its references can be evaluated")
        default_steps = len(self._grid) - 1
        by_key: dict[tuple[int, int, int], list[int]] = {}
        for k, episode in enumerate(self.episodes):
            by_key.setdefault((*_identity(episode), episode.steps or default_steps), []).append(k)
        plan: list[tuple[str, object, np.ndarray]] = []
        tables, stackable, own = {}, {}, []
        for key, rows in by_key.items():
            episode = self.episodes[rows[0]]
            if len(rows) > 1:
                # A table lives as long as an env runs its episode's references.
                held = self._tables.get(key)
                table = held[1] if held is not None else reference_table(episode, self._grid[: key[2] + 1])
                tables[key] = (episode, table)
                plan.append(("shared", table, np.array(rows)))
            elif _stack_key(episode) is not None:  # one env's own polynomial: stacked with its like
                stackable.setdefault(_stack_key(episode), []).extend(rows)
            else:
                own.append((rows[0], key))
        self._tables = tables
        plan += [
            ("stacked", StackedReach([self.episodes[k] for k in rows]), np.array(rows)) for rows in stackable.values()
        ]
        if own and self._own is None and self._own_bytes() <= TABLE_BUDGET:
            self._own = np.empty((len(self.episodes), len(self._grid), TABLE_WIDTH))
        if own and self._own is None:  # beyond the budget: evaluated at each step
            plan += [("alone", self.episodes[k], np.array([k])) for k, _ in own]
        elif own:
            for k, key in own:
                held = self._own_keys[k]
                if held is None or held[0] != key:
                    self._own[k, : key[2] + 1] = reference_table(self.episodes[k], self._grid[: key[2] + 1])
                    self._own_keys[k] = (key, self.episodes[k])
            plan.append(("own", self._own, np.array([k for k, _ in own])))
        return plan

    def _own_bytes(self) -> int:
        return len(self.episodes) * len(self._grid) * TABLE_WIDTH * 8


def _identity(episode: EpisodeReferences) -> tuple[int, int]:
    return id(episode.joint_reference), id(episode.task_reference)


def _shared_values(episode: EpisodeReferences, times: np.ndarray) -> tuple[Block, Block]:
    """One episode's references at many times: the primary trajectory evaluated, its image mapped."""
    joint, task = episode.joint_reference, episode.task_reference
    if isinstance(joint, JointSpaceTrajectory) and joint.task is task:
        x = task.at(times)
        return _joint_image(joint, x), (x.q, x.qd, x.qdd)
    if isinstance(task, TaskSpaceTrajectory) and task.joint is joint:
        q = joint.at(times)
        return (q.q, q.qd, q.qdd), _task_image(task, q.q, q.qd, q.qdd)
    q, x = joint.at(times), task.at(times)
    return (q.q, q.qd, q.qdd), (x.q, x.qd, x.qdd)


def _joint_image(joint: JointSpaceTrajectory, x) -> Block:
    state = joint._joint_state(list(x.q.T), list(x.qd.T), list(x.qdd.T), formulas.NUMPY)
    return tuple(np.stack(np.broadcast_arrays(*values), axis=1) for values in state)


def _task_image(task: TaskSpaceTrajectory, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> Block:
    state = task._task_state(list(q.T), list(qd.T), list(qdd.T), formulas.NUMPY)
    return tuple(np.stack(np.broadcast_arrays(*values), axis=1) for values in state)


def _stack_key(episode: EpisodeReferences) -> tuple | None:
    """What stacks with what: joint polynomials of one shape whose task reference is their image."""
    joint, task = episode.joint_reference, episode.task_reference
    if isinstance(joint, PiecewisePolynomial) and isinstance(task, TaskSpaceTrajectory) and task.joint is joint:
        return ("polynomial", joint.coefficients.shape, id(task.robot))
    return None


class StackedReach:
    """Polynomial joint references of several envs (one segment count and degree) as one array.

    Each env i's position is sum_k c[i, s, k] (t - knots[i, s])^k on its segment s, and holds its end
    after its duration; the task reference is the tool along it.
    """

    def __init__(self, episodes: list[EpisodeReferences]) -> None:
        joints: list[PiecewisePolynomial] = [e.joint_reference for e in episodes]
        self._knots = np.stack([j.knots for j in joints])  # (m, S + 1)
        coefficients = np.stack([j.coefficients for j in joints])  # (m, S, K, 3)
        degree = coefficients.shape[2] - 1
        self._coefficients = coefficients
        self._derivative = coefficients[:, :, 1:, :] * np.arange(1, degree + 1)[None, None, :, None]
        self._second = self._derivative[:, :, 1:, :] * np.arange(1, degree)[None, None, :, None]
        self._duration = self._knots[:, -1]
        self._task: TaskSpaceTrajectory = episodes[0].task_reference

    def values_at(self, times: np.ndarray, which: np.ndarray) -> tuple[Block, Block]:
        """The references at ``times`` (T,) s, time i of the episode ``which[i]``."""
        duration = self._duration[which]
        after = times > duration
        t = np.minimum(times, duration)
        segments = self._knots.shape[1] - 1
        knots = self._knots[which]
        index = np.clip((t[:, None] >= knots[:, 1:-1]).sum(axis=1), 0, segments - 1)
        rows = np.arange(len(times))
        tau = (t - knots[rows, index])[:, None]
        q = horner(self._coefficients[which, index], tau)
        qd = horner(self._derivative[which, index], tau)
        qdd = horner(self._second[which, index], tau)
        qd[after], qdd[after] = 0.0, 0.0
        return (q, qd, qdd), _task_image(self._task, q, qd, qdd)
