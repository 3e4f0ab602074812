"""A residual on ``time_optimal``'s plan: an agent that chooses the friction the motion is replanned with.

``docs/results/min_time_headroom.md`` measured that no bounded correction of ``time_optimal``'s
torque wins back what friction costs it: its plan drives the motors to their limits, so the arm
falls behind it and the time is lost in the plan, not in the tracking. ``time_optimal_adaptive``
(``baselines.adaptive_planning``) corrects the plan instead: it measures the first
``ESTIMATE_STEPS`` control steps, fits the friction by least squares and replans. This module
makes that decision a learned one, with the same information:

- the agent observes what the fit reads of the window (``window_features``): per joint, the
  moments of the torque the nominal model does not explain and of the model file's friction at the
  measured speeds, on the samples the fit counts;
- its action, one number in [-1, 1], is the friction scale of the replan,
  ``PLAN_SCALE_MAX * |action|``; 0 keeps the first plan, so the untrained agent (its mean
  zero-initialised by ``residual_agent.make_agent``) is exactly ``time_optimal``, as an untrained
  torque residual is its base;
- ``PlanResidualEnv`` makes one episode of the minimum-time task one agent step: the reset runs
  the window, the step replans with the action and tracks to the episode's end. Its reward is the
  episode's return (minus the time to the goal, or the time limit if the arm never arrives) over
  the first plan's duration, so goals near and far weigh alike.

The agent is not told the friction (nor its presence): it learns from the rewards of the train
pairs what scale to read from the window.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np

from puma_gym.baselines.adaptive_planning import (
    ESTIMATE_STEPS,
    AdaptivePlanPolicy,
    Measurements,
    friction_window,
)
from puma_gym.robot import Puma
from puma_gym.tasks.observation import GOAL_OBSERVATION_SLICES
from puma_gym.validation import check_count

# The largest friction scale the agent can choose: the robustness sweep's friction axis ends at 4.
PLAN_SCALE_MAX = 4.0

_Q, _QD = GOAL_OBSERVATION_SLICES["q"], GOAL_OBSERVATION_SLICES["qd"]
_PLANT_SALT = 0x504C414E  # "PLAN": mixed into a reset's seed for the plant draws


# The features' unit: the moments below are of the order of 10 at the documented friction and a
# fast motion; divided by it they are of the order of 1, where an MLP's default initialisation is at home.
FEATURE_UNIT = 10.0
FEATURE_SIZE = 6  # the agent's observation: two moments per joint, whatever the window's length


def window_features(
    robot: Puma, q: np.ndarray, qd: np.ndarray, torque: np.ndarray, dt: float, physics_step: float
) -> np.ndarray:
    """The agent's observation of a window (the arguments are ``adaptive_planning.friction_fit``'s):
    (6,) float32, per joint the window's mean of r f, then of f f, over ``FEATURE_UNIT``, where r is the
    torque the nominal model does not explain and f the model file's friction at the measured speed,
    both in units of the joint's Coulomb coefficient and zero on the samples the fit does not count.
    These are the moments a least-squares fit reads: per joint, the first over the second is that
    joint's friction scale (``friction_fit`` pools the joints in N m instead); the agent learns what
    to make of them."""
    window = friction_window(robot, q, qd, torque, dt, physics_step)
    unit = np.array(robot.params.friction_coulomb)
    counted = window.moving.astype(float)
    r, f = window.unexplained * counted / unit, window.unit * counted / unit
    moments = np.concatenate([(r * f).mean(axis=0), (f * f).mean(axis=0)])
    return (moments / FEATURE_UNIT).astype(np.float32)


def plan_friction_scale(action: Any) -> float:
    """The friction scale an action in [-1, 1] replans with, ``PLAN_SCALE_MAX * |action|`` (0: no replan).

    Symmetric, so that no half of the action space is a plateau where SAC's critic sees no slope."""
    value = float(np.asarray(action, dtype=float).reshape(-1)[0])
    if not np.isfinite(value):
        raise ValueError(f"the plan residual's action must be finite, got {value}")
    return PLAN_SCALE_MAX * min(1.0, abs(value))


class PlanResidualPolicy(AdaptivePlanPolicy):
    """``time_optimal`` whose plan is replanned after its window with the friction an agent chooses.

    SB3's ``predict`` like every ``GoalPolicy``; per row, ``scales`` holds the scale the agent chose
    in the current episode and ``replanned`` whether it replanned.

    Args:
        robot: the nominal model.
        dt: the env's control period, s.
        physics_step: the simulator's step, s (the features' viscous speed, as the fit's).
        agent: anything with SB3's ``predict(observation, deterministic=True)`` on ``window_features``
            (a batch of one), returning an action of shape (1, 1) or (1,).
        estimate_steps: control steps observed before the replan, >= 1.
    """

    def __init__(
        self, robot: Puma, dt: float, physics_step: float, agent: Any, estimate_steps: int = ESTIMATE_STEPS
    ) -> None:
        super().__init__(robot, dt, physics_step, estimate_steps)
        self.agent = agent

    def __repr__(self) -> str:
        return f"PlanResidualPolicy(time_optimal, replanned after {self.estimate_steps} steps with a learned friction)"

    @property
    def scales(self) -> list[float | None]:
        """Per row, the friction scale the agent chose in its current episode (None before its window closes)."""
        return [None if m is None else m.scale for m in self._measured]

    def features(self, measured: Measurements) -> np.ndarray:
        """The agent's observation of a closed window."""
        return window_features(*self._window(measured))

    def next_features(self, row: int, observation: np.ndarray) -> np.ndarray:
        """The observation the agent is shown if ``row``'s window closes at its next ``predict`` on
        ``observation`` (the window so far and that observation's state), without changing anything."""
        measured = self._measured[row]
        pending = Measurements(
            [*measured.q, observation[_Q].astype(float)],
            [*measured.qd, observation[_QD].astype(float)],
            list(measured.torque),
        )
        return self.features(pending)

    def plan_duration(self, row: int) -> float:
        """The duration of ``row``'s current plan, s."""
        return self._motions[row][0].duration

    def _friction_scale(self, row: int, measured: Measurements) -> float | None:
        action, _ = self.agent.predict(self.features(measured)[None], deterministic=True)
        scale = measured.scale = plan_friction_scale(action)
        return scale if scale > 0.0 else None


def plan_residual_from(agent: Any, sidecar: dict[str, Any], env: gym.Env) -> PlanResidualPolicy:
    """The ``PlanResidualPolicy`` of a loaded agent for the minimum-time ``env`` (unwrapped), as its
    sidecar (``save_agent``'s, with ``acts_on: "plan"``) says it was trained.

    Raises:
        ValueError: for an env of another task, or an agent trained with another window or range.
    """
    if not env.task.objective.arrives:
        raise ValueError(f"a plan residual acts on the minimum-time task, not the {env.task.name} task")
    steps = check_count(sidecar.get("estimate_steps", ESTIMATE_STEPS), "the sidecar's estimate_steps")
    if float(sidecar.get("plan_scale_max", PLAN_SCALE_MAX)) != PLAN_SCALE_MAX:
        raise ValueError(
            f"the model chose friction scales up to {sidecar['plan_scale_max']}, this version up to {PLAN_SCALE_MAX}"
        )
    if agent.action_space.shape != (1,):
        raise ValueError(f"the model acts with {agent.action_space.shape} entries, a plan residual with (1,)")
    if agent.observation_space.shape != (FEATURE_SIZE,):
        shape = agent.observation_space.shape
        raise ValueError(f"the model observes {shape} entries, the window's moments are ({FEATURE_SIZE},)")
    return PlanResidualPolicy(env.nominal_robot, env.dt, float(env.model.opt.timestep), agent, steps)


class _GivenAction:
    """The training env's stand-in agent: ``predict`` returns the action SAC chose for this episode."""

    def __init__(self) -> None:
        self.action = np.zeros(1, dtype=np.float32)

    def predict(self, observation: np.ndarray, deterministic: bool = True) -> tuple[np.ndarray, None]:
        return self.action[None], None


class PlanResidualEnv(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """A minimum-time env seen by the plan residual agent: one episode is one agent step.

    ``reset`` resets ``env`` (or, with ``plants``, one of ``env`` and ``plants`` drawn uniformly:
    the same task on other plants, e.g. another friction) and runs ``time_optimal`` for
    ``estimate_steps`` control steps; its observation is ``window_features`` and its info the inner
    reset's (``optimal_time`` and all).
    ``step(action)`` replans with ``plan_friction_scale(action)`` (as ``PlanResidualPolicy`` does
    with the same features) and tracks to the episode's end; it returns the episode's return over
    the first plan's duration (s / s), ``terminated`` (the agent's episode is its one decision) and
    the inner episode's last info, with ``control_steps`` (the steps it ran), ``friction_scale`` (the
    one chosen) and ``inner_terminated`` / ``inner_truncated``. An episode over within the window
    ends at the first ``step`` whatever the action.
    """

    def __init__(self, env: gym.Env, estimate_steps: int = ESTIMATE_STEPS, plants: Sequence[gym.Env] = ()) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, estimate_steps=estimate_steps)
        gym.Wrapper.__init__(self, env)
        self._plants = [env, *plants]
        self._plant_draws = np.random.default_rng()
        puma = env.unwrapped
        for other in plants:
            inner = other.unwrapped
            if (
                inner.spec.id != puma.spec.id
                or inner.dt != puma.dt
                or inner.spec.kwargs.get("bank") != puma.spec.kwargs.get("bank")
            ):
                raise ValueError(
                    "plants must be the same task as env, at the same control period, on the same bank split"
                )
        self._agent = _GivenAction()
        self.policy = PlanResidualPolicy(
            puma.nominal_robot, puma.dt, float(puma.model.opt.timestep), self._agent, estimate_steps
        )
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (FEATURE_SIZE,), np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        if seed is not None:  # the plant draws: from the seed, apart from the inner envs' own draws
            self._plant_draws = np.random.default_rng([seed, _PLANT_SALT])
        chosen = self._plants[int(self._plant_draws.integers(len(self._plants)))] if len(self._plants) > 1 else self.env
        if seed is not None:  # every plant's own draws from the seed too, not only this episode's
            for index, plant in enumerate(self._plants):
                if plant is not chosen:
                    plant.reset(seed=int(np.random.SeedSequence([seed, _PLANT_SALT, index]).generate_state(1)[0]))
        self.env = chosen
        observation, info = self.env.reset(seed=seed, options=options)
        self._return, self._steps, self._last = 0.0, 0, None
        self._observation = observation
        self._duration = None
        for _ in range(self.policy.estimate_steps):
            self._advance()
            if self._last is not None:
                break
        self._features = self.policy.next_features(0, self._observation)
        return self._features.copy(), info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        action = np.asarray(action, dtype=np.float32)
        if action.size != 1:
            raise ValueError(f"action must hold one number in [-1, 1], got shape {action.shape}")
        self._agent.action = action.reshape(1)
        while self._last is None:
            self._advance()
        terminated, truncated, info = self._last
        scales = self.policy.scales
        info = {
            **info,
            "control_steps": self._steps,
            "friction_scale": scales[0] if scales else None,
            "inner_terminated": terminated,
            "inner_truncated": truncated,
        }
        # The agent's episode is over either way: its one decision has its whole outcome, and nothing to
        # bootstrap from (a truncated inner episode is already scored at its time limit).
        return self._features.copy(), self._return / self._duration, True, False, info

    def close(self) -> None:
        for plant in self._plants:
            plant.close()

    def _advance(self) -> None:
        """One control step of the policy on the inner env; the episode's end kept in ``_last``."""
        action, _ = self.policy.predict(self._observation)
        if self._duration is None:
            self._duration = max(self.policy.plan_duration(0), self.policy.dt)
        self._observation, reward, terminated, truncated, info = self.env.step(action)
        self._return += float(reward)
        self._steps += 1
        if terminated or truncated:
            self._last = (bool(terminated), bool(truncated), info)
