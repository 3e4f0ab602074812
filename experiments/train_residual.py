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
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from _common import RESULTS_DIR, read_curve, run_trainings, write_results

import puma_gym  # noqa: F401  (registers the envs)
from puma_gym.baselines.registry import residual_policy
from puma_gym.baselines.train_config import TrainConfig
from puma_gym.config import parse
from puma_gym.rollout import CONDITIONS, make_env, run_episode
from puma_gym.tasks.transient import START_TRANSIENT, after_start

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


def rms_on_default_env(condition: str, model: str | None) -> tuple[float, float]:
    """RMS tool position error (m) of a deterministic episode on the default env under ``condition``:
    after the start transient (``tasks.transient.START_TRANSIENT``) and over the whole episode."""
    if model is None:
        episode = run_episode(ENV_ID, "task_pd", 0, condition=condition)
    else:
        env = make_env(ENV_ID, condition)
        episode = run_episode(ENV_ID, "", 0, condition=condition, policy=residual_policy(model, env))
    late = episode.error[after_start(episode.time)]
    return float(np.sqrt(np.mean(late**2))), float(np.sqrt(np.mean(episode.error**2)))


def train_all(args: Args) -> dict:
    """Train every (condition, kind, seed); evaluate the best models; save and return the rows."""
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
    results, hours = run_trainings(configs, args.jobs)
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
    saved = {"rows": rows, "hours": hours, "timesteps": args.timesteps, "seeds": args.seeds, "jobs": args.jobs,
             "eval_seeds": args.eval_seeds}  # fmt: skip
    Path(args.out).mkdir(parents=True, exist_ok=True)
    (Path(args.out) / "results.json").write_text(json.dumps(saved, indent=1, default=float))
    return saved


def main() -> None:
    args = parse(Args, description=__doc__)
    saved = json.loads((Path(args.out) / "results.json").read_text()) if args.report_only else train_all(args)
    lines = [
        f"{saved['timesteps']:,} agent steps per run (agent at 50 Hz, action_repeat 10: {10 * saved['timesteps']:,} "
        f"control steps), seeds {saved['seeds']}, {saved['jobs']} runs in parallel, {saved['hours']:.2f} h in all. "
        f"Each seed's checkpoint chosen on the validation episodes (reset seeds {saved.get('eval_seeds')}, 0.01 rad "
        f"start noise) by the RMS after the first {START_TRANSIENT:g} s; reported on the test episode, the default "
        f"{ENV_ID} (no start noise, as `puma-gym compare` runs it): RMS tool position error in mm after the first "
        f"{START_TRANSIENT:g} s, over all 2500 control steps in brackets. The bundled `residual_sac` is an earlier "
        "seed-0 run of this study (its own figure: docs/results/compare.md).",
        "",
        f"| condition | policy | RMS after {START_TRANSIENT:g} s (whole), mean +- std | per seed | vs TaskPD | "
        "training (min/run) | best at step |",
        "|---|---|---|---|---|---|---|",
    ]
    base_by_condition, summary = {}, {}
    for condition, kind, rms, minutes, best, _ in saved["rows"]:
        after, whole = (1e3 * np.array([r[k] for r in rms]) for k in (0, 1))
        mean, std = after.mean(), after.std()
        summary[(condition, kind)] = (mean, std)
        if kind.startswith("TaskPD"):
            base_by_condition[condition] = mean
            lines.append(f"| {condition} | {kind} | {mean:.3f} ({whole.mean():.3f}) | - | - | - | - |")
            continue
        change = 100 * (mean / base_by_condition[condition] - 1)
        seeds = ", ".join(f"{a:.3f}" for a in after)
        lines.append(
            f"| {condition} | {kind} | {mean:.3f} +- {std:.3f} ({whole.mean():.3f} +- {whole.std():.3f}) | {seeds} | "
            f"{change:+.0f} % | {minutes:.1f} | {', '.join(str(b) for b in best)} |"
        )
    folder = Path(args.docs) if args.docs else RESULTS_DIR
    folder.mkdir(parents=True, exist_ok=True)
    plot_curves(saved["rows"], base_by_condition, folder / "residual_learning_curves.png")
    lines += ["", "![learning curves](residual_learning_curves.png)"]
    friction, base = summary[("friction", "residual")], base_by_condition["friction"]
    headline = (
        f"with the unmodelled joint friction the residual SAC cuts TaskPD's RMS tracking error on {ENV_ID} after "
        f"{START_TRANSIENT:g} s from {base:.1f} mm to {friction[0]:.2f} +- {friction[1]:.2f} mm "
        f"({saved['timesteps']:,} agent steps, "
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
            errors = np.array([[1e3 * float(row["rms_after_start"]) for row in run][: len(steps)] for run in runs])
            mean, std = errors.mean(axis=0), errors.std(axis=0)
            ax.plot(steps, mean, color=f"C{k}", label=kind)
            ax.fill_between(steps, mean - std, mean + std, color=f"C{k}", alpha=0.25)
        ax.axhline(base_by_condition[condition], color="k", linestyle="--", linewidth=1, label="TaskPD alone")
        ax.set(title=f"{ENV_ID}, {condition}", xlabel="agent steps", yscale="log")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best")
    axes[0].set_ylabel(f"validation RMS after {START_TRANSIENT:g} s [mm] (mean +- std over seeds)")
    figure.savefig(path, dpi=110)


if __name__ == "__main__":
    main()
