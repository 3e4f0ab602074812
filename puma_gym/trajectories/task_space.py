"""Task-space images of joint-space references: where the tool goes when the joints follow them.

x = pose(q), xd = J qd, xdd = J qdd + Jdot qd: exact at every time, the counterpart of
``to_joint_space``, so a task-space tracker can follow a joint-space reference.
"""

from __future__ import annotations

import numpy as np

from puma_gym import formulas
from puma_gym.robot import Puma
from puma_gym.trajectories.base import JOINT, TASK, Trajectory, TrajectoryPoint


class TaskSpaceTrajectory(Trajectory):
    """The tool pose (x, z, alpha) along a joint-space trajectory.

    Attributes:
        joint: the joint-space trajectory it follows.
        robot: the ``Puma`` whose kinematics map it.
    """

    def __init__(self, joint: Trajectory, robot: Puma) -> None:
        if not isinstance(joint, Trajectory) or joint.space is not JOINT:
            raise ValueError("joint must be a joint-space Trajectory of 3 angles")
        if not isinstance(robot, Puma):
            raise ValueError(f"robot must be a Puma, got {type(robot).__name__}")
        super().__init__(joint.duration, TASK)
        self.joint, self.robot = joint, robot
        self._params = robot.params

    def _task_state(self, q, qd, qdd, ops):
        kin = formulas.kinematics(self._params, q, ops)
        (jx0, jx1, jx2), (jz0, jz1, jz2), _ = formulas.jacobian_at(kin)
        bx, bz, _ = formulas.jacobian_dot_qd_at(kin, qd)
        xd = [jx0 * qd[0] + jx1 * qd[1] + jx2 * qd[2], jz0 * qd[0] + jz1 * qd[1] + jz2 * qd[2], qd[0] + qd[1] + qd[2]]
        xdd = [
            jx0 * qdd[0] + jx1 * qdd[1] + jx2 * qdd[2] + bx,
            jz0 * qdd[0] + jz1 * qdd[1] + jz2 * qdd[2] + bz,
            qdd[0] + qdd[1] + qdd[2],
        ]
        return [kin.tool[0], kin.tool[1], kin.alpha], xd, xdd

    def _evaluate_one(self, t: float) -> tuple[list[float], list[float], list[float]]:
        return self._task_state(*self.joint._evaluate_one(t), formulas.MATH)

    def map(self, joint_point: TrajectoryPoint) -> TrajectoryPoint:
        """The task-space point of a joint-space point of ``joint`` (e.g. ``joint.at(t)``), each (3,)."""
        values = self.map_values(joint_point.q.tolist(), joint_point.qd.tolist(), joint_point.qdd.tolist())
        return TrajectoryPoint(*(np.array(v) for v in values))

    def map_values(self, q: list[float], qd: list[float], qdd: list[float]) -> tuple[list[float], ...]:
        """``map`` on lists of floats (the allocation-free path the envs use every step)."""
        return self._task_state(q, qd, qdd, formulas.MATH)

    def _evaluate_many(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        q, qd, qdd = self.joint._evaluate_many(t)
        state = self._task_state(list(q.T), list(qd.T), list(qdd.T), formulas.NUMPY)
        return tuple(np.stack(np.broadcast_arrays(*values), axis=1) for values in state)


def to_task_space(joint: Trajectory, robot: Puma) -> TaskSpaceTrajectory:
    """The tool's pose, velocity and acceleration while ``robot`` follows the joint trajectory ``joint``."""
    return TaskSpaceTrajectory(joint, robot)
