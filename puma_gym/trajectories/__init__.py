"""References for the tasks, controllers and planners (course report parts B and C).

Pure functions that build ``Trajectory`` objects: exact position, velocity and acceleration at any
time, holding the end at rest afterwards. Joint space, task space (x, z, alpha) and scalar path
parameters share the one container. Harmonic paths (sums of sines under a phase that starts and
ends at rest) are the tracking banks' references: circles, figure-eights and random smooth curves.
"""

from puma_gym.trajectories.base import JOINT, PATH, SAMPLE_PERIOD, TASK, Space, Trajectory, TrajectoryPoint
from puma_gym.trajectories.circle import CircleTrajectory, circle
from puma_gym.trajectories.harmonic import HarmonicTrajectory, figure_eight, harmonic_circle, harmonic_path
from puma_gym.trajectories.joint_space import JointSpaceTrajectory, check_reachable, to_joint_space
from puma_gym.trajectories.polynomial import (
    PiecewisePolynomial,
    cubic,
    cubic_via,
    heuristic_via_velocities,
    hold,
    min_duration,
    min_duration_cubic,
    parabolic_blend,
)
from puma_gym.trajectories.task_space import TaskSpaceTrajectory, to_task_space

__all__ = [
    "JOINT",
    "PATH",
    "SAMPLE_PERIOD",
    "TASK",
    "CircleTrajectory",
    "HarmonicTrajectory",
    "JointSpaceTrajectory",
    "PiecewisePolynomial",
    "Space",
    "TaskSpaceTrajectory",
    "Trajectory",
    "TrajectoryPoint",
    "check_reachable",
    "circle",
    "cubic",
    "cubic_via",
    "figure_eight",
    "harmonic_circle",
    "harmonic_path",
    "heuristic_via_velocities",
    "hold",
    "min_duration",
    "min_duration_cubic",
    "parabolic_blend",
    "to_joint_space",
    "to_task_space",
]
