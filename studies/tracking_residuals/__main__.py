"""The tracking residuals on the reference bank.

    python -m studies.tracking_residuals train [--seeds 0 1 2] [--jobs 3]
    python -m studies.tracking_residuals report [--jobs 2] [--references N]

``train`` trains every learned policy's seeds on PumaTrack-v0's train references, each checkpoint
chosen on validation references (``studies.tracking_residuals.training``). ``report`` scores every
seed's chosen model beside task_pd, osc and osc_adaptive on the test references (each policy and
condition one batch of the native vector env), writes the raw records and the
page docs/results/tracking_residuals.md computed from them, and with ``--bundle`` copies each
learned policy's seed chosen on validation into the package's bundled models.
"""

from __future__ import annotations

import argparse
import csv
import json
import shutil
from pathlib import Path
from typing import Any

from studies.tracking_residuals.training import LEARNED, TrainingArgs, policy_of, train_all

RENDERER = "studies.tracking_residuals.report:render"
PAGE = "tracking_residuals"
TITLE = "Residual RL on held-out tracking references"
# Where each learned policy's bundled model goes (puma_gym.rl.registry.PRETRAINED names them).
BUNDLED = {"residual_sac": "residual_sac_track_friction", "residual_sac_osc": "residual_sac_osc_track_friction_axis"}


def collect_runs(out: Path) -> list[dict[str, Any]]:
    """Every run folder under ``out`` with a chosen model: its policy, seed, budget and choice, from
    its sidecar and its learning curve (as written so far, for a run stopped before its budget)."""
    from puma_gym.rl.train_config import TrainConfig

    runs = []
    for model in sorted(out.glob("*/best_model.zip")):
        sidecar = json.loads(model.with_suffix(".json").read_text())
        with (model.parent / "learning_curve.csv").open() as handle:
            curve = list(csv.DictReader(handle))
        config = TrainConfig(env_id=sidecar["env_id"], base=sidecar["base_policy"], bank=True)
        runs.append(
            {
                "policy": policy_of(config),
                "seed": int(sidecar["seed"]),
                "model": str(model),
                "planned_steps": int(sidecar["timesteps"]),
                "steps": int(curve[-1]["steps"]),  # the last evaluation: where the run stood when it stopped
                "chosen_at": int(sidecar["best_at_step"]),
                "validation_score": float(sidecar["eval"]["score"]),
                "untrained_validation_score": float(curve[0]["score"]),
                "minutes": float(curve[-1]["minutes"]),
                "curve": [[int(row["steps"]), float(row["score"])] for row in curve],
            }
        )
    for name in {r["policy"] for r in runs}:
        chosen = min((r for r in runs if r["policy"] == name), key=lambda r: r["validation_score"])
        for r in runs:
            if r["policy"] == name:
                r["bundled"] = r is chosen
    return runs


def bundle(runs: list[dict[str, Any]]) -> None:
    """Copy each learned policy's seed chosen on validation (zip and sidecar) into the bundled models."""
    from puma_gym.rl.registry import PRETRAINED_DIR

    for r in runs:
        if r["bundled"]:
            target = PRETRAINED_DIR / f"{BUNDLED[r['policy']]}.zip"
            shutil.copyfile(r["model"], target)
            sidecar = json.loads(Path(r["model"]).with_suffix(".json").read_text())
            sidecar["trained_steps"] = r["steps"]  # the planned budget is "timesteps"
            target.with_suffix(".json").write_text(json.dumps(sidecar, indent=1) + "\n")


def report(out: Path, jobs: int, references: int | None, notes: str) -> Path:
    from benchmarks.pages import write_page
    from puma_gym.tasks.reference_bank import load_references
    from studies.tracking_residuals.report import score

    runs = collect_runs(out)
    if not runs:
        raise SystemExit(f"no trained model under {out}: run the train phase first")
    episodes = score(runs, jobs, references)
    records = {
        "what": (
            "Residual SAC agents trained on the reference bank's train references of PumaTrack-v0 (circles, "
            "figure-eights and smooth random curves), each checkpoint chosen on its validation references, "
            "scored here on its test references: residual_sac on task_pd trained with the documented friction, "
            "residual_sac_osc on osc observing the torque the nominal model does not explain and the error in "
            "mm, trained with the friction drawn per episode from [0, 2]x."
        ),
        "bank_sha256": load_references("test").sha256,
        "runs": [{k: v for k, v in r.items() if k != "model"} for r in runs],
        "episodes": episodes,
        "notes": notes,
    }
    return write_page(PAGE, TITLE, records, RENDERER)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("phase", choices=("train", "report"))
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--jobs", type=int, default=3)
    parser.add_argument("--out", default="runs/tracking_residuals")
    parser.add_argument("--timesteps", type=int, nargs=2, metavar=("RESIDUAL_SAC", "RESIDUAL_SAC_OSC"))
    parser.add_argument("--eval-episodes", type=int, default=TrainingArgs.eval_episodes)
    parser.add_argument("--policies", nargs="+", choices=list(LEARNED), default=list(LEARNED))
    parser.add_argument("--references", type=int, default=None, help="report: only the first N test references")
    parser.add_argument("--notes", default="", help="report: a paragraph under the tables (how the runs went)")
    parser.add_argument("--bundle", action="store_true", help="report: bundle the seeds chosen on validation")
    args = parser.parse_args(argv)
    if args.phase == "train":
        training = TrainingArgs(
            seeds=args.seeds, jobs=args.jobs, out=args.out, eval_episodes=args.eval_episodes, policies=args.policies
        )
        if args.timesteps:
            training.timesteps = dict(zip(("residual_sac", "residual_sac_osc"), args.timesteps))
        saved = train_all(training)
        print(json.dumps({run["policy"] + f" seed {run['seed']}": run["validation_score"] for run in saved["runs"]}))
        return
    page = report(Path(args.out), args.jobs, args.references, args.notes)
    if args.bundle:
        bundle(collect_runs(Path(args.out)))
    print(f"wrote {page}")


if __name__ == "__main__":
    main()
