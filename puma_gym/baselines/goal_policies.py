"""Policies for the minimum-time task: a motion planned when an episode starts, then tracked to the goal.

The minimum-time observation holds no reference, so each policy makes its own from the start and
the goal it observes when an episode begins: the course's computeTf cubic, the fastest cubic the
torque limits allow, or the CasADi minimum-time motion. It then acts on the control grid
t_k = k dt, reading k from the observed time. Plans use ``TRACKING_HEADROOM`` of the torque
limits, leaving the rest to the feedback: the classical split of a planner and a tracker. The plans
are the policies' memory, kept in the policy per row (``puma_gym.baselines.protocol``'s convention).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from puma_gym import formulas
from puma_gym.baselines.protocol import PredictsTorque, clock_readings, episode_starts, observation_clock
from puma_gym.controllers import Controller
from puma_gym.parameters import PumaParameters
from puma_gym.robot import Puma
from puma_gym.tasks.objectives import Clock
from puma_gym.tasks.observation import GOAL_OBSERVATION_SIZE, GOAL_OBSERVATION_SLICES
from puma_gym.trajectories import cubic, min_duration
from puma_gym.validation import check_rows

# The plans and cubics use this fraction of the torque limits; the feedback has the rest.
TRACKING_HEADROOM = 0.98
# Points per control interval at which the feedforward torque is averaged (the zero-order hold).
HOLD_SAMPLES = 8
# The minimum-time tracker's feedback: e'' + KV e' + KP e = 0 through the mass matrix (30 rad/s, critical).
FEEDBACK_KP, FEEDBACK_KV = 900.0, 60.0

_Q, _QD, _GOAL = GOAL_OBSERVATION_SLICES["q"], GOAL_OBSERVATION_SLICES["qd"], GOAL_OBSERVATION_SLICES["goal"]
_TIME = GOAL_OBSERVATION_SLICES["time_elapsed"].start


@dataclass(frozen=True)
class Motion:
    """A rest-to-rest motion sampled on the control grid t_k = k dt, k = 0..K, then the goal at rest.

    Attributes:
        q, qd, qdd: the reference at the grid points, (K + 1, 3) rad, rad/s, rad/s^2.
        feedforward: the torque to hold over each interval [t_k, t_k+1), (K, 3) N m, the mean of
            the inverse dynamics along the motion over the interval (what a zero-order hold should
            apply); None for motions tracked by a controller's own feedforward.
        duration: s.
    """

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    feedforward: np.ndarray | None
    duration: float

    def at_step(self, k: int) -> tuple[list[float], list[float], list[float]]:
        """The reference at grid point k (the goal at rest beyond the end), as lists of 3 floats."""
        k = min(k, len(self.q) - 1)
        if k == len(self.q) - 1:
            return self.q[k].tolist(), [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
        return self.q[k].tolist(), self.qd[k].tolist(), self.qdd[k].tolist()


MotionBuilder = Callable[[Puma, np.ndarray, np.ndarray, float], Motion]


def _grid(duration: float, dt: float) -> np.ndarray:
    """The control grid over the motion: 0, dt, ..., K dt with K dt >= duration."""
    return np.arange(math.ceil(duration / dt - 1e-9) + 1) * dt


def cubic_motion(robot: Puma, start: np.ndarray, goal: np.ndarray, duration: float, dt: float) -> Motion:
    """The rest-to-rest cubic of ``duration`` s from ``start`` to ``goal`` on the control grid."""
    point = cubic(start, goal, duration).at(_grid(duration, dt))
    return Motion(point.q, point.qd, point.qdd, None, duration)


def computetf_cubic(robot: Puma, start: np.ndarray, goal: np.ndarray, dt: float) -> Motion:
    """The course's computeTf cubic: as fast as the velocity and acceleration limits allow."""
    return cubic_motion(
        robot, start, goal, min_duration(start, goal, robot.velocity_limits, robot.acceleration_limits), dt
    )


def fastest_cubic(robot: Puma, start: np.ndarray, goal: np.ndarray, dt: float) -> Motion:
    """The fastest rest-to-rest cubic within ``TRACKING_HEADROOM`` of the torque limits (no velocity limit)."""
    return cubic_motion(robot, start, goal, _fastest_cubic_duration(robot.params, _key(start), _key(goal)), dt)


def min_time_goal_motion(robot: Puma, start: np.ndarray, goal: np.ndarray, dt: float) -> Motion:
    """The CasADi minimum-time motion at ``TRACKING_HEADROOM`` of the torque limits, with its
    zero-order-hold feedforward.

    A control action is held for dt while the plan's torque changes within it (and jumps where
    it switches): the torque held over [t_k, t_k + dt) is the mean of the plan's inverse dynamics
    at ``HOLD_SAMPLES`` midpoints of the interval, so the arm's state at t_k+1 matches the plan's
    to second order and the held torque never exceeds what the plan itself uses there.

    Raises:
        ValueError: if the planner finds no motion (status and message in the error).
    """
    from puma_gym.planning.references import min_time_motion

    return held_motion(robot, start, goal, min_time_motion(robot, start, goal, TRACKING_HEADROOM), dt, 0.0)


def plant_min_time_goal_motion(
    robot: Puma,
    start: np.ndarray,
    goal: np.ndarray,
    dt: float,
    *,
    friction_scale: float = 0.0,
    torque_limit_scale: float = 1.0,
) -> Motion:
    """``min_time_goal_motion`` of the plant: the minimum-time motion of ``robot`` (its payload
    included) with the joint friction times ``friction_scale``, at ``TRACKING_HEADROOM`` of the
    motors' torque limits times ``torque_limit_scale``
    (``puma_gym.planning.references.plant_min_time_motion``); the held torque is the mean of the
    plan's inverse dynamics plus its friction. With neither, it is ``min_time_goal_motion``.

    Raises:
        ValueError: if the planner finds no motion (status and message in the error).
    """
    from puma_gym.planning.references import plant_min_time_motion

    plan = plant_min_time_motion(
        robot, start, goal, torque_limit_scale=TRACKING_HEADROOM * torque_limit_scale, friction_scale=friction_scale
    )
    return held_motion(robot, start, goal, plan, dt, friction_scale)


def plant_motion_builder(friction_scale: float, torque_limit_scale: float) -> MotionBuilder:
    """A ``MotionBuilder`` of ``plant_min_time_goal_motion`` for one plant's friction and motors."""

    def plant_goal_motion(robot: Puma, start: np.ndarray, goal: np.ndarray, dt: float) -> Motion:
        return plant_min_time_goal_motion(
            robot, start, goal, dt, friction_scale=friction_scale, torque_limit_scale=torque_limit_scale
        )

    return plant_goal_motion


def held_motion(robot: Puma, start: np.ndarray, goal: np.ndarray, plan: Any, dt: float, friction: float) -> Motion:
    """A solved plan on the control grid, with the zero-order-hold mean of its torque (inverse
    dynamics, plus its joint friction times ``friction``) as the feedforward."""
    if not plan.success:
        raise ValueError(f"no minimum-time motion from {start.tolist()} to {goal.tolist()}: {plan.message}")
    trajectory = plan.trajectory()
    grid = _grid(plan.duration, dt)
    point = trajectory.at(grid)
    offsets = (np.arange(HOLD_SAMPLES) + 0.5) * dt / HOLD_SAMPLES
    inside = trajectory.at((grid[:-1, None] + offsets[None, :]).ravel())
    columns = [list(a.T) for a in (inside.q, inside.qd, inside.qdd)]
    terms = formulas.inverse_dynamics(robot.params, *columns, formulas.NUMPY)
    if friction > 0.0:
        from puma_gym.planning.point_to_point import FRICTION_SMOOTHING

        losses = formulas.joint_friction(robot.params, columns[1], friction, FRICTION_SMOOTHING, formulas.NUMPY)
        terms = [t + f for t, f in zip(terms, losses)]
    torque = np.stack(np.broadcast_arrays(*terms), axis=1)
    feedforward = torque.reshape(len(grid) - 1, HOLD_SAMPLES, 3).mean(axis=1)
    return Motion(point.q, point.qd, point.qdd, feedforward, plan.duration)


@functools.lru_cache(maxsize=256)
def _fastest_cubic_duration(params: PumaParameters, start: tuple, goal: tuple) -> float:
    from puma_gym.planning import fastest_feasible_cubic

    return fastest_feasible_cubic(
        Puma.from_parameters(params),
        np.array(start),
        np.array(goal),
        torque_margin=TRACKING_HEADROOM,
        velocity_limits=False,
    )


def _key(q: np.ndarray) -> tuple[float, ...]:
    return tuple(np.asarray(q, dtype=float).tolist())


class GoalPolicy(PredictsTorque):
    """A motion planned from each episode's start to its goal, tracked on the control grid.

    ``predict`` follows SB3 (one observation (16,) or a batch (n, 16) of the minimum-time task;
    float32 actions in [-1, 1]); ``predict_torque`` also returns the torque asked for before the
    motors clip it, N m. Its plans are its memory (``puma_gym.baselines.protocol``'s convention),
    one per row, kept in the policy: a row plans afresh where it begins an episode (its
    ``episode_start`` is set, or ``clock`` says so: the time elapsed reads 0), where its goal
    changes, and on a batch of another size (a row that never saw its start plans from where it
    is). It returns the ``state`` it was given.

    Args:
        robot: the nominal model the planner and the controller believe in.
        dt: the env's control period, s.
        plan: builds the episode's ``Motion`` from (robot, start, goal, dt).
        controller: tracks the motion with its own feedforward (``JointPD``, ``ComputedTorque``);
            None: the motion's zero-order-hold feedforward plus a computed-torque feedback, the
            sum clipped to the torque limits (so the policy never asks for more than the motors give).
        clock: where the observation keeps the time (the objective's ``Clock``); None: the
            minimum-time objective's.

    If ``plan`` raises ``ValueError`` (no motion within its limits: a goal the nominal motors can
    barely hold, say), the row tracks the computeTf cubic instead, and ``plan_failure`` keeps the
    reason: the policy never stops an episode with a traceback.
    """

    def __init__(
        self,
        robot: Puma,
        dt: float,
        plan: MotionBuilder,
        controller: Controller | None = None,
        clock: Clock | None = None,
    ) -> None:
        self.robot, self.dt, self.plan, self.controller = robot, float(dt), plan, controller
        self.clock = observation_clock(GOAL_OBSERVATION_SIZE) if clock is None else clock
        self.torque_limits = robot.torque_limits
        self._limits = self.torque_limits.tolist()
        self._motions: list[tuple[Motion, int, np.ndarray] | None] = []  # per row: motion, its first step, goal
        self._clock = np.zeros(0)  # per row: the time it last observed, s (NaN: none)
        self.plan_failure: str | None = None

    def __repr__(self) -> str:
        tracker = "feedforward + feedback" if self.controller is None else type(self.controller).__name__
        return f"GoalPolicy({self.plan.__name__}, {tracker})"

    def predict_torque(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any, np.ndarray]:
        """``predict``'s action and state, and the torque asked for, (3,) or (n, 3) N m."""
        batch, single = check_rows(observation, "observation", GOAL_OBSERVATION_SIZE)
        if not np.all(np.isfinite(batch)):
            raise ValueError("observation must be finite")
        if len(self._motions) != len(batch):
            self._start_rows(len(batch))
        starts = episode_starts(self.clock, batch, self._clock, episode_start)
        self._clock = clock_readings(self.clock, batch)
        torques = np.array([self._torque(i, row, bool(starts[i])) for i, row in enumerate(batch)])
        actions = np.clip(torques / self.torque_limits, -1.0, 1.0).astype(np.float32)
        return (actions[0], state, torques[0]) if single else (actions, state, torques)

    def _start_rows(self, count: int) -> None:
        """Forget every row's memory: ``count`` rows, none with a plan or a last time."""
        self._motions = [None] * count
        self._clock = np.full(count, np.nan)

    def _torque(self, row: int, values: np.ndarray, started: bool) -> list[float]:
        k = round(values[_TIME] / self.dt)
        if self._needs_plan(row, values, started):
            self._plan_row(row, values, k)
        return self._track(row, values, k)

    def _needs_plan(self, row: int, values: np.ndarray, started: bool) -> bool:
        """Whether ``row`` plans afresh: it begins an episode (``started``), has no plan or a new goal."""
        held = self._motions[row]
        return started or held is None or not np.array_equal(held[2], values[_GOAL])

    def _plan_row(self, row: int, values: np.ndarray, k: int) -> None:
        """Plans ``row``'s motion from its observed q to its goal, starting at control step k."""
        q, goal = values[_Q], values[_GOAL]
        try:
            motion = self.plan(self.robot, q.copy(), goal.copy(), self.dt)
        except ValueError as error:
            self.plan_failure = str(error)
            motion = computetf_cubic(self.robot, q.copy(), goal.copy(), self.dt)
        self._motions[row] = (motion, k, goal.copy())

    def _track(self, row: int, values: np.ndarray, k: int) -> list[float]:
        """The torque at control step k that tracks ``row``'s motion, N m, clipped to the limits."""
        motion, first, _ = self._motions[row]
        position, velocity, acceleration = motion.at_step(k - first)
        q, qd = values[_Q].tolist(), values[_QD].tolist()
        if self.controller is not None:
            return self.controller.torque_values(q, qd, position, velocity, acceleration)
        command = [-FEEDBACK_KP * (q[i] - position[i]) - FEEDBACK_KV * (qd[i] - velocity[i]) for i in range(3)]
        params = self.robot.params
        if motion.feedforward is not None and k - first < len(motion.feedforward):
            feedback = formulas.matvec_3x3(formulas.mass_matrix(params, q, formulas.MATH), command)
            tau = [f + b for f, b in zip(motion.feedforward[k - first].tolist(), feedback)]
        else:  # past the plan (or without a feedforward): computed torque on the reference
            command = [a + c for a, c in zip(acceleration, command)]
            tau = formulas.inverse_dynamics(params, q, qd, command, formulas.MATH)
        return [min(limit, max(-limit, t)) for t, limit in zip(tau, self._limits)]
