"""The residual-RL experiment of the README: base vs residual SAC vs SAC from scratch.

For each condition (PumaCircle-v0 nominal and with friction) and seed, trains the residual agent
on the TaskPD base and SAC from scratch with the same hyperparameters, observation, reward and
budget (``puma_gym.baselines.training``), two runs at a time (one per core). Then every best
model is evaluated deterministically on the default env (start exactly on the circle, as
`puma-gym compare` runs it), and the table (mean +- std over seeds) and the learning curves
are written to ``--out``.

    python benchmarks/train_residual.py [--timesteps 50000] [--seeds 0 1 2] [--jobs 2]
"""

from __future__ import annotations

import csv
import json
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from datetime import date
from pathlib import Path

import gymnasium as gym
import numpy as np
from _common import parse_options
from matplotlib.figure import Figure

import puma_gym  # noqa: F401  (registers the envs)
from puma_gym.baselines.residual_agent import residual_policy
from puma_gym.baselines.training import TrainConfig, train
from puma_gym.compare import run_episode

ENV_ID = "PumaCircle-v0"
KINDS = {"residual": "task_pd", "pure SAC": "none"}


@dataclass
class Args:
    timesteps: int = 50_000
    seeds: list[int] = field(default_factory=lambda: [0, 1, 2])
    jobs: int = 2
    eval_every: int = 2_500
    out: str = "runs/residual_experiment"
    docs: str = "docs"


def rms_on_default_env(friction: bool, model: str | None) -> float:
    """RMS tool position error (m) of a deterministic episode on the default env."""
    condition = "friction" if friction else "nominal"
    if model is None:
        return float(np.sqrt(np.mean(run_episode(ENV_ID, "task_pd", 0, condition=condition).error ** 2)))
    env = gym.make(ENV_ID, friction=friction, max_episode_steps=-1)
    episode = run_episode(ENV_ID, "", 0, condition=condition, policy=residual_policy(model, env))
    return float(np.sqrt(np.mean(episode.error**2)))


def main() -> None:
    args = parse_options(Args, __doc__)

    # Seeding: each run's SAC, env resets and action noise are seeded by its own seed.
    configs = [
        TrainConfig(
            env_id=ENV_ID,
            base=base,
            friction=friction,
            timesteps=args.timesteps,
            seed=seed,
            eval_every=args.eval_every,
            out=args.out,
        )
        for friction in (False, True)
        for base in KINDS.values()
        for seed in args.seeds
    ]
    start = time.perf_counter()
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        results = list(pool.map(train, configs))
    hours = (time.perf_counter() - start) / 3600

    rows, curves = [], {}
    for friction in (False, True):
        condition = "friction" if friction else "nominal"
        base_rms = rms_on_default_env(friction, None)
        rows.append((condition, "TaskPD (base)", [base_rms], None, None))
        for kind, base in KINDS.items():
            runs = [r for r in results if r["config"]["friction"] == friction and r["config"]["base"] == base]
            rms = [rms_on_default_env(friction, r["model"]) for r in runs]
            minutes = [r["minutes"] for r in runs]
            rows.append((condition, kind, rms, np.mean(minutes), [r["best"]["steps"] for r in runs]))
            curves[(condition, kind)] = [read_curve(r["learning_curve"]) for r in runs]

    out = Path(args.docs)
    out.mkdir(parents=True, exist_ok=True)
    lines = [
        f"Measured {date.today().isoformat()} on the 2-core CI machine: {args.timesteps:,} agent steps per run "
        f"(agent at 50 Hz, action_repeat 10: {10 * args.timesteps:,} control steps), seeds {args.seeds}, "
        f"{args.jobs} runs in parallel, {hours:.2f} h in all.",
        "",
        "| condition | policy | RMS error (mm), mean +- std | vs TaskPD | training (min/run) | best at step |",
        "|---|---|---|---|---|---|",
    ]
    base_by_condition = {}
    for condition, kind, rms, minutes, best in rows:
        mean, std = 1e3 * np.mean(rms), 1e3 * np.std(rms)
        if kind.startswith("TaskPD"):
            base_by_condition[condition] = mean
            lines.append(f"| {condition} | {kind} | {mean:.3f} | - | - | - |")
            continue
        change = 100 * (mean / base_by_condition[condition] - 1)
        lines.append(
            f"| {condition} | {kind} | {mean:.3f} +- {std:.3f} | {change:+.0f} % | {minutes:.1f} | "
            f"{', '.join(str(b) for b in best)} |"
        )
    (out / "residual_results.md").write_text("\n".join(lines) + "\n")
    plot_curves(curves, base_by_condition, out / "residual_learning_curves.png")
    (Path(args.out) / "results.json").write_text(json.dumps({"rows": rows, "hours": hours}, indent=1, default=float))
    print("\n".join(lines))


def read_curve(path: str) -> list[dict[str, str]]:
    with open(path) as handle:
        return list(csv.DictReader(handle))


def plot_curves(curves, base_by_condition, path: Path) -> None:
    figure = Figure(figsize=(12, 4.5), layout="constrained")
    axes = figure.subplots(1, 2, sharey=True)
    for ax, condition in zip(axes, ("nominal", "friction")):
        for k, kind in enumerate(KINDS):
            runs = curves[(condition, kind)]
            steps = np.array([float(row["steps"]) for row in runs[0]])
            errors = np.array([[1e3 * float(row["rms_error"]) for row in run][: len(steps)] for run in runs])
            mean, std = errors.mean(axis=0), errors.std(axis=0)
            ax.plot(steps, mean, color=f"C{k}", label=kind)
            ax.fill_between(steps, mean - std, mean + std, color=f"C{k}", alpha=0.25)
        ax.axhline(base_by_condition[condition], color="k", linestyle="--", linewidth=1, label="TaskPD alone")
        ax.set(title=f"{ENV_ID}, {condition}", xlabel="agent steps", yscale="log")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best")
    axes[0].set_ylabel("evaluation RMS tracking error [mm] (mean +- std over seeds)")
    figure.savefig(path, dpi=110)


if __name__ == "__main__":
    main()
