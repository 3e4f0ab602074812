"""Objectives: what an episode rewards, what the policy observes, when it ends and what it reports.

An ``Objective`` is a small object with a fixed face, as panda-gym's ``Task`` is: the env hands
it the measured state (``puma_gym.tasks.measurement.Measurement``), the episode's progress and
its constants, and the objective returns the observation's entries, the reward's terms,
termination and truncation and the info entries. The env never asks what kind it runs.

Every method is written once over a backend ``ops`` (``formulas.MATH``: Python floats, one arm;
``formulas.NUMPY``: (n,) arrays, n arms), so ``PumaEnv`` and ``PumaVectorEnv`` run the same
lines. The built-in objectives are ``Tracking`` (follow the reference) and ``MinTime`` (reach the
goal and stop as fast as the motors allow); ``OBJECTIVES`` has them by name.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar, NamedTuple

import numpy as np

from puma_gym import formulas
from puma_gym.formulas import Scalar
from puma_gym.tasks.measurement import Measurement
from puma_gym.tasks.observation import (
    GOAL_OBSERVATION_SIZE,
    GOAL_OBSERVATION_SLICES,
    OBSERVATION_SIZE,
    OBSERVATION_SLICES,
    goal_observation_rows,
    observation_rows,
)
from puma_gym.trajectories import Space

if TYPE_CHECKING:
    from puma_gym.robot import Puma
    from puma_gym.tasks.episode import EpisodeReferences

# The episode's constants (Objective.episode_values), by name.
EpisodeConstants = Mapping[str, Any]


@dataclass(frozen=True)
class RewardSettings:
    """What an objective reads of the env it runs in.

    Attributes:
        dt: the control period, s.
        tracking_weight, velocity_weight, control_weight: the tracking reward's weights.
        tracking_scale, velocity_scale: normalisers of the error and of its rate, in the error
            space's units (m or rad, per s).
    """

    dt: float
    tracking_weight: float = 1.0
    velocity_weight: float = 0.1
    control_weight: float = 0.05
    tracking_scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    velocity_scale: tuple[float, float, float] = (1.0, 1.0, 1.0)


class Progress(NamedTuple):
    """How far an episode is: control steps taken, the episode's length in control steps (ints for
    one arm, (n,) int arrays for a batch) and the success rule's memory after this step (its
    ``update``'s; e.g. ``SettleAtGoal``'s is when the current stay at the goal began, s)."""

    steps: Scalar
    episode_steps: Scalar
    memory: Scalar = 0.0


class Clock(NamedTuple):
    """Where an objective's observation keeps the episode's time and which way it runs: what a policy
    with memory reads to tell that an episode began when its caller does not say so
    (``puma_gym.baselines.protocol``).

    ``entry``: the time's index in the observation (s); ``runs``: +1 for the time elapsed, -1 for the
    time left; ``start``: what it reads at every reset, where that is the same for every episode (the
    time elapsed: 0; the time left starts at the episode's length, None).
    """

    entry: int
    runs: int
    start: float | None = None

    def starts(self, last: np.ndarray, observations: np.ndarray) -> np.ndarray:
        """(n,) bools: the rows of ``observations`` (n, size) that began an episode since ``last`` (n,),
        each row's time at its previous observation (NaN: none): where the time ran backwards (the
        time left jumps up at a reset) or reads ``start``. The same time twice is the same episode."""
        now = np.asarray(observations, dtype=np.float64)[:, self.entry]
        began = self.runs * (now - np.asarray(last, dtype=np.float64)) < 0.0  # False against NaN
        return began | (now == self.start) if self.start is not None else began


class Metric(NamedTuple):
    """An objective's headline metric: the record field a row of a table is read by, and how it is shown.

    ``name``: the field of an episode's record (``puma_gym.evaluation.summaries``) and of a summary's
    ``statistics``; ``label``: what a table calls it; ``unit``: its display unit, None for the task's
    error unit (its registration's ``error_unit``, mm or mrad, in which the record already is);
    ``scale``: the record's value to the display unit (a gap is a fraction, shown in %).
    """

    name: str
    label: str
    unit: str | None = None
    scale: float = 1.0

    def show(self, value: float) -> str:
        """``value`` (the record's) in the display unit: a signed percentage, or three decimals."""
        if self.unit == "%":
            return f"{self.scale * value:+.1f} %" if math.isfinite(value) else "inf"
        return f"{self.scale * value:.3f}"


class Objective:
    """The face every objective has. Subclass it, set the class attributes, override the methods.

    Class attributes: ``name`` (what policies, docs and the registry call it),
    ``observation_size``, ``reward_terms`` (``info["reward_<term>"]``; the reward is their sum),
    ``clock`` (the observation's time, a ``Clock``; None if it has none).

    ``episode_values(episode, robot)`` computes the episode's constants once per reset with Python
    floats (for one arm and for N alike, so both envs see the same numbers): floats, lists of three
    floats or strings. The other methods get them back as ``values``: for a batch each float is an
    (n,) array, each list three (n,) arrays, each string an (n,) object array.

    ``settings`` (a ``RewardSettings``) is set by the env through ``configured``.

    What the layers above ask of it (they never ask its name): ``metric`` (its headline ``Metric``),
    ``columns`` (the ``Summary`` fields of its own, beside the common ones), ``record_fields`` (the
    fields of an episode's record it produces, which a scorecard row copies), ``statistics`` (the
    record fields a summary and a scorecard aggregate carry statistics of), ``aggregates`` (the
    fields of a scorecard's aggregate row of its own), ``observation_slices`` (where its
    observation keeps the arm's state) and ``reference_slices`` (the entries an episode's joint and
    tool references are read from: the references, or the goal and its pose), ``arrives`` (its
    episodes end on arriving at a goal and are scored by the time to it against an optimum, which
    the figures then show; otherwise by the tracking error along the reference).
    """

    name: ClassVar[str] = "objective"
    observation_size: ClassVar[int] = OBSERVATION_SIZE
    reward_terms: ClassVar[tuple[str, ...]] = ()
    clock: ClassVar[Clock | None] = None
    metric: ClassVar[Metric] = Metric("rms_error", "RMS")
    columns: ClassVar[tuple[str, ...]] = ()
    record_fields: ClassVar[tuple[str, ...]] = ()
    statistics: ClassVar[tuple[str, ...]] = ("success", "saturated_steps", "joint_limit_steps")
    aggregates: ClassVar[tuple[str, ...]] = ()
    observation_slices: ClassVar[Mapping[str, slice]] = OBSERVATION_SLICES
    reference_slices: ClassVar[tuple[str, str]] = ("joint_reference", "task_reference")
    arrives: ClassVar[bool] = False
    settings: RewardSettings | None = None

    def configured(self, settings: RewardSettings) -> Objective:
        """A copy of this objective that reads ``settings``."""
        configured = copy.copy(self)
        configured.settings = settings
        return configured

    # ------------------------------------------------------------ what an episode is
    def observation_rows(self, error_space: Space) -> list[tuple[str, str, str]]:
        """(description, name, unit) of every observation entry, in order."""
        raise NotImplementedError

    def episode_values(self, episode: EpisodeReferences, robot: Puma) -> dict[str, Any]:
        """The episode's constants the other methods read."""
        return {}

    def reset_info(self, episode: EpisodeReferences) -> dict[str, Any]:
        """What a reset adds to its info (numbers or strings): the episode's own info."""
        return dict(episode.info)

    # ------------------------------------------------------------ one step
    def observe(self, state: Measurement, progress: Progress, values: EpisodeConstants, ops) -> list[Scalar]:
        """The observation's entries, in ``observation_rows`` order."""
        raise NotImplementedError

    def reward(
        self,
        state: Measurement,
        action: list[Scalar],
        progress: Progress,
        success: Scalar,
        values: EpisodeConstants,
        ops,
    ) -> dict[str, Scalar]:
        """The reward's terms by name; ``action`` is what reached the motors, in [-1, 1]; ``success``
        the success rule's verdict on this step."""
        raise NotImplementedError

    def diverged_reward(self, progress: Progress, values: EpisodeConstants, ops) -> dict[str, Scalar]:
        """The terms on the step the simulation diverged on (the episode ends there): the worst
        the episode could still get, so that diverging never pays."""
        raise NotImplementedError

    def terminated(self, success: Scalar, ops) -> Scalar:
        """Whether a step's success ends the episode (divergence always does). Default: never."""
        return ops.full(False, success)

    def ended(self, success: Scalar, progress: Progress, ops) -> tuple[Scalar, Scalar]:
        """(terminated, truncated) after a step that did not diverge: truncation at the episode's length."""
        terminated = self.terminated(success, ops)
        return terminated, ops.both(ops.neither(terminated), progress.steps >= progress.episode_steps)

    def step_info(self, values: EpisodeConstants, ops) -> dict[str, Any]:
        """Entries of every step's info beyond the common ones (``common_info``)."""
        return {}

    def final_info(self, progress: Progress, values: EpisodeConstants, success: Scalar, ops) -> dict[str, Any]:
        """Entries of the info of an episode's last step (terminated, truncated or diverged)."""
        return {}


class Tracking(Objective):
    """Follow the reference: the tracking reward, both references observed, truncation at the task's length.

    reward = reward_tracking + reward_velocity + reward_control, each in [-w, 0]:
    -w_tracking tanh(|e / s_e|), -w_velocity tanh(|edot / s_v|), -w_control mean(action^2).
    """

    name = "tracking"
    observation_size = OBSERVATION_SIZE
    reward_terms = ("tracking", "velocity", "control")
    clock = Clock(OBSERVATION_SLICES["time_remaining"].start, -1)
    metric = Metric("rms_error", "RMS")
    columns = ("rms_after_start",)
    record_fields = ("unit", "rms_error", "rms_after_start", "max_error", "final_error")
    statistics = ("rms_error", "rms_after_start", "max_error", "final_error", *Objective.statistics)
    aggregates = ("unit", "rms_error", "max_error", "final_error", "rms_after_start")

    def observation_rows(self, error_space: Space) -> list[tuple[str, str, str]]:
        return observation_rows(error_space)

    def observe(self, state: Measurement, progress: Progress, values: EpisodeConstants, ops) -> list[Scalar]:
        (jq, jqd, jqdd), (tq, tqd, tqdd) = state.joint_reference, state.task_reference
        remaining = (progress.episode_steps - progress.steps) * self.settings.dt
        return [
            *state.q, *state.qd, *state.x, *state.xd, *jq, *jqd, *jqdd, *tq, *tqd, *tqdd,
            *state.error, *state.error_rate, remaining,
        ]  # fmt: skip

    def reward(
        self,
        state: Measurement,
        action: list[Scalar],
        progress: Progress,
        success: Scalar,
        values: EpisodeConstants,
        ops,
    ) -> dict[str, Scalar]:
        s = self.settings
        (e0, e1, e2), (s0, s1, s2) = state.error, s.tracking_scale
        e0, e1, e2 = e0 / s0, e1 / s1, e2 / s2
        (v0, v1, v2), (s0, s1, s2) = state.error_rate, s.velocity_scale
        v0, v1, v2 = v0 / s0, v1 / s1, v2 / s2
        a0, a1, a2 = action
        return {
            "tracking": -s.tracking_weight * ops.tanh(ops.sqrt(e0 * e0 + e1 * e1 + e2 * e2)),
            "velocity": -s.velocity_weight * ops.tanh(ops.sqrt(v0 * v0 + v1 * v1 + v2 * v2)),
            "control": -s.control_weight * ((a0 * a0 + a1 * a1 + a2 * a2) / 3.0),
        }

    def diverged_reward(self, progress: Progress, values: EpisodeConstants, ops) -> dict[str, Scalar]:
        s, like = self.settings, progress.steps
        return {
            "tracking": ops.full(-s.tracking_weight, like),
            "velocity": ops.full(-s.velocity_weight, like),
            "control": ops.full(-s.control_weight, like),
        }


class MinTime(Objective):
    """Reach the goal and stop as fast as the motors allow: -dt per step, the goal observed (no
    reference), termination on success, and the time to the goal against the episode's optimum.

    Its task's success rule waits for the arm to settle and remembers when the final stay began
    (``SettleAtGoal``, whose ``memory_is_arrival_time``): that is the time to the goal, and the steps
    spent proving the stay are refunded at termination (``reward_settle``), so a successful
    episode's return is minus the time to the goal (to round-off: a sum of -dt terms) and a truncated
    one's minus the time limit. The episode's ``info`` must hold ``optimal_time`` (s, finite and > 0:
    the optimum of the plant the episode runs) and ``plan_status``, and may hold ``nominal_optimal_time`` (the
    nominal model's); ``optimality_gap`` = time_to_goal / max(optimal_time, dt) - 1 (an episode
    cannot end before its first step), ``nominal_optimality_gap`` the same against the nominal one.
    """

    name = "min_time"
    observation_size = GOAL_OBSERVATION_SIZE
    reward_terms = ("time", "settle")
    clock = Clock(GOAL_OBSERVATION_SLICES["time_elapsed"].start, 1, 0.0)
    metric = Metric("gap", "gap", "%", 100.0)
    columns = ("optimal_time", "time_to_goal", "optimality_gap", "worst_gap", "median_gap",
               "nominal_gap", "nominal_median_gap", "nominal_worst_gap")  # fmt: skip
    record_fields = ("time_to_goal", "optimal_time", "nominal_optimal_time", "gap", "nominal_gap", "score")
    statistics = ("gap", "nominal_gap", "score", *Objective.statistics)
    aggregates = ("mean_time_to_goal", "gap", "nominal_gap")
    observation_slices = GOAL_OBSERVATION_SLICES
    reference_slices = ("goal", "goal_pose")
    arrives = True

    def observation_rows(self, error_space: Space) -> list[tuple[str, str, str]]:
        return goal_observation_rows()

    def episode_values(self, episode: EpisodeReferences, robot: Puma) -> dict[str, Any]:
        goal = episode.goal.tolist()
        kin = formulas.kinematics(robot.params, goal, formulas.MATH)
        optimum = float(episode.info["optimal_time"])
        nominal = float(episode.info.get("nominal_optimal_time", optimum))
        # A gap against an optimum of 0 (or NaN) would score a policy that does nothing: refused here.
        for name, value in (("optimal_time", optimum), ("nominal_optimal_time", nominal)):
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f'a minimum-time episode\'s info["{name}"] must be a finite time > 0 s, got {value!r}')
        return {
            "goal": goal,
            "goal_pose": [kin.tool[0], kin.tool[1], kin.alpha],
            "optimal_time": optimum,
            "nominal_optimal_time": nominal,
            "plan_status": str(episode.info["plan_status"]),
        }

    def observe(self, state: Measurement, progress: Progress, values: EpisodeConstants, ops) -> list[Scalar]:
        elapsed = progress.steps * self.settings.dt
        return [*state.q, *state.qd, *values["goal"], *state.x, *values["goal_pose"], elapsed]

    def reward(
        self,
        state: Measurement,
        action: list[Scalar],
        progress: Progress,
        success: Scalar,
        values: EpisodeConstants,
        ops,
    ) -> dict[str, Scalar]:
        dt = self.settings.dt
        settled = self._time_to_goal(progress, success, ops)
        return {"time": ops.full(-dt, state.time), "settle": ops.where(success, progress.steps * dt - settled, 0.0)}

    def diverged_reward(self, progress: Progress, values: EpisodeConstants, ops) -> dict[str, Scalar]:
        # The rest of the clock: ending the episode by diverging never pays.
        like = progress.steps
        return {"time": -self.settings.dt * (progress.episode_steps - progress.steps), "settle": ops.full(0.0, like)}

    def _time_to_goal(self, progress: Progress, success: Scalar, ops) -> Scalar:
        """When the arm arrived, s: the start of its final stay (the success rule's memory); inf without success."""
        return ops.where(success, progress.memory, math.inf)

    def terminated(self, success: Scalar, ops) -> Scalar:
        return success

    def step_info(self, values: EpisodeConstants, ops) -> dict[str, Any]:
        return {
            "optimal_time": values["optimal_time"],
            "nominal_optimal_time": values["nominal_optimal_time"],
            "plan_status": values["plan_status"],
        }

    def final_info(self, progress: Progress, values: EpisodeConstants, success: Scalar, ops) -> dict[str, Any]:
        dt = self.settings.dt
        time_to_goal = self._time_to_goal(progress, success, ops)
        return {
            "time_to_goal": time_to_goal,
            "optimality_gap": time_to_goal / ops.maximum(values["optimal_time"], dt) - 1.0,
            "nominal_optimality_gap": time_to_goal / ops.maximum(values["nominal_optimal_time"], dt) - 1.0,
        }


def common_info(state: Measurement, success: Scalar, ops) -> dict[str, Any]:
    """What every step's and reset's info holds, whatever the objective: the tool's position and
    orientation errors against the task reference (m, rad), the joint error against the joint
    reference (rad), the position reference of the error space, success, divergence and time (s)."""
    (tx, tz, talpha), (j0, j1, j2) = state.task_reference[0], state.joint_reference[0]
    q0, q1, q2 = state.q
    d0, d1, d2 = q0 - j0, q1 - j1, q2 - j2
    dx, dz = state.x[0] - tx, state.x[1] - tz
    return {
        "position_error": ops.sqrt(dx * dx + dz * dz),
        "orientation_error": abs(state.x[2] - talpha),
        "joint_error": ops.sqrt(d0 * d0 + d1 * d1 + d2 * d2),
        "reference": ops.pack(state.reference),
        "is_success": success,
        "diverged": ops.full(False, success),
        "time": state.time,
    }


def diverged_info(time: Scalar, ops) -> dict[str, Any]:
    """``common_info`` of a step that diverged: infinite errors, no reference, no success (never NaN)."""
    inf = ops.full(math.inf, time)
    return {
        "position_error": inf,
        "orientation_error": inf,
        "joint_error": inf,
        "reference": ops.pack([ops.full(0.0, time)] * 3),
        "is_success": ops.full(False, time),
        "diverged": ops.full(True, time),
        "time": time,
    }


OBJECTIVES: dict[str, Objective] = {"tracking": Tracking(), "min_time": MinTime()}


def objective_named(objective: str | Objective) -> Objective:
    """``objective`` itself, or the built-in one of that name; ValueError otherwise."""
    if isinstance(objective, Objective):
        return objective
    if isinstance(objective, str) and objective in OBJECTIVES:
        return OBJECTIVES[objective]
    raise ValueError(f"objective must be one of {sorted(OBJECTIVES)} or an Objective, got {objective!r}")


__all__ = [
    "OBJECTIVES",
    "Clock",
    "Metric",
    "MinTime",
    "Objective",
    "Progress",
    "RewardSettings",
    "Tracking",
    "common_info",
    "diverged_info",
    "objective_named",
]
