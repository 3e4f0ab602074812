"""Time-optimal references for the tasks: the reach task's minimum-time motion.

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
