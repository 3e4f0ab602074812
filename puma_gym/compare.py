"""The comparison run: every policy on every task, nominal and with joint friction, over seeds.

``compare(...)`` rolls out each (task, condition, policy, seed) with the policy's
``predict(observation, deterministic=True)``, records what happened, and summarises it in one
table (also written as CSV and Markdown) and the seed report's figures (``puma_gym.compare_plots``).
"""

from __future__ import annotations

import csv
import dataclasses
import math
import time
from collections.abc import Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from puma_gym.baselines import POLICIES, make_policy
from puma_gym.envs.base import OBSERVATION_SLICES

CONDITIONS = {"nominal": {}, "friction": {"friction": True}}
# Per task: the info entry that measures its tracking error, and the unit the table uses for it.
ERROR_METRIC = {"PumaReach-v0": ("joint_error", "mrad")}
DEFAULT_ERROR_METRIC = ("position_error", "mm")
ERROR_SCALE = {"mm": 1e3, "mrad": 1e3}  # SI (m, rad) to the reported unit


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


@dataclass
class Summary:
    """One row of the comparison table (errors in the task's display unit)."""

    task: str
    condition: str
    policy: str
    episodes: int
    unit: str
    rms_error: float
    max_error: float
    final_error: float
    success_rate: float
    peak_torque: tuple[float, float, float]  # max |tau| / limit per joint, demanded torque
    saturated_fraction: float  # steps where a joint's demanded torque exceeded its limit
    effort: float  # RMS of the applied torque / limit over steps and joints
    wall_time: float  # s for all episodes of the row
    diverged: int = 0
    extra: dict = field(default_factory=dict)


def make_env(task: str, condition: str = "nominal", **kwargs: Any) -> gym.Env:
    """``task`` under ``condition`` (a key of ``CONDITIONS``) with no outer time limit: the env
    truncates itself at its own length. ``kwargs`` go to ``gymnasium.make``."""
    if condition not in CONDITIONS:
        raise ValueError(f"condition must be one of {sorted(CONDITIONS)}, got {condition!r}")
    return gym.make(task, max_episode_steps=-1, **CONDITIONS[condition], **kwargs)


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
) -> Episode:
    """Roll out ``policy_name`` on ``task`` under ``condition`` from ``reset(seed=seed)``.

    ``policy`` (anything with SB3's ``predict``) replaces the registered one; the name then only
    labels the episode.
    """
    env = make_env(task, condition)
    policy = make_policy(policy_name, env) if policy is None else policy
    limits = env.unwrapped.robot.torque_limits
    metric = ERROR_METRIC.get(task, DEFAULT_ERROR_METRIC)[0]
    steps = episode_length(env, max_steps)
    observation, _ = env.reset(seed=seed)
    rows, demanded, applied, error = [], [], [], []
    success = diverged = False
    state, episode_start = None, True  # SB3's recurrent-policy protocol, for stateful policies
    start = time.perf_counter()
    for _ in range(steps):
        action, state = policy.predict(observation, state, np.array([episode_start]), deterministic=True)
        episode_start = False
        # What the policy asked for before the motors clip it: analytic policies report it.
        wanted = getattr(policy, "last_torque", None)
        demanded.append(wanted if wanted is not None else np.clip(action, -1, 1) * limits)
        observation, _, terminated, truncated, info = env.step(action)
        rows.append(observation)
        applied.append(info["torque"])
        error.append(info[metric])
        success, diverged = info["is_success"], info["diverged"]
        if terminated or truncated:
            break
    wall_time = time.perf_counter() - start
    env.close()
    states = np.array(rows)
    return Episode(
        task=task,
        condition=condition,
        policy=policy_name,
        seed=seed,
        time=(np.arange(len(rows)) + 1) * env.unwrapped.dt,
        q=states[:, OBSERVATION_SLICES["q"]],
        q_reference=states[:, OBSERVATION_SLICES["joint_reference"]][:, :3],
        x=states[:, OBSERVATION_SLICES["x"]],
        x_reference=states[:, OBSERVATION_SLICES["task_reference"]][:, :3],
        demanded_torque=np.array(demanded),
        applied_torque=np.array(applied),
        error=np.array(error),
        torque_limits=limits,
        success=bool(success),
        diverged=bool(diverged),
        wall_time=wall_time,
    )


def summarize(episodes: Sequence[Episode]) -> Summary:
    """Aggregate the episodes of one (task, condition, policy)."""
    first = episodes[0]
    unit = ERROR_METRIC.get(first.task, DEFAULT_ERROR_METRIC)[1]
    scale = ERROR_SCALE[unit]
    finite = [e for e in episodes if not e.diverged and len(e.error)]
    errors = np.concatenate([e.error for e in finite]) if finite else np.array([math.inf])
    demanded = np.concatenate([np.abs(e.demanded_torque) / e.torque_limits for e in episodes])
    applied = np.concatenate([e.applied_torque / e.torque_limits for e in episodes])
    return Summary(
        task=first.task,
        condition=first.condition,
        policy=first.policy,
        episodes=len(episodes),
        unit=unit,
        rms_error=float(np.sqrt(np.mean(errors**2))) * scale,
        max_error=float(np.max(errors)) * scale,
        final_error=float(np.mean([e.error[-1] for e in finite])) * scale if finite else math.inf,
        success_rate=float(np.mean([e.success for e in episodes])),
        peak_torque=tuple(float(v) for v in demanded.max(axis=0)),
        saturated_fraction=float(np.mean(np.any(demanded > 1.0 + 1e-9, axis=1))),
        effort=float(np.sqrt(np.mean(applied**2))),
        wall_time=float(sum(e.wall_time for e in episodes)),
        diverged=sum(e.diverged for e in episodes),
    )


COLUMNS = (
    ("task", "task"),
    ("condition", "condition"),
    ("policy", "policy"),
    ("rms_error", "RMS error"),
    ("max_error", "max error"),
    ("final_error", "final error"),
    ("unit", "unit"),
    ("success_rate", "success"),
    ("peak_torque", "peak |tau|/limit (sh, el, wr)"),
    ("saturated_fraction", "saturated steps"),
    ("effort", "effort (RMS tau/limit)"),
    ("wall_time", "wall time (s)"),
)


def _cell(name: str, value: object) -> str:
    if name == "peak_torque":
        return " / ".join(f"{v:.2f}" for v in value)
    if name == "success_rate":
        return f"{100 * value:.0f} %"
    if name == "saturated_fraction":
        return f"{100 * value:.1f} %"
    if name in ("rms_error", "max_error", "final_error"):
        return f"{value:.3f}"
    if name in ("effort", "wall_time"):
        return f"{value:.2f}"
    return str(value)


def table_rows(summaries: Iterable[Summary]) -> list[list[str]]:
    return [[_cell(name, getattr(s, name)) for name, _ in COLUMNS] for s in summaries]


def markdown_table(summaries: Sequence[Summary]) -> str:
    header = [title for _, title in COLUMNS]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in table_rows(summaries)]
    return "\n".join(lines)


def text_table(summaries: Sequence[Summary]) -> str:
    header = [title for _, title in COLUMNS]
    rows = table_rows(summaries)
    widths = (
        [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(header)] if rows else [len(h) for h in header]
    )
    line = lambda cells: "  ".join(c.ljust(w) for c, w in zip(cells, widths))  # noqa: E731
    return "\n".join([line(header), line(["-" * w for w in widths]), *(line(r) for r in rows)])


def write_tables(summaries: Sequence[Summary], out: Path) -> tuple[Path, Path]:
    """comparison.csv (raw numbers) and comparison.md (the table as printed) in ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    csv_path, md_path = out / "comparison.csv", out / "comparison.md"
    with csv_path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(
            ["task", "condition", "policy", "episodes", "unit", "rms_error", "max_error", "final_error",
             "success_rate", "peak_torque_shoulder", "peak_torque_elbow", "peak_torque_wrist",
             "saturated_fraction", "effort", "wall_time_s", "diverged"]
        )  # fmt: skip
        for s in summaries:
            writer.writerow(
                [s.task, s.condition, s.policy, s.episodes, s.unit, s.rms_error, s.max_error, s.final_error,
                 s.success_rate, *s.peak_torque, s.saturated_fraction, s.effort, s.wall_time, s.diverged]
            )  # fmt: skip
    md_path.write_text(markdown_table(summaries) + "\n")
    return csv_path, md_path


def seed_independent(task: str) -> bool:
    """Whether ``task``'s episodes (by default) do not depend on the reset seed.

    The policies act deterministically, so such a task's seeds give bit-identical episodes.
    """
    env = gym.make(task, max_episode_steps=-1)
    independent = env.unwrapped.seed_independent
    env.close()
    return independent


def run_all(
    runs: Sequence[tuple[str, str, str, int]], max_steps: int | None, jobs: int, progress=None
) -> list[Episode]:
    """``run_episode`` for every (task, condition, policy, seed), on ``jobs`` processes, in order.

    Seeds of a ``seed_independent`` task are rolled out once and the episode reused for the
    others (relabelled with their seed): the same result for a fraction of the time.
    ``progress`` wraps the iterator of finished rollouts (e.g. a tqdm bar); the episodes come
    back in the order of ``runs``.
    """
    progress = progress or (lambda items, total: items)
    independent = {task: seed_independent(task) for task in {run[0] for run in runs}}
    source = {}  # run index -> index of the run whose rollout it reuses
    unique: list[tuple[str, str, str, int]] = []
    first: dict[tuple[str, str, str], int] = {}
    for k, (task, condition, policy, seed) in enumerate(runs):
        key = (task, condition, policy)
        if independent[task] and key in first:
            source[k] = first[key]
        else:
            first.setdefault(key, len(unique))
            source[k] = len(unique)
            unique.append((task, condition, policy, seed))
    rolled: list[Episode | None] = [None] * len(unique)
    if jobs <= 1:
        for k, (t, c, p, s) in enumerate(progress(unique, len(unique))):
            rolled[k] = run_episode(t, p, s, condition=c, max_steps=max_steps)
    else:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            futures = {
                pool.submit(run_episode, t, p, s, condition=c, max_steps=max_steps): k
                for k, (t, c, p, s) in enumerate(unique)
            }
            for future in progress(as_completed(futures), len(unique)):
                rolled[futures[future]] = future.result()
    return [dataclasses.replace(rolled[source[k]], seed=run[3]) for k, run in enumerate(runs)]


def check_names(values: Sequence[str], allowed: Iterable[str], what: str) -> list[str]:
    allowed = list(allowed)
    unknown = [v for v in values if v not in allowed]
    if unknown or not values:
        raise ValueError(f"{what} must be a non-empty selection of {allowed}, got {list(values)}")
    return list(values)


def default_policies() -> list[str]:
    """The registered policies that can run here (a learned one needs the rl extra and its model)."""
    return [name for name, spec in POLICIES.items() if spec.available()]


def runs_for(tasks: Sequence[str], conditions: Sequence[str], policies: Sequence[str], seeds: Sequence[int]):
    """Every (task, condition, policy, seed), skipping policies that are not for a task."""
    return [
        (t, c, p, s)
        for t in tasks
        for c in conditions
        for p in policies
        if POLICIES[p].tasks is None or t in POLICIES[p].tasks
        for s in seeds
    ]
