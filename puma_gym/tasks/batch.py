"""A task evaluated for many envs at once: their references at their own times, their success rules.

``ReferenceBatch`` holds one ``EpisodeReferences`` per env and evaluates all of them at an array
of times with numpy over the batch axis: envs that share a trajectory (the circle; the reach task
without start noise) in one call, envs with their own polynomial references (the reach task's
cubics) as one stacked polynomial, and only references of neither kind one by one. The results
equal each env's ``EpisodeReferences.values_at`` to round-off.
"""

from __future__ import annotations

import numpy as np

from puma_gym import formulas
from puma_gym.tasks.base import EpisodeReferences, SuccessRule
from puma_gym.trajectories import PiecewisePolynomial
from puma_gym.trajectories.joint_space import JointSpaceTrajectory
from puma_gym.trajectories.task_space import TaskSpaceTrajectory

Block = tuple[np.ndarray, np.ndarray, np.ndarray]  # position, velocity, acceleration, each (n, 3)


class ReferenceBatch:
    """The references of ``count`` envs, each set at its reset, evaluated together."""

    def __init__(self, count: int) -> None:
        self.episodes: list[EpisodeReferences | None] = [None] * count
        self._plan: list[tuple[str, object, np.ndarray]] | None = None

    def set(self, index: int, episode: EpisodeReferences) -> None:
        self.episodes[index] = episode
        self._plan = None

    def values_at(self, times: np.ndarray) -> tuple[Block, Block]:
        """Joint-space and task-space references of every env at its time ``times[i]`` (s), (n, 3) each."""
        if self._plan is None:
            self._plan = self._group()
        count = len(self.episodes)
        joint = tuple(np.empty((count, 3)) for _ in range(3))
        task = tuple(np.empty((count, 3)) for _ in range(3))
        for kind, source, rows in self._plan:
            if kind == "shared":
                j, x = _shared_values(source, times[rows])
            elif kind == "stacked":
                j, x = source.values_at(times[rows])
            else:
                j, x = (tuple(np.array(v)[None] for v in block) for block in source.values_at(float(times[rows[0]])))
            for target, values in zip((*joint, *task), (*j, *x)):
                target[rows] = values
        return joint, task

    def _group(self) -> list[tuple[str, object, np.ndarray]]:
        if any(e is None for e in self.episodes):
            raise RuntimeError("every env needs its episode (reset) before its references can be evaluated")
        shared: dict[tuple[int, int], list[int]] = {}
        for k, episode in enumerate(self.episodes):
            shared.setdefault((id(episode.joint_reference), id(episode.task_reference)), []).append(k)
        plan, singles = [], []
        for rows in shared.values():
            if len(rows) > 1:
                plan.append(("shared", self.episodes[rows[0]], np.array(rows)))
            else:
                singles.extend(rows)
        stackable: dict[tuple, list[int]] = {}
        for k in singles:
            key = _stack_key(self.episodes[k])
            stackable.setdefault(key if key is not None else ("alone", k), []).append(k)
        for key, rows in stackable.items():
            if key[0] != "alone" and len(rows) > 1:
                plan.append(("stacked", StackedReach([self.episodes[k] for k in rows]), np.array(rows)))
            else:
                plan += [("alone", self.episodes[k], np.array([k])) for k in rows]
        return plan


def _shared_values(episode: EpisodeReferences, times: np.ndarray) -> tuple[Block, Block]:
    """One episode's references at many times: the primary trajectory evaluated, its image mapped."""
    joint, task = episode.joint_reference, episode.task_reference
    if isinstance(joint, JointSpaceTrajectory) and joint.task is task:
        x = task.at(times)
        return _joint_image(joint, x), tuple(x)
    if isinstance(task, TaskSpaceTrajectory) and task.joint is joint:
        q = joint.at(times)
        return tuple(q), _task_image(task, q)
    return tuple(joint.at(times)), tuple(task.at(times))


def _joint_image(joint: JointSpaceTrajectory, x) -> Block:
    state = joint._joint_state(list(x.q.T), list(x.qd.T), list(x.qdd.T), formulas.NUMPY)
    return tuple(np.stack(np.broadcast_arrays(*values), axis=1) for values in state)


def _task_image(task: TaskSpaceTrajectory, q) -> Block:
    state = task._task_state(list(q.q.T), list(q.qd.T), list(q.qdd.T), formulas.NUMPY)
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

    def values_at(self, times: np.ndarray) -> tuple[Block, Block]:
        rows = np.arange(len(times))
        after = times > self._duration
        t = np.minimum(times, self._duration)
        segments = self._knots.shape[1] - 1
        index = np.clip((t[:, None] >= self._knots[:, 1:-1]).sum(axis=1), 0, segments - 1)
        tau = (t - self._knots[rows, index])[:, None]
        q = _horner(self._coefficients[rows, index], tau)
        qd = _horner(self._derivative[rows, index], tau)
        qdd = _horner(self._second[rows, index], tau)
        qd[after], qdd[after] = 0.0, 0.0
        state = self._task._task_state(list(q.T), list(qd.T), list(qdd.T), formulas.NUMPY)
        return (q, qd, qdd), tuple(np.stack(np.broadcast_arrays(*v), axis=1) for v in state)


def _horner(coefficients: np.ndarray, tau: np.ndarray) -> np.ndarray:
    result = np.zeros((coefficients.shape[0], coefficients.shape[2]))
    for k in range(coefficients.shape[1] - 1, -1, -1):
        result = result * tau + coefficients[:, k, :]
    return result


def success_batch(rule: SuccessRule, memory: np.ndarray, time: np.ndarray, error: np.ndarray, q, qd, goal):
    """``rule.update`` for n envs at once: (success (n,) bool, memory (n,)). The built-in rules have a
    vectorised ``update_batch``; any other rule is updated env by env."""
    if hasattr(rule, "update_batch"):
        return rule.update_batch(memory, time, error, q, qd, goal)
    results = [
        rule.update(
            memory[k],
            time[k],
            error[k].tolist(),
            q[k].tolist(),
            qd[k].tolist(),
            None if goal is None else goal[k].tolist(),
        )
        for k in range(len(time))
    ]
    return np.array([r[0] for r in results], dtype=bool), np.array([r[1] for r in results], dtype=np.float64)
