"""Minimum-time trajectories on the full rigid-body dynamics (CasADi + IPOPT).

They sit below the envs in the data flow (the envs can use their plans as references).
"""

from puma_gym.planning.path_parameterization import (
    JointPath,
    ParameterizedPath,
    PathOptions,
    PathPlanResult,
    min_time_path,
)
from puma_gym.planning.point_to_point import PointToPointOptions, PointToPointPlanner, min_time_point_to_point
from puma_gym.planning.results import PlanResult, PlanStatus, cubic_peak_torque, fastest_feasible_cubic

__all__ = [
    "JointPath",
    "ParameterizedPath",
    "PathOptions",
    "PathPlanResult",
    "PlanResult",
    "PlanStatus",
    "PointToPointOptions",
    "PointToPointPlanner",
    "cubic_peak_torque",
    "fastest_feasible_cubic",
    "min_time_path",
    "min_time_point_to_point",
]
