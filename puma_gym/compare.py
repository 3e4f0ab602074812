"""The comparison run: every policy on every task, nominal and with joint friction, over seeds.

``compare(CompareConfig(...))`` rolls out each (task, condition, policy, seed) with
``puma_gym.rollout.run_episode``, summarises the episodes in one table (also written as CSV and
Markdown) and draws the seed report's figures (``puma_gym.compare_plots``); ``puma-gym compare``
is this function with the config's fields as its flags. The tasks are the registered ids and
``rollout.TASK_VARIANTS`` (the circle at the torque limits); the minimum-time task's rows add the
time to the goal and the optimality gap.
"""

from __future__ import annotations

import csv
import dataclasses
import math
import os
from collections.abc import Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from puma_gym.baselines import POLICIES
from puma_gym.config import option
from puma_gym.registration import REGISTRATIONS
from puma_gym.rollout import (
    CONDITIONS,
    ERROR_SCALE,
    TASK_NAMES,
    Episode,
    error_metric,
    make_env,
    resolve_task,
    run_batch,
    run_episode,
)
from puma_gym.validation import check_count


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
    # The minimum-time task's (None for tracking tasks): the mean optimum and time to the goal over
    # the episodes that arrived (s), and the mean and worst optimality gap over all (inf if one failed).
    optimal_time: float | None = None
    time_to_goal: float | None = None
    optimality_gap: float | None = None
    worst_gap: float | None = None


def summarize(episodes: Sequence[Episode]) -> Summary:
    """Aggregate the episodes of one (task, condition, policy)."""
    first = episodes[0]
    unit = error_metric(first.task)[1]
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
        **_min_time_summary(episodes),
    )


def _min_time_summary(episodes: Sequence[Episode]) -> dict[str, float | None]:
    """The minimum-time columns of a row: empty for a tracking task."""
    if episodes[0].optimality_gap is None:
        return {}
    arrived = [e.time_to_goal for e in episodes if math.isfinite(e.time_to_goal)]
    gaps = [e.optimality_gap for e in episodes]
    return {
        "optimal_time": float(np.mean([e.optimal_time for e in episodes])),
        "time_to_goal": float(np.mean(arrived)) if arrived else math.inf,
        "optimality_gap": float(np.mean(gaps)),
        "worst_gap": float(np.max(gaps)),
    }


COLUMNS = (
    ("task", "task"),
    ("condition", "condition"),
    ("policy", "policy"),
    ("rms_error", "RMS error"),
    ("max_error", "max error"),
    ("final_error", "final error"),
    ("unit", "unit"),
    ("success_rate", "success"),
    ("time_to_goal", "time to goal (s)"),
    ("optimality_gap", "gap (mean / worst)"),
    ("peak_torque", "peak |tau|/limit (sh, el, wr)"),
    ("saturated_fraction", "saturated steps"),
    ("effort", "effort (RMS tau/limit)"),
    ("wall_time", "wall time (s)"),
)


def _cell(name: str, value: object, summary: Summary) -> str:
    if name in ("time_to_goal", "optimality_gap") and value is None:
        return "-"  # a tracking task
    if name == "time_to_goal":
        return f"{value:.4f}"
    if name == "optimality_gap":
        return f"{_percent(value)} / {_percent(summary.worst_gap)}"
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


def _percent(value: float) -> str:
    return f"{100 * value:+.1f} %" if math.isfinite(value) else "inf"


def table_rows(summaries: Iterable[Summary]) -> list[list[str]]:
    return [[_cell(name, getattr(s, name), s) for name, _ in COLUMNS] for s in summaries]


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
             "saturated_fraction", "effort", "wall_time_s", "diverged",
             "optimal_time_s", "time_to_goal_s", "optimality_gap", "worst_optimality_gap"]
        )  # fmt: skip
        for s in summaries:
            minimum_time = [
                ("" if v is None else v) for v in (s.optimal_time, s.time_to_goal, s.optimality_gap, s.worst_gap)
            ]
            writer.writerow(
                [s.task, s.condition, s.policy, s.episodes, s.unit, s.rms_error, s.max_error, s.final_error,
                 s.success_rate, *s.peak_torque, s.saturated_fraction, s.effort, s.wall_time, s.diverged,
                 *minimum_time]
            )  # fmt: skip
    md_path.write_text(markdown_table(summaries) + "\n")
    return csv_path, md_path


def seed_independent(task: str) -> bool:
    """Whether ``task``'s episodes (by default) do not depend on the reset seed.

    The policies act deterministically, so such a task's seeds give bit-identical episodes.
    """
    env = make_env(task)
    independent = env.unwrapped.seed_independent
    env.close()
    return independent


# A (task, condition, policy) with at least this many seeds to roll out runs them as one batch
# (the native vector env and one predict per step): from about 8 seeds that is the faster way
# (benchmarked in tests' terms: equal episodes to round-off).
BATCH_MIN_SEEDS = 8


def run_all(
    runs: Sequence[tuple[str, str, str, int]], max_steps: int | None, jobs: int, progress=None
) -> list[Episode]:
    """The episode of every (task, condition, policy, seed), on ``jobs`` processes, in order.

    Seeds of a ``seed_independent`` task are rolled out once and the episode reused for the
    others (relabelled with their seed): the same result for a fraction of the time. A group of
    at least ``BATCH_MIN_SEEDS`` seeds of one (task, condition, policy) is rolled out as one batch
    (``rollout.run_batch``), the others one by one (``rollout.run_episode``). ``progress`` wraps
    the iterator of finished units (e.g. a tqdm bar); the episodes come back in the order of ``runs``.
    """
    progress = progress or (lambda items, total: items)
    independent = {task: seed_independent(task) for task in {run[0] for run in runs}}
    seeds: dict[tuple[str, str, str], list[int]] = {}
    for task, condition, policy, seed in runs:
        group = seeds.setdefault((task, condition, policy), [])
        if seed not in group and not (independent[task] and group):
            group.append(seed)
    units = []  # (function, args, kwargs): one episode, or one batch of a group's seeds
    for (task, condition, policy), group in seeds.items():
        if len(group) >= BATCH_MIN_SEEDS and REGISTRATIONS[resolve_task(task)[0]].native_vector:
            units.append((run_batch, (task, policy, group), {"condition": condition, "max_steps": max_steps}))
        else:
            units += [(run_episode, (task, policy, s), {"condition": condition, "max_steps": max_steps}) for s in group]
    finished: list[list[Episode]] = [[] for _ in units]
    if jobs <= 1:
        for k, (function, args, kwargs) in enumerate(progress(units, len(units))):
            finished[k] = _as_list(function(*args, **kwargs))
    else:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            futures = {pool.submit(function, *args, **kwargs): k for k, (function, args, kwargs) in enumerate(units)}
            for future in progress(as_completed(futures), len(units)):
                finished[futures[future]] = _as_list(future.result())
    rolled = {(e.task, e.condition, e.policy, e.seed): e for episodes in finished for e in episodes}
    result = []
    for task, condition, policy, seed in runs:
        key = (task, condition, policy, seed if not independent[task] else seeds[(task, condition, policy)][0])
        result.append(dataclasses.replace(rolled[key], seed=seed))
    return result


def file_label(task: str) -> str:
    """A task name as it appears in file names (a variant's "/" would be a folder)."""
    return task.replace("/", "_")


def _as_list(result: Episode | list[Episode]) -> list[Episode]:
    return result if isinstance(result, list) else [result]


def check_names(values: Sequence[str], allowed: Iterable[str], what: str) -> list[str]:
    """``values`` as a list if it is a non-empty selection of ``allowed``, else a ValueError naming ``what``."""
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
        if POLICIES[p].runs_on(resolve_task(t)[0])
        for s in seeds
    ]


@dataclass
class CompareConfig:
    """One comparison run: what ``puma-gym compare`` takes as flags."""

    tasks: list[str] | None = option(
        None, "env ids or variants (default: every id of puma_gym.ENV_IDS and the circle at the torque limits)"
    )
    policies: list[str] | None = option(None, "policy names (default: all registered that can run here)")
    conditions: list[str] = option(lambda: ["nominal", "friction"], "nominal and/or friction", factory=True)
    seeds: list[int] = option(lambda: [0, 1, 2], "reset seeds", factory=True)
    episodes: int = option(1, "episodes per seed (seeds s, s + 1000, ...)")
    max_steps: int | None = option(None, "cut every episode after this many steps")
    out: str = option("out/compare", "folder for comparison.csv/.md and the figures")
    jobs: int = option(min(2, os.cpu_count() or 1), "processes for the rollouts")
    plots: bool = option(True, "only the tables")
    video: bool = option(False, "also write a GIF per task and policy (first seed)")

    def __post_init__(self) -> None:
        self.tasks = check_names(self.tasks or list(TASK_NAMES), TASK_NAMES, "tasks")
        self.policies = check_names(self.policies or default_policies(), default_policies(), "policies")
        self.conditions = check_names(self.conditions, CONDITIONS, "conditions")
        self.episodes = check_count(self.episodes, "episodes")
        self.jobs = check_count(self.jobs, "jobs")
        if self.max_steps is not None:
            self.max_steps = check_count(self.max_steps, "max_steps")
        if not self.seeds:
            raise ValueError("seeds must name at least one seed")

    @property
    def runs(self) -> list[tuple[str, str, str, int]]:
        """Every (task, condition, policy, seed) of this run."""
        seeds = [seed + 1000 * k for seed in self.seeds for k in range(self.episodes)]
        return runs_for(self.tasks, self.conditions, self.policies, seeds)


@dataclass
class Comparison:
    """What ``compare`` produced: the episodes by (task, condition, policy), their summaries, the files."""

    episodes: dict[tuple[str, str, str], list[Episode]]
    summaries: list[Summary]
    out: Path

    def table(self) -> str:
        return text_table(self.summaries)


def compare(config: CompareConfig, progress=None) -> Comparison:
    """Run ``config``; write tables and figures to ``config.out``. ``progress`` wraps the rollouts (tqdm)."""
    from puma_gym.compare_plots import plot_episode, plot_overlay

    runs = config.runs
    if not runs:
        raise ValueError(f"none of the policies {config.policies} is for the tasks {config.tasks}")
    out = Path(config.out)
    episodes: dict[tuple[str, str, str], list[Episode]] = {}
    for episode in run_all(runs, config.max_steps, min(config.jobs, len(runs)), progress):
        episodes.setdefault((episode.task, episode.condition, episode.policy), []).append(episode)
    summaries = [summarize(group) for group in episodes.values()]
    write_tables(summaries, out)
    if config.plots:
        for task in config.tasks:
            for condition in config.conditions:
                firsts = [
                    episodes[(task, condition, p)][0] for p in config.policies if (task, condition, p) in episodes
                ]
                if not firsts:
                    continue
                label = file_label(task)
                plot_overlay(firsts, out / f"{label}_{condition}_overlay.png")
                if condition == "nominal":
                    for episode in firsts:
                        plot_episode(episode, out / f"{label}_{condition}_{episode.policy}.png")
    if config.video:
        from puma_gym.video import record_rollout

        for task, policy in sorted({(t, p) for t, _, p, _ in runs}):
            path = out / f"{file_label(task)}_{policy}.gif"
            record_rollout(task, policy, path, seed=config.seeds[0], max_steps=config.max_steps)
    return Comparison(episodes, summaries, out)
