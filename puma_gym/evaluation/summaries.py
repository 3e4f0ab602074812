"""An episode's record and a group's summary: the one set of metrics compare, evaluate and sweep report.

``episode_record(episode)`` is the flat record of one episode (what a worker sends back and the
store keeps: a few numbers, not the time series); ``summarize(records)`` aggregates the records of
one (task, condition, policy): the pooled figures of the comparison table (the RMS over every step
of the episodes, the worst error, the mean final error, the saturated fraction of the steps) and,
per metric, the mean and IQM over the episodes with their 95 % stratified-bootstrap intervals and
the sample std (``statistics``). ``summarize`` takes ``Episode``s too.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from puma_gym.evaluation.statistics import Statistics, aggregate
from puma_gym.rollout import ERROR_SCALE, Episode, error_metric, task_objective
from puma_gym.tasks.objectives import Objective
from puma_gym.tasks.transient import after_start

# The per-episode figures a record holds, in the task's display unit (errors) or as counts.
TRACKING_METRICS = ("rms_error", "rms_after_start", "max_error", "final_error")
MIN_TIME_METRICS = ("time_to_goal", "optimal_time", "nominal_optimal_time", "gap", "nominal_gap", "score")
# ``fallbacks``: control steps at which the policy's solver failed and its fallback law acted
# (``baselines.protocol.ReportsFallbacks``; None for a policy that solves nothing).
COUNTS = ("steps", "steps_after_start", "saturated_steps", "joint_limit_steps", "fallbacks")
METRICS = (
    *TRACKING_METRICS,
    "success",
    "diverged",
    "peak_torque_shoulder",
    "peak_torque_elbow",
    "peak_torque_wrist",
    "saturated_fraction",
    "effort",
    *COUNTS,
    *MIN_TIME_METRICS,
)


def _rms(values: np.ndarray) -> float:
    return float(np.sqrt(np.mean(values**2))) if values.size else math.inf


def score(time_to_goal: float, optimal_time: float, dt: float) -> float:
    """The normalised minimum-time score T*/T in [0, 1]: max(optimal_time, dt) / time_to_goal, 0 for
    an episode that never arrived, at most 1 (an arrival on the step the optimum's rounding puts
    before its time)."""
    if not math.isfinite(time_to_goal):
        return 0.0
    return min(1.0, max(optimal_time, dt) / time_to_goal)


def episode_record(episode: Episode) -> dict[str, Any]:
    """The record of one episode: its identity and every metric of ``METRICS`` (None where a metric is
    not the task's). Errors are in the task's display unit; a diverged episode's errors are inf."""
    unit = error_metric(episode.task)[1]
    scale = ERROR_SCALE[unit]
    finite = not episode.diverged and len(episode.error) > 0
    errors = episode.error if finite else np.array([])
    after = errors[after_start(episode.time[: len(errors)])] if finite else np.array([])
    demanded = np.abs(episode.demanded_torque) / episode.torque_limits
    applied = episode.applied_torque / episode.torque_limits
    steps = len(episode.time)
    record: dict[str, Any] = {
        "task": episode.task,
        "condition": episode.condition,
        "policy": episode.policy,
        "seed": episode.seed,
        "index": episode.index,
        "unit": unit,
        "rms_error": _rms(errors) * scale,
        "rms_after_start": None,
        "max_error": float(np.max(errors)) * scale if finite else math.inf,
        "final_error": float(errors[-1]) * scale if finite else math.inf,
        "success": float(episode.success),
        "diverged": int(episode.diverged),
        "peak_torque_shoulder": float(demanded[:, 0].max()),
        "peak_torque_elbow": float(demanded[:, 1].max()),
        "peak_torque_wrist": float(demanded[:, 2].max()),
        "saturated_fraction": episode.saturated_steps / steps,
        "effort": float(np.sqrt(np.mean(applied**2))),
        "steps": steps,
        "steps_after_start": None,
        "saturated_steps": episode.saturated_steps,
        "joint_limit_steps": episode.joint_limit_steps,
        "fallbacks": episode.fallbacks,
        "wall_time": float(episode.wall_time),
        **dict.fromkeys(MIN_TIME_METRICS),
    }
    if episode.optimality_gap is None:
        record |= {"rms_after_start": _rms(after) * scale, "steps_after_start": int(after.size)}
    else:
        dt = float(episode.time[0])
        record |= {
            "time_to_goal": episode.time_to_goal,
            "optimal_time": episode.optimal_time,
            "nominal_optimal_time": episode.nominal_optimal_time,
            "gap": episode.optimality_gap,
            "nominal_gap": episode.nominal_optimality_gap,
            "score": score(episode.time_to_goal, episode.optimal_time, dt),
        }
    return record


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
    # A tracking task's RMS error over the steps after START_TRANSIENT (None for minimum time).
    rms_after_start: float | None = None
    extra: dict = field(default_factory=dict)
    # The minimum-time task's (None for tracking tasks): the mean optimum and time to the goal over
    # the episodes that arrived (s), and the mean, median and worst optimality gap over all (an
    # episode that did not arrive counts as inf); the nominal_ ones against the nominal model's
    # optimum, where the episodes report it beside the plant's.
    optimal_time: float | None = None
    time_to_goal: float | None = None
    optimality_gap: float | None = None
    worst_gap: float | None = None
    median_gap: float | None = None
    nominal_gap: float | None = None
    nominal_median_gap: float | None = None
    nominal_worst_gap: float | None = None
    # Per metric of the objective's ``statistics``: mean and IQM over the episodes with their intervals, the sample std.
    statistics: dict[str, Statistics] = field(default_factory=dict)

    @property
    def objective(self) -> Objective:
        """The task's objective: its headline metric, its columns, what its statistics are of."""
        return task_objective(self.task)


def _column(records: Sequence[dict[str, Any]], name: str) -> np.ndarray:
    return np.array([math.inf if r[name] is None else r[name] for r in records], dtype=float)


def _table(records: Sequence[dict[str, Any]], name: str) -> tuple[list[np.ndarray], list[int] | None]:
    """The strata of ``name`` for ``aggregate``: one array of the episodes, or, for a policy of several
    seeds (``policy_seed``), a (seeds, episodes) table, every seed on the same episodes in order."""
    seeds = sorted({r.get("policy_seed") for r in records} - {None})
    if len(seeds) < 2:
        return [_column(records, name)], None
    rows = [_column([r for r in records if r.get("policy_seed") == s], name) for s in seeds]
    if len({len(row) for row in rows}) != 1:
        raise ValueError("every seed of a policy must be scored on the same episodes")
    return [np.stack(rows)], seeds


def summarize(episodes: Sequence[Episode | dict[str, Any]]) -> Summary:
    """Aggregate the episodes (or their records) of one (task, condition, policy)."""
    records = [e if isinstance(e, dict) else episode_record(e) for e in episodes]
    first = records[0]
    finite = [r for r in records if not r["diverged"] and math.isfinite(r["rms_error"])]
    steps = np.array([r["steps"] for r in records], dtype=float)
    finite_steps = np.array([r["steps"] for r in finite], dtype=float)
    summary = Summary(
        task=first["task"],
        condition=first["condition"],
        policy=first["policy"],
        episodes=len(records),
        unit=first["unit"],
        rms_error=_pooled(finite, "rms_error", finite_steps),
        max_error=max((r["max_error"] for r in finite), default=math.inf),
        final_error=float(np.mean([r["final_error"] for r in finite])) if finite else math.inf,
        success_rate=float(np.mean([r["success"] for r in records])),
        peak_torque=tuple(
            float(max(r[f"peak_torque_{joint}"] for r in records)) for joint in ("shoulder", "elbow", "wrist")
        ),
        saturated_fraction=float(sum(r["saturated_steps"] for r in records) / steps.sum()),
        effort=_pooled(records, "effort", steps),
        wall_time=float(sum(r["wall_time"] for r in records)),
        diverged=sum(int(r["diverged"]) for r in records),
        **_objective_columns(records, finite),
    )
    summary.statistics = {name: aggregate(*_table(records, name)) for name in summary.objective.statistics}
    return summary


def _pooled(records: Sequence[dict[str, Any]], name: str, weights: np.ndarray) -> float:
    """The RMS over every step of ``records`` from each one's RMS and steps (inf if there are none)."""
    if not records:
        return math.inf
    values = np.array([r[name] for r in records], dtype=float)
    return float(np.sqrt(np.sum(values**2 * weights) / np.sum(weights)))


def _objective_columns(records: Sequence[dict[str, Any]], finite: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """A tracking row's RMS after the start, or the minimum-time columns."""
    if records[0]["gap"] is None:
        kept = [r for r in finite if r["steps_after_start"]]
        weights = np.array([r["steps_after_start"] for r in kept], dtype=float)
        return {"rms_after_start": _pooled(kept, "rms_after_start", weights)}
    arrived = [r["time_to_goal"] for r in records if math.isfinite(r["time_to_goal"])]
    gaps = [r["gap"] for r in records]
    columns = {
        "optimal_time": float(np.mean([r["optimal_time"] for r in records])),
        "time_to_goal": float(np.mean(arrived)) if arrived else math.inf,
        "optimality_gap": float(np.mean(gaps)),
        "worst_gap": float(np.max(gaps)),
        "median_gap": float(np.median(gaps)),
    }
    nominal = [r["nominal_gap"] for r in records]
    if all(gap is not None for gap in nominal):
        columns |= {
            "nominal_gap": float(np.mean(nominal)),
            "nominal_median_gap": float(np.median(nominal)),
            "nominal_worst_gap": float(np.max(nominal)),
        }
    return columns
