"""One episode of a policy on a task, recorded: what the comparison, its figures and the videos share.

``run_episode`` makes the env (a task under a condition: nominal or with the model mismatch),
rolls the policy out with SB3's ``predict`` protocol (state and episode_start threaded through
for stateful policies) and records states, references, torques and the task's tracking error,
and for the minimum-time task the optimum and the time to the goal. A task is a registered id or
one of ``TASK_VARIANTS`` (an id with keyword arguments, named ``<id>/<variant>``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from puma_gym.baselines import TorquePolicy, make_policy
from puma_gym.envs.observation import GOAL_OBSERVATION_SLICES, OBSERVATION_SLICES
from puma_gym.registration import ENV_IDS, MIN_TIME_IDS, REGISTRATIONS
from puma_gym.tasks import MIN_TIME

# A condition is env kwargs: nominal is the model the controllers know; friction adds the documented
# joint friction (friction_scale 1), which they do not model.
CONDITIONS = {"nominal": {}, "friction": {"friction_scale": 1.0}}
# Tasks beyond the registered ids: an id with keyword arguments. The circle with its reference at
# the torque limits shows what each controller does when the reference uses the whole budget.
TASK_VARIANTS = {"PumaCircle-v0/time_optimal": ("PumaCircle-v0", {"profile": "time_optimal", "laps": 3})}
TASK_NAMES = (*ENV_IDS, *TASK_VARIANTS)
# Per id: the info entry that measures its tracking error, and the unit the table uses for it
# (the minimum-time task's is the distance to the goal in joint space).
ERROR_METRIC = {"PumaReach-v0": ("joint_error", "mrad"), **{i: ("joint_error", "mrad") for i in MIN_TIME_IDS}}
DEFAULT_ERROR_METRIC = ("position_error", "mm")
ERROR_SCALE = {"mm": 1e3, "mrad": 1e3}  # SI (m, rad) to the reported unit


def resolve_task(task: str) -> tuple[str, dict[str, Any]]:
    """(env id, kwargs) of a task name: a registered id, or a ``TASK_VARIANTS`` name."""
    if task in TASK_VARIANTS:
        env_id, kwargs = TASK_VARIANTS[task]
        return env_id, dict(kwargs)
    if task in REGISTRATIONS:
        return task, {}
    raise ValueError(f"task must be one of {list(TASK_NAMES)}, got {task!r}")


def error_metric(task: str) -> tuple[str, str]:
    """(info key, display unit) of the tracking error of a task name."""
    return ERROR_METRIC.get(resolve_task(task)[0], DEFAULT_ERROR_METRIC)


@dataclass
class Episode:
    """One rollout. Arrays have one row per control step (after each step), SI units."""

    task: str
    condition: str
    policy: str
    seed: int
    time: np.ndarray  # (N,) s
    q: np.ndarray  # (N, 3) rad
    q_reference: np.ndarray  # (N, 3) rad
    x: np.ndarray  # (N, 3) tool pose, m m rad
    x_reference: np.ndarray  # (N, 3)
    demanded_torque: np.ndarray  # (N, 3) N m, the policy's torque before the motors clip it
    applied_torque: np.ndarray  # (N, 3) N m
    error: np.ndarray  # (N,) the task's tracking error (m or rad, see ERROR_METRIC)
    torque_limits: np.ndarray  # (3,) N m
    success: bool
    diverged: bool
    wall_time: float  # s, policy and env together
    optimal_time: float | None = None  # s, the minimum-time task's optimum (None for tracking tasks)
    time_to_goal: float | None = None  # s, inf without success (None for tracking tasks)

    @property
    def optimality_gap(self) -> float | None:
        """time_to_goal / max(optimal_time, dt) - 1 (as the env reports it), None for tracking tasks."""
        if self.time_to_goal is None or self.optimal_time is None:
            return None
        dt = float(self.time[0]) if len(self.time) else 0.0
        return self.time_to_goal / max(self.optimal_time, dt) - 1.0


def make_env(task: str, condition: str = "nominal", **kwargs: Any) -> gym.Env:
    """``task`` (an env id or a ``TASK_VARIANTS`` name) under ``condition`` (a key of ``CONDITIONS``);
    ``kwargs`` go to ``gymnasium.make``. The env truncates itself at its own length."""
    if condition not in CONDITIONS:
        raise ValueError(f"condition must be one of {sorted(CONDITIONS)}, got {condition!r}")
    env_id, variant = resolve_task(task)
    return gym.make(env_id, **{**variant, **CONDITIONS[condition], **kwargs})


def _references(env: gym.Env, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The joint and tool references of observations ``states`` (steps, size): the goal and its
    tool pose for the minimum-time task."""
    if env.unwrapped.task.objective == MIN_TIME:
        return states[:, GOAL_OBSERVATION_SLICES["goal"]], states[:, GOAL_OBSERVATION_SLICES["goal_pose"]]
    joint, tool = OBSERVATION_SLICES["joint_reference"], OBSERVATION_SLICES["task_reference"]
    return states[:, joint][:, :3], states[:, tool][:, :3]


def episode_length(env: gym.Env, max_steps: int | None) -> int:
    """Control steps to roll out: the env's episode, cut at ``max_steps`` if given."""
    steps = env.unwrapped.episode_steps
    return steps if max_steps is None else min(max_steps, steps)


def run_episode(
    task: str,
    policy_name: str,
    seed: int,
    *,
    condition: str = "nominal",
    max_steps: int | None = None,
    policy: Any | None = None,
    env_kwargs: dict[str, Any] | None = None,
    on_step: Callable[[gym.Env, int], None] | None = None,
) -> Episode:
    """Roll out ``policy_name`` on ``task`` under ``condition`` from ``reset(seed=seed)``.

    ``policy`` (anything with SB3's ``predict``) replaces the registered one; the name then only
    labels the episode. ``env_kwargs`` go to ``gymnasium.make``; ``on_step(env, k)`` is called
    after the reset (k = 0) and after every step k (to render frames, say).
    """
    env = make_env(task, condition, **(env_kwargs or {}))
    policy = make_policy(policy_name, env) if policy is None else policy
    reports_demand = isinstance(policy, TorquePolicy)
    limits = env.unwrapped.robot.torque_limits
    metric = error_metric(task)[0]
    observation, reset_info = env.reset(seed=seed)
    steps = episode_length(env, max_steps)  # after the reset: a minimum-time episode has its own length
    if on_step is not None:
        on_step(env, 0)
    rows, demanded, applied, error = [], [], [], []
    success = diverged = False
    state = None  # SB3's recurrent-policy protocol, for stateful policies
    start = time.perf_counter()
    for k in range(1, steps + 1):
        # What the policy asked for before the motors clip it: a TorquePolicy returns it.
        if reports_demand:
            action, state, wanted = policy.predict_torque(observation, state, np.array([k == 1]), deterministic=True)
        else:
            action, state = policy.predict(observation, state, np.array([k == 1]), deterministic=True)
            wanted = np.clip(action, -1, 1) * limits
        demanded.append(wanted)
        observation, _, terminated, truncated, info = env.step(action)
        rows.append(observation)
        applied.append(info["torque"])
        error.append(info[metric])
        success, diverged = info["is_success"], info["diverged"]
        if on_step is not None:
            on_step(env, k)
        if terminated or truncated:
            break
    wall_time = time.perf_counter() - start
    env.close()
    states = np.array(rows)
    q_reference, x_reference = _references(env, states)
    # The minimum-time task's: an episode cut by max_steps before it arrived has not arrived (inf).
    time_to_goal = info.get("time_to_goal", math.inf) if "optimal_time" in reset_info else None
    return Episode(
        task=task,
        condition=condition,
        policy=policy_name,
        seed=seed,
        time=(np.arange(len(rows)) + 1) * env.unwrapped.dt,
        q=states[:, OBSERVATION_SLICES["q"]],
        q_reference=q_reference,
        x=states[:, OBSERVATION_SLICES["x"]],
        x_reference=x_reference,
        demanded_torque=np.array(demanded),
        applied_torque=np.array(applied),
        error=np.array(error),
        torque_limits=limits,
        success=bool(success),
        diverged=bool(diverged),
        wall_time=wall_time,
        optimal_time=reset_info.get("optimal_time"),
        time_to_goal=time_to_goal,
    )


def run_batch(
    task: str, policy_name: str, seeds: list[int], *, condition: str = "nominal", max_steps: int | None = None
) -> list[Episode]:
    """``run_episode`` for many seeds at once: the seeds' envs as one ``PumaVectorEnv``, the policy on
    the batch of their observations in one call per step. Equal to the episodes one by one to
    round-off; faster once there are enough seeds to fill a batch (``compare`` decides).
    """
    from puma_gym.vector import make_vector_env

    if condition not in CONDITIONS:
        raise ValueError(f"condition must be one of {sorted(CONDITIONS)}, got {condition!r}")
    env_id, variant = resolve_task(task)
    if not REGISTRATIONS[env_id].native_vector:
        raise ValueError(f"{task} has no native vector env: roll its seeds out with run_episode")
    count = len(seeds)
    venv = make_vector_env(env_id, count, **variant, **CONDITIONS[condition])
    env = venv.unwrapped.env
    policy = make_policy(policy_name, env)
    reports_demand = isinstance(policy, TorquePolicy)
    limits = env.robot.torque_limits
    metric = error_metric(task)[0]
    steps = env.episode_steps if max_steps is None else min(max_steps, env.episode_steps)
    observations, _ = venv.reset(seed=[int(s) for s in seeds])
    rows, demanded, applied, error, success, diverged, alive = [], [], [], [], [], [], []
    running = np.ones(count, dtype=bool)  # an arm stops recording at its episode's end
    state, start = None, time.perf_counter()
    for k in range(steps):
        starts = np.full(count, k == 0)
        if reports_demand:
            actions, state, wanted = policy.predict_torque(observations, state, starts, deterministic=True)
        else:
            actions, state = policy.predict(observations, state, starts, deterministic=True)
            wanted = np.clip(actions, -1, 1) * limits
        demanded.append(wanted)
        observations, _, terminated, truncated, info = venv.step(actions)
        rows.append(observations)
        applied.append(info["torque"])
        error.append(info[metric])
        success.append(info["is_success"])
        diverged.append(info["diverged"])
        alive.append(running.copy())
        running &= ~(terminated | truncated)
        if not running.any():
            break
    wall_time = (time.perf_counter() - start) / count
    venv.close()
    states, lived = np.array(rows), np.array(alive)
    episodes = []
    for i, seed in enumerate(seeds):
        last = int(lived[:, i].sum())
        row = states[:last, i]
        episodes.append(
            Episode(
                task=task,
                condition=condition,
                policy=policy_name,
                seed=int(seed),
                time=(np.arange(last) + 1) * env.dt,
                q=row[:, OBSERVATION_SLICES["q"]],
                q_reference=row[:, OBSERVATION_SLICES["joint_reference"]][:, :3],
                x=row[:, OBSERVATION_SLICES["x"]],
                x_reference=row[:, OBSERVATION_SLICES["task_reference"]][:, :3],
                demanded_torque=np.array(demanded)[:last, i],
                applied_torque=np.array(applied)[:last, i],
                error=np.array(error)[:last, i],
                torque_limits=limits,
                success=bool(success[last - 1][i]),
                diverged=bool(diverged[last - 1][i]),
                wall_time=wall_time,
            )
        )
    return episodes
