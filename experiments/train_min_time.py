"""The learned minimum-time policies on the goal bank: a residual SAC on time_optimal and SAC from scratch.

Three splits, never mixed (the goal bank's, ``puma_gym.tasks.goal_bank``): each run trains on the
``train`` pairs with the documented joint friction, its checkpoint is chosen on the first
``--eval-pairs`` ``validation`` pairs (every ``--eval-every`` agent steps, the untrained agent
included: chosen, it is reported as "no gain"), and the chosen model is scored by `puma-gym
evaluate`'s ``min_time`` protocol on the ``test`` pairs (settled arrival, against the optimum of the
plant each episode runs), nominal and with friction, beside ``time_optimal`` and the oracle scored
the same way. The residual agent and SAC from scratch share the hyperparameters, observation,
shaped reward and budget (``puma_gym.baselines.training``; ``MinTimeShaping``); ``--jobs`` runs at
a time (one per core). Every figure is a mean +- std over the seeds with each seed's value.

Writes ``docs/results/min_time_learning.md``, the learning curves (validation score against agent
steps and wall time, per seed) as ``docs/results/min_time_learning_curves.png`` and their data as
``docs/results/min_time_learning_curves.csv``. ``--report-only`` rewrites them from the runs in ``--out``.

    python experiments/train_min_time.py [--timesteps 40000] [--seeds 0 1 2] [--jobs 2]
"""

from __future__ import annotations

import csv
import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import gymnasium as gym
import numpy as np
from matplotlib.figure import Figure

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from _common import RESULTS_DIR, percent, read_curve, run_trainings, spread, write_results

import puma_gym  # noqa: F401  (registers the envs)
from puma_gym.baselines.train_config import TrainConfig, wrap
from puma_gym.config import parse
from puma_gym.evaluate import EvaluateConfig, evaluate
from puma_gym.evaluate.scorecard import read_number
from puma_gym.rollout import CONDITIONS
from puma_gym.tasks.goal_bank import load_bank

ENV_ID = "PumaReachMinTime-v0"
KINDS = {"residual SAC on time_optimal": "time_optimal", "SAC from scratch": "none"}
REFERENCES = ("time_optimal", "time_optimal_oracle")
TRAIN_FRICTION = 1.0  # the documented joint friction, unmodelled by time_optimal's plan
CURVE_FILE = "min_time_learning_curves"


@dataclass
class Args:
    timesteps: int = 40_000
    seeds: list[int] = field(default_factory=lambda: [0, 1, 2])
    kinds: list[str] = field(default_factory=lambda: list(KINDS.values()))  # bases: time_optimal, none (scratch)
    jobs: int = 2
    eval_every: int = 2_500
    eval_pairs: int = 25  # validation pairs the checkpoints are chosen on
    test_pairs: int = 0  # test pairs scored (0: all of the split, the protocol's complete figure)
    fade_radius: float = 0.0  # rad: the residual weighed by min(1, |q - goal| / R) (0: whole, as before)
    observe_disturbance: bool = False  # every agent also observes the unexplained torque (baselines.disturbance)
    name: str = "min_time_learning"  # the results page (and its curves) the run writes
    out: str = ""  # the runs' folder (default runs/min_time_experiment; with another --name, runs/<name>)
    docs: str = ""  # folder for the results page and figure (default docs/results, and README's headline)
    report_only: bool = False


def configs(args: Args) -> list[TrainConfig]:
    # Seeding: each run's SAC, its draws of train pairs and its action noise, by its own seed.
    return [
        TrainConfig(
            env_id=ENV_ID,
            base=base,
            friction_scale=TRAIN_FRICTION,
            bank=True,
            eval_episodes=args.eval_pairs,
            timesteps=args.timesteps,
            seed=seed,
            eval_every=args.eval_every,
            fade_radius=(args.fade_radius or None) if base != "none" else None,
            observe_disturbance=args.observe_disturbance,
            out=args.out,
            progress=False,
        )
        for base in args.kinds
        for seed in args.seeds
    ]


def scored(policy: str, args: Args, folder: Path) -> dict:
    """The test-split aggregates of ``policy`` (a registered name or a trained zip), per condition."""
    zipped = policy.endswith(".zip")
    config = EvaluateConfig(
        protocol="min_time",
        split="test",
        policy=policy,
        algo="sac" if zipped else None,
        episodes=args.test_pairs or None,
        references=False,
        out=str(folder),
        jobs=args.jobs,
    )
    card = evaluate(config).card
    return {a["condition"]: a for a in card["aggregates"]}


def train_all(args: Args) -> dict:
    """Train every (kind, seed); score each chosen model and the references on the test split; save."""
    results, hours = run_trainings(configs(args), args.jobs)
    out = Path(args.out)
    runs = []
    for result in results:
        config = result["config"]
        kind = next(k for k, base in KINDS.items() if base == config["base"])
        test = scored(result["model"], args, out / "scorecards" / Path(result["model"]).parent.name)
        runs.append(
            {
                "kind": kind,
                "seed": config["seed"],
                "chosen_at": result["best"]["steps"],
                "validation": result["best"]["score"],
                "minutes": result["minutes"],
                "curve": result["learning_curve"],
                "test": test,
            }
        )
    references = {name: scored(name, args, out / "scorecards" / name) for name in REFERENCES}
    saved = {
        "runs": runs,
        "references": references,
        "hours": hours,
        "timesteps": args.timesteps,
        "seeds": args.seeds,
        "jobs": args.jobs,
        "eval_pairs": args.eval_pairs,
        "eval_every": args.eval_every,
        "test_pairs": args.test_pairs or len(load_bank("test")),
        "fade_radius": args.fade_radius,
        "observe_disturbance": args.observe_disturbance,
    }
    out.mkdir(parents=True, exist_ok=True)
    (out / "results.json").write_text(json.dumps(saved, indent=1))
    return saved


def constant_residual_arrivals(pairs: int, outputs=(0.0, 0.05, 0.1, 0.25, 0.5)) -> dict[str, int]:
    """How many of the first ``pairs`` validation pairs (with friction) time_optimal still reaches when
    the residual agent's output is a constant: what the residual's range leaves of settled arrival."""
    scale = TrainConfig(env_id=ENV_ID, base="time_optimal").scale
    arrivals = {}
    for output in outputs:
        env = wrap(gym.make(ENV_ID, friction_scale=TRAIN_FRICTION, bank="validation"), "time_optimal", scale, 10)
        reached = 0
        for pair in range(pairs):
            env.reset(seed=0, options={"pair": pair})
            while True:
                _, _, terminated, truncated, info = env.step(np.full(3, output, dtype=np.float32))
                if terminated or truncated:
                    break
            reached += bool(info["is_success"])
        arrivals[f"{output:g}"] = reached
    return arrivals


def figures(aggregate: dict) -> tuple[float, float, float]:
    """(success rate, mean gap over the pairs that arrived, median gap over all pairs) of a test aggregate."""
    gap = aggregate["gap"]
    arrived = gap["arrived_mean"] if gap["arrived_mean"] is not None else math.inf
    return aggregate["success_rate"], arrived, read_number(gap["median"])


def seed_cell(run: dict, condition: str) -> str:
    success, arrived, _ = figures(run["test"][condition])
    untrained = " (step 0 chosen: no gain)" if run["chosen_at"] == 0 else ""
    return f"seed {run['seed']}: {percent(arrived)}, {success:.0%}{untrained}"


def table(saved: dict) -> tuple[list[str], dict]:
    lines = [
        "| condition | policy | test: mean gap (arrived) | median gap | success | per seed: mean gap, success | "
        "chosen at step | training (min/run) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    summary = {}
    for condition in CONDITIONS:
        for name, aggregates in saved["references"].items():
            success, arrived, median = figures(aggregates[condition])
            summary[(condition, name)] = (arrived, success)
            cells = f"{percent(arrived)} | {percent(median)} | {success:.1%}"
            lines.append(f"| {condition} | {name} (analytic) | {cells} | - | - | - |")
        for kind in trained_kinds(saved):
            runs = [r for r in saved["runs"] if r["kind"] == kind]
            values = [figures(r["test"][condition]) for r in runs]
            success = [v[0] for v in values]
            summary[(condition, kind)] = (float(np.mean([v[1] for v in values])), float(np.mean(success)))
            lines.append(
                f"| {condition} | {kind} | {spread([v[1] for v in values])} | {spread([v[2] for v in values])} | "
                f"{spread(success, 100, ' %').lstrip('+')} | {'; '.join(seed_cell(r, condition) for r in runs)} | "
                f"{', '.join(str(r['chosen_at']) for r in runs)} | {np.mean([r['minutes'] for r in runs]):.1f} |"
            )
    return lines, summary


def trained_kinds(saved: dict) -> list[str]:
    """The kinds of ``KINDS`` that ``saved`` has runs of, in ``KINDS``' order."""
    return [kind for kind in KINDS if any(run["kind"] == kind for run in saved["runs"])]


def write_curves(saved: dict, folder: Path, name: str = CURVE_FILE) -> None:
    """Every run's validation curve as one CSV (kind, seed, steps, minutes, score, success) and a figure:
    the score against agent steps and against wall time, each seed a thin line, the mean +- std a band."""
    rows = [
        {"kind": run["kind"], "seed": run["seed"], **{k: row[k] for k in ("steps", "minutes", "score", "success")}}
        for run in saved["runs"]
        for row in read_curve(run["curve"])
    ]
    with (folder / f"{name}.csv").open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=["kind", "seed", "steps", "minutes", "score", "success"])
        writer.writeheader()
        writer.writerows(rows)
    figure = Figure(figsize=(12, 4.5), layout="constrained")
    by_steps, by_minutes = figure.subplots(1, 2, sharey=True)
    for k, kind in enumerate(trained_kinds(saved)):
        curves = [[r for r in rows if r["kind"] == kind and r["seed"] == seed] for seed in saved["seeds"]]
        length = min(len(c) for c in curves)
        steps = np.array([float(r["steps"]) for r in curves[0][:length]])
        scores = np.array([[100 * float(r["score"]) for r in c[:length]] for c in curves])
        for curve, score in zip(curves, scores):
            minutes = [float(r["minutes"]) for r in curve[:length]]
            by_steps.plot(steps, score, color=f"C{k}", linewidth=0.6, alpha=0.6)
            by_minutes.plot(minutes, score, color=f"C{k}", linewidth=0.8, label=f"{kind}, seed {curve[0]['seed']}")
        mean, std = scores.mean(axis=0), scores.std(axis=0)
        by_steps.plot(steps, mean, color=f"C{k}", linewidth=2, label=f"{kind}, mean of {len(curves)} seeds")
        by_steps.fill_between(steps, mean - std, mean + std, color=f"C{k}", alpha=0.2)
    for ax, label in ((by_steps, "agent steps"), (by_minutes, "wall time of the run [min]")):
        ax.set(xlabel=label, yscale="symlog", title=f"{ENV_ID} with friction: validation pairs")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=7)
    by_steps.set_ylabel("validation score: mean gap [%], a failure at its time limit")
    figure.savefig(folder / f"{name}.png", dpi=110)


def faded_arrivals(saved: dict) -> str:
    """With a fade: the least validation success over every residual checkpoint (the fade's effect)."""
    if not saved.get("fade_radius"):
        return ""
    runs = [r for r in saved["runs"] if r["kind"] == "residual SAC on time_optimal"]
    least = min(float(row["success"]) for run in runs for row in read_curve(run["curve"]))
    return (
        f" (That is without the fade. With it, the least validation success over every checkpoint of every "
        f"residual seed is {least:.0%}.)"
    )


def main() -> None:
    args = parse(Args, description=__doc__)
    args.out = args.out or ("runs/min_time_experiment" if args.name == "min_time_learning" else f"runs/{args.name}")
    saved = json.loads((Path(args.out) / "results.json").read_text()) if args.report_only else train_all(args)
    if "constant_residual" not in saved:  # measured once, kept beside the runs
        saved["constant_residual"] = constant_residual_arrivals(saved["eval_pairs"])
        (Path(args.out) / "results.json").write_text(json.dumps(saved, indent=1))
    rows, summary = table(saved)
    curves = CURVE_FILE if args.name == "min_time_learning" else f"{args.name}_curves"
    fade = saved.get("fade_radius", 0.0)
    faded = (
        f" The residual fades near the goal: weighed by min(1, |q - goal| / {fade:g} rad), it vanishes where "
        "a held residual keeps the arm from settling (`--fade-radius`)."
        if fade
        else ""
    )
    if saved.get("observe_disturbance"):
        faded += (
            " Every agent (the residual and SAC from scratch: the same observation) also observes the torque the "
            "nominal model did not explain over its last agent step "
            "(`observe_disturbance`, puma_gym/baselines/disturbance.py)."
        )
    scale = TrainConfig(env_id=ENV_ID, base="time_optimal").scale
    constant = "; ".join(
        f"{100 * scale * float(output):g} % of the torque limits: {reached}"
        for output, reached in saved["constant_residual"].items()
    )
    lines = [
        f"{saved['timesteps']:,} agent steps per run (agent at 50 Hz, action_repeat 10), seeds {saved['seeds']}, "
        f"{saved['jobs']} runs in parallel, {saved['hours']:.2f} h in all. Trained on the goal bank's train "
        f"pairs with the documented joint friction (`friction_scale=1`); reward shaped for learning (-1 per agent "
        "step + 10 per rad of potential-based progress to the goal, `MinTimeShaping`). The checkpoint of each "
        f"seed chosen every {saved['eval_every']:,} agent steps on validation pairs 0-{saved['eval_pairs'] - 1} "
        "(the mean gap, a failure at its time limit; the untrained agent is a checkpoint too); reported on the "
        f"test split ({saved['test_pairs']} pairs) by `puma-gym evaluate --protocol min_time`: settled arrival, "
        "the gap against the optimum of the plant each episode runs, nominal and with friction. Mean gap over "
        "the pairs that arrived; a learned row is the mean +- std over the seeds, each seed beside it." + faded,
        "",
        *rows,
        "",
        f"What the residual's range leaves of settled arrival: time_optimal with a constant residual on every "
        f"joint, of the first {saved['eval_pairs']} validation pairs with friction reaching and staying in the goal "
        f"band: {constant}. The agent's actions span +-{100 * scale:g} % of the torque limits; at the goal its "
        "output must stay within a few percent of zero, or the arm leaves the 5 mrad band." + faded_arrivals(saved),
        "",
        f"![validation curves]({curves}.png) (data: [{curves}.csv]({curves}.csv))",
    ]
    folder = Path(args.docs) if args.docs else RESULTS_DIR
    folder.mkdir(parents=True, exist_ok=True)
    write_curves(saved, folder, curves)
    residual = summary[("friction", "residual SAC on time_optimal")]
    base, oracle = summary[("friction", "time_optimal")], summary[("friction", "time_optimal_oracle")]
    scratch = summary.get(("friction", "SAC from scratch"))
    residual_runs = [r for r in saved["runs"] if r["kind"] == "residual SAC on time_optimal"]
    untrained = sum(r["chosen_at"] == 0 for r in residual_runs)
    learned = (
        f"no gain: every seed's best validation checkpoint is the untrained one (= time_optimal, {percent(base[0])})"
        if untrained == len(residual_runs)
        else f"a mean gap of {percent(residual[0])} with {residual[1]:.0%} of the pairs reached "
        f"({untrained} of {len(residual_runs)} seeds at step 0; time_optimal {percent(base[0])})"
    )
    headline = (
        f"test bank with friction: the residual SAC on time_optimal{' fading near the goal' if fade else ''} "
        f"({len(saved['seeds'])} seeds, "
        f"{saved['timesteps']:,} agent steps, chosen on validation pairs) {learned}; the oracle {percent(oracle[0])}"
        + (f"; SAC from scratch reaches {scratch[1]:.0%} of the pairs" if scratch else "")
    )
    title = "Learning minimum-time reaching" + (f", the residual fading within {fade:g} rad" if fade else "")
    title += ", observing the disturbance" if saved.get("observe_disturbance") else ""
    print(write_results(args.name, title, "\n".join(lines), headline, args.docs).read_text())


if __name__ == "__main__":
    main()
