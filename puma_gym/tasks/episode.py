"""One episode's data: where the arm starts, what it follows, what it must reach."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from puma_gym.trajectories import Trajectory
from puma_gym.trajectories.joint_space import JointSpaceTrajectory
from puma_gym.trajectories.task_space import TaskSpaceTrajectory

Values = list[float]
ReferenceValues = tuple[Values, Values, Values]  # position, velocity, acceleration


@dataclass(frozen=True)
class EpisodeReferences:
    """What one reset produces: where the arm starts and what it must follow.

    Attributes:
        start: joint angles the arm starts from, at rest, (3,) rad.
        joint_reference: the joint-space reference (q, qd, qdd in rad, rad/s, rad/s^2).
        task_reference: the tool's pose reference (x, z, alpha in m, m, rad), the image of the
            joint reference or the one it was mapped from.
        goal: the joint configuration to reach and hold, (3,) rad, or None for a tracking task.
        outline: the tool path to draw, (n, 2) x, z in m.
        steps: this episode's length in control steps, when it has its own (the minimum-time
            task's is a multiple of its optimum); None: the task's ``steps``.
        info: what the reset reports in ``info`` (the minimum-time task's optimum and plan status).
    """

    start: np.ndarray
    joint_reference: Trajectory
    task_reference: Trajectory
    goal: np.ndarray | None
    outline: np.ndarray
    steps: int | None = None
    info: Mapping[str, Any] = field(default_factory=dict)

    def values_at(self, time: float) -> tuple[ReferenceValues, ReferenceValues]:
        """Joint-space and task-space reference at ``time`` (s) as lists of floats.

        Whichever reference the other is mapped from is evaluated once and mapped, not both.
        """
        joint, task = self.joint_reference, self.task_reference
        if isinstance(joint, JointSpaceTrajectory) and joint.task is task:
            values = task.values_at(time)
            return joint.map_values(*values), values
        if isinstance(task, TaskSpaceTrajectory) and task.joint is joint:
            values = joint.values_at(time)
            return values, task.map_values(*values)
        return joint.values_at(time), task.values_at(time)
