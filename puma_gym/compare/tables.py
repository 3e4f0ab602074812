"""The comparison table: its columns, its cells as text, Markdown and CSV.

Beside the pooled figures (the RMS over every step of a row's episodes, ...), each row shows its
headline metric over its episodes (a tracking task's RMS error per episode, the minimum-time
task's gap) as the mean with its 95 % stratified-bootstrap interval and the IQM; the CSV adds
both intervals and the sample std.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Iterable, Sequence
from pathlib import Path

from puma_gym.evaluation.summaries import Summary
from puma_gym.tasks.transient import START_TRANSIENT

COLUMNS = (
    ("task", "task"),
    ("condition", "condition"),
    ("policy", "policy"),
    ("episodes", "episodes"),
    ("headline", "per episode: mean [95 % CI], IQM"),
    ("rms_error", "RMS error"),
    ("rms_after_start", f"RMS after {START_TRANSIENT:g} s"),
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


def headline(summary: Summary) -> str:
    """The row's headline metric over its episodes (its objective's: a tracking task's RMS error, the
    minimum-time task's gap): mean [95 % CI], IQM."""
    metric = summary.objective.metric
    stats = summary.statistics[metric.name]
    mean, low, high, iqm = (metric.show(v) for v in (stats.mean, *stats.mean_ci, stats.iqm))
    return f"{metric.label} {mean} [{low}, {high}], IQM {iqm}"


def _cell(name: str, value: object, summary: Summary) -> str:
    if name == "headline":
        return headline(summary)
    if name in ("time_to_goal", "optimality_gap", "rms_after_start") and value is None:
        return "-"  # a tracking task's, or a minimum-time task's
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
    if name in ("rms_error", "rms_after_start", "max_error", "final_error"):
        return f"{value:.3f}"
    if name in ("effort", "wall_time"):
        return f"{value:.2f}"
    return str(value)


def _percent(value: float) -> str:
    return f"{100 * value:+.1f} %" if math.isfinite(value) else "inf"


def table_rows(summaries: Iterable[Summary]) -> list[list[str]]:
    return [[_cell(name, getattr(s, name, None), s) for name, _ in COLUMNS] for s in summaries]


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


# The headline metric's statistics in the CSV: the tracking RMS error per episode or the gap.
STATISTICS_COLUMNS = ("headline_metric", "mean", "mean_low", "mean_high", "iqm", "iqm_low", "iqm_high", "sample_std")


def _statistics_cells(summary: Summary) -> list[object]:
    name = summary.objective.metric.name
    stats = summary.statistics[name]
    return [name, stats.mean, *stats.mean_ci, stats.iqm, *stats.iqm_ci, "" if stats.std is None else stats.std]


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
             "optimal_time_s", "time_to_goal_s", "optimality_gap", "worst_optimality_gap", "rms_error_after_start",
             *STATISTICS_COLUMNS]
        )  # fmt: skip
        for s in summaries:
            minimum_time = [
                ("" if v is None else v) for v in (s.optimal_time, s.time_to_goal, s.optimality_gap, s.worst_gap)
            ]
            writer.writerow(
                [s.task, s.condition, s.policy, s.episodes, s.unit, s.rms_error, s.max_error, s.final_error,
                 s.success_rate, *s.peak_torque, s.saturated_fraction, s.effort, s.wall_time, s.diverged,
                 *minimum_time, "" if s.rms_after_start is None else s.rms_after_start, *_statistics_cells(s)]
            )  # fmt: skip
    md_path.write_text(markdown_table(summaries) + "\n")
    return csv_path, md_path
