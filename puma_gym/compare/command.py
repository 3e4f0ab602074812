"""The comparison run as a config and a function: ``CompareConfig`` (the flags of ``puma-gym compare``),
``compare`` (the run: the engine's episodes, tables, figures, videos) and ``report`` (what it prints)."""

from __future__ import annotations

import dataclasses
import os
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from puma_gym.baselines import POLICIES
from puma_gym.compare.tables import text_table, write_tables
from puma_gym.config import option
from puma_gym.evaluation.engine import Request, run
from puma_gym.evaluation.policies import REGISTERED, PolicySource
from puma_gym.evaluation.protocols import CONDITIONS, OVERVIEW, OVERVIEW_REFERENCES, EpisodeSpec, condition_episode
from puma_gym.evaluation.summaries import Summary, summarize
from puma_gym.rollout import Episode, make_env, resolve_task, task_names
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


def default_policies() -> list[str]:
    """The registered policies that can run here (a learned one needs the rl extra and its model)."""
    return [name for name, spec in POLICIES.items() if spec.available()]


def unavailable_policies() -> dict[str, str]:
    """The registered policies that cannot run here, each with why (a learned one without the rl extra)."""
    reasons = {name: spec.why_unavailable() for name, spec in POLICIES.items()}
    return {name: reason for name, reason in reasons.items() if reason is not None}


def left_out_note() -> str | None:
    """One line naming the registered policies left out here and why, those of one reason together
    (None: every one can run)."""
    by_reason: dict[str, list[str]] = {}
    for name, reason in unavailable_policies().items():
        by_reason.setdefault(reason, []).append(name)
    if not by_reason:
        return None
    return "left out " + "; ".join(f"{', '.join(names)}: {reason}" for reason, names in by_reason.items())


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


def seed_independent(task: str) -> bool:
    """Whether ``task``'s episodes (by default) do not depend on the reset seed.

    The policies act deterministically, so such a task's seeds give bit-identical episodes.
    """
    env = make_env(task)
    independent = env.unwrapped.seed_independent
    env.close()
    return independent


@dataclass
class CompareConfig:
    """One comparison run: what ``puma-gym compare`` takes as flags."""

    tasks: list[str] | None = option(
        None,
        "env ids or variants, each from --seeds (default: the quick overview: PumaReach-v0, PumaCircle-v0 and "
        f"PumaReachMinTime-v0 once each, the first {OVERVIEW_REFERENCES} PumaTrack-v0 test references)",
    )
    policies: list[str] | None = option(None, "policy names (default: all registered that can run here)")
    conditions: list[str] = option(lambda: ["nominal", "friction"], "nominal and/or friction", factory=True)
    seeds: list[int] | None = option(None, "reset seeds of --tasks (default: 0 1 2)")
    episodes: int = option(1, "episodes per seed of --tasks (seeds s, s + 1000, ...)")
    max_steps: int | None = option(None, "cut every episode after this many steps")
    out: str = option("out/compare", "folder for comparison.csv/.md and the figures")
    jobs: int = option(min(2, os.cpu_count() or 1), "processes for the rollouts")
    plots: bool = option(
        True,
        "only the tables (by default the figures too: per task and condition an overlay of "
        "every policy, and with --tasks each policy's own nominal figure)",
    )
    video: bool = option(False, "also write a GIF per task and policy (first seed)")

    def __post_init__(self) -> None:
        if self.tasks is not None:
            self.tasks = check_names(self.tasks, task_names(), "tasks")
        unavailable = unavailable_policies()
        asked = [name for name in self.policies or () if name in unavailable]
        if asked:
            raise ValueError(f"policies {asked} cannot run here: {unavailable[asked[0]]}")
        # The quick overview leaves out the policies that solve an optimisation at every control step.
        default = [name for name in default_policies() if POLICIES[name].quick or not self.overview]
        self.policies = check_names(self.policies or default, default_policies(), "policies")
        self.conditions = check_names(self.conditions, CONDITIONS, "conditions")
        self.episodes = check_count(self.episodes, "episodes")
        self.jobs = check_count(self.jobs, "jobs")
        if self.max_steps is not None:
            self.max_steps = check_count(self.max_steps, "max_steps")
        if self.seeds is not None and not self.seeds:
            raise ValueError("seeds must name at least one seed")

    @property
    def overview(self) -> bool:
        """Whether this run is the quick overview (no --tasks)."""
        return self.tasks is None

    def specs(self) -> list[EpisodeSpec]:
        """Every episode of this run, before the policies: the overview's, or each task's seeds."""
        if self.overview:
            chosen = [s for s in OVERVIEW.episodes("test") if s.condition in self.conditions]
            return [dataclasses.replace(s, max_steps=self.max_steps) for s in chosen]
        seeds = [seed + 1000 * k for seed in (self.seeds or [0, 1, 2]) for k in range(self.episodes)]
        return [condition_episode(t, c, s, self.max_steps) for t in self.tasks for c in self.conditions for s in seeds]

    @property
    def runs(self) -> list[tuple[str, str, str, EpisodeSpec]]:
        """Every (task, condition, policy, episode) of this run, in the table's order."""
        return [
            (spec.task, spec.condition, policy, spec)
            for spec in self.specs()
            for policy in self.policies
            if POLICIES[policy].runs_on(resolve_task(spec.task)[0])
        ]


@dataclass
class Comparison:
    """What ``compare`` produced: the records and the kept episodes by (task, condition, policy), their
    summaries, the files."""

    records: dict[tuple[str, str, str], list[dict]]
    episodes: dict[tuple[str, str, str], list[Episode]]
    summaries: list[Summary]
    out: Path

    def table(self) -> str:
        return text_table(self.summaries)


def compare(config: CompareConfig, quiet: bool = True) -> Comparison:
    """Run ``config`` with the engine; write tables and figures to ``config.out``.

    A seed-independent task's seeds are rolled out once and the record reused for the others
    (relabelled with their seed); each (task, condition, policy)'s first episode is kept whole for
    the figures and the video.
    """
    runs = config.runs
    if not runs:
        raise ValueError(f"none of the policies {config.policies} is for the tasks {config.tasks}")
    independent = {task: seed_independent(task) for task in {r[0] for r in runs}} if not config.overview else {}
    groups: dict[tuple[str, str, str], list[EpisodeSpec]] = {}
    for task, condition, policy, spec in runs:
        groups.setdefault((task, condition, policy), []).append(spec)
    from puma_gym.compare.plots import plot_episode

    out = Path(config.out)
    requests = []
    for (task, condition, policy), specs in groups.items():
        unique = specs[:1] if independent.get(task) else specs
        first = [n == 0 for n in range(len(unique))]
        # Each policy's nominal figure is drawn where its episode ran (the overlays, of every policy, here).
        # The quick overview draws the overlays only: its per-policy figures would double its time.
        drawn = config.plots and condition == "nominal" and not config.overview
        path = str(out / f"{file_label(task)}_{condition}_{policy}.png") if drawn else None
        figures = [path if n == 0 else None for n in range(len(unique))]
        requests.append(Request(PolicySource(policy, REGISTERED), unique, first, figures=figures, draw=plot_episode))
    out.mkdir(parents=True, exist_ok=True)
    results = run(requests, config.jobs, description="compare", quiet=quiet)
    records, episodes = {}, {}
    for (key, specs), rows, kept in zip(groups.items(), results.records, results.kept):
        # A seed-independent task's record stands for each seed given.
        records[key] = [rows[k] if k < len(rows) else {**rows[0], "seed": spec.seed} for k, spec in enumerate(specs)]
        episodes[key] = list(kept.values())
    summaries = [summarize(records[key]) for key in groups]
    write_tables(summaries, out)
    if config.plots:
        _figures(config, episodes, out)
    if config.video:
        from puma_gym.video import record_rollout

        for task, policy in dict.fromkeys((t, p) for t, _, p in groups):
            seed = next(specs[0].seed for (t, _, p), specs in groups.items() if (t, p) == (task, policy))
            path = out / f"{file_label(task)}_{policy}.gif"
            record_rollout(task, policy, path, seed=seed, max_steps=config.max_steps)
    return Comparison(records, episodes, summaries, out)


def _figures(config: CompareConfig, episodes: dict[tuple[str, str, str], list[Episode]], out: Path) -> None:
    """Per task and condition the overlay of every policy's first episode."""
    from puma_gym.compare.plots import plot_overlay

    for task in dict.fromkeys(k[0] for k in episodes):
        for condition in config.conditions:
            firsts = [episodes[(task, condition, p)][0] for p in config.policies if episodes.get((task, condition, p))]
            if firsts:
                plot_overlay(firsts, out / f"{file_label(task)}_{condition}_overlay.png")


def report(config: CompareConfig) -> str:
    """``puma-gym compare``: run ``config`` with a progress bar; the table, where the files are and
    the run's wall time (rollouts, tables and figures; the imports before it excluded)."""
    start = time.perf_counter()
    result = compare(config, quiet=False)
    elapsed = time.perf_counter() - start
    count = sum(map(len, result.records.values()))
    what = "the quick overview (evaluate scores the full test splits)" if config.overview else "episodes"
    left_out = left_out_note()
    return (
        result.table()
        + f"\n\ntables and figures written to {result.out}/"
        + f"\n{count} episodes, their tables and figures in {elapsed:.1f} s"
        + (f"; {what}" if config.overview else "")
        + (f"\n{left_out}" if left_out else "")
    )
