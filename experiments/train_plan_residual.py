"""The plan residual on the goal bank: SAC choosing the friction ``time_optimal`` replans with.

``docs/results/min_time_headroom.md`` measured that a bounded correction of ``time_optimal``'s torque
cannot win back what friction costs it, because the time is lost in the plan. So this residual
acts on the plan (``puma_gym.baselines.plan_residual``): after 5 control steps it chooses the
friction scale of the replan from what the window measured. Three splits, never mixed: each seed
trains on the bank's ``train`` pairs with the documented joint friction
(``puma_gym.baselines.plan_training``), its checkpoint is chosen on the first ``--eval-pairs``
``validation`` pairs (the untrained agent, which is ``time_optimal``, included: chosen, it is
reported as "no gain"), and the chosen zip is scored by `puma-gym evaluate`'s ``min_time``
protocol on the ``test`` pairs, nominal and with friction, beside ``time_optimal``,
``time_optimal_adaptive`` (the least-squares fit of the same window) and the oracle, scored the
same way in the same run. Every learned figure is a mean +- std over the seeds with each seed's value.

Writes ``docs/results/min_time_plan_residual.md``, the learning curves as
``docs/results/min_time_plan_residual_curves.png`` and their data as
``docs/results/min_time_plan_residual_curves.csv`` (with ``--name``, pages of that name).
``--report-only`` rewrites them from the runs in ``--out``.

    python experiments/train_plan_residual.py [--timesteps 1000] [--seeds 0 1 2] [--jobs 2]
"""

from __future__ import annotations

import csv
import json
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from _common import (
    RESULTS_DIR,
    arrived_mean,
    below_half,
    gap_cells,
    percent,
    read_curve,
    score_on_test_bank,
    spread,
    write_results,
)

from puma_gym.baselines.plan_residual import PLAN_SCALE_MAX
from puma_gym.baselines.plan_training import PlanTrainConfig, train_plan_residual
from puma_gym.evaluate.scorecard import read_number
from puma_gym.rollout import CONDITIONS
from puma_gym.tasks.goal_bank import load_bank
from puma_gym.workers import fresh_pool

NAME = "min_time_plan_residual"
REFERENCES = ("time_optimal", "time_optimal_adaptive", "time_optimal_oracle")
LEARNED = "plan residual SAC on time_optimal"


@dataclass
class Args:
    timesteps: int = 1000  # agent steps per seed: one episode each
    seeds: list[int] = field(default_factory=lambda: [0, 1, 2])
    jobs: int = 2
    eval_every: int = 100
    eval_pairs: int = 25  # validation pairs the checkpoints are chosen on
    test_pairs: int = 0  # test pairs scored (0: all of the split, the protocol's complete figure)
    # The plants each training episode is drawn from (the bank's: 0 nominal, 1 the documented friction);
    # validation scores each on its own pairs.
    friction_scales: list[float] = field(default_factory=lambda: [1.0])
    name: str = NAME  # the results page (and its curves) the run writes
    out: str = ""  # the runs' folder (default runs/<name>)
    docs: str = ""  # folder for the results page and figure (default docs/results, and README's headline)
    report_only: bool = False


def train_all(args: Args) -> dict:
    """Train every seed, ``jobs`` at a time; score each chosen zip and the references on the test split."""
    configs = [
        PlanTrainConfig(seed=seed, timesteps=args.timesteps, eval_every=args.eval_every, eval_pairs=args.eval_pairs,
                        friction_scales=tuple(args.friction_scales), out=args.out)
        for seed in args.seeds
    ]  # fmt: skip
    if args.jobs == 1:
        results = [train_plan_residual(config) for config in configs]
    else:
        with fresh_pool(min(args.jobs, len(configs))) as pool:
            results = list(pool.map(train_plan_residual, configs))
    scorecards = Path(args.out) / "scorecards"
    runs = [
        {
            "seed": result["config"]["seed"],
            "chosen_at": result["best"]["steps"],
            "validation": result["best"]["score"],
            "minutes": result["minutes"],
            "curve": result["learning_curve"],
            "model": result["model"],
            "test": score_on_test_bank(
                result["model"], "", scorecards, args.test_pairs, args.jobs, algo="sac",
                label=f"plan_residual_seed{result['config']['seed']}",
            ),
        }
        for result in results
    ]  # fmt: skip
    references = {name: score_on_test_bank(name, "", scorecards, args.test_pairs, args.jobs) for name in REFERENCES}
    saved = {
        "runs": runs,
        "references": references,
        "timesteps": args.timesteps,
        "seeds": args.seeds,
        "jobs": args.jobs,
        "eval_pairs": args.eval_pairs,
        "eval_every": args.eval_every,
        "test_pairs": args.test_pairs or len(load_bank("test")),
        "friction_scales": args.friction_scales,
    }
    Path(args.out).mkdir(parents=True, exist_ok=True)
    (Path(args.out) / "results.json").write_text(json.dumps(saved, indent=1))
    return saved


def seed_cell(run: dict, condition: str) -> str:
    aggregate = run["test"][condition]
    untrained = " (step 0 chosen: no gain)" if run["chosen_at"] == 0 else ""
    return f"seed {run['seed']}: {percent(arrived_mean(aggregate))}, {aggregate['success_rate']:.0%}{untrained}"


def table(saved: dict) -> list[str]:
    lines = [
        "| condition | policy | test: mean gap (arrived) | median gap | success | per seed: mean gap, success | "
        "chosen at step | training (min/run) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    runs = saved["runs"]
    for condition in CONDITIONS:
        for name, aggregates in saved["references"].items():
            lines.append(f"| {condition} | {name} (analytic) | {gap_cells(aggregates[condition])} | - | - | - |")
        tests = [run["test"][condition] for run in runs]
        medians = [read_number(t["gap"]["median"]) for t in tests]
        lines.append(
            f"| {condition} | {LEARNED} | {spread([arrived_mean(t) for t in tests])} | {spread(medians)} | "
            f"{100 * np.mean([t['success_rate'] for t in tests]):.1f} % | "
            f"{'; '.join(seed_cell(run, condition) for run in runs)} | "
            f"{', '.join(str(run['chosen_at']) for run in runs)} | {np.mean([run['minutes'] for run in runs]):.1f} |"
        )
    return lines


def write_curves(saved: dict, folder: Path, name: str) -> None:
    """Every seed's validation curve as one CSV and a figure: the score against agent steps and wall
    time (each seed a thin line, the mean +- std a band) and the mean friction scale the agent chose."""
    columns = ["seed", "steps", "minutes", "score", "gap", "success", "mean_scale"]
    rows = [{"seed": run["seed"], **{k: row[k] for k in columns[1:]}} for run in saved["runs"]
            for row in read_curve(run["curve"])]  # fmt: skip
    with (folder / f"{name}.csv").open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=columns)
        writer.writeheader()
        writer.writerows(rows)
    figure = Figure(figsize=(14, 4.2), layout="constrained")
    by_steps, by_minutes, scales = figure.subplots(1, 3)
    curves = [[r for r in rows if r["seed"] == run["seed"]] for run in saved["runs"]]
    length = min(len(c) for c in curves)
    steps = np.array([float(r["steps"]) for r in curves[0][:length]])
    score = np.array([[100 * float(r["score"]) for r in c[:length]] for c in curves])
    for curve, values in zip(curves, score):
        label = f"seed {curve[0]['seed']}"
        by_steps.plot(steps, values, linewidth=0.7, alpha=0.7, label=label)
        by_minutes.plot([float(r["minutes"]) for r in curve[:length]], values, linewidth=0.8, label=label)
        scales.plot(steps, [float(r["mean_scale"]) for r in curve[:length]], linewidth=0.8, label=label)
    by_steps.plot(steps, score.mean(axis=0), color="k", linewidth=2, label=f"mean of {len(curves)} seeds")
    by_steps.fill_between(steps, score.mean(axis=0) - score.std(axis=0), score.mean(axis=0) + score.std(axis=0),
                          color="k", alpha=0.15)  # fmt: skip
    plants = "with friction" if saved.get("friction_scales", [1.0]) == [1.0] else "the mean over the plants"
    scales.axhline(1.0, color="k", linestyle="--", linewidth=0.8, label="the documented friction (never told)")
    for ax, label in ((by_steps, "agent steps (episodes)"), (by_minutes, "wall time of the run [min]")):
        ax.set(xlabel=label, ylabel="validation score: mean gap [%]", title=f"validation pairs, {plants}")
    scales.set(xlabel="agent steps (episodes)", ylabel="mean friction scale chosen", title="what the agent chooses")
    for ax in (by_steps, by_minutes, scales):
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=7)
    figure.savefig(folder / f"{name}.png", dpi=110)


def run_sidecar(saved: dict) -> dict:
    """The first run's sidecar: the SAC settings every run of a study shares."""
    return json.loads(Path(saved["runs"][0]["model"]).with_suffix(".json").read_text())


def agent_settings(saved: dict) -> str:
    """The runs' SAC settings beside the residual agent's hyperparameters, as their sidecars recorded them."""
    sidecar = run_sidecar(saved)
    entropy = sidecar.get("target_entropy")
    target = (
        f"an entropy target of {entropy:g} (`puma_gym.baselines.plan_training` says why)"
        if entropy is not None
        else "SB3's default entropy target, -1"
    )
    return (
        f"the residual agent's hyperparameters with {sidecar['gradient_steps']} gradient steps per agent step at a "
        f"learning rate of {sidecar['learning_rate']:g}, an initial noise of {sidecar['initial_std']:g} "
        f"and {target}"
    )


def trained_on(plants: list[float]) -> str:
    """The training plants in words."""
    if plants == [1.0]:
        return "with the documented joint friction"
    return "with each episode's friction drawn from " + ", ".join(f"{p:g}x" for p in plants) + " of the documented one"


def main() -> None:
    from puma_gym.config import parse

    args = parse(Args, description=__doc__)
    args.out = args.out or f"runs/{args.name}"
    saved = json.loads((Path(args.out) / "results.json").read_text()) if args.report_only else train_all(args)
    folder = Path(args.docs) if args.docs else RESULTS_DIR
    folder.mkdir(parents=True, exist_ok=True)
    curves = f"{args.name}_curves"
    write_curves(saved, folder, curves)
    plants = saved.get("friction_scales", [1.0])
    base = saved["references"]["time_optimal"]["friction"]
    half = arrived_mean(base) / 2
    learned = [run["test"]["friction"] for run in saved["runs"]]
    met = sum(below_half(t, half) for t in learned)
    friction_gaps = spread([arrived_mean(t) for t in learned])
    oracle = arrived_mean(saved["references"]["time_optimal_oracle"]["friction"])
    adaptive = arrived_mean(saved["references"]["time_optimal_adaptive"]["friction"])
    lines = [
        f"{saved['timesteps']:,} agent steps (episodes) per seed, seeds {saved['seeds']}, {saved['jobs']} at a time. "
        f"The agent observes the first {run_sidecar(saved)['estimate_steps']} control steps of time_optimal's motion "
        "(the unexplained torque and the model file's friction at the measured speeds: the moments a least-squares "
        f"fit reads, per joint) and chooses the friction scale of the replan, {PLAN_SCALE_MAX:g} |action| (0 keeps "
        "the first plan). Trained on the goal "
        f"bank's train pairs {trained_on(plants)}; reward: minus the time to the goal (the time "
        "limit if the arm never arrives) over the first plan's duration. The checkpoint of each seed chosen "
        f"every {saved['eval_every']} agent steps on validation pairs 0-{saved['eval_pairs'] - 1}"
        f"{' of each of those plants' if len(plants) > 1 else ''} (the mean gap, "
        "a failure at its time limit; the untrained agent, exactly time_optimal, is a checkpoint too); reported "
        f"on the test split ({saved['test_pairs']} pairs) by `puma-gym evaluate --protocol min_time`: settled "
        "arrival, the gap against the optimum of the plant each episode runs. The references were scored in "
        f"the same run. SAC: {agent_settings(saved)}.",
        "",
        *table(saved),
        "",
        f"With friction, a mean gap of at most half of time_optimal's ({percent(half)}) "
        f"with at least 95 % of the test pairs arriving: met by {met} of {len(learned)} seeds.",
        "",
        f"![validation curves]({curves}.png) (data: [{curves}.csv]({curves}.csv))",
    ]
    nominal = spread([arrived_mean(run["test"]["nominal"]) for run in saved["runs"]])
    base_nominal = arrived_mean(saved["references"]["time_optimal"]["nominal"])
    headline = (
        f"test bank, plan residual SAC on time_optimal ({len(learned)} seeds x {saved['timesteps']:,} episodes"
        f"{', nominal and friction plants' if len(plants) > 1 else ''}, chosen on validation pairs): friction "
        f"{friction_gaps} ({met}/{len(learned)} seeds within half of time_optimal's, {percent(half)}; time_optimal "
        f"{percent(arrived_mean(base))}, time_optimal_adaptive {percent(adaptive)}, oracle {percent(oracle)}); "
        f"nominal {nominal} (time_optimal {percent(base_nominal)})"
    )
    title = "A residual on time_optimal's plan, learned" + (f", {trained_on(plants)}" if len(plants) > 1 else "")
    title += "" if "target_entropy" in run_sidecar(saved) else ", SB3's default entropy target"
    page = write_results(args.name, title, "\n".join(lines), headline, args.docs)
    print(page.read_text())


if __name__ == "__main__":
    main()
