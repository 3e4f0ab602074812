"""toppra (Pham and Pham 2018) on the same problem as ``min_time_path``: the reference to check it by.

toppra is a test and benchmark dependency (the ``dev`` extra), not needed to plan.
"""

from __future__ import annotations

import time

import numpy as np

from puma_gym.planning.path_parameterization import JointPath
from puma_gym.robot import Puma


def toppra_duration(
    robot: Puma,
    path: JointPath,
    gridpoints: np.ndarray,
    *,
    torque_margin: float = 0.95,
    velocity_limits: bool = True,
) -> tuple[float, float]:
    """toppra's minimum duration (s) of ``path`` on ``gridpoints`` and the time the whole call took (s).

    Same spline (not-a-knot through the path's waypoints at its knots), velocity limits (unless
    ``velocity_limits`` is False) and torque limits times ``torque_margin`` (collocation) as
    ``min_time_path``; the duration
    is read off toppra's constant-acceleration parameterisation. The time covers the same work as
    a call of ``min_time_path``: the spline, the constraints' parameters and the solve.

    Raises:
        ImportError: when toppra is not installed.
    """
    import toppra
    from toppra import algorithm, constraint

    toppra.setup_logging("WARNING")
    start = time.perf_counter()
    spline = toppra.SplineInterpolator(
        path.knots, path.waypoints, bc_type="not-a-knot" if len(path.knots) > 3 else "natural"
    )
    velocity = constraint.JointVelocityConstraint(np.stack([-robot.velocity_limits, robot.velocity_limits], axis=1))
    limits = torque_margin * robot.torque_limits
    torque = constraint.JointTorqueConstraint(
        lambda q, qd, qdd: robot.inverse_dynamics(q, qd, qdd),
        np.stack([-limits, limits], axis=1),
        np.zeros(3),
        discretization_scheme=constraint.DiscretizationType.Collocation,
    )
    constraints = [velocity, torque] if velocity_limits else [torque]
    instance = algorithm.TOPPRA(
        constraints, spline, gridpoints=np.asarray(gridpoints), parametrizer="ParametrizeConstAccel"
    )
    trajectory = instance.compute_trajectory(0, 0)
    return float(trajectory.duration), time.perf_counter() - start
