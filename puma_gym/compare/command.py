"""The comparison run as a config and a function: ``CompareConfig`` (the flags of ``puma-gym compare``),
``compare`` (the run: rollouts, tables, figures, videos) and ``report`` (what the command prints)."""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from puma_gym.compare.scheduling import default_policies, run_all, runs_for
from puma_gym.compare.summaries import Summary, summarize
from puma_gym.compare.tables import text_table, write_tables
from puma_gym.config import option
from puma_gym.rollout import CONDITIONS, TASK_NAMES, Episode
from puma_gym.validation import check_count


def file_label(task: str) -> str:
    """A task name as it appears in file names (a variant's "/" would be a folder)."""
    return task.replace("/", "_")


def check_names(values: Sequence[str], allowed: Iterable[str], what: str) -> list[str]:
    """``values`` as a list if it is a non-empty selection of ``allowed``, else a ValueError naming ``what``."""
    allowed = list(allowed)
    unknown = [v for v in values if v not in allowed]
    if unknown or not values:
        raise ValueError(f"{what} must be a non-empty selection of {allowed}, got {list(values)}")
    return list(values)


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
    from puma_gym.compare.plots import plot_episode, plot_overlay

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


def _progress(items, total: int | None = None):
    """A progress bar on stderr (tqdm), quiet when stderr is not a terminal."""
    from tqdm import tqdm

    return tqdm(items, desc="compare", total=total, unit="run", disable=not sys.stderr.isatty(), leave=False)


def report(config: CompareConfig) -> str:
    """``puma-gym compare``: run ``config`` with a progress bar; the table, where the files are and
    the run's wall time (rollouts, tables and figures; the imports before it excluded)."""
    start = time.perf_counter()
    result = compare(config, progress=_progress)
    elapsed = time.perf_counter() - start
    return (
        result.table()
        + f"\n\ntables and figures written to {result.out}/"
        + f"\n{sum(map(len, result.episodes.values()))} episodes, their tables and figures in {elapsed:.1f} s"
    )
