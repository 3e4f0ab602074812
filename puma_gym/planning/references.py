"""Minimum-time motions for the tasks: the reach task's reference and the minimum-time task's optimum,
of the nominal model (``min_time_motion``) and of the plant an episode runs (``plant_min_time_motion``).

The circle's time law lives beside it in ``puma_gym.planning.circle``.
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np

from puma_gym.models import FRICTION_SCALE_RANGE
from puma_gym.parameters import PumaParameters
from puma_gym.planning.point_to_point import (
    FRICTION_SMOOTHING,
    PointToPointPlanner,
    min_time_point_to_point,
    point_to_point_planner,
)
from puma_gym.planning.results import PlanResult, constant_acceleration_trajectory
from puma_gym.robot import Puma
from puma_gym.trajectories import Trajectory
from puma_gym.validation import Interval, check_count, check_positive

# The motors deliver this fraction of their torque limits (the envs' torque_limit_scale).
TORQUE_LIMIT_SCALE_RANGE = Interval(0, 1, open_low=True)


@functools.lru_cache(maxsize=256)
def _min_time_reference_plan(params: PumaParameters, start: tuple[float, ...], goal: tuple[float, ...]) -> PlanResult:
    return min_time_point_to_point(Puma.from_parameters(params), np.array(start), np.array(goal))


def min_time_reference(robot: Puma, start: np.ndarray, goal: np.ndarray) -> Trajectory:
    """The minimum-time motion from ``start`` to ``goal`` (3,) rad at 95 % of the torque limits.

    The NLP is built once per robot; plans are cached per (robot, start, goal), so resets to the
    same start (``reset_noise_scale=0``) reuse them. With start noise every reset is a new start
    and solves anew (about 0.1 s).

    Raises:
        ValueError: if the planner finds no motion (its status and message are in the error).
    """
    plan = _min_time_reference_plan(robot.params, tuple(start.tolist()), tuple(goal.tolist()))
    if not plan.success:
        raise ValueError(
            f"no minimum-time reference from {start.tolist()} to {goal.tolist()}: {plan.status.name} ({plan.message})"
        )
    return plan.trajectory()


def min_time_planner(robot: Puma, torque_margin: float = 1.0) -> PointToPointPlanner:
    """The planner of ``min_time_motion`` (the torque limits times ``torque_margin``, no velocity
    limits, 100 intervals), built once per process: for a replan from a moving state, or with a
    friction of its own (``PointToPointPlanner.solve``'s ``qd0`` and ``friction_scale``)."""
    return point_to_point_planner(robot, torque_margin=torque_margin, velocity_limits=False)


@functools.lru_cache(maxsize=256)
def _min_time_motion(
    params: PumaParameters, start: tuple[float, ...], goal: tuple[float, ...], torque_margin: float
) -> PlanResult:
    return min_time_planner(Puma.from_parameters(params), torque_margin).solve(np.array(start), np.array(goal))


def min_time_motion(robot: Puma, start: np.ndarray, goal: np.ndarray, torque_margin: float = 1.0) -> PlanResult:
    """The fastest rest-to-rest motion the arm's physical limits allow, from ``start`` to ``goal`` (3,) rad.

    ``min_time_point_to_point`` with the torque limits times ``torque_margin`` and the joint
    limits, without the trajectory generators' velocity limits (the motors have none), on 100
    intervals. Cached per (robot, start, goal, margin): deterministic resets solve once. Never
    raises from the solver: a failure is the result's status and message. The optimum of the
    plant an episode runs (friction, payload, weaker motors, delay) is ``plant_min_time_motion``.
    """
    key = (tuple(np.asarray(start, dtype=float).tolist()), tuple(np.asarray(goal, dtype=float).tolist()))
    return _min_time_motion(robot.params, *key, float(torque_margin))


@functools.lru_cache(maxsize=256)
def _plant_min_time_motion(
    params: PumaParameters,
    start: tuple[float, ...],
    goal: tuple[float, ...],
    torque_limit_scale: float,
    friction_scale: float,
    friction_smoothing: float,
    delay: float,
) -> PlanResult:
    if friction_scale == 0.0:  # the rigid-body arm: the nominal problem, solved once for both
        plan = _min_time_motion(params, start, goal, torque_limit_scale)
    else:
        plan = min_time_point_to_point(
            Puma.from_parameters(params),
            np.array(start),
            np.array(goal),
            torque_margin=torque_limit_scale,
            velocity_limits=False,
            friction_scale=friction_scale,
            friction_smoothing=friction_smoothing,
        )
    return _delayed(plan, delay, Puma.from_parameters(params)) if delay > 0.0 and plan.success else plan


def plant_min_time_motion(
    robot: Puma,
    start: np.ndarray,
    goal: np.ndarray,
    *,
    torque_limit_scale: float = 1.0,
    friction_scale: float = 0.0,
    action_delay: int = 0,
    dt: float | None = None,
    friction_smoothing: float = FRICTION_SMOOTHING,
) -> PlanResult:
    """The fastest rest-to-rest motion of the plant an episode runs, from ``start`` to ``goal`` (3,) rad.

    ``min_time_motion`` of the plant rather than of the nominal model:

    - ``robot``: the plant's arm, its payload included (a ``PumaEnv``'s ``robot``);
    - ``torque_limit_scale``: its motors deliver this fraction of the torque limits, in (0, 1];
    - ``friction_scale``: its joints have the model file's friction (``robot.params``'
      ``friction_viscous`` and ``friction_coulomb``) times this, in ``FRICTION_SCALE_RANGE``. The
      motors then overcome tau = M qdd + C qd + G + s (viscous qd + coulomb tanh(qd / eps)),
      eps = ``friction_smoothing`` rad/s (``formulas.joint_friction``). Coulomb friction's sign
      is smoothed for the solver; from the default 0.01 rad/s to ten times sharper the optimum
      moves by less than 2e-4 of itself, the solver's own scatter (tests hold it on two moves).
      MuJoCo's ``frictionloss`` is no smooth sign but a constraint force within
      [-coulomb, coulomb] (which also holds a slow joint still). For any friction within those
      bounds the optimum lies between the viscous-only optima at the torque limits plus and minus
      the Coulomb friction: for home -> ready at scale 1, from 0.9 % below this one to 0.6 %
      above (a test holds the bracket);
    - ``action_delay``: whole control steps of ``dt`` s between an action and the motors
      (``dt`` required when the delay is not 0). A delayed plant is the undelayed one shifted:
      whatever the motors do at t + d dt was asked at t, so the fastest a policy can make them
      move is the undelayed optimum started d dt late. The result holds the start for d dt and
      then moves as the undelayed optimum does, its duration the optimum + d dt. The envs' motors
      are off until the first action arrives, so their arm sags under gravity for those d steps
      instead of resting; from that sag the exact optimum differs by less than 0.2 % for delays up
      to 5 steps on home -> ready (shorter there, the sag going the move's way; a test measures it).

    With no friction and ``action_delay`` 0 it is ``min_time_motion(robot, start, goal,
    torque_limit_scale)``, the same solve. Cached per argument set: deterministic resets solve
    once. A friction plan costs what a nominal one does (the same compiled NLP, its friction a parameter:
    docs/results/planner_speed.md). Never raises from the solver: a failure is the result's status and message.

    Raises:
        ValueError: for an argument outside its range, or a start or goal outside the joint limits.
    """
    if not isinstance(robot, Puma):
        raise ValueError(f"robot must be a Puma, got {type(robot).__name__}")
    scale = TORQUE_LIMIT_SCALE_RANGE.check(torque_limit_scale, "torque_limit_scale")
    friction = FRICTION_SCALE_RANGE.check(friction_scale, "friction_scale")
    smoothing = check_positive(friction_smoothing, "friction_smoothing")
    delay = check_count(action_delay, "action_delay", 0)
    if delay and dt is None:
        raise ValueError("an action_delay needs the control period dt (s) its steps last")
    period = 0.0 if dt is None else check_positive(dt, "dt")
    start = robot.check_configuration(start, "start")
    goal = robot.check_configuration(goal, "goal")
    key = (tuple(start.tolist()), tuple(goal.tolist()))
    return _plant_min_time_motion(robot.params, *key, scale, friction, smoothing, delay * period)


def _delayed(plan: PlanResult, delay: float, robot: Puma) -> PlanResult:
    """``plan`` started ``delay`` s late: a first node holding the start at rest (torque G), then
    the plan's nodes shifted."""
    times = np.concatenate([[0.0], plan.times + delay])
    rest = np.zeros((1, 3))
    q, qd, qdd = np.vstack([plan.q[:1], plan.q]), np.vstack([rest, plan.qd]), np.vstack([rest, plan.qdd])
    return dataclasses.replace(
        plan,
        message=f"{plan.message}; started {delay:g} s late (the action delay)",
        times=times,
        q=q,
        qd=qd,
        qdd=qdd,
        tau=np.vstack([robot.gravity(plan.q[0]), plan.tau]),
        duration=plan.duration + delay,
        _trajectory=constant_acceleration_trajectory(times, q, qd, qdd),
    )
