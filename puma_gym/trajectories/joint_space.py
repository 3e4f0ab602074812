"""Joint-space versions of task-space references, through the closed-form IK on one elbow branch.

q(t) = ik(x(t)), qd = J^-1 xd, qdd = J^-1 (xdd - Jdot qd) (``formulas.joint_rates``): exact at
every time, so a joint-space tracker can follow the circle with the same reference as a task-space
one.
"""

from __future__ import annotations

import numpy as np

from puma_gym import formulas
from puma_gym.models import JOINT_NAMES
from puma_gym.robot import Puma, elbow_sign
from puma_gym.trajectories.base import JOINT, TASK, Trajectory, TrajectoryPoint

# Where a path is checked for reachability and singularity when it is converted.
CHECK_PERIOD = 0.02  # s (0.25 m/s circles: a check every 5 mm)
# Refuse paths on which |det J| drops below this fraction of its maximum (the elbow within about
# 0.01 rad of stretched): there the joint velocities grow as 1 / det J, and between two checked
# samples a path can come closer still. The course's circle keeps 55 % of the maximum.
SINGULARITY_MARGIN = 1e-2


def check_reachable(robot: Puma, poses: np.ndarray, elbow: str, *, what: str) -> formulas.InverseKinematics:
    """IK of ``poses`` (N, 3) on the ``elbow`` branch; ValueError naming the first pose out of reach.

    A pose is out of reach when its wrist point is beyond the arm's reach or when a joint would
    leave its limits.
    """
    x, z, alpha = np.asarray(poses, dtype=np.float64).T
    solution = formulas.inverse_kinematics(robot.params, (x, z, alpha), elbow_sign(elbow), formulas.NUMPY)
    out_of_reach = np.abs(solution.cos_elbow) > 1.0 + 1e-12
    outside_limits = ~np.logical_and.reduce(solution.within_limits)
    bad = np.flatnonzero(out_of_reach | outside_limits)
    if bad.size:
        k = bad[0]
        point = f"(x, z) = ({x[k]:.4f}, {z[k]:.4f}) m"
        if out_of_reach[k]:
            raise ValueError(
                f"{what} leaves the workspace: the point {point} puts the wrist {solution.reach[k]:.4f} m "
                "from the shoulder, beyond the arm's reach"
            )
        joint = next(j for j in range(3) if not solution.within_limits[j][k])
        raise ValueError(
            f"{what} leaves the workspace: the point {point} needs {JOINT_NAMES[joint]} = "
            f"{solution.q[joint][k]:.4f} rad on the elbow-{elbow} branch, outside its joint limits "
            f"{robot.joint_limits[joint].tolist()}"
        )
    return solution


class JointSpaceTrajectory(Trajectory):
    """The joint-space image of a task-space trajectory on one IK branch.

    Attributes:
        task: the task-space trajectory (x, z, alpha) it follows.
        robot: the ``Puma`` whose IK and Jacobian map it.
        elbow: "up" or "down", the branch (fixed, so q(t) is continuous).
    """

    def __init__(self, task: Trajectory, robot: Puma, elbow: str = "down") -> None:
        if not isinstance(task, Trajectory) or task.space is not TASK:
            raise ValueError("task must be a task-space Trajectory (x, z, alpha)")
        if not isinstance(robot, Puma):
            raise ValueError(f"robot must be a Puma, got {type(robot).__name__}")
        self._sign = elbow_sign(elbow)
        super().__init__(task.duration, JOINT)
        self.task, self.robot, self.elbow = task, robot, elbow
        self._params = robot.params
        self._check_path()

    def _check_path(self) -> None:
        times, point = self.task.sample(CHECK_PERIOD)
        solution = check_reachable(self.robot, point.q, self.elbow, what="the reference")
        det = formulas.jacobian_determinant(solution.kinematics)
        (l1, _), (l2, _), _ = self._params.dh_links
        worst = int(np.argmin(np.abs(det)))
        if abs(det[worst]) < SINGULARITY_MARGIN * l1 * l2:
            raise ValueError(
                f"the reference passes the stretched-arm singularity at t = {times[worst]:.3f} s "
                f"(|det J| = {abs(det[worst]):.2e}); its joint velocities would be unbounded"
            )

    def _joint_state(self, x, xd, xdd, ops):
        solution = formulas.inverse_kinematics(self._params, x, self._sign, ops)
        return (solution.q, *formulas.joint_rates(solution.kinematics, xd, xdd))

    def _evaluate_one(self, t: float) -> tuple[list[float], list[float], list[float]]:
        return self._joint_state(*self.task._evaluate_one(t), formulas.MATH)

    def map(self, task_point: TrajectoryPoint) -> TrajectoryPoint:
        """The joint-space point of a task-space point of ``task`` (e.g. ``task.at(t)``), each (3,).

        ``traj.map(traj.task.at(t))`` equals ``traj.at(t)``, held end included, but costs one
        evaluation of the task trajectory less when the caller has that point already.
        """
        values = self.map_values(task_point.q.tolist(), task_point.qd.tolist(), task_point.qdd.tolist())
        return TrajectoryPoint(*(np.array(v) for v in values))

    def map_values(self, x: list[float], xd: list[float], xdd: list[float]) -> tuple[list[float], ...]:
        """``map`` on lists of floats (the allocation-free path of ``values_at``)."""
        return self._joint_state(x, xd, xdd, formulas.MATH)

    def _evaluate_many(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        x, xd, xdd = self.task._evaluate_many(t)
        state = self._joint_state(list(x.T), list(xd.T), list(xdd.T), formulas.NUMPY)
        return tuple(np.stack(np.broadcast_arrays(*values), axis=1) for values in state)


def to_joint_space(task: Trajectory, robot: Puma, elbow: str = "down") -> JointSpaceTrajectory:
    """The joint-space reference that makes ``robot``'s tool follow ``task`` on the ``elbow`` branch.

    Raises:
        ValueError: if a point of the path is out of reach or outside the joint limits on that
            branch, or the path passes the stretched-arm singularity.
    """
    return JointSpaceTrajectory(task, robot, elbow)
