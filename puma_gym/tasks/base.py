"""Tasks as data: what an episode asks of the arm, with no Gymnasium and no simulator in it.

A ``Task`` is a reset rule (the start and the references of an episode, drawn from the env's
seeded generator), an objective (track the reference, or reach the goal in minimum time), the
space its tracking error is measured in, a success rule, a length in control steps and the
reward's default normalisers. ``PumaEnv`` runs any task; the registered ids are tasks built with
keyword arguments (``puma_gym.tasks.TASKS``).
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol

import numpy as np

from puma_gym.robot import Puma
from puma_gym.tasks.episode import EpisodeReferences, Values
from puma_gym.tasks.objectives import MinTime, Objective, Tracking, objective_named
from puma_gym.trajectories import JOINT, TASK, Space
from puma_gym.validation import Interval, is_real

# Longest episode, s: a longer reference is refused (an episode's path is sampled for drawing).
MAX_EPISODE_TIME = 600.0
# The built-in objectives' names (puma_gym.tasks.objectives has what each one is).
TRACKING = Tracking.name
MIN_TIME = MinTime.name


class SuccessRule(Protocol):
    """Whether an episode is succeeding, from its state and a memory the rule keeps per episode.

    Written once for one arm and for n (as ``puma_gym.tasks.objectives`` is): ``update`` gets the
    backend ``ops`` (``formulas.MATH`` with floats, ``formulas.NUMPY`` with (n,) arrays) and every
    joint quantity as three components. ``needs_goal``: the rule reads the episode's goal (its
    reset must draw one).
    """

    needs_goal: bool

    def initial(self) -> float:
        """The memory at the start of an episode."""
        ...

    def update(self, memory, time, error: Values, q: Values, qd: Values, goal, ops) -> tuple[Any, Any]:
        """(success so far, new memory) after a step: ``error`` in the task's error space, ``q``, ``qd``,
        ``goal`` (three components each; ``goal`` None when the rule needs none)."""
        ...


@dataclass(frozen=True)
class StayWithin:
    """Success while the tool's position error has stayed within ``tolerance`` (m) since ``settle_time`` (s).

    The memory is the worst position error seen after the settling time.
    """

    tolerance: float
    settle_time: float
    needs_goal: ClassVar[bool] = False

    def initial(self) -> float:
        return 0.0

    def update(self, memory, time, error, q, qd, goal, ops):
        e0, e1 = error[0], error[1]
        position = ops.sqrt(e0 * e0 + e1 * e1)
        memory = ops.where(time >= self.settle_time - 1e-12, ops.maximum(memory, position), memory)
        return memory <= self.tolerance, memory


@dataclass(frozen=True)
class ReachAndHold:
    """Success while every joint is within ``position_tolerance`` (rad) and ``velocity_tolerance``
    (rad/s) of the goal at rest. Needs no memory."""

    position_tolerance: float
    velocity_tolerance: float
    needs_goal: ClassVar[bool] = True

    def initial(self) -> float:
        return 0.0

    def update(self, memory, time, error, q, qd, goal, ops):
        (q0, q1, q2), (g0, g1, g2), (v0, v1, v2) = q, goal, qd
        far = ops.maximum(ops.maximum(abs(q0 - g0), abs(q1 - g1)), abs(q2 - g2))
        fast = ops.maximum(ops.maximum(abs(v0), abs(v1)), abs(v2))
        return ops.both(far <= self.position_tolerance, fast <= self.velocity_tolerance), memory


@dataclass(frozen=True)
class SettleAtGoal:
    """Success once every joint has stayed within ``position_tolerance`` (rad) of the goal and under
    ``velocity_tolerance`` (rad/s) for ``settle_window`` s: arrival means the arm stopped there.

    The memory is the time (s) the current stay in the band began, inf while outside it: passing
    through the band, or entering it and drifting out, starts no stay that counts. The stay's start
    is the arrival time (the standard settling time), so the window does not lengthen it.
    """

    position_tolerance: float
    velocity_tolerance: float
    settle_window: float
    needs_goal: ClassVar[bool] = True
    memory_is_arrival_time: ClassVar[bool] = True  # what the minimum-time objective reports

    def initial(self) -> float:
        return math.inf

    def update(self, memory, time, error, q, qd, goal, ops):
        (q0, q1, q2), (g0, g1, g2), (v0, v1, v2) = q, goal, qd
        far = ops.maximum(ops.maximum(abs(q0 - g0), abs(q1 - g1)), abs(q2 - g2))
        fast = ops.maximum(ops.maximum(abs(v0), abs(v1)), abs(v2))
        inside = ops.both(far <= self.position_tolerance, fast <= self.velocity_tolerance)
        memory = ops.where(inside, ops.minimum(memory, time), math.inf)
        # 1e-9 s: the clock is a sum of time steps, the window a decimal.
        return ops.both(inside, time - memory >= self.settle_window - 1e-9), memory


# reset(rng) or reset(rng, options): the env's seeded generator, and the options reset() was given.
ResetRule = Callable[..., EpisodeReferences]


@dataclass(frozen=True)
class TaskContext:
    """What a task is built for: the arm's analytic model (from the env's model file, with any
    payload), the control period in s, the model's named configurations (rad), the nominal model
    a controller designer has (the model file without payload; None: ``robot``), and what else
    makes the env's plant differ from it: the fraction of the torque limits its motors deliver,
    the documented joint friction's scale, the action delay in control steps, the payload (kg,
    already in ``robot``) and the scale of the friction outside the viscous + Coulomb model."""

    robot: Puma
    dt: float
    keyframes: dict[str, tuple[float, ...]]
    nominal_robot: Puma | None = None
    torque_limit_scale: float = 1.0
    friction_scale: float = 0.0
    action_delay: int = 0
    payload: float = 0.0
    friction_shape: float = 0.0

    @property
    def nominal(self) -> Puma:
        """The nominal model (``nominal_robot``, or ``robot`` when none was given)."""
        return self.robot if self.nominal_robot is None else self.nominal_robot


@dataclass(frozen=True)
class Task:
    """An episode's rules, everything ``PumaEnv`` needs beyond the arm.

    Attributes:
        name: the task family ("reach", "circle"), what a learned policy was trained for.
        reset: draws an episode's start and references from the env's generator.
        error_space: where the tracking error (observation, reward) is measured: ``JOINT`` or ``TASK``.
        success: the success rule (``StayWithin``, ``ReachAndHold``).
        steps: control steps in an episode; the env truncates after them.
        tracking_scale, velocity_scale: default reward normalisers of the error and its rate, in
            the error space's units.
        seed_independent: whether every reset gives the same episode (no random start or goal).
        objective: what the episode rewards, observes and reports, and when it ends: an
            ``Objective`` (``puma_gym.tasks.objectives``), or the name of a built-in one:
            "tracking" (the default: the tracking reward, the references in the observation, the
            episode runs its length) or "min_time" (-dt per step, the goal in the observation, the
            episode ends at success; ``steps`` is then the longest an episode can be).
    """

    name: str
    reset: ResetRule
    error_space: Space
    success: SuccessRule
    steps: int
    tracking_scale: tuple[float, float, float]
    velocity_scale: tuple[float, float, float]
    seed_independent: bool
    objective: Objective | str = TRACKING

    def __post_init__(self) -> None:
        object.__setattr__(self, "objective", objective_named(self.objective))  # a name becomes its object
        if isinstance(self.objective, MinTime) and not getattr(self.success, "memory_is_arrival_time", False):
            raise ValueError("a minimum-time task needs a success rule that records the arrival time (SettleAtGoal)")
        if self.error_space not in (JOINT, TASK):
            raise ValueError(f"error_space must be JOINT or TASK, got {self.error_space!r}")
        if not (isinstance(self.steps, int) and self.steps >= 1):
            raise ValueError(f"steps must be a positive number of control steps, got {self.steps!r}")

    def draw(self, rng: np.random.Generator, options: Mapping[str, Any] | None = None) -> EpisodeReferences:
        """The next episode: ``reset(rng)``, or ``reset(rng, options)`` when ``reset()`` was given options.

        Raises:
            ValueError: for options that are not a dict, or given to a task whose reset takes none.
        """
        if options is not None and not isinstance(options, Mapping):
            raise ValueError(f"reset options must be a dict (or None), got {type(options).__name__} {options!r}")
        if not options:
            return self.reset(rng)
        if len(inspect.signature(self.reset).parameters) < 2:
            given = ", ".join(sorted(map(repr, options)))
            raise ValueError(
                f"the {self.name!r} task takes no reset options (its episodes are drawn from the seed alone: "
                f"options must be None or {{}}), got {given}"
            )
        return self.reset(rng, options)


def episode_steps(duration: float, dt: float, what: str) -> int:
    """Control steps of ``dt`` s that cover ``duration`` s; ValueError beyond ``MAX_EPISODE_TIME``."""
    if duration > MAX_EPISODE_TIME:
        raise ValueError(f"{what} lasts {duration:.6g} s, longer than the longest episode, {MAX_EPISODE_TIME:g} s")
    return math.ceil(duration / dt - 1e-9)


def noisy_start(rng: np.random.Generator, start: np.ndarray, noise: float) -> np.ndarray:
    """``start`` plus seeded uniform noise of half-width ``noise`` (rad) on each joint.

    Drawn even for zero noise, so that a task's draws from the generator do not depend on it.
    """
    return start + rng.uniform(-noise, noise, size=3)


def check_reset_noise(noise: object, start: np.ndarray, joint_limits: np.ndarray) -> float:
    """``noise`` (rad) if ``start`` +- noise stays within the joint limits (3, 2), else a ValueError with the range."""
    if not (is_real(noise) and noise >= 0.0):
        raise ValueError(f"reset_noise_scale must be a number >= 0 rad, got {noise!r}")
    room = float(np.min(np.minimum(start - joint_limits[:, 0], joint_limits[:, 1] - start)))
    allowed = Interval(0, max(0.0, math.floor(room * 1e4) / 1e4), "rad")  # stated to 0.1 mrad, rounded down
    if not allowed.contains(noise):
        raise ValueError(
            f"reset_noise_scale must be in {allowed} for this task: the start {np.round(start, 4).tolist()} rad "
            f"is that far from its nearest joint limit, got {noise!r}"
        )
    return float(noise)
