"""The residual-RL study: TaskPD vs a residual SAC on it vs SAC from scratch, nominal and with friction.

For each condition (PumaCircle-v0 nominal and with the joint friction) and seed, trains the
residual agent on the TaskPD base and SAC from scratch with the same hyperparameters,
observation, reward and budget (``puma_gym.baselines.training``), ``--jobs`` runs at a time (one
per core). Every best model is then evaluated deterministically on the default env (start
exactly on the circle, as `puma-gym compare` runs it), and the table (mean +- std over seeds) and
the learning curves are written to ``docs/results/residual.md`` and
``docs/results/residual_learning_curves.png``. ``--report-only`` rewrites them from the runs
already in ``--out`` (their results.json and learning curves), without training.

    python experiments/train_residual.py [--timesteps 30000] [--seeds 0 1 2] [--jobs 2]
"""

from __future__ import annotations

import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from _common import RESULTS_DIR, read_curve, write_results

import puma_gym  # noqa: F401  (registers the envs)
from puma_gym.baselines.registry import residual_policy
from puma_gym.baselines.train_config import TrainConfig
from puma_gym.config import parse
from puma_gym.rollout import CONDITIONS, make_env, run_episode

ENV_ID = "PumaCircle-v0"
KINDS = {"residual": "task_pd", "pure SAC": "none"}


def friction_scale(condition: str) -> float:
    """The friction_scale of a comparison condition (nominal: 0, friction: 1)."""
    return CONDITIONS[condition].get("friction_scale", 0.0)


@dataclass
class Args:
    timesteps: int = 30_000
    seeds: list[int] = field(default_factory=lambda: [0, 1, 2])
    jobs: int = 2
    eval_every: int = 2_500
    eval_seeds: list[int] = field(default_factory=lambda: list(TrainConfig.eval_seeds))  # evaluation episodes
    out: str = "runs/residual_experiment"
    docs: str = ""  # folder for the results page and figure (default docs/results, and README's headline)
    report_only: bool = False


def rms_on_default_env(condition: str, model: str | None) -> float:
    """RMS tool position error (m) of a deterministic episode on the default env under ``condition``."""
    if model is None:
        return float(np.sqrt(np.mean(run_episode(ENV_ID, "task_pd", 0, condition=condition).error ** 2)))
    env = make_env(ENV_ID, condition)
    episode = run_episode(ENV_ID, "", 0, condition=condition, policy=residual_policy(model, env))
    return float(np.sqrt(np.mean(episode.error**2)))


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
            eval_seeds=tuple(args.eval_seeds),
            out=args.out,
            progress=False,
        )
        for condition in CONDITIONS
        for base in KINDS.values()
        for seed in args.seeds
    ]
    start = time.perf_counter()
    if args.jobs == 1:  # in this process: no worker to start and import torch again
        results = [train(config) for config in configs]
    else:
        with ProcessPoolExecutor(max_workers=args.jobs) as pool:
            results = list(pool.map(train, configs))
    hours = (time.perf_counter() - start) / 3600
    rows = []
    for condition in CONDITIONS:
        rows.append((condition, "TaskPD (base)", [rms_on_default_env(condition, None)], None, None, None))
        for kind, base in KINDS.items():
            runs = [r for r in results if r["config"]["friction_scale"] == friction_scale(condition)]
            runs = [r for r in runs if r["config"]["base"] == base]
            rms = [rms_on_default_env(condition, r["model"]) for r in runs]
            minutes = float(np.mean([r["minutes"] for r in runs]))
            curves = [r["learning_curve"] for r in runs]
            rows.append((condition, kind, rms, minutes, [r["best"]["steps"] for r in runs], curves))
    saved = {"rows": rows, "hours": hours, "timesteps": args.timesteps, "seeds": args.seeds, "jobs": args.jobs}
    Path(args.out).mkdir(parents=True, exist_ok=True)
    (Path(args.out) / "results.json").write_text(json.dumps(saved, indent=1, default=float))
    return saved


def main() -> None:
    args = parse(Args, description=__doc__)
    saved = json.loads((Path(args.out) / "results.json").read_text()) if args.report_only else train_all(args)
    lines = [
        f"{saved['timesteps']:,} agent steps per run (agent at 50 Hz, action_repeat 10: {10 * saved['timesteps']:,} "
        f"control steps), seeds {saved['seeds']}, {saved['jobs']} runs in parallel, {saved['hours']:.2f} h in all. "
        f"Each best model evaluated deterministically on the default {ENV_ID}; RMS over all 2500 control steps.",
        "",
        "| condition | policy | RMS error (mm), mean +- std | per seed (mm) | vs TaskPD | training (min/run) "
        "| best at step |",
        "|---|---|---|---|---|---|---|",
    ]
    base_by_condition, summary = {}, {}
    for condition, kind, rms, minutes, best, _ in saved["rows"]:
        mean, std = 1e3 * np.mean(rms), 1e3 * np.std(rms)
        summary[(condition, kind)] = (mean, std)
        if kind.startswith("TaskPD"):
            base_by_condition[condition] = mean
            lines.append(f"| {condition} | {kind} | {mean:.3f} | - | - | - | - |")
            continue
        change = 100 * (mean / base_by_condition[condition] - 1)
        seeds = ", ".join(f"{1e3 * r:.3f}" for r in rms)
        lines.append(
            f"| {condition} | {kind} | {mean:.3f} +- {std:.3f} | {seeds} | {change:+.0f} % | {minutes:.1f} | "
            f"{', '.join(str(b) for b in best)} |"
        )
    folder = Path(args.docs) if args.docs else RESULTS_DIR
    folder.mkdir(parents=True, exist_ok=True)
    plot_curves(saved["rows"], base_by_condition, folder / "residual_learning_curves.png")
    lines += ["", "![learning curves](residual_learning_curves.png)"]
    friction, base = summary[("friction", "residual")], base_by_condition["friction"]
    headline = (
        f"with the unmodelled joint friction the residual SAC cuts TaskPD's RMS tracking error on {ENV_ID} from "
        f"{base:.1f} mm to {friction[0]:.1f} +- {friction[1]:.1f} mm ({saved['timesteps']:,} agent steps, "
        f"{len(saved['seeds'])} seeds); SAC from scratch reaches {summary[('friction', 'pure SAC')][0]:.0f} mm"
    )
    print(
        write_results("residual", "Residual reinforcement learning", "\n".join(lines), headline, args.docs).read_text()
    )


def plot_curves(rows, base_by_condition, path: Path) -> None:
    figure = Figure(figsize=(12, 4.5), layout="constrained")
    axes = figure.subplots(1, 2, sharey=True)
    curves = {(condition, kind): paths for condition, kind, _, _, _, paths in rows if paths}
    for ax, condition in zip(axes, CONDITIONS):
        for k, kind in enumerate(KINDS):
            runs = [read_curve(p) for p in curves[(condition, kind)]]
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
