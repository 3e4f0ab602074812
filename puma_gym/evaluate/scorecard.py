"""The scorecard: a policy's episodes on a protocol as JSON rows and aggregates, and as Markdown.

The numbers are the comparison's: each row and each aggregate is ``compare.summarize`` of the
episodes (one, or a (task, condition)'s), so a scorecard and a ``puma-gym compare`` table of the
same episodes agree to the last digit. The JSON follows ``scorecard.schema.json`` (version
``SCHEMA_VERSION``); an infinite value is the string "inf" (JSON has no infinity).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

import puma_gym
from puma_gym.compare import Summary, summarize
from puma_gym.evaluate.policies import PolicySource
from puma_gym.evaluate.protocols import EpisodeSpec, Protocol
from puma_gym.evaluate.schema import SCHEMA_VERSION
from puma_gym.rollout import Episode
from puma_gym.tasks import MIN_TIME

INFINITE = "inf"


def number(value: float) -> float | str:
    """A float as the scorecard writes it: "inf" for +inf (a NaN is a bug, not a score)."""
    if math.isnan(value):
        raise ValueError("a scorecard number is NaN")
    return INFINITE if value == math.inf else float(value)


def read_number(value: float | str) -> float:
    """``number``'s inverse."""
    return math.inf if value == INFINITE else float(value)


def episode_row(spec: EpisodeSpec, episode: Episode, objective: str) -> dict[str, Any]:
    row = {
        "task": spec.task,
        "condition": spec.condition,
        "seed": spec.seed,
        "pair": spec.pair,
        "success": bool(episode.success),
        "diverged": bool(episode.diverged),
        "steps": len(episode.time),
    }
    if objective == MIN_TIME:
        return row | {
            "time_to_goal": number(episode.time_to_goal),
            "optimal_time": float(episode.optimal_time),
            "nominal_optimal_time": float(episode.nominal_optimal_time),
            "gap": number(episode.optimality_gap),
            "nominal_gap": number(episode.nominal_optimality_gap),
        }
    summary = summarize([episode])
    return row | _errors(summary)


def _errors(summary: Summary) -> dict[str, Any]:
    return {
        "unit": summary.unit,
        "rms_error": number(summary.rms_error),
        "max_error": number(summary.max_error),
        "final_error": number(summary.final_error),
    }


def aggregate_rows(specs: Sequence[EpisodeSpec], episodes: Sequence[Episode], objective: str) -> list[dict[str, Any]]:
    """One row per (task, condition), in the protocol's order: ``summarize`` of its episodes."""
    groups: dict[tuple[str, str], list[Episode]] = {}
    for spec, episode in zip(specs, episodes):
        groups.setdefault(spec.group, []).append(episode)
    rows = []
    for (task, condition), group in groups.items():
        summary = summarize(group)
        row = {
            "task": task,
            "condition": condition,
            "episodes": summary.episodes,
            "success_rate": summary.success_rate,
            "diverged": int(summary.diverged),
        }
        if objective == MIN_TIME:
            arrived = [e.time_to_goal for e in group if math.isfinite(e.time_to_goal)]
            row |= {
                "mean_time_to_goal": summary.time_to_goal if arrived else None,
                "gap": _statistics(
                    summary.optimality_gap, summary.median_gap, summary.worst_gap, [e.optimality_gap for e in group]
                ),
                "nominal_gap": _statistics(
                    summary.nominal_gap,
                    summary.nominal_median_gap,
                    summary.nominal_worst_gap,
                    [e.nominal_optimality_gap for e in group],
                ),
            }
        else:
            row |= _errors(summary)
        rows.append(row)
    return rows


def _statistics(mean: float, median: float, worst: float, gaps: Sequence[float]) -> dict[str, float | str | None]:
    """The summary's gap statistics over every episode, and the mean over the arrivals alone (what
    the policy achieved where it did arrive; None if it arrived nowhere)."""
    arrived = [gap for gap in gaps if math.isfinite(gap)]
    return {
        "mean": number(mean),
        "median": number(median),
        "worst": number(worst),
        "arrived_mean": float(np.mean(arrived)) if arrived else None,
    }


def scorecard(
    protocol: Protocol,
    split: str,
    episodes_per_group: int | None,
    complete: bool,
    source: PolicySource,
    specs: Sequence[EpisodeSpec],
    episodes: Sequence[Episode],
    references: dict[PolicySource, Sequence[Episode]],
) -> dict[str, Any]:
    """The scorecard of ``episodes`` (one per spec of ``specs``) and the references' aggregates."""
    objective = protocol.objective
    return {
        "scorecard_version": SCHEMA_VERSION,
        "protocol": {
            "name": protocol.name,
            "version": protocol.version,
            "objective": objective,
            "split": split,
            "description": protocol.description,
            "tasks": list(protocol.tasks),
            "conditions": {name: dict(kwargs) for name, kwargs in protocol.conditions.items()},
            "episodes_per_group": episodes_per_group,
            "complete": complete,
            "source": protocol.source(split),
        },
        "package": {"name": "puma_gym", "version": puma_gym.__version__},
        "policy": source.describe(),
        "episodes": [episode_row(spec, episode, objective) for spec, episode in zip(specs, episodes)],
        "aggregates": aggregate_rows(specs, episodes, objective),
        "references": [
            {"policy": reference.describe(), "aggregates": aggregate_rows(specs, rolled, objective)}
            for reference, rolled in references.items()
        ],
    }


def _cell(value: Any, percent: bool = False) -> str:
    if value is None:
        return "-"
    if value == INFINITE:
        return "inf"
    return f"{100 * value:+.1f} %" if percent else f"{value:.3f}"


def markdown(card: dict[str, Any]) -> str:
    """The scorecard as a Markdown page: what was scored on what, and a table of aggregates per policy."""
    protocol, policy = card["protocol"], card["policy"]
    reduced = "" if protocol["complete"] else f", reduced: the first {protocol['episodes_per_group']} of each"
    lines = [
        f"# Scorecard: {policy['label']} on {protocol['name']} v{protocol['version']} ({protocol['split']} split)",
        "",
        f"puma_gym {card['package']['version']}, scorecard schema v{card['scorecard_version']}; "
        f"{len(card['episodes'])} episodes{reduced}. Policy: {policy['kind']} `{policy['spec']}`"
        + (f" ({policy['algo']})" if policy["algo"] else "")
        + ".",
        "",
    ]
    rows = [(policy["label"], card["aggregates"])] + [
        (reference["policy"]["label"] + " (reference)", reference["aggregates"]) for reference in card["references"]
    ]
    if protocol["objective"] == MIN_TIME:
        header = ["policy", "task", "condition", "episodes", "success", "mean time to goal (s)",
                  "gap mean / median / worst (arrivals' mean)", "nominal gap (the same)"]  # fmt: skip
        cells = lambda a: [  # noqa: E731
            _cell(a["mean_time_to_goal"]),
            *(
                " / ".join(_cell(a[key][k], True) for k in ("mean", "median", "worst"))
                + f" ({_cell(a[key]['arrived_mean'], True)})"
                for key in ("gap", "nominal_gap")
            ),
        ]
    else:
        header = ["policy", "task", "condition", "episodes", "success", "RMS error", "max error", "final error", "unit"]
        cells = lambda a: [_cell(a["rms_error"]), _cell(a["max_error"]), _cell(a["final_error"]), a["unit"]]  # noqa: E731
    lines += ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for label, aggregates in rows:
        for a in aggregates:
            # The count, not a rounded percentage: 249 of 250 is not 100 %.
            successes = round(a["success_rate"] * a["episodes"])
            common = [label, a["task"], a["condition"], str(a["episodes"]), f"{successes} / {a['episodes']}"]
            lines.append("| " + " | ".join(common + cells(a)) + " |")
    return "\n".join(lines) + "\n"
