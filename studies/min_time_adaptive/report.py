"""The min_time_adaptive page, computed from its records alone.

``render(records)`` gives the page's headline and body: the number of measured steps chosen on the
validation pairs, the test bank's scorecards of ``time_optimal``, ``time_optimal_adaptive`` and the
oracle, nominal and with friction, and the first test pairs across the friction axis and under the
mismatches the adaptive policy is not built for.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from benchmarks import pages
from benchmarks._common import ARRIVING, against_half, gap_cells, gap_interval, percent
from puma_gym.evaluation.statistics import aggregate

ENV_ID = "PumaReachMinTime-v0"
POLICIES = ("time_optimal", "time_optimal_adaptive", "time_optimal_oracle")


def plant_figures(results: list[dict]) -> dict:
    """``plant_run``'s pairs as the page gives them: {"gap": the mean over the arrived pairs, "gaps": those
    pairs' gaps, "score": the mean score, "score_ci": its 95 % interval, "success": the arrived fraction,
    "fits": the fitted scales, "replans": how many}."""
    arrived = [pages.figure(r["gap"]) for r in results if r["success"] == 1.0]
    fits = [r["fit"] for r in results if r["fit"] is not None]
    score = aggregate([np.array([r["score"] for r in results])])
    return {
        "gap": float(np.mean(arrived)) if arrived else float("inf"),
        "gaps": arrived,
        "score": score.mean,
        "score_ci": score.mean_ci,
        "success": len(arrived) / len(results),
        "fits": fits,
        "replans": len(fits),
    }


def run_cells(row: dict) -> str:
    return f"{gap_interval(row['gaps'])}, {row['success']:.0%}"


def fit_cell(row: dict, pairs: int) -> str:
    """The replanned pairs, and their fitted scales' mean [95 % interval] and spread (std)."""
    values = np.array(row["fits"])
    fitted = "-"
    if len(values) > 1:
        stats = aggregate([values])
        fitted = f"{stats.mean:.3f} [{stats.mean_ci[0]:.3f}, {stats.mean_ci[1]:.3f}], std {values.std():.3f}"
    elif len(values):
        fitted = f"{values[0]:.3f}"
    return f"{row['replans']} of {pairs} | {fitted}"


def render(records: dict[str, Any]) -> tuple[str, str]:
    """(headline, body) of the page: the window chosen on validation, the test bank, the friction axis."""
    args, milliseconds, estimate_steps = records["args"], records["control_step_ms"], records["estimate_steps"]
    validation = {row["steps"]: plant_figures(row["pairs"]) for row in records["validation"]}
    steps_grid = list(validation)
    chosen = min(steps_grid, key=lambda steps: (round(validation[steps]["score"], 3), -steps))
    scores = {name: card["aggregates"] for name, card in records["test_bank"].items()}
    gaps = {name: card["gaps"] for name, card in records["test_bank"].items()}
    axis = {(row["policy"], row["scale"]): plant_figures(row["pairs"]) for row in records["axis"]}
    others = {(row["policy"], row["mismatch"]): plant_figures(row["pairs"]) for row in records["mismatches"]}
    scales = list(dict.fromkeys(row["scale"] for row in records["axis"]))
    mismatches = list(dict.fromkeys(row["mismatch"] for row in records["mismatches"]))

    adaptive, base_gaps = scores["time_optimal_adaptive"]["friction"], gaps["time_optimal"]["friction"]
    versus = against_half(adaptive, gaps["time_optimal_adaptive"]["friction"], base_gaps)
    half = gap_interval([pages.figure(g) / 2 for g in base_gaps])
    registered = (
        "the registered `ESTIMATE_STEPS`"
        if chosen == estimate_steps
        else f"not the registered `ESTIMATE_STEPS` = {estimate_steps}, which the test rows below are"
    )
    lines = [
        f"{ENV_ID}. `time_optimal_adaptive` tracks time_optimal's nominal plan for its first steps, fits the scale "
        "of the model file's friction to the torque the nominal model does not explain (least squares), and, if "
        "the fit explains that torque, replans the rest of the motion from the arm's moving state with that "
        "friction. It is never told the friction. The replan is solved inside one control step's `predict` "
        "(about 0.1 s of CPU, which the simulation waits for).",
        "",
        f"Measured steps, scored on the first {args['pairs']} validation pairs with friction (the mean gap, a failure "
        f"at its time limit; equal scores at 0.1 point go to the longer window): {chosen} ({registered}).",
        "",
        "| measured steps | ms | validation: mean gap (failures at their time limit) [95 % interval] | arrivals "
        "| replanned | fitted scale |",
        "|---|---|---|---|---|---|",
    ]
    for steps in steps_grid:
        row = validation[steps]
        low, high = row["score_ci"]
        lines.append(
            f"| {steps} | {steps * milliseconds:g} | {percent(row['score'])} [{100 * low:+.1f}, {100 * high:+.1f}] | "
            f"{row['success']:.0%} | {fit_cell(row, args['pairs'])} |"
        )
    lines += [
        "",
        "Test bank"
        + (f" (its first {args['test_pairs']} pairs)" if args["test_pairs"] else "")
        + ", by `puma-gym evaluate --protocol min_time` (settled arrival, against the optimum of the plant the "
        "episode runs): mean gap of the arrived pairs with its 95 % stratified-bootstrap interval, median (a "
        "failure is inf), success.",
        "",
        "| policy | friction: mean gap [95 % interval] | median | success | nominal: mean gap | median | success |",
        "|---|---|---|---|---|---|---|",
    ]
    lines += [
        f"| {name} | {gap_cells(scores[name]['friction'], gaps[name]['friction'])} | "
        f"{gap_cells(scores[name]['nominal'], gaps[name]['nominal'])} |"
        for name in POLICIES
    ]
    lines += [
        "",
        f"With friction, time_optimal_adaptive's mean gap, {gap_interval(gaps['time_optimal_adaptive']['friction'])} "
        f"with {adaptive['success_rate']:.0%} of the pairs arriving, is {versus} half of time_optimal's, {half}, by "
        "their 95 % intervals (half of time_optimal's gap is what the minimum-time studies compare a design with, "
        f"when at least {ARRIVING:.0%} of its pairs arrive). It is a model-based controller, not a learned residual "
        "(the learned one on the same plan is docs/results/min_time_plan_residual.md).",
        "",
        f"Across the friction axis, the first {args['axis_pairs']} test pairs (mean gap of the arrived with its 95 % "
        "interval, success; the pairs the adaptive policy replanned, and its fitted scale over them: mean [95 % "
        "interval] and std):",
        "",
        "| friction scale | time_optimal | time_optimal_adaptive | replanned | fitted scale | time_optimal_oracle |",
        "|---|---|---|---|---|---|",
    ]
    for scale in scales:
        rows = [axis[(name, scale)] for name in POLICIES]
        lines.append(
            f"| {scale:g} | {run_cells(rows[0])} | {run_cells(rows[1])} | {fit_cell(rows[1], args['axis_pairs'])} | "
            f"{run_cells(rows[2])} |"
        )
    lines += [
        "",
        "Mismatches it is not built for, each with the friction, on the same pairs. The torque they leave "
        "unexplained is not shaped like friction, so the fit explains too little of it (or reads it as more "
        "friction than the range allows) and the policy keeps time_optimal's plan, except where it still fits "
        "the friction well. The oracle is told the plant (not its delay or noise).",
        "",
        "| friction and | time_optimal | time_optimal_adaptive | replanned | fitted scale | time_optimal_oracle |",
        "|---|---|---|---|---|---|",
    ]
    for label in mismatches:
        rows = [others[(name, label)] for name in POLICIES]
        lines.append(
            f"| {label} | {run_cells(rows[0])} | {run_cells(rows[1])} | {fit_cell(rows[1], args['axis_pairs'])} | "
            f"{run_cells(rows[2])} |"
        )
    bank = {(name, condition): gap_interval(gaps[name][condition]) for name in POLICIES for condition in gaps[name]}
    pairs = len(gaps["time_optimal"]["friction"])
    headline = (
        f"mean gaps over the test bank's {pairs} pairs with friction [95 % intervals]: time_optimal "
        f"{bank['time_optimal', 'friction']}, time_optimal_adaptive (friction fitted over "
        f"{estimate_steps * milliseconds:g} ms, the rest replanned) {bank['time_optimal_adaptive', 'friction']}, the "
        f"oracle {bank['time_optimal_oracle', 'friction']}; nominal {bank['time_optimal', 'nominal']}, "
        f"{bank['time_optimal_adaptive', 'nominal']}, {bank['time_optimal_oracle', 'nominal']}"
    )
    return headline, "\n".join(lines)
