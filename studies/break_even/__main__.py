"""The break-even map: where along each mismatch axis a learned residual overtakes the model-based trackers.

    python -m studies.break_even train [--seeds 0 1 2] [--jobs 3] [--timesteps 50000]
    python -m studies.break_even report [--references 16] [--jobs 2]

``train`` trains the residual on osc across every axis at once (``studies.break_even.training``).
``report`` scores every model-based tracker and every seed's chosen checkpoint along each axis of
``studies.break_even.axes.GRID`` on PumaTrack-v0's test references (the evaluation engine, each
episode one record in a store, so a stopped run resumes), and writes the raw records, one figure per
axis and the page docs/results/break_even.md computed from them.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import asdict

from studies.break_even.training import TrainingArgs, train_all


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("phase", choices=("train", "report"))
    parser.add_argument("--seeds", type=int, nargs="+", default=TrainingArgs().seeds)
    parser.add_argument("--jobs", type=int, default=None, help="processes (train: 3, report: 2)")
    parser.add_argument("--out", default=TrainingArgs.out, help="folder of the runs and the episode records")
    parser.add_argument("--timesteps", type=int, default=TrainingArgs.timesteps)
    parser.add_argument("--eval-every", type=int, default=TrainingArgs.eval_every)
    parser.add_argument("--eval-episodes", type=int, default=TrainingArgs.eval_episodes)
    parser.add_argument("--references", type=int, default=None, help="report: the first N test references")
    parser.add_argument("--axes", nargs="+", default=None, help="report: these axes only (default: all)")
    parser.add_argument("--points", type=int, default=None, help="report: each axis's first N points only")
    parser.add_argument("--model-based", nargs="+", default=None, help="report: these model-based policies only")
    parser.add_argument("--page-dir", default=None, help="report: folder of the page (default docs/results)")
    args = parser.parse_args(argv)
    if args.phase == "train":
        training = TrainingArgs(timesteps=args.timesteps, eval_every=args.eval_every, seeds=args.seeds,
                                eval_episodes=args.eval_episodes, jobs=args.jobs or 3, out=args.out)  # fmt: skip
        saved = train_all(training)
        print(json.dumps({f"seed {run['seed']}": run["validation_score"] for run in saved["runs"]}))
        print(json.dumps(asdict(training)))
        return
    from studies.break_even.scoring import MODEL_BASED, report

    model_based = tuple(args.model_based or MODEL_BASED)
    page = report(args.out, args.jobs or 2, args.references, args.page_dir, args.axes, args.points, model_based)
    print(f"wrote {page}")


if __name__ == "__main__":
    main()
