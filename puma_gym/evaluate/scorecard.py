"""The scorecard: a policy's episodes on a protocol as JSON rows and aggregates, and as Markdown.

The numbers are the engine's: each row is an episode's record (``evaluation.summaries.episode_record``)
and each aggregate ``summarize`` of a (task, condition)'s records, so a scorecard and a ``puma-gym
compare`` table of the same episodes agree to the last digit. An aggregate carries, beside the
pooled figures, per metric the mean and the IQM over the episodes with their 95 %
stratified-bootstrap intervals, the sample std, the count and, for a policy scored from several
training seeds, each seed's mean and IQM (``statistics``). The JSON follows
``scorecard.schema.json`` (version ``SCHEMA_VERSION``); an infinite value is the string "inf" (JSON
has no infinity). ``load_scorecard`` reads one back and ``check_comparable`` refuses to put
scorecards of different protocols, protocol versions, splits or schema versions side by side.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

import puma_gym
from puma_gym.evaluate.schema import SCHEMA_VERSION, validate
from puma_gym.evaluation.protocols import Protocol
from puma_gym.evaluation.summaries import Summary, summarize
from puma_gym.rollout import task_objective
from puma_gym.tasks.objectives import Objective

INFINITE = "inf"


def number(value: float) -> float | str:
    """A float as the scorecard writes it: "inf" for +inf (a NaN is a bug, not a score)."""
    if math.isnan(value):
        raise ValueError("a scorecard number is NaN")
    return INFINITE if value == math.inf else float(value)


def read_number(value: float | str) -> float:
    """``number``'s inverse."""
    return math.inf if value == INFINITE else float(value)


def protocol_objective(protocol: Protocol | dict[str, Any]) -> Objective:
    """The objective of a protocol's tasks (or a scorecard's ``protocol`` entry's): they share one."""
    tasks = protocol["tasks"] if isinstance(protocol, dict) else protocol.tasks
    return task_objective(tasks[0])


def episode_row(record: dict[str, Any], objective: Objective) -> dict[str, Any]:
    """An episode's scorecard row from its record: the common fields and the objective's ``record_fields``."""
    row = {
        "task": record["task"],
        "condition": record["condition"],
        "seed": int(record["seed"]),
        "index": record["index"],
        "policy_seed": record.get("policy_seed"),
        "success": bool(record["success"]),
        "diverged": bool(record["diverged"]),
        "steps": int(record["steps"]),
        "saturated_steps": int(record["saturated_steps"]),
        "joint_limit_steps": int(record["joint_limit_steps"]),
    }
    if record.get("fallbacks") is not None:  # a policy that solves a problem at each step: how often it failed
        row["fallbacks"] = int(record["fallbacks"])
    own = {name: record[name] for name in objective.record_fields}
    return row | {name: value if isinstance(value, str) else number(value) for name, value in own.items()}


def aggregate_rows(records: Sequence[dict[str, Any]], objective: Objective) -> list[dict[str, Any]]:
    """One row per (task, condition), in the protocol's order: ``summarize`` of its records."""
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for record in records:
        groups.setdefault((record["task"], record["condition"]), []).append(record)
    return [_aggregate(summarize(group), group, objective) for group in groups.values()]


def _aggregate(summary: Summary, group: Sequence[dict[str, Any]], objective: Objective) -> dict[str, Any]:
    row = {
        "task": summary.task,
        "condition": summary.condition,
        "episodes": summary.episodes,
        "success_rate": summary.success_rate,
        "diverged": int(summary.diverged),
    }
    row |= {name: AGGREGATES[name](summary, group) for name in objective.aggregates}
    return row | {"statistics": {name: stats.describe(number) for name, stats in summary.statistics.items()}}


def _gap(mean: float, median: float, worst: float, gaps: Sequence[float]) -> dict[str, float | str | None]:
    """The summary's gap figures over every episode, and the mean over the arrivals alone (what the
    policy achieved where it did arrive; None if it arrived nowhere)."""
    arrived = [gap for gap in gaps if math.isfinite(gap)]
    return {
        "mean": number(mean),
        "median": number(median),
        "worst": number(worst),
        "arrived_mean": float(np.mean(arrived)) if arrived else None,
    }


# The fields an objective's aggregate row may name (its ``aggregates``), from a group's summary and records.
AGGREGATES: dict[str, Callable[[Summary, Sequence[dict[str, Any]]], Any]] = {
    "unit": lambda s, group: s.unit,
    "rms_error": lambda s, group: number(s.rms_error),
    "max_error": lambda s, group: number(s.max_error),
    "final_error": lambda s, group: number(s.final_error),
    "rms_after_start": lambda s, group: number(s.rms_after_start),
    "mean_time_to_goal": lambda s, group: s.time_to_goal if math.isfinite(s.time_to_goal) else None,
    "gap": lambda s, group: _gap(s.optimality_gap, s.median_gap, s.worst_gap, [r["gap"] for r in group]),
    "nominal_gap": lambda s, group: _gap(
        s.nominal_gap, s.nominal_median_gap, s.nominal_worst_gap, [r["nominal_gap"] for r in group]
    ),
}


def protocol_entry(protocol: Protocol, split: str, episodes_per_group: int | None, complete: bool) -> dict[str, Any]:
    return {
        "name": protocol.name,
        "version": protocol.version,
        "objective": protocol.objective,
        "split": split,
        "description": protocol.description,
        "held_out": protocol.held_out,
        "tasks": list(protocol.tasks),
        "conditions": {name: dict(kwargs) for name, kwargs in protocol.conditions.items()},
        "episodes_per_group": episodes_per_group,
        "complete": complete,
        "source": protocol.source(split),
    }


def scorecard(
    protocol: Protocol,
    split: str,
    episodes_per_group: int | None,
    complete: bool,
    policy: dict[str, Any],
    records: Sequence[dict[str, Any]],
    references: Sequence[tuple[dict[str, Any], Sequence[dict[str, Any]]]] = (),
) -> dict[str, Any]:
    """The scorecard of ``policy`` (its entry) from its ``records`` (every seed's, in the protocol's
    order), with the references' (entry, records) aggregated beside it."""
    objective = protocol_objective(protocol)
    entry = protocol_entry(protocol, split, episodes_per_group, complete)
    scored = {record["task"] for record in records}
    entry["tasks"] = [task for task in entry["tasks"] if task in scored]  # a reduced protocol's own
    return {
        "scorecard_version": SCHEMA_VERSION,
        "protocol": entry,
        "package": {"name": "puma_gym", "version": puma_gym.__version__},
        "policy": policy,
        "episodes": [episode_row(record, objective) for record in records],
        "aggregates": aggregate_rows(records, objective),
        "references": [
            {"policy": entry, "aggregates": aggregate_rows(rolled, objective)} for entry, rolled in references
        ],
    }


def check_comparable(*cards: dict[str, Any]) -> None:
    """A ValueError unless every card has this schema version and the first's protocol, version and split."""
    for card in cards:
        if card.get("scorecard_version") != SCHEMA_VERSION:
            raise ValueError(
                f"a scorecard of schema version {card.get('scorecard_version')} cannot be compared with this "
                f"version's ({SCHEMA_VERSION}): score the policy again with this version"
            )
    first = cards[0]["protocol"]
    for card in cards[1:]:
        other = card["protocol"]
        for key in ("name", "version", "split"):
            if other[key] != first[key]:
                raise ValueError(
                    f"scorecards of different protocols cannot be compared or merged: "
                    f"{first['name']} v{first['version']} ({first['split']} split) against "
                    f"{other['name']} v{other['version']} ({other['split']} split)"
                )


def load_scorecard(path: str | Path) -> dict[str, Any]:
    """A scorecard read back from its JSON, of this schema version and valid; a ValueError naming the
    file otherwise."""
    try:
        card = json.loads(Path(path).read_text())
    except (OSError, ValueError) as error:
        raise ValueError(f"scorecard {str(path)!r} cannot be read: {error}") from None
    if not isinstance(card, dict) or card.get("scorecard_version") != SCHEMA_VERSION:
        version = card.get("scorecard_version") if isinstance(card, dict) else None
        raise ValueError(
            f"scorecard {str(path)!r} is of schema version {version}, this version reads {SCHEMA_VERSION}: "
            "score the policy again"
        )
    validate(card)
    return card


def _cell(value: Any, percent: bool = False) -> str:
    if value is None:
        return "-"
    if value == INFINITE:
        return "inf"
    return f"{100 * value:+.1f} %" if percent else f"{value:.3f}"


def _interval(stats: dict[str, Any], key: str, percent: bool = False) -> str:
    low, high = stats[f"{key}_ci"]
    return f"{_cell(stats[key], percent)} [{_cell(low, percent)}, {_cell(high, percent)}]"


def _seeds(stats: dict[str, Any], percent: bool = False) -> str:
    if stats["seeds"] is None:
        return "-"
    return ", ".join(f"{s['seed']}: {_cell(s['mean'], percent)}" for s in stats["seeds"])


def markdown(card: dict[str, Any], beside: Sequence[dict[str, Any]] = ()) -> str:
    """The scorecard as a Markdown page: what was scored on what, and a table of aggregates per policy
    (the references, then the scorecards ``beside`` it, below the scored one)."""
    protocol, policy = card["protocol"], card["policy"]
    reduced = "" if protocol["complete"] else f", reduced: the first {protocol['episodes_per_group']} of each"
    held = "" if protocol["held_out"] else " Not held out: the protocol's episodes are the course's own."
    lines = [
        f"# Scorecard: {policy['label']} on {protocol['name']} v{protocol['version']} ({protocol['split']} split)",
        "",
        f"puma_gym {card['package']['version']}, scorecard schema v{card['scorecard_version']}; "
        f"{len(card['episodes'])} episodes{reduced}. Policy: {policy['kind']} `{policy['spec']}`"
        + (f" ({policy['algo']})" if policy["algo"] else "")
        + (f", {len(policy['seeds'])} training seeds" if policy["seeds"] else "")
        + f".{held}",
        "",
        "Per episode: the mean and the interquartile mean (IQM) over the episodes with their 95 % "
        "stratified-bootstrap intervals, and the sample std; a policy's seeds each with their mean.",
        "",
    ]
    rows = [(policy["label"], card["aggregates"])]
    rows += [(r["policy"]["label"] + " (reference)", r["aggregates"]) for r in card["references"]]
    rows += [(other["policy"]["label"], other["aggregates"]) for other in beside]
    if protocol_objective(protocol).arrives:
        header = ["policy", "task", "condition", "episodes", "success", "gap mean [95 % CI]", "gap IQM [95 % CI]",
                  "gap sample std", "median / worst (arrivals' mean)", "score T*/T mean [95 % CI]",
                  "nominal gap mean", "seeds' mean gaps"]  # fmt: skip

        def cells(a: dict[str, Any]) -> list[str]:
            gap, stats = a["gap"], a["statistics"]["gap"]
            return [
                _interval(stats, "mean", True),
                _interval(stats, "iqm", True),
                _cell(stats["std"], True),
                f"{_cell(gap['median'], True)} / {_cell(gap['worst'], True)} ({_cell(gap['arrived_mean'], True)})",
                _interval(a["statistics"]["score"], "mean"),
                _cell(a["nominal_gap"]["mean"], True),
                _seeds(stats, True),
            ]
    else:
        header = ["policy", "task", "condition", "episodes", "success", "RMS error mean [95 % CI]",
                  "RMS error IQM [95 % CI]", "sample std", "pooled RMS", "max error", "final error", "unit",
                  "saturated / joint-limit steps (mean)", "seeds' mean RMS"]  # fmt: skip

        def cells(a: dict[str, Any]) -> list[str]:
            stats = a["statistics"]["rms_error"]
            counts = a["statistics"]["saturated_steps"]["mean"], a["statistics"]["joint_limit_steps"]["mean"]
            return [
                _interval(stats, "mean"),
                _interval(stats, "iqm"),
                _cell(stats["std"]),
                _cell(a["rms_error"]),
                _cell(a["max_error"]),
                _cell(a["final_error"]),
                a["unit"],
                f"{counts[0]:.1f} / {counts[1]:.1f}",
                _seeds(stats),
            ]

    lines += ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for label, aggregates in rows:
        for a in aggregates:
            # The count, not a rounded percentage: 249 of 250 is not 100 %.
            successes = round(a["success_rate"] * a["episodes"])
            common = [label, a["task"], a["condition"], str(a["episodes"]), f"{successes} / {a['episodes']}"]
            lines.append("| " + " | ".join(common + cells(a)) + " |")
    return "\n".join(lines) + "\n"
