"""``time_optimal_adaptive``: ``time_optimal`` that measures the friction early in its motion and replans.

``time_optimal`` plans on the nominal model, which has no friction. On a plant with friction its plan
is the wrong one: the arm falls behind it, ends off the goal and spends the last tenth of a radian
against the Coulomb friction (docs/results/min_time_headroom.md: no bounded correction of its
torque wins the time back). The control engineer's answer is to identify and replan:

1. plan and track the nominal minimum-time motion as ``time_optimal`` does;
2. over its first ``estimate_steps`` control steps, collect what the controller itself sees: the
   measured q and qd at each step and the torque it asked for in between. The nominal model
   explains ``M(q) qdd + C(q, qd) qd + G(q)`` of that torque (qdd the finite difference of qd over
   the step, the model at the step's midpoint); the rest is the joints' friction;
3. fit one number to it: the scale s of the model file's friction, ``s (b v + c tanh(qd / 0.01))``
   per joint, by least squares over the moving joints' samples. ``v`` is the speed the simulator's
   damping acts on: MuJoCo's implicit integrator applies it at the speed at the end of each physics
   step, on average half a physics step after the control step's midpoint (without that half step
   the fit reads 4 % high);
4. if the fit explains the unexplained torque (at least ``FIT_QUALITY`` of its square) with a scale
   inside the friction's range, replan the fastest motion from where the arm is, moving, to rest at
   the goal on the nominal model plus that friction, and track it with the plan's friction in the
   feedforward, as ``time_optimal_oracle`` does. Otherwise keep the first plan: the nominal plant
   (nothing to explain), or a mismatch the friction does not describe.

It is told the friction's form (the model file's viscous and Coulomb coefficients, which the
nominal model carries), not its size: the benchmark's friction axis scales exactly those
coefficients, so one number is what there is to identify. ``osc_adaptive`` (``baselines.adaptive``)
identifies each joint's two coefficients instead, which a tracking episode has seconds of motion
for; a minimum-time motion has milliseconds before replanning stops paying. The replan is solved
inside one ``predict`` (about 0.1 s of CPU): the simulation waits for it, as it waits for every
policy's plan at an episode's start, where a real 500 Hz controller would have to plan ahead.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from puma_gym.baselines.adaptive import COULOMB_WIDTH, model_torque
from puma_gym.baselines.goal_policies import TRACKING_HEADROOM, GoalPolicy, held_motion, min_time_goal_motion
from puma_gym.models import FRICTION_SCALE_RANGE
from puma_gym.robot import Puma
from puma_gym.tasks.objectives import Clock
from puma_gym.tasks.observation import GOAL_OBSERVATION_SLICES
from puma_gym.validation import check_count, check_positive

# Control steps the friction is measured over before the replan (10 ms at 500 Hz);
# studies/min_time_adaptive measures the choice on the goal bank's validation pairs.
ESTIMATE_STEPS = 5
# The share of the unexplained torque's square the friction fit must explain for a replan. Over the
# 5-step window on three bank pairs: the friction plants' fits explain 0.9996 or more; a 2 kg payload's
# or 80 % motors' at most 0.97, a 2-step delay's or 5e-4 observation noise's under 0.8 (they are not
# friction); the nominal plant's about 0.6 (there is nothing to explain).
FIT_QUALITY = 0.98
# rad/s: a joint's sample counts only if it moved at least this fast at both ends of its step, in one
# direction: a joint at rest is held by the Coulomb friction's constraint at any force within its bound.
MIN_SPEED = 0.01

_Q, _QD, _GOAL = GOAL_OBSERVATION_SLICES["q"], GOAL_OBSERVATION_SLICES["qd"], GOAL_OBSERVATION_SLICES["goal"]
_TIME = GOAL_OBSERVATION_SLICES["time_elapsed"].start


class FrictionFit(NamedTuple):
    """The least-squares friction scale: ``scale`` (unclipped; 0 with no sample), ``explained`` (the
    share of the unexplained torque's square it explains, 1 - |r - s f|^2 / |r|^2; 0 with no
    sample) and ``samples`` (the moving joints' samples it used)."""

    scale: float
    explained: float
    samples: int

    @property
    def usable(self) -> bool:
        """Whether a replan should believe it: explained to ``FIT_QUALITY``, inside the friction's range."""
        return self.explained >= FIT_QUALITY and 0.0 < self.scale <= FRICTION_SCALE_RANGE.high


def friction_fit(
    robot: Puma, q: np.ndarray, qd: np.ndarray, torque: np.ndarray, dt: float, physics_step: float
) -> FrictionFit:
    """The scale of the model file's joint friction that best explains the torque applied.

    Args:
        robot: the nominal model (its ``params`` carry the friction's coefficients).
        q, qd: (m + 1, 3) the measured state at m + 1 consecutive control steps, rad and rad/s.
        torque: (m, 3) the torque applied over each step, N m (row k between states k and k + 1).
        dt: the control step, s.
        physics_step: the simulator's step, s (the viscous term's half-step offset; 0 for a
            continuous-time plant).
    """
    window = friction_window(robot, q, qd, torque, dt, physics_step)
    r, f = window.unexplained[window.moving], window.unit[window.moving]
    power, energy = float(np.sum(f**2)), float(np.sum(r**2))
    if power == 0.0 or energy == 0.0:
        return FrictionFit(0.0, 0.0, int(window.moving.sum()))
    scale = float(np.sum(r * f)) / power
    return FrictionFit(scale, 1.0 - float(np.sum((r - scale * f) ** 2)) / energy, int(window.moving.sum()))


class FrictionWindow(NamedTuple):
    """What a window of measured control steps says about the friction, (m, 3) each, per step and joint:
    ``unexplained`` the torque the nominal model does not explain (N m), ``unit`` the model file's
    friction at the step's speeds (N m, the scale 1) and ``moving`` the samples that count (the joint
    moving one way at both ends of its step, faster than ``MIN_SPEED``)."""

    unexplained: np.ndarray
    unit: np.ndarray
    moving: np.ndarray


def friction_window(
    robot: Puma, q: np.ndarray, qd: np.ndarray, torque: np.ndarray, dt: float, physics_step: float
) -> FrictionWindow:
    """The ``FrictionWindow`` of m measured control steps (the arguments are ``friction_fit``'s)."""
    q_mid, qd_mid = (q[1:] + q[:-1]) / 2, (qd[1:] + qd[:-1]) / 2
    qdd = np.diff(qd, axis=0) / dt
    unexplained = torque - model_torque(robot, q_mid, qd_mid, qdd)
    params = robot.params
    damped = qd_mid + 0.5 * physics_step * qdd
    unit = np.array(params.friction_viscous) * damped + np.array(params.friction_coulomb) * np.tanh(
        qd_mid / COULOMB_WIDTH
    )
    moving = (np.abs(qd[1:]) > MIN_SPEED) & (np.abs(qd[:-1]) > MIN_SPEED) & (np.sign(qd[1:]) == np.sign(qd[:-1]))
    return FrictionWindow(unexplained, unit, moving)


@dataclass
class Measurements:
    """One row's episode so far: the states observed since its plan and the torques applied between."""

    q: list[np.ndarray]
    qd: list[np.ndarray]
    torque: list[list[float]] = field(default_factory=list)
    closed: bool = False  # the window is over: nothing more is collected
    fit: FrictionFit | None = None
    scale: float | None = None  # the friction scale chosen for the replan (0: none), when the window closed


class AdaptivePlanPolicy(GoalPolicy):
    """``time_optimal`` that fits the friction over its first ``estimate_steps`` control steps and
    replans the rest of the motion with it when the fit is usable (see the module). SB3's
    ``predict`` like every ``GoalPolicy``, and like it keeps its memory (plans, windows, fits) per
    row in the policy, afresh with each row's episode. Per row, in its current episode: ``fits``
    holds the ``FrictionFit`` (None before it is made; none is made for a motion shorter than the
    window) and ``replanned`` whether the motion was replanned with it.

    Args:
        robot: the nominal model.
        dt: the env's control period, s.
        physics_step: the simulator's step, s (``friction_fit``).
        estimate_steps: control steps measured before the replan, >= 1.
        clock: where the observation keeps the time (``GoalPolicy``'s).
    """

    def __init__(
        self,
        robot: Puma,
        dt: float,
        physics_step: float,
        estimate_steps: int = ESTIMATE_STEPS,
        clock: Clock | None = None,
    ) -> None:
        from puma_gym.planning.references import min_time_planner  # CasADi, when built

        super().__init__(robot, dt, min_time_goal_motion, clock=clock)
        self.physics_step = check_positive(physics_step, "physics_step")
        self.estimate_steps = check_count(estimate_steps, "estimate_steps", 1)
        self._planner = min_time_planner(robot, TRACKING_HEADROOM)  # time_optimal's, shared
        self._measured: list[Measurements | None] = []
        self.replanned: list[bool] = []

    def __repr__(self) -> str:
        return f"AdaptivePlanPolicy(time_optimal, friction fitted over {self.estimate_steps} steps, then replanned)"

    @property
    def fits(self) -> list[FrictionFit | None]:
        return [None if m is None else m.fit for m in self._measured]

    def _start_rows(self, count: int) -> None:
        super()._start_rows(count)
        self._measured = [None] * count
        self.replanned = [False] * count

    def _torque(self, row: int, values: np.ndarray, started: bool) -> list[float]:
        k = round(values[_TIME] / self.dt)
        measured = self._measured[row]
        if self._needs_plan(row, values, started) or measured is None:
            self._plan_row(row, values, k)
            measured = self._measured[row] = Measurements([values[_Q].astype(float)], [values[_QD].astype(float)])
            self.replanned[row] = False
        elif not measured.closed:
            measured.q.append(values[_Q].astype(float))
            measured.qd.append(values[_QD].astype(float))
            if len(measured.torque) == self.estimate_steps:
                measured.closed = True
                self._replan(row, values, k, measured)
        tau = self._track(row, values, k)
        if not measured.closed:
            measured.torque.append(tau)
        return tau

    def _replan(self, row: int, values: np.ndarray, k: int, measured: Measurements) -> None:
        """Replans ``row`` from its state at step k with the friction ``_friction_scale`` gives for
        ``measured``, if it gives one. A motion already over keeps its plan (no fit is made); a
        replan the planner fails keeps the first plan (the failure in ``plan_failure``)."""
        motion, first, _ = self._motions[row]
        if motion.feedforward is None or k - first >= len(motion.feedforward):
            return
        scale = self._friction_scale(row, measured)
        if scale is None:
            return
        q, qd, goal = values[_Q].astype(float), values[_QD].astype(float), values[_GOAL].astype(float)
        try:
            plan = self._planner.solve(q, goal, qd0=qd, friction_scale=scale)
            replanned = held_motion(self.robot, q, goal, plan, self.dt, scale)
        except ValueError as error:  # outside the joint limits, or no motion found: keep the first plan
            self.plan_failure = str(error)
            return
        self._motions[row] = (replanned, k, goal.copy())
        self.replanned[row] = True

    def _friction_scale(self, row: int, measured: Measurements) -> float | None:
        """The friction scale to replan ``row`` with after its window ``measured`` (None: keep the first
        plan): the least-squares fit's, if it is usable."""
        measured.fit = fit = friction_fit(*self._window(measured))
        return fit.scale if fit.usable else None

    def _window(self, measured: Measurements) -> tuple[Puma, np.ndarray, np.ndarray, np.ndarray, float, float]:
        """``friction_fit``'s (and ``friction_window``'s) arguments for a window."""
        q, qd, torque = np.array(measured.q), np.array(measured.qd), np.array(measured.torque)
        return self.robot, q, qd, torque, self.dt, self.physics_step
