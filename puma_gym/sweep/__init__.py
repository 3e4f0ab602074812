"""Robustness sweeps: every policy against every kind of model mismatch, locally or on a Ray cluster.

``run(SweepConfig(...))`` (or ``puma-gym sweep``) is the evaluation engine's third face: a spec's
cells (conditions x tasks x policies x seeds, ``puma_gym.sweep.spec``), each an episode of the
engine scored with the comparison's metrics, run as the engine runs them (batches of the vector
env for a policy that takes them, on local worker processes or as Ray tasks) into the engine's
SQLite store, which survives a kill (a rerun does only the episodes not yet done); then the
robustness curves and the survival table beside the store.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from pathlib import Path

from puma_gym.config import option
from puma_gym.evaluation.scheduler import ENGINES
from puma_gym.evaluation.store import Store, check_writable
from puma_gym.sweep.spec import SweepSpec, default_spec, load_spec
from puma_gym.validation import check_count

EXPORTS = ("csv", "parquet")


@dataclass
class SweepConfig:
    """One sweep run: what ``puma-gym sweep`` takes as flags."""

    config: str | None = option(
        None, "a JSON or TOML file of tasks, policies, seeds and conditions or grid (default: the default grid)"
    )
    store: str = option("out/sweep/results.sqlite", "the SQLite results store (resumed if it exists)")
    workers: int = option(os.cpu_count() or 1, "worker processes (local) or CPUs of a local Ray instance")
    engine: str = option("local", "local or ray")
    address: str | None = option(None, "a Ray cluster's address (default: start a local Ray instance)")
    export: list[str] | None = option(None, "FORMAT PATH: also write the table as csv or parquet")
    plots: bool = option(True, "no figures")
    quiet: bool = option(False, "no progress bar")

    def __post_init__(self) -> None:
        self.workers = check_count(self.workers, "workers")
        if self.engine not in ENGINES:
            raise ValueError(f"engine must be one of {ENGINES}, got {self.engine!r}")
        if self.export is not None and (len(self.export) != 2 or self.export[0] not in EXPORTS):
            raise ValueError(f"export must be FORMAT PATH with FORMAT one of {EXPORTS}, got {self.export!r}")
        check_writable(self.store)

    def spec(self) -> SweepSpec:
        return default_spec() if self.config is None else load_spec(self.config)


@dataclass
class SweepResult:
    """What a run did: the store, the cells it ran now and how they ended, its wall time, its files,
    and the store's rows of its cells (those of earlier runs into the same store included)."""

    store: Path
    cells: int
    ran: int
    done: int
    failed: int
    seconds: float
    figures: list[Path]
    survival: str
    rows: list[dict] = field(default_factory=list)


def run(config: SweepConfig) -> SweepResult:
    """Run the sweep of ``config``: everything is checked before the first episode runs."""
    from puma_gym.evaluation.engine import Request
    from puma_gym.evaluation.engine import run as run_engine
    from puma_gym.evaluation.policies import REGISTERED, PolicySource
    from puma_gym.sweep.figures import plot_sweep, survival_table

    cells = config.spec().cells()
    by_policy: dict[str, list] = {}
    for cell in cells:
        by_policy.setdefault(cell.policy, []).append(cell.episode)
    requests = [Request(PolicySource(policy, REGISTERED), specs) for policy, specs in by_policy.items()]
    store = Store(config.store)
    try:
        start = time.perf_counter()
        results = run_engine(requests, config.workers, engine=config.engine, address=config.address, store=store,
                             catch=True, description="sweep", quiet=config.quiet)  # fmt: skip
        seconds = time.perf_counter() - start
        keys = {key for request in requests for key in request.record_keys()}
        rows = store.rows(keys=keys)
        figures = plot_sweep(rows, Path(config.store).parent) if config.plots else []
        survival = survival_table(rows)
        (Path(config.store).parent / "survival.md").write_text(survival + "\n")
        if config.export is not None:
            store.export(*config.export)
        return SweepResult(
            store.path, len(cells), results.ran, results.done, results.failed, seconds, figures, survival, rows
        )
    finally:
        store.close()


def report(config: SweepConfig) -> str:
    """``puma-gym sweep``: run, then say what was done and where it is."""
    result = run(config)
    lines = [
        f"{result.cells} cells in the sweep, {result.ran} run now ({result.done} done, {result.failed} failed) "
        f"in {result.seconds:.1f} s; store {result.store}",
        "",
        "largest mismatch each policy survives within the tolerance (median over seeds):",
        result.survival,
    ]
    if result.figures:
        lines += ["", "figures: " + ", ".join(str(p) for p in result.figures)]
    return "\n".join(lines)


__all__ = ["SweepConfig", "SweepResult", "run"]
