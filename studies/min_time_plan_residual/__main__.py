"""The plan residual on the goal bank: SAC choosing the friction ``time_optimal`` replans with.

A bounded correction of ``time_optimal``'s torque cannot win back what friction costs it: the time
is lost in the plan (docs/results/min_time_headroom.md). So this residual acts on the plan
(``puma_gym.rl.plan_residual``): after 5 control steps it chooses the friction scale of the
replan from what the window measured. Three splits, never mixed: each seed trains on the goal
bank's ``train`` pairs, each episode's plant drawn from the nominal one and the documented joint
friction (the two plants the ``min_time`` protocol scores), its checkpoint is chosen on the first
``--eval-pairs`` ``validation`` pairs of each plant (the untrained agent, which is
``time_optimal``, included), and the chosen zip is scored by `puma-gym evaluate`'s ``min_time``
protocol on the ``test`` pairs, nominal and with friction, beside ``time_optimal``,
``time_optimal_adaptive`` (the least-squares fit of the same window) and the oracle, scored the
same way in the same run.

    python -m studies.min_time_plan_residual train [--timesteps 1000] [--seeds 0 1 2] [--jobs 3]
    python -m studies.min_time_plan_residual report

``train`` writes the runs, their test scorecards and their summary under ``--out``; ``report``
writes the page docs/results/min_time_plan_residual.md and its records (every seed's learning
curve and every test pair's gap, per policy and condition), the curves' figure beside them, and
with ``--bundle`` copies the seed chosen on validation (the best validation score) into the
package's bundled models as ``residual_sac_plan``.
"""

from __future__ import annotations

import argparse
import json
import shutil
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from benchmarks import pages

NAME = "min_time_plan_residual"
TITLE = "A residual on time_optimal's plan, learned"
RENDERER = "studies.min_time_plan_residual.report:render"
REFERENCES = ("time_optimal", "time_optimal_adaptive", "time_optimal_oracle")
# Where the bundled seed goes (puma_gym.rl.registry.PRETRAINED names it).
BUNDLED = "residual_sac_plan"


@dataclass
class Args:
    timesteps: int = 1000  # agent steps per seed: one episode each
    seeds: list[int] = field(default_factory=lambda: [0, 1, 2])
    jobs: int = 3
    eval_every: int = 100
    eval_pairs: int = 25  # validation pairs of each plant the checkpoints are chosen on
    test_pairs: int = 0  # test pairs scored (0: all of the split)
    friction_scales: list[float] = field(default_factory=lambda: [0.0, 1.0])  # the training plants
    out: str = f"runs/{NAME}"  # the runs' folder
    docs: str = ""  # folder for the page and its records (default docs/results)
    bundle: bool = False  # report: copy the seed chosen on validation into the bundled models


def test_scorecard(policy: str, folder: Path, pairs: int, jobs: int, algo: str | None = None) -> dict[str, Any]:
    """``puma-gym evaluate --protocol min_time --split test`` of ``policy`` (a registered name, or a zip
    with ``algo``), its scorecard written under ``folder``."""
    from puma_gym.evaluate import EvaluateConfig, evaluate

    config = EvaluateConfig(protocol="min_time", split="test", policy=policy, algo=algo, episodes=pairs or None,
                            references=False, out=str(folder), jobs=jobs)  # fmt: skip
    return evaluate(config).card


def gaps_of(card: dict[str, Any]) -> dict[str, list]:
    """Each condition's gap per test pair, in the protocol's order (a scorecard number: "inf" for no arrival)."""
    gaps: dict[str, list] = {}
    for episode in card["episodes"]:
        gaps.setdefault(episode["condition"], []).append(episode["gap"])
    return gaps


def train(args: Args) -> None:
    """Train every seed, ``jobs`` at a time; score each chosen zip and the references on the test split."""
    from puma_gym.rl.plan_training import PlanTrainConfig, train_plan_residual
    from puma_gym.workers import fresh_pool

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
    runs = []
    for result in results:
        seed = result["config"]["seed"]
        test_scorecard(result["model"], scorecards / f"plan_residual_seed{seed}", args.test_pairs, args.jobs, "sac")
        best = result["best"]
        run = {"seed": seed, "chosen_at": best["steps"], "validation": best["score"], "minutes": result["minutes"]}
        runs.append(run | {"curve": result["learning_curve"], "model": result["model"]})
    for name in REFERENCES:
        test_scorecard(name, scorecards / name, args.test_pairs, args.jobs)
    saved = {"args": asdict(args), "runs": runs}
    (Path(args.out) / "results.json").write_text(json.dumps(saved, indent=1))


def collect(out: Path) -> dict[str, Any]:
    """The study's records from its runs' folder: the settings, every seed's choice, curve and test gaps,
    the references' test gaps."""
    import csv

    saved = json.loads((out / "results.json").read_text())
    scorecards = out / "scorecards"

    def card(label: str) -> dict[str, Any]:
        return json.loads(next((scorecards / label).glob("*_min_time_test.json")).read_text())

    runs = []
    for run in saved["runs"]:
        sidecar = json.loads(Path(run["model"]).with_suffix(".json").read_text())
        with open(run["curve"]) as handle:
            curve = [{k: float(v) for k, v in row.items()} for row in csv.DictReader(handle)]
        label = f"plan_residual_seed{run['seed']}"
        runs.append({
            "seed": run["seed"], "chosen_at": run["chosen_at"], "validation": run["validation"],
            "bundled": run["seed"] == min(saved["runs"], key=lambda r: r["validation"])["seed"],
            "minutes": run["minutes"], "curve": curve, "test": gaps_of(card(label)),
            "settings": {k: sidecar.get(k) for k in ("gradient_steps", "learning_rate", "initial_std",
                                                      "target_entropy", "estimate_steps", "friction_scales")},
        })  # fmt: skip
    args = saved.get("args") or {k: saved[k] for k in ("timesteps", "seeds", "jobs", "eval_pairs", "eval_every")}
    args.setdefault("friction_scales", saved.get("friction_scales", [1.0]))
    return {"args": args, "runs": runs, "references": {name: gaps_of(card(name)) for name in REFERENCES}}


def report(args: Args) -> None:
    from studies.min_time_plan_residual.report import plot_curves

    records = collect(Path(args.out))
    folder = Path(args.docs) if args.docs else pages.RESULTS_DIR
    folder.mkdir(parents=True, exist_ok=True)
    plot_curves(records, folder / f"{NAME}_curves.png")
    if args.bundle:
        from puma_gym.rl.registry import PRETRAINED

        chosen = next(run for run in records["runs"] if run["bundled"])
        model = Path(args.out) / f"plan_residual_seed{chosen['seed']}" / "best_model.zip"
        shutil.copyfile(model, PRETRAINED[BUNDLED].path)
        shutil.copyfile(model.with_suffix(".json"), PRETRAINED[BUNDLED].path.with_suffix(".json"))
    print(pages.write_page(NAME, TITLE, records, RENDERER, args.docs or None).read_text())


def main() -> None:
    from puma_gym.config import add_options, from_namespace

    parser = argparse.ArgumentParser(prog="python -m studies.min_time_plan_residual", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    commands = parser.add_subparsers(dest="command", required=True)
    for name in ("train", "report"):
        add_options(commands.add_parser(name), Args)
    namespace = parser.parse_args()
    args = from_namespace(Args, namespace)
    train(args) if namespace.command == "train" else report(args)


if __name__ == "__main__":
    main()
