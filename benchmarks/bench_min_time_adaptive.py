"""time_optimal_adaptive on the goal bank: the friction measured in mid-motion, the rest replanned.

``time_optimal_adaptive`` (``puma_gym.baselines.adaptive_planning``) tracks ``time_optimal``'s
nominal plan for its first ``ESTIMATE_STEPS`` control steps, fits the scale of the model file's
friction to the torque the nominal model does not explain, and replans the rest of the motion with
it when the fit explains that torque. This script:

1. scores the number of measured steps on the first ``--pairs`` validation pairs with friction
   (the training study's criterion: the mean gap, a failure at its time limit), chooses the best
   (scores equal at the page's 0.1 point go to the longer window, which averages more samples) and
   says whether the choice is the registered ``ESTIMATE_STEPS``;
2. scores ``time_optimal``, ``time_optimal_adaptive`` and ``time_optimal_oracle`` on the test bank,
   nominal and with friction, by ``puma-gym evaluate --protocol min_time``: with friction the adaptive
   policy's mean gap against half of time_optimal's (each mean with its 95 % interval);
3. runs the three on the first ``--axis-pairs`` test pairs at other friction scales, with the
   estimates the adaptive policy made against the plant's scale, and under two mismatches it is
   not built for (a payload, weaker motors), which it reads as friction.

Writes ``docs/results/min_time_adaptive.md``.

    python -m benchmarks.bench_min_time_adaptive [--pairs 25] [--test-pairs 0] [--axis-pairs 50] [--jobs 2]
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

import puma_gym  # noqa: F401  (registers the envs)
from benchmarks import pages
from benchmarks._common import (
    ARRIVING,
    ROOT,
    against_half,
    bank_score,
    bank_scorecard,
    gap_cells,
    gap_interval,
    percent,
    scorecard_records,
)
from puma_gym.baselines import make_policy
from puma_gym.baselines.adaptive_planning import ESTIMATE_STEPS, AdaptivePlanPolicy
from puma_gym.config import parse
from puma_gym.evaluation.statistics import aggregate

ENV_ID = "PumaReachMinTime-v0"
FRICTION = 1.0  # the protocol's friction condition: the model file's friction
STEP_GRID = (3, 5, 10, 20)  # control steps measured before the replan, chosen from on validation
AXIS = (0.5, 1.0, 2.0, 4.0)  # friction scales of the axis table
# Mismatches it is not built for, each with the friction: what the fit's check keeps it from.
OTHER_MISMATCHES = {
    "a 2 kg payload": {"payload": 2.0},
    "motors at 80 % of their limits": {"torque_limit_scale": 0.8},
    "a 1-step action delay": {"action_delay": 1},
    "observation noise 5e-4": {"observation_noise": 5e-4},
}
POLICIES = ("time_optimal", "time_optimal_adaptive", "time_optimal_oracle")
SCORECARDS = ROOT / "runs" / "min_time_adaptive"


@dataclass
class Args:
    pairs: int = 25  # validation pairs the number of measured steps is chosen on
    test_pairs: int = 0  # test pairs scored (0: the protocol's 250)
    axis_pairs: int = 50  # test pairs of the friction-axis and mismatch tables
    axis: list[float] = field(default_factory=lambda: list(AXIS))
    jobs: int = 2
    out: str = ""  # a folder for the page and the scorecards instead of docs/results (the tests)


def plant_run(name: str, pairs: int, split: str, steps: int | None = None, **env_kwargs: float) -> list[dict]:
    """``name`` (or, with ``steps``, the adaptive policy measuring that many) on the first ``pairs``
    pairs of ``split`` of the plant ``env_kwargs``, one episode at a time: each pair's {"gap" (inf: no
    arrival), "score": bank_score's, "success", "fit": the adaptive policy's fitted scale where it
    replanned, else None}."""
    env = gym.make(ENV_ID, bank=split, **env_kwargs)
    if steps is None:
        policy = make_policy(name, env)
    else:  # as the registry builds it, but for the window
        unwrapped = env.unwrapped
        policy = AdaptivePlanPolicy(unwrapped.nominal_robot, unwrapped.dt, unwrapped.model.opt.timestep, steps)
    env.close()
    results = []
    for k in range(pairs):
        result = bank_score(policy, [k], split, **env_kwargs)
        replanned = isinstance(policy, AdaptivePlanPolicy) and policy.replanned[0]
        results.append({"gap": result["gap"], "score": result["score"], "success": result["success"],
                        "fit": float(policy.fits[0].scale) if replanned else None})  # fmt: skip
    return results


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


def measure(args: Args) -> dict[str, Any]:
    """Every pair's figures of every validation window, policy and plant; the test bank's scorecards."""
    probe = gym.make(ENV_ID)
    milliseconds = 1e3 * probe.unwrapped.dt
    probe.close()
    validation = [
        {"steps": steps, "pairs": plant_run("", args.pairs, "validation", steps, friction_scale=FRICTION)}
        for steps in STEP_GRID
    ]
    scores = {
        name: scorecard_records(bank_scorecard(name, args.out, SCORECARDS, args.test_pairs, args.jobs))
        for name in POLICIES
    }
    axis = [
        {"scale": scale, "policy": n, "pairs": plant_run(n, args.axis_pairs, "test", friction_scale=scale)}
        for scale in args.axis
        for n in POLICIES
    ]
    others = [
        {"mismatch": label, "policy": n,
         "pairs": plant_run(n, args.axis_pairs, "test", friction_scale=FRICTION, **kwargs)}
        for label, kwargs in OTHER_MISMATCHES.items()
        for n in POLICIES
    ]  # fmt: skip
    run = {"control_step_ms": milliseconds, "estimate_steps": ESTIMATE_STEPS}
    return pages.jsonable({"args": asdict(args), **run, "validation": validation, "test_bank": scores, "axis": axis,
                           "mismatches": others})  # fmt: skip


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


def main() -> None:
    args = parse(Args, description=__doc__)
    title = "time_optimal_adaptive: the friction measured, the motion replanned"
    renderer = "benchmarks.bench_min_time_adaptive:render"
    print(pages.write_page("min_time_adaptive", title, measure(args), renderer, args.out or None).read_text())


if __name__ == "__main__":
    main()
