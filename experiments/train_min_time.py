"""The learned minimum-time policies: a residual SAC on time_optimal and SAC from scratch, nominal and with friction.

For each condition (PumaReachMinTime-v0 nominal and with the joint friction) and seed, trains the
residual agent on the ``time_optimal`` base and SAC from scratch with the same hyperparameters,
observation, shaped reward and budget (``puma_gym.baselines.training``; ``MinTimeShaping``),
``--jobs`` runs at a time (one per core). Every best model is then evaluated deterministically on
the default env (home to ready, as `puma-gym compare` runs it) by its optimality gap, and the
table (mean +- std over seeds, beside the analytic baselines of the same run) and the learning
curves of the gap are written to ``docs/results/min_time_learning.md`` and
``docs/results/min_time_learning_curves.png``. ``--report-only`` rewrites them from the runs
already in ``--out``, without training.

    python experiments/train_min_time.py [--timesteps 30000] [--seeds 0 1] [--jobs 2]
"""

from __future__ import annotations

import csv
import json
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from _common import RESULTS_DIR, write_results

import puma_gym  # noqa: F401  (registers the envs)
from puma_gym.baselines.registry import residual_policy
from puma_gym.baselines.train_config import TrainConfig
from puma_gym.config import parse
from puma_gym.rollout import CONDITIONS, make_env, run_episode

ENV_ID = "PumaReachMinTime-v0"
KINDS = {"residual SAC on time_optimal": "time_optimal", "SAC from scratch": "none"}
BASELINES = ("time_optimal", "computed_torque_fastest_cubic", "joint_pd_fastest_cubic")


def friction_scale(condition: str) -> float:
    """The friction_scale of a comparison condition (nominal: 0, friction: 1)."""
    return CONDITIONS[condition].get("friction_scale", 0.0)


@dataclass
class Args:
    timesteps: int = 30_000
    seeds: list[int] = field(default_factory=lambda: [0, 1])
    jobs: int = 2
    eval_every: int = 2_500
    out: str = "runs/min_time_experiment"
    docs: str = ""  # folder for the results page and figure (default docs/results, and README's headline)
    report_only: bool = False


def gap_on_default_env(condition: str, policy: str, model: str | None = None) -> float:
    """The optimality gap of a deterministic episode on the default env under ``condition`` (inf if it
    does not arrive)."""
    if model is None:
        return run_episode(ENV_ID, policy, 0, condition=condition).optimality_gap
    env = make_env(ENV_ID, condition)
    return run_episode(ENV_ID, policy, 0, condition=condition, policy=residual_policy(model, env)).optimality_gap


def train_all(args: Args) -> dict:
    """Train every (condition, kind, seed); evaluate the best models; save and return the rows."""
    from puma_gym.baselines.training import train

    # Seeding: each run's SAC, env resets and action noise are seeded by its own seed.
    configs = [
        TrainConfig(
            env_id=ENV_ID,
            base=base,
            friction_scale=friction_scale(condition),
            timesteps=args.timesteps,
            seed=seed,
            eval_every=args.eval_every,
            out=args.out,
            progress=False,
        )
        for condition in CONDITIONS
        for base in KINDS.values()
        for seed in args.seeds
    ]
    start = time.perf_counter()
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        results = list(pool.map(train, configs))
    hours = (time.perf_counter() - start) / 3600
    rows = []
    for condition in CONDITIONS:
        for name in BASELINES:
            rows.append((condition, name, [gap_on_default_env(condition, name)], None, None, None, None))
        for kind, base in KINDS.items():
            runs = [r for r in results if r["config"]["friction_scale"] == friction_scale(condition)]
            runs = [r for r in runs if r["config"]["base"] == base]
            gaps = [gap_on_default_env(condition, kind, r["model"]) for r in runs]
            minutes = float(np.mean([r["minutes"] for r in runs]))
            curves = [r["learning_curve"] for r in runs]
            models = [r["model"] for r in runs]
            rows.append((condition, kind, gaps, minutes, [r["best"]["steps"] for r in runs], curves, models))
    saved = {"rows": rows, "hours": hours, "timesteps": args.timesteps, "seeds": args.seeds, "jobs": args.jobs}
    Path(args.out).mkdir(parents=True, exist_ok=True)
    (Path(args.out) / "results.json").write_text(json.dumps(saved, indent=1, default=float))
    return saved


def percent(value: float) -> str:
    return f"{100 * value:+.1f} %" if math.isfinite(value) else "does not arrive"


def main() -> None:
    args = parse(Args, description=__doc__)
    saved = json.loads((Path(args.out) / "results.json").read_text()) if args.report_only else train_all(args)
    lines = [
        f"{saved['timesteps']:,} agent steps per run (agent at 50 Hz, action_repeat 10), seeds {saved['seeds']}, "
        f"{saved['jobs']} runs in parallel, {saved['hours']:.2f} h in all; reward shaped for learning "
        "(-1 per agent step + 10 per rad of potential-based progress to the goal, `MinTimeShaping`), "
        f"training starts with 0.01 rad of noise. Each best model evaluated deterministically on the default "
        f"{ENV_ID} (home to ready; optimum 0.2498 s), beside the analytic baselines of the same run.",
        "",
        "| condition | policy | optimality gap, mean +- std | per seed | training (min/run) | best at step |",
        "|---|---|---|---|---|---|",
    ]
    summary = {}
    for condition, kind, gaps, minutes, best, _, _ in saved["rows"]:
        finite = [g for g in gaps if math.isfinite(g)]
        mean = float(np.mean(gaps)) if len(finite) == len(gaps) else math.inf
        std = float(np.std(gaps)) if len(finite) == len(gaps) else math.nan
        summary[(condition, kind)] = mean
        if minutes is None:
            lines.append(f"| {condition} | {kind} (analytic) | {percent(mean)} | - | - | - |")
            continue
        spread = f" +- {100 * std:.1f} %" if math.isfinite(std) else ""
        seeds = ", ".join(percent(g) for g in gaps)
        lines.append(
            f"| {condition} | {kind} | {percent(mean)}{spread} | {seeds} | {minutes:.1f} | "
            f"{', '.join(str(b) for b in best)} |"
        )
    folder = Path(args.docs) if args.docs else RESULTS_DIR
    folder.mkdir(parents=True, exist_ok=True)
    plot_curves(saved["rows"], summary, folder / "min_time_learning_curves.png")
    lines += ["", "![learning curves of the gap](min_time_learning_curves.png)"]
    residual, base = summary[("friction", "residual SAC on time_optimal")], summary[("friction", "time_optimal")]
    headline = (
        f"with the unmodelled friction the residual SAC brings time_optimal's gap on {ENV_ID} from {percent(base)} "
        f"to {percent(residual)} ({saved['timesteps']:,} agent steps, {len(saved['seeds'])} seeds); "
        f"SAC from scratch: {percent(summary[('friction', 'SAC from scratch')])}"
    )
    print(
        write_results(
            "min_time_learning", "Learning minimum-time reaching", "\n".join(lines), headline, args.docs
        ).read_text()
    )


def read_curve(path: str) -> list[dict[str, str]]:
    with open(path) as handle:
        return list(csv.DictReader(handle))


def plot_curves(rows, summary, path: Path) -> None:
    """The evaluation gap (failures at the time limit) against agent steps, mean +- std over seeds."""
    figure = Figure(figsize=(12, 4.5), layout="constrained")
    axes = figure.subplots(1, 2, sharey=True)
    curves = {(condition, kind): paths for condition, kind, _, _, _, paths, _ in rows if paths}
    for ax, condition in zip(axes, CONDITIONS):
        for k, kind in enumerate(KINDS):
            runs = [read_curve(p) for p in curves[(condition, kind)]]
            steps = np.array([float(row["steps"]) for row in runs[0]])
            scores = np.array([[100 * float(row["score"]) for row in run][: len(steps)] for run in runs])
            mean, std = scores.mean(axis=0), scores.std(axis=0)
            ax.plot(steps, mean, color=f"C{k}", label=kind)
            ax.fill_between(steps, mean - std, mean + std, color=f"C{k}", alpha=0.25)
        for k, name in enumerate(BASELINES[:2]):
            if math.isfinite(summary[(condition, name)]):
                ax.axhline(100 * summary[(condition, name)], color=f"C{k + 2}", linestyle="--", linewidth=1, label=name)
        ax.set(title=f"{ENV_ID}, {condition}", xlabel="agent steps", yscale="symlog")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best")
    axes[0].set_ylabel("evaluation gap [%] (a failure at the time limit)")
    figure.savefig(path, dpi=110)


if __name__ == "__main__":
    main()
