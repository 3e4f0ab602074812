"""One episode of a policy on a task, recorded: what the evaluation engine, the figures and the videos share.

``run_spec`` makes the env of an ``EpisodeSpec`` (a task, the kwargs of its condition and bank
split, its reset seed and options), rolls the policy out with SB3's ``predict`` protocol (state
and episode_start threaded through for stateful policies) and records states, references,
torques and the task's tracking error, and for the minimum-time task the optimum and the time to
the goal. ``run_specs`` does the same for many episodes of one task and kwargs on the task's
native vector env, each arm with its own seed and reset options; both run one recording loop
(``_record``). ``run_episode`` is ``run_spec`` by the task's name, a condition's and a seed. A task
is a registered id or one of ``TASK_VARIANTS`` (an id with keyword arguments, named ``<id>/<variant>``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from puma_gym.baselines import TorquePolicy, make_policy
from puma_gym.baselines.protocol import ReportsFallbacks
from puma_gym.evaluation.protocols import CONDITIONS, EpisodeSpec, condition_episode
from puma_gym.registration import ENV_IDS, REGISTRATIONS, Registration
from puma_gym.tasks.objectives import Objective

# Tasks beyond the registered ids: an id with keyword arguments. The circle with its reference at
# the torque limits shows what each controller does when the reference uses the whole budget.
TASK_VARIANTS = {"PumaCircle-v0/min_time": ("PumaCircle-v0", {"profile": "min_time", "laps": 3})}
TASK_NAMES = (*ENV_IDS, *TASK_VARIANTS)  # the built-in ones; task_names() adds the tasks registered since
ERROR_SCALE = {"mm": 1e3, "mrad": 1e3}  # SI (m, rad) to the reported unit
# A demanded torque counts as saturated beyond its limit by more than this fraction (round-off);
# a joint is at its limit within this many rad of it (MuJoCo's limit constraint acts there).
SATURATION_TOLERANCE = 1e-9
JOINT_LIMIT_BAND = 1e-3


def task_names() -> tuple[str, ...]:
    """Every task name: the registered ids (with those of ``register_task``) and ``TASK_VARIANTS``."""
    return (*REGISTRATIONS, *TASK_VARIANTS)


def resolve_task(task: str) -> tuple[str, dict[str, Any]]:
    """(env id, kwargs) of a task name: a registered id, or a ``TASK_VARIANTS`` name."""
    if task in TASK_VARIANTS:
        env_id, kwargs = TASK_VARIANTS[task]
        return env_id, dict(kwargs)
    if task in REGISTRATIONS:
        return task, {}
    raise ValueError(f"task must be one of {list(task_names())}, got {task!r}")


def registration(task: str) -> Registration:
    """The registration of a task name (a variant's is its id's)."""
    return REGISTRATIONS[resolve_task(task)[0]]


def task_objective(task: str) -> Objective:
    """The objective of a task name: what its episodes record and its tables show."""
    return registration(task).objective


def error_metric(task: str) -> tuple[str, str]:
    """(info key, display unit) of the tracking error of a task name (the minimum-time task's is the
    distance to the goal in joint space)."""
    entry = registration(task)
    return entry.error_key, entry.error_unit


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
    error: np.ndarray  # (N,) the task's tracking error (m or rad, its registration's error_key)
    torque_limits: np.ndarray  # (3,) N m
    success: bool
    diverged: bool
    wall_time: float  # s, policy and env together
    optimal_time: float | None = None  # s, the minimum-time task's optimum of the plant (None for tracking tasks)
    time_to_goal: float | None = None  # s, inf without success (None for tracking tasks)
    nominal_optimal_time: float | None = None  # s, the nominal model's optimum (None for tracking tasks)
    start: np.ndarray | None = None  # (3,) rad, the joint angles at the reset (row 0 is after one step)
    joint_limits: np.ndarray | None = None  # (3, 2) rad, the model's [low, high] per joint
    index: int | None = None  # the bank's episode (a reference or a pair), None off a bank
    fallbacks: int | None = (
        None  # control steps the policy's solver failed at (its fallback law acted); None: it solves nothing
    )

    @property
    def saturated_steps(self) -> int:
        """Steps at which a joint's demanded torque was beyond its limit."""
        return int(
            np.sum(np.any(np.abs(self.demanded_torque) > self.torque_limits * (1 + SATURATION_TOLERANCE), axis=1))
        )

    @property
    def joint_limit_steps(self) -> int:
        """Steps that ended with a joint within ``JOINT_LIMIT_BAND`` of (or beyond) one of its limits."""
        if self.joint_limits is None:
            return 0
        low, high = self.joint_limits[:, 0] + JOINT_LIMIT_BAND, self.joint_limits[:, 1] - JOINT_LIMIT_BAND
        return int(np.sum(np.any((self.q <= low) | (self.q >= high), axis=1)))

    @property
    def optimality_gap(self) -> float | None:
        """time_to_goal / max(optimal_time, dt) - 1 (as the env reports it), None for tracking tasks."""
        return self._gap(self.optimal_time)

    @property
    def nominal_optimality_gap(self) -> float | None:
        """The gap against the nominal model's optimum (as the env's ``nominal_optimality_gap``)."""
        return self._gap(self.nominal_optimal_time)

    def _gap(self, optimum: float | None) -> float | None:
        if self.time_to_goal is None or optimum is None:
            return None
        dt = float(self.time[0]) if len(self.time) else 0.0
        return self.time_to_goal / max(optimum, dt) - 1.0


def _env_arguments(task: str, condition: str, kwargs: dict[str, Any]) -> tuple[str, dict[str, Any]]:
    """(env id, kwargs) of ``task`` under ``condition``, the caller's ``kwargs`` last."""
    if condition not in CONDITIONS:
        raise ValueError(f"condition must be one of {sorted(CONDITIONS)}, got {condition!r}")
    env_id, variant = resolve_task(task)
    return env_id, {**variant, **CONDITIONS[condition], **kwargs}


def make_env(task: str, condition: str = "nominal", **kwargs: Any) -> gym.Env:
    """``task`` (an env id or a ``TASK_VARIANTS`` name) under ``condition`` (a key of ``CONDITIONS``);
    ``kwargs`` go to ``gymnasium.make``. The env truncates itself at its own length."""
    env_id, arguments = _env_arguments(task, condition, kwargs)
    return gym.make(env_id, **arguments)


def _references(objective: Objective, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The joint and tool references of observations ``states`` (steps, size), where the objective
    keeps them (the minimum-time one: the goal and its tool pose); the positions of each."""
    joint, tool = (objective.observation_slices[name] for name in objective.reference_slices)
    return states[:, joint][:, :3], states[:, tool][:, :3]


def episode_length(env: gym.Env, max_steps: int | None) -> int:
    """Control steps to roll out: the env's episode, cut at ``max_steps`` if given."""
    steps = env.unwrapped.episode_steps
    return steps if max_steps is None else min(max_steps, steps)


@dataclass
class _Recording:
    """What the loop recorded, one row per control step and one column per arm (a single env is one arm)."""

    observations: np.ndarray  # (N, arms, size)
    demanded: np.ndarray  # (N, arms, 3) N m
    applied: np.ndarray  # (N, arms, 3) N m
    error: np.ndarray  # (N, arms)
    success: np.ndarray  # (N, arms) bool
    diverged: np.ndarray  # (N, arms) bool
    lengths: np.ndarray  # (arms,) the steps of each arm's episode (up to its end, or N)
    time_to_goal: np.ndarray  # (arms,) s, the last step's info["time_to_goal"], NaN where it has none
    wall_time: float  # s, policy and env together, per arm
    fallbacks: np.ndarray | None = None  # (arms,) the policy's solver fallbacks (a ReportsFallbacks), else None


def _arm_values(info: dict[str, Any], key: str, arms: int, batched: bool) -> np.ndarray:
    """``info[key]`` per arm, (arms,) float, NaN where an arm's info lacks it (a vector env's info
    holds an entry for all arms with the mask ``_key`` saying which have it)."""
    if key not in info:
        return np.full(arms, np.nan)
    if not batched:
        return np.array([info[key]], dtype=float)
    return np.where(info.get(f"_{key}", True), np.asarray(info[key], dtype=float), np.nan)


def _record(
    step: Callable[[np.ndarray], tuple],
    observation: np.ndarray,
    policy: Any,
    steps: int,
    limits: np.ndarray,
    metric: str,
    on_step: Callable[[int], None] | None = None,
) -> _Recording:
    """The recording loop, for one env (observation (size,)) and for a vector env's batch (arms, size).

    The policy sees what the env gives, so one env takes its float path and a batch its vectorised
    one, with SB3's state and episode_start threaded through; ``step`` is the env's. Each arm is
    recorded up to its episode's end; the loop stops when every arm has ended or after ``steps``.
    """
    batched = np.ndim(observation) == 2
    arms = len(observation) if batched else 1
    reports_demand = isinstance(policy, TorquePolicy)
    rows, demanded, applied, error, success, diverged, ends = ([] for _ in range(7))
    arrivals: dict[int, np.ndarray] = {}  # step: time_to_goal per arm, where the step's info has it
    ended = np.zeros(arms, dtype=bool)
    first, later = np.ones(arms, dtype=bool), np.zeros(arms, dtype=bool)  # episode_start
    state = None  # SB3's recurrent-policy protocol, for stateful policies
    start = time.perf_counter()
    for k in range(steps):
        starts = first if k == 0 else later
        # What the policy asked for before the motors clip it: a TorquePolicy returns it.
        if reports_demand:
            action, state, wanted = policy.predict_torque(observation, state, starts, deterministic=True)
        else:
            action, state = policy.predict(observation, state, starts, deterministic=True)
            wanted = np.clip(action, -1, 1) * limits
        observation, _, terminated, truncated, info = step(action)
        rows.append(observation)
        demanded.append(wanted)
        applied.append(info["torque"])
        error.append(info[metric])
        success.append(info["is_success"])
        diverged.append(info["diverged"])
        if "time_to_goal" in info:
            arrivals[k] = _arm_values(info, "time_to_goal", arms, batched)
        done = terminated | truncated
        ends.append(done)
        if on_step is not None:
            on_step(k + 1)
        if batched:
            ended |= done
            if ended.all():
                break
        elif done:
            break
    wall_time = (time.perf_counter() - start) / arms
    fallbacks = np.asarray(policy.fallback_counts()) if isinstance(policy, ReportsFallbacks) else None
    if fallbacks is not None and fallbacks.shape != (arms,):
        fallbacks = None  # a policy that reports nothing for these rows (never called on them)
    per_arm = (lambda values: np.array(values)) if batched else (lambda values: np.array(values)[:, None])
    ends = per_arm(ends)
    lengths = np.where(ends.any(axis=0), ends.argmax(axis=0) + 1, len(ends))
    time_to_goal = np.array([arrivals.get(last - 1, np.full(arms, np.nan))[arm] for arm, last in enumerate(lengths)])
    return _Recording(
        observations=per_arm(rows),
        demanded=per_arm(demanded),
        applied=per_arm(applied),
        error=per_arm(error),
        success=per_arm(success),
        diverged=per_arm(diverged),
        lengths=lengths,
        time_to_goal=time_to_goal,
        wall_time=wall_time,
        fallbacks=fallbacks,
    )


def _episodes(
    recording: _Recording,
    task: str,
    condition: str,
    policy_name: str,
    seeds: list[int],
    dt: float,
    limits: np.ndarray,
    optimal_times: np.ndarray,
    nominal_times: np.ndarray,
    first_observations: np.ndarray,
    joint_limits: np.ndarray | None = None,
    indices: Sequence[int | None] | None = None,
) -> list[Episode]:
    """Each arm's recording up to its episode's end, as an ``Episode``; ``optimal_times`` and
    ``nominal_times`` (arms,) are the reset's minimum-time optima per arm, the plant's and the
    nominal model's (NaN for a tracking task); ``first_observations`` (arms, size) the reset's
    observations; ``indices`` each arm's bank episode (None: off a bank)."""
    episodes = []
    objective = task_objective(task)
    layout = objective.observation_slices
    indices = [None] * len(seeds) if indices is None else list(indices)
    for arm, seed in enumerate(seeds):
        last = int(recording.lengths[arm])
        states = recording.observations[:last, arm]
        q_reference, x_reference = _references(objective, states)
        optimal = float(optimal_times[arm])
        # The minimum-time task's: an episode cut by max_steps before it arrived has not arrived (inf).
        arrival = float(recording.time_to_goal[arm])
        episodes.append(
            Episode(
                task=task,
                condition=condition,
                policy=policy_name,
                seed=int(seed),
                time=(np.arange(last) + 1) * dt,
                q=states[:, layout["q"]],
                q_reference=q_reference,
                x=states[:, layout["x"]],
                x_reference=x_reference,
                demanded_torque=recording.demanded[:last, arm],
                applied_torque=recording.applied[:last, arm],
                error=recording.error[:last, arm],
                torque_limits=limits,
                success=bool(recording.success[last - 1, arm]),
                diverged=bool(recording.diverged[last - 1, arm]),
                wall_time=recording.wall_time,
                optimal_time=None if math.isnan(optimal) else optimal,
                time_to_goal=None if math.isnan(optimal) else (math.inf if math.isnan(arrival) else arrival),
                nominal_optimal_time=None if math.isnan(nominal_times[arm]) else float(nominal_times[arm]),
                start=np.array(first_observations[arm, layout["q"]], dtype=float),
                joint_limits=joint_limits,
                index=indices[arm],
                fallbacks=None if recording.fallbacks is None else int(recording.fallbacks[arm]),
            )
        )
    return episodes


def run_episode(
    task: str,
    policy_name: str,
    seed: int,
    *,
    condition: str = "nominal",
    max_steps: int | None = None,
    policy: Any | None = None,
    build: Callable[[gym.Env], Any] | None = None,
    env_kwargs: dict[str, Any] | None = None,
    on_step: Callable[[gym.Env, int], None] | None = None,
    options: dict[str, Any] | None = None,
) -> Episode:
    """Roll out ``policy_name`` on ``task`` under ``condition`` from ``reset(seed=seed, options=options)``.

    ``policy`` (anything with SB3's ``predict``), or the one ``build(env)`` returns for the
    episode's env, replaces the registered one; the name then only labels the episode.
    ``env_kwargs`` go to ``gymnasium.make`` after the condition's; ``options`` to the reset (e.g. a
    goal bank's ``{"pair": k}``); ``on_step(env, k)`` is called after the reset (k = 0) and after
    every step k (to render frames, say).
    """
    spec = condition_episode(task, condition, seed, max_steps)
    spec = EpisodeSpec(task, condition, seed, None, {**spec.env_kwargs, **(env_kwargs or {})}, options, max_steps)
    return run_spec(spec, policy_name, policy=policy, build=build, on_step=on_step)


def run_spec(
    spec: EpisodeSpec,
    policy_name: str,
    *,
    policy: Any | None = None,
    build: Callable[[gym.Env], Any] | None = None,
    on_step: Callable[[gym.Env, int], None] | None = None,
) -> Episode:
    """The episode ``spec`` of ``policy_name`` (or of ``policy``, or of ``build(env)``: ``run_episode``'s)."""
    if policy is not None and build is not None:
        raise ValueError("give policy or build, not both")
    env_id, variant = resolve_task(spec.task)
    env = gym.make(env_id, **{**variant, **spec.env_kwargs})
    if policy is None:
        policy = make_policy(policy_name, env) if build is None else build(env)
    observation, reset_info = env.reset(seed=spec.seed, options=spec.options)
    steps = episode_length(env, spec.max_steps)  # after the reset: a minimum-time episode has its own length
    if on_step is not None:
        on_step(env, 0)
    robot = env.unwrapped.robot
    recording = _record(
        env.step,
        observation,
        policy,
        steps,
        robot.torque_limits,
        error_metric(spec.task)[0],
        None if on_step is None else lambda k: on_step(env, k),
    )
    env.close()
    optimal = _arm_values(reset_info, "optimal_time", 1, batched=False)
    nominal = _arm_values(reset_info, "nominal_optimal_time", 1, batched=False)
    first = np.asarray(observation)[None]
    dt = env.unwrapped.dt
    return _episodes(recording, spec.task, spec.condition, policy_name, [spec.seed], dt, robot.torque_limits,
                     optimal, nominal, first, robot.joint_limits, [spec.index])[0]  # fmt: skip


def run_specs(
    specs: Sequence[EpisodeSpec], policy_name: str, *, build: Callable[[gym.Env], Any] | None = None
) -> list[Episode]:
    """The episodes ``specs`` (one task, condition label, kwargs and cut: one ``vector_group``) as one
    ``PumaVectorEnv``, each arm from its own seed and reset options, the policy on the batch of their
    observations in one call per step. Equal to the episodes one by one to round-off.
    """
    first = specs[0]
    if any(s.vector_group != first.vector_group or s.condition != first.condition for s in specs):
        raise ValueError("a batch's episodes must share their task, condition, env kwargs and max_steps")
    env_id, variant = resolve_task(first.task)
    if not REGISTRATIONS[env_id].native_vector:
        raise ValueError(f"{first.task} has no native vector env: roll its episodes out with run_spec")
    arguments = {**variant, **first.env_kwargs}
    # One env of the task builds the policy and says its limits, dt and longest episode.
    env = gym.make(env_id, **arguments)
    policy = make_policy(policy_name, env) if build is None else build(env)
    robot, dt, steps = env.unwrapped.robot, env.unwrapped.dt, episode_length(env, first.max_steps)
    env.close()
    # One physics thread: the engine's parallelism is its worker processes, and a thread pool's sync
    # at every step costs more than it gains for the arms of a batch (osc on PumaTrack-v0).
    venv = gym.make_vec(
        env_id, num_envs=len(specs), vectorization_mode="vector_entry_point", num_threads=1, **arguments
    )
    options = [s.options for s in specs]
    observations, reset_info = venv.reset(
        seed=[int(s.seed) for s in specs], options=options if any(o is not None for o in options) else None
    )
    recording = _record(venv.step, observations, policy, steps, robot.torque_limits, error_metric(first.task)[0])
    venv.close()
    optimal = _arm_values(reset_info, "optimal_time", len(specs), batched=True)
    nominal = _arm_values(reset_info, "nominal_optimal_time", len(specs), batched=True)
    seeds = [s.seed for s in specs]
    return _episodes(recording, first.task, first.condition, policy_name, seeds, dt, robot.torque_limits, optimal,
                     nominal, observations, robot.joint_limits, [s.index for s in specs])  # fmt: skip
