"""Time-optimal motions for the tasks: the reach task's reference and the minimum-time task's optimum.

The circle's time law lives beside it in ``puma_gym.planning.circle``.
"""

from __future__ import annotations

import functools

import numpy as np

from puma_gym.parameters import PumaParameters
from puma_gym.planning.point_to_point import min_time_point_to_point
from puma_gym.planning.results import PlanResult
from puma_gym.robot import Puma
from puma_gym.trajectories import Trajectory


@functools.lru_cache(maxsize=256)
def _time_optimal_plan(params: PumaParameters, start: tuple[float, ...], goal: tuple[float, ...]) -> PlanResult:
    return min_time_point_to_point(Puma.from_parameters(params), np.array(start), np.array(goal))


def time_optimal_reference(robot: Puma, start: np.ndarray, goal: np.ndarray) -> Trajectory:
    """The minimum-time motion from ``start`` to ``goal`` (3,) rad at 95 % of the torque limits.

    The NLP is built once per robot; plans are cached per (robot, start, goal), so resets to the
    same start (``reset_noise_scale=0``) reuse them. With start noise every reset is a new start
    and solves anew (about 0.1 s).

    Raises:
        ValueError: if the planner finds no motion (its status and message are in the error).
    """
    plan = _time_optimal_plan(robot.params, tuple(start.tolist()), tuple(goal.tolist()))
    if not plan.success:
        raise ValueError(
            f"no time-optimal reference from {start.tolist()} to {goal.tolist()}: {plan.status.name} ({plan.message})"
        )
    return plan.trajectory()


@functools.lru_cache(maxsize=256)
def _minimum_time_motion(
    params: PumaParameters, start: tuple[float, ...], goal: tuple[float, ...], torque_margin: float
) -> PlanResult:
    robot = Puma.from_parameters(params)
    return min_time_point_to_point(
        robot, np.array(start), np.array(goal), torque_margin=torque_margin, velocity_limits=False
    )


def minimum_time_motion(robot: Puma, start: np.ndarray, goal: np.ndarray, torque_margin: float = 1.0) -> PlanResult:
    """The fastest rest-to-rest motion the arm's physical limits allow, from ``start`` to ``goal`` (3,) rad.

    ``min_time_point_to_point`` with the torque limits times ``torque_margin`` and the joint
    limits, without the trajectory generators' velocity limits (the motors have none), on 100
    intervals. Cached per (robot, start, goal, margin): deterministic resets solve once. Never
    raises from the solver: a failure is the result's status and message.
    """
    key = (tuple(np.asarray(start, dtype=float).tolist()), tuple(np.asarray(goal, dtype=float).tolist()))
    return _minimum_time_motion(robot.params, *key, float(torque_margin))
