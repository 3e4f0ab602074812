"""The minimum-time time law along a task-space circle: its joint path, grid and the planned law.

Shared by ``PumaCircle-v0(profile="min_time")`` and ``benchmarks/bench_planners.py``, so that
the env runs exactly the problem the benchmark times.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from puma_gym.parameters import PumaParameters
from puma_gym.planning.path_parameterization import min_time_path
from puma_gym.robot import Puma
from puma_gym.trajectories import PATH, PiecewisePolynomial, Trajectory, circle, to_joint_space

# Waypoints per lap of the joint path that is parameterised, and grid points per lap.
WAYPOINTS_PER_LAP = 120
GRID_PER_LAP = 600  # the torque between grid points stays within 2 % of the plan's


@dataclass(frozen=True)
class CircleJointPath:
    """A circle through the IK (elbow down) as the joint path the planners parameterise.

    Attributes:
        waypoints: (n, 3) joint angles, rad, at evenly spaced path angles beta.
        knots: (n,) path parameter s = beta / sweep of each waypoint, in [0, 1].
        gridpoints: grid points of the path-parameterisation problem.
        sweep: total path angle, rad (2 pi per lap).
    """

    waypoints: np.ndarray
    knots: np.ndarray
    gridpoints: int
    sweep: float


def circle_joint_path(
    robot: Puma, center: tuple[float, float], radius: float, laps: float, direction: str = "counterclockwise"
) -> CircleJointPath:
    """The joint path and grid for a circle (center (x, z) m, radius m) of ``laps`` laps."""
    geometry = circle(center, radius, angular_speed=1.0, laps=laps, direction=direction)
    count = max(3, math.ceil(laps * WAYPOINTS_PER_LAP) + 1)
    waypoints = to_joint_space(geometry, robot).at(np.linspace(0.0, geometry.duration, count)).q
    return CircleJointPath(
        waypoints=waypoints,
        knots=np.linspace(0.0, 1.0, count),
        gridpoints=max(101, math.ceil(laps * GRID_PER_LAP) + 1),
        sweep=geometry.sweep,
    )


@functools.lru_cache(maxsize=32)
def min_time_circle_law(
    params: PumaParameters, center: tuple[float, float], radius: float, laps: float, direction: str
) -> Trajectory:
    """The fastest time law beta(t) for the circle under the torque and velocity limits, rad.

    The joint path of ``circle_joint_path`` is parameterised by ``min_time_path`` at 95 % of
    the torque limits and the resulting s(t) scaled to beta(t). Cached per circle and robot.

    Raises:
        ValueError: if the planner finds no profile (its status and message are in the error).
    """
    robot = Puma.from_parameters(params)
    path = circle_joint_path(robot, center, radius, laps, direction)
    plan = min_time_path(robot, path.waypoints, knots=path.knots, gridpoints=path.gridpoints)
    if not plan.success:
        raise ValueError(f"no minimum-time profile for this circle: {plan.status.name} ({plan.message})")
    law = plan.path_parameter()
    return PiecewisePolynomial(law.knots, law.coefficients * path.sweep, PATH)
