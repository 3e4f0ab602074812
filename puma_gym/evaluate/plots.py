"""The scorecard's figure: every episode's score, sorted, beside the protocol's reference policies.

For ``min_time`` one panel per condition shows the optimality gap of each test pair (against the
plant's optimum), each policy's pairs sorted from its best to its worst, so the curves read as
"the fraction of pairs within a gap"; a pair that was not reached sits on the top edge as a cross.
For ``tracking`` one panel per task shows, per condition, each policy's episodes' RMS errors as
dots, their median as a bar across them (log scale).
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from puma_gym.evaluate.scorecard import check_comparable, protocol_objective, read_number

DPI = 110


def scorecard_figure(card: dict[str, Any], others: Sequence[dict[str, Any]] = ()) -> Figure:
    """The figure of ``card`` with the episodes of the scorecards ``others`` (the references', say) beside
    its own; a ValueError if one is of another protocol, version, split or schema version."""
    check_comparable(card, *others)
    series = {c["policy"]["label"]: c["episodes"] for c in (card, *others)}
    protocol = card["protocol"]
    min_time = protocol_objective(protocol).arrives
    panels = list(protocol["conditions"] if min_time else protocol["tasks"])
    figure = Figure(figsize=(5.5 * len(panels) + 3, 4.5), layout="constrained")
    axes = figure.subplots(1, len(panels), squeeze=False)[0]
    for ax, panel in zip(axes, panels):
        if min_time:
            _gaps(ax, [(label, [r for r in rows if r["condition"] == panel]) for label, rows in series.items()])
            ax.set(title=f"{panel}: every pair", xlabel="pairs, each policy's sorted by its gap")
            ax.set_ylabel("gap to the plant's optimum [%]")
        else:
            _errors(ax, list(protocol["conditions"]), [(label, [r for r in rows if r["task"] == panel])
                                                         for label, rows in series.items()])  # fmt: skip
            unit = next(r["unit"] for r in card["episodes"] if r["task"] == panel)
            ax.set(title=panel, ylabel=f"RMS tracking error [{unit}]", yscale="log")
        ax.grid(True, alpha=0.3)
    figure.legend(*axes[0].get_legend_handles_labels(), loc="outside right upper")
    reduced = "" if protocol["complete"] else f", the first {protocol['episodes_per_group']} of each"
    figure.suptitle(
        f"{card['policy']['label']} on {protocol['name']} v{protocol['version']} ({protocol['split']} split{reduced})"
    )
    return figure


def _gaps(ax, series: list[tuple[str, list[dict[str, Any]]]]) -> None:
    """Each policy's gaps (%) sorted, the scored one solid, references dashed; pairs not reached as
    crosses on the top edge."""
    scores = {label: np.sort([100 * read_number(r["gap"]) for r in rows]) for label, rows in series}
    finite = np.concatenate([v[np.isfinite(v)] for v in scores.values()])
    top = max(1.1 * float(np.max(finite, initial=0.0)), 10.0)
    missed = False
    for k, (label, values) in enumerate(scores.items()):
        ranks = np.arange(1, len(values) + 1)
        reached = np.isfinite(values)
        ax.plot(ranks[reached], values[reached], "-" if k == 0 else "--", marker=".", color=f"C{k}", label=label)
        if not reached.all():
            missed = True
            ax.plot(ranks[~reached], np.full((~reached).sum(), top), "x", color=f"C{k}", clip_on=False)
    ax.axhline(0.0, color="black", linewidth=0.8)
    ax.set_ylim(top=top)
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    if missed:
        ax.annotate("x: not reached (gap inf)", (0.01, 0.98), xycoords="axes fraction", va="top", fontsize=8)


def _errors(ax, conditions: list[str], series: list[tuple[str, list[dict[str, Any]]]]) -> None:
    """Per condition, each policy's episodes' RMS errors as dots and their median as a bar across
    them (the table's aggregate is the RMS over every step of them)."""
    width = 0.8 / len(series)
    for k, (label, rows) in enumerate(series):
        for c, condition in enumerate(conditions):
            values = np.array([read_number(r["rms_error"]) for r in rows if r["condition"] == condition])
            x = c - 0.4 + width * (k + 0.5)
            half = 0.4 * width
            ax.hlines(
                np.median(values), x - half, x + half, color=f"C{k}", linewidth=3, label=label if c == 0 else None
            )
            ax.plot(np.full(len(values), x), values, "o", color=f"C{k}", markersize=4, alpha=0.6)
    ax.set_xticks(range(len(conditions)), conditions)


def png_bytes(figure: Figure) -> bytes:
    """The figure as PNG bytes: written to disk only once the whole scorecard is ready."""
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=DPI)
    return buffer.getvalue()
