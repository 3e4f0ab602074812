"""The page of ``python -m studies.mpc_tracking``: the weight designs on validation, the trackers on test."""

from __future__ import annotations

from typing import Any

import numpy as np

from puma_gym.evaluation.statistics import aggregate

TASK = "PumaTrack-v0"
# The QP's weight designs: the joint error (rad) and velocity error (rad/s) that cost as much as a
# full-range torque correction.
GRID = {"position": (1e-6, 3e-6, 1e-5), "velocity": (1e-3, 3e-3, 1e-2)}
TESTED = ("osc", "osc_adaptive", "mpc", "mpc_offset_free", "mpc_oracle")
CONDITIONS = ("nominal", "friction")
METRIC = "rms_after_start"  # mm: the RMS tool error after the 0.2 s start transient


def design_score(design: dict[str, Any]) -> dict[str, float]:
    """A design's mean validation figure per condition, and over both (its score: lower is better)."""
    means = {c: float(np.mean([e[METRIC] for e in design["episodes"] if e["condition"] == c])) for c in CONDITIONS}
    return {**means, "score": float(np.mean([e[METRIC] for e in design["episodes"]]))}


def chosen(records: dict[str, Any]) -> dict[str, Any]:
    """The design with the lowest validation score."""
    return min(records["designs"], key=lambda d: design_score(d)["score"])


def _mm(value: float) -> str:
    """A figure in mm to three significant digits (the MPCs' run from mm to nm)."""
    return f"{value:.3g}"


def _interval(low: float, high: float) -> str:
    return f"[{_mm(low)}, {_mm(high)}]"


def render(records: dict[str, Any]) -> tuple[str, str]:
    args, best = records["args"], chosen(records)
    design_rows = []
    for design in records["designs"]:
        score = design_score(design)
        mark = " (chosen)" if design is best else ""
        design_rows.append(
            f"| {design['position']:g} | {design['velocity']:g}{mark} | {_mm(score['nominal'])} | "
            f"{_mm(score['friction'])} | {_mm(score['score'])} |"
        )
    stats: dict[tuple[str, str], Any] = {}
    for policy in TESTED:
        for condition in CONDITIONS:
            values = [e[METRIC] for e in records["test"] if e["policy"] == policy and e["condition"] == condition]
            if values:
                stats[policy, condition] = (aggregate([np.array(values)]), values)
    test_rows = []
    for (policy, condition), (s, values) in stats.items():
        diverged = sum(e["diverged"] for e in records["test"] if e["policy"] == policy and e["condition"] == condition)
        test_rows.append(
            f"| {policy} | {condition} | {s.count} | {_mm(s.mean)} {_interval(*s.mean_ci)} | {_mm(s.iqm)} | "
            f"{'-' if s.std is None else _mm(s.std)} | {_mm(max(values))} | {diverged} |"
        )
    lines = [
        f"PumaTrack-v0's held-out references (`puma-gym evaluate --protocol tracking --tasks {TASK}`), nominal and "
        "with the documented friction; the figure is each episode's RMS tool error after the 0.2 s start "
        "transient, mm.",
        "",
        f"### The weights, chosen on the first {args['validation']} validation references",
        "",
        "`mpc` on the nominal model with each design: the joint error (rad) and velocity error (rad/s) that "
        "cost as much as a full-range torque correction; the design with the lowest mean over both "
        "conditions is chosen and is the package's default (`puma_gym.baselines.mpc.MpcWeights`).",
        "",
        "| position (rad) | velocity (rad/s) | nominal mean (mm) | friction mean (mm) | both (mm) |",
        "|---|---|---|---|---|",
        *design_rows,
        "",
        f"### The trackers on the first {args['test']} test references",
        "",
        "Mean with its 95 % bootstrap interval (2,000 resamples of the references), IQM, sample std, the "
        "worst reference, the episodes that diverged.",
        "",
        "| policy | condition | references | mean [95 % CI] (mm) | IQM | std | worst | diverged |",
        "|---|---|---|---|---|---|---|---|",
        *test_rows,
    ]

    def mean(policy: str, condition: str) -> str:
        if (policy, condition) not in stats:  # a run that scored fewer policies (a smoke run)
            return "-"
        s = stats[policy, condition][0]
        return f"{_mm(s.mean)} {_interval(*s.mean_ci)}"

    headline = (
        f"On {args['test']} held-out PumaTrack-v0 references mpc tracks at {mean('mpc', 'nominal')} mm nominally "
        f"(osc {mean('osc', 'nominal')}); with the friction it is not told {mean('mpc', 'friction')} mm (osc "
        f"{mean('osc', 'friction')}, osc_adaptive {mean('osc_adaptive', 'friction')}), offset-free "
        f"{mean('mpc_offset_free', 'friction')} mm; weights {best['position']:g} rad, {best['velocity']:g} rad/s "
        "chosen on validation references"
    )
    return headline, "\n".join(lines)
