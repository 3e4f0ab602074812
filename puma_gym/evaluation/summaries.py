"""A comparison row: the episodes of one (task, condition, policy) summarised with the metrics."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from puma_gym.rollout import ERROR_SCALE, Episode, error_metric
from puma_gym.tasks.transient import after_start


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
        rms_after_start=_rms_after_start(finite, scale) if first.optimality_gap is None else None,
        **_min_time_summary(episodes),
    )


def _rms_after_start(finite: Sequence[Episode], scale: float) -> float:
    """The RMS error over the steps after the start transient (``tasks.transient.after_start``) of every
    episode that did not diverge, in the display unit (inf if none is left)."""
    after = [e.error[after_start(e.time)] for e in finite]
    errors = np.concatenate(after) if after else np.array([])
    return float(np.sqrt(np.mean(errors**2))) * scale if errors.size else math.inf


def _min_time_summary(episodes: Sequence[Episode]) -> dict[str, float | None]:
    """The minimum-time columns of a row: empty for a tracking task."""
    if episodes[0].optimality_gap is None:
        return {}
    arrived = [e.time_to_goal for e in episodes if math.isfinite(e.time_to_goal)]
    gaps = [e.optimality_gap for e in episodes]
    columns = {
        "optimal_time": float(np.mean([e.optimal_time for e in episodes])),
        "time_to_goal": float(np.mean(arrived)) if arrived else math.inf,
        "optimality_gap": float(np.mean(gaps)),
        "worst_gap": float(np.max(gaps)),
        "median_gap": float(np.median(gaps)),
    }
    nominal = [e.nominal_optimality_gap for e in episodes]
    if all(gap is not None for gap in nominal):
        columns |= {
            "nominal_gap": float(np.mean(nominal)),
            "nominal_median_gap": float(np.median(nominal)),
            "nominal_worst_gap": float(np.max(nominal)),
        }
    return columns
