"""The plan residual's page and figure, computed from the study's records alone.

A gap is time to the goal / the plant's optimal time - 1 under settled arrival ("inf" for a test
pair the arm never reached). Per condition and policy the page gives the share of the test pairs
reached and the mean gap over them with its 95 % bootstrap interval; the learned policy's interval
resamples its seeds and its pairs (``puma_gym.evaluation.statistics``), and each seed's mean is
shown. The curves' figure draws every seed's validation score against agent steps and wall time.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from puma_gym.evaluate.scorecard import read_number
from puma_gym.evaluation.statistics import aggregate

LEARNED = "plan residual SAC on time_optimal"
CONDITIONS = ("nominal", "friction")


def percent(value: float) -> str:
    return f"{100 * value:+.1f} %" if math.isfinite(value) else "inf"


def gap_table(values: list[list]) -> np.ndarray:
    """(seeds, pairs) of gaps as floats (inf where a pair was never reached)."""
    return np.array([[read_number(v) for v in row] for row in values], dtype=float)


def summary(table: np.ndarray, seeds: list[int] | None = None) -> dict[str, Any]:
    """The share reached and the mean gap over the reached pairs [95 % interval], over a (seeds, pairs) table.

    The interval resamples the reached pairs (and, with ``seeds``, the seeds): a pair that one seed
    reaches and another does not leaves the table for every seed, so the pairs stay paired.
    """
    reached = np.all(np.isfinite(table), axis=0)
    share = float(np.mean(np.isfinite(table)))
    if not reached.any():
        return {"share": share, "mean": math.inf, "ci": (math.inf, math.inf), "seeds": None}
    kept = table[:, reached]
    stats = aggregate([kept], seeds=seeds) if seeds is not None else aggregate([kept.reshape(-1)])
    return {"share": share, "mean": stats.mean, "ci": stats.mean_ci, "seeds": stats.seeds, "pairs": int(reached.sum())}


def _cell(entry: dict[str, Any]) -> str:
    low, high = entry["ci"]
    return f"{percent(entry['mean'])} [{percent(low)}, {percent(high)}]"


def render(records: dict[str, Any]) -> tuple[str, str]:
    """(headline, body) of the page."""
    args, runs, references = records["args"], records["runs"], records["references"]
    seeds = [run["seed"] for run in runs]
    learned = {c: summary(gap_table([run["test"][c] for run in runs]), seeds) for c in CONDITIONS}
    analytic = {(name, c): summary(gap_table([gaps[c]])) for name, gaps in references.items() for c in CONDITIONS}
    settings = runs[0]["settings"]
    plants = ", ".join(f"{s:g}x" for s in args["friction_scales"])
    pairs = len(runs[0]["test"]["friction"])
    lines = [
        f"{args['timesteps']:,} agent steps (episodes) per seed, seeds {seeds}. After the first "
        f"{settings['estimate_steps']} control steps of time_optimal's motion the agent observes, per joint, "
        "the moments a least-squares fit of the friction reads (the torque the nominal model does not explain "
        "and the model file's friction at the measured speeds) and chooses the friction scale of the replan. "
        f"Trained on the goal bank's train pairs, each episode's plant drawn from {plants} of the documented "
        "friction; the checkpoint of each seed chosen every "
        f"{args['eval_every']} agent steps on validation pairs 0-{args['eval_pairs'] - 1} of each plant (the mean "
        "gap, a pair not reached at its time limit; the untrained agent, exactly time_optimal, is a checkpoint "
        f"too); scored on the {pairs} test pairs by `puma-gym evaluate --protocol min_time`, the references in "
        f"the same run. SAC: {settings['gradient_steps']} gradient steps per agent step at a learning rate of "
        f"{settings['learning_rate']:g}, an initial noise of {settings['initial_std']:g}, an entropy target of "
        f"{settings['target_entropy']:g}.",
        "",
        "Mean gap over the test pairs reached [95 % bootstrap interval]; the learned row's interval resamples "
        "its seeds and pairs, each seed's mean beside it.",
        "",
        "| condition | policy | reached | mean gap [95 % CI] | per seed | chosen at step | training (min/run) |",
        "|---|---|---|---|---|---|---|",
    ]
    for condition in CONDITIONS:
        for name in references:
            entry = analytic[(name, condition)]
            lines.append(f"| {condition} | {name} | {entry['share']:.1%} | {_cell(entry)} | - | - | - |")
        entry = learned[condition]
        per_seed = "; ".join(f"seed {s}: {percent(m)}" for s, m, _ in entry["seeds"] or [])
        lines.append(
            f"| {condition} | {LEARNED} | {entry['share']:.1%} | {_cell(entry)} | {per_seed} | "
            f"{', '.join(str(run['chosen_at']) for run in runs)} | {np.mean([run['minutes'] for run in runs]):.1f} |"
        )
    lines += [
        "",
        "A seed chosen at step 0 kept the untrained agent: no gain on the validation pairs. Bundled as "
        "`residual_sac_plan`: seed "
        + ", ".join(str(run["seed"]) for run in runs if run.get("bundled"))
        + ", the best validation score ("
        + ", ".join(f"seed {run['seed']} {percent(run['validation'])}" for run in runs)
        + ").",
        "",
        "![validation curves](min_time_plan_residual_curves.png)",
    ]
    friction, nominal = learned["friction"], learned["nominal"]
    headline = (
        f"{pairs} test pairs with friction, mean gap [95 % CI]: plan residual SAC on time_optimal "
        f"{_cell(friction)} ({len(seeds)} seeds; every seed: "
        + ", ".join(percent(m) for _, m, _ in friction["seeds"] or [])
        + "), "
        + ", ".join(f"{name} {_cell(analytic[(name, 'friction')])}" for name in references)
        + f"; nominal {_cell(nominal)} (time_optimal {_cell(analytic[('time_optimal', 'nominal')])})"
    )
    return headline, "\n".join(lines)


def plot_curves(records: dict[str, Any], path: Path) -> None:
    """Every seed's validation score (the mean gap, %) against agent steps and wall time, and the mean
    friction scale it chose."""
    figure = Figure(figsize=(14, 4.2), layout="constrained")
    by_steps, by_minutes, scales = figure.subplots(1, 3)
    for run in records["runs"]:
        steps = [row["steps"] for row in run["curve"]]
        score = [100 * row["score"] for row in run["curve"]]
        label = f"seed {run['seed']}"
        by_steps.plot(steps, score, linewidth=0.8, label=label)
        by_minutes.plot([row["minutes"] for row in run["curve"]], score, linewidth=0.8, label=label)
        scales.plot(steps, [row["mean_scale"] for row in run["curve"]], linewidth=0.8, label=label)
    scales.axhline(1.0, color="k", linestyle="--", linewidth=0.8, label="the documented friction (never told)")
    for ax, label in ((by_steps, "agent steps (episodes)"), (by_minutes, "wall time of the run [min]")):
        ax.set(xlabel=label, ylabel="validation score: mean gap [%]", title="validation pairs, mean over the plants")
    scales.set(xlabel="agent steps (episodes)", ylabel="mean friction scale chosen", title="what the agent chooses")
    for ax in (by_steps, by_minutes, scales):
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=7)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=110)
