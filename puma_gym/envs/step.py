"""The step of an arm after its physics, written once for one arm and for N.

A step is: check the action, command the motors (``actuation.MotorQueue``), advance the physics,
measure (``puma_gym.tasks.measurement``), judge, assemble the info. The physics is each env's own
(``mujoco.mj_step`` for one arm, ``mujoco.batch.Batch`` for N); the rest is here, over the
backend ``ops``: ``formulas.MATH`` (Python floats, one arm) or ``formulas.NUMPY`` ((n,) arrays,
n arms). ``PumaEnv.step`` and ``PumaVectorEnv.step`` call these functions in the same order, so
what an arm observes, earns and reports cannot differ between the two.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from puma_gym.envs.arm_config import ArmConfig
from puma_gym.formulas import Scalar
from puma_gym.tasks import Progress
from puma_gym.tasks.measurement import Measurement
from puma_gym.tasks.objectives import EpisodeConstants, common_info, diverged_info
from puma_gym.validation import check_triple


def checked_action(action: object) -> list[float]:
    """One arm's action as 3 floats clipped to [-1, 1]; ValueError for a wrong shape or NaN/inf."""
    a0, a1, a2 = check_triple(action, "action")
    # Finite out-of-range actions saturate, as the motors would (documented).
    return [min(1.0, max(-1.0, a0)), min(1.0, max(-1.0, a1)), min(1.0, max(-1.0, a2))]


def checked_actions(actions: object, count: int) -> np.ndarray:
    """N arms' actions (count, 3) float64 clipped to [-1, 1]; ValueError naming the arms that are not finite."""
    array = np.asarray(actions)
    shape = (count, 3)
    if array.shape != shape or array.dtype.kind not in "iuf":
        raise ValueError(f"actions must be a real array of shape {shape}, got {array.shape} {array.dtype}")
    array = array.astype(np.float64)  # a copy: the caller's actions are left as they are
    if not np.isfinite(array).all():
        bad = np.flatnonzero(~np.isfinite(array).all(axis=1))
        raise ValueError(f"actions must be finite: envs {bad.tolist()} are not")
    return np.clip(array, -1.0, 1.0, out=array)  # the same saturation as checked_action's


class Judgement(NamedTuple):
    """What the task and its objective make of a measured step.

    Attributes:
        success: whether the task's success rule holds after the step.
        progress: the step count, the episode's length and the success rule's memory after the step.
        terms: the reward's terms by name; reward: their sum.
        terminated, truncated: Gymnasium's two ends of an episode.
    """

    success: Scalar
    progress: Progress
    terms: dict[str, Scalar]
    reward: Scalar
    terminated: Scalar
    truncated: Scalar


def judge(
    config: ArmConfig,
    state: Measurement,
    command: Any,
    steps: Any,
    episode_steps: Any,
    memory: Any,
    goal: Any,
    values: EpisodeConstants,
    ops,
    measured: Any = True,
) -> Judgement:
    """Success, reward and end of the step that led to ``state``.

    Args:
        command: what reached the motors, 3 normalised torques (floats, or (n,) columns).
        steps, episode_steps: the steps taken (this one included) and the episode's length.
        memory: the success rule's memory before the step.
        goal: the episode's joint goal (3 components; zeros for a tracking task).
        values: the objective's constants of the episode.
        measured: which arms stepped and stayed finite (for N arms; one arm is judged only then):
            the others keep their memory, neither succeed nor end here.
    """
    task, objective = config.task, config.objective
    success, updated = task.success.update(memory, state.time, state.error, state.q, state.qd, goal, ops)
    if measured is not True:
        success = ops.both(success, measured)
        updated = ops.where(measured, updated, memory)
    progress = Progress(steps, episode_steps, updated)
    terms = objective.reward(state, command, progress, success, values, ops)
    terminated, truncated = objective.ended(success, progress, ops)
    if measured is not True:
        terminated, truncated = ops.both(terminated, measured), ops.both(truncated, measured)
    return Judgement(success, progress, terms, sum(terms.values()), terminated, truncated)


def step_info(
    config: ArmConfig, state: Measurement, judgement: Judgement, torque: Any, values: EpisodeConstants, ops
) -> dict[str, Any]:
    """The step's info: every reward term as ``reward_<name>``, the errors, ``is_success``,
    ``diverged`` (False), ``time``, the applied ``torque`` (N m) and the objective's own entries."""
    terms = judgement.terms
    info: dict[str, Any] = {key: terms[term] for term, key in config.reward_keys}
    info.update(common_info(state, judgement.success, ops))
    info["torque"] = torque
    info.update(config.objective.step_info(values, ops))
    return info


def diverged_step(
    config: ArmConfig, progress: Progress, values: EpisodeConstants, time: Any, torque: Any, ops
) -> tuple[dict[str, Any], Any]:
    """(info, reward) of a step whose simulation diverged: the worst reward (diverging never pays),
    infinite errors, ``diverged`` True, the last finite ``time`` and the last commanded ``torque``."""
    objective = config.objective
    worst = objective.diverged_reward(progress, values, ops)
    info: dict[str, Any] = {key: worst[term] for term, key in config.reward_keys}
    info.update(diverged_info(time, ops), torque=torque)
    info.update(objective.step_info(values, ops))
    return info, sum(worst[term] for term in objective.reward_terms)
