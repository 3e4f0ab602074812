"""A residual SAC on the best analytic tracking controller, ``osc``, under the unmodelled friction.

Trains the residual agent on the ``osc`` base on PumaCircle-v0 with the documented joint friction,
one run per seed (``--jobs`` at a time), each checkpoint chosen on the validation episodes (the
evaluation seeds' starts, 0.01 rad of start noise) by the RMS error after the start transient
(``tasks.transient.START_TRANSIENT``). The chosen models are reported on other episodes, the test ones:
the default episodes of PumaCircle-v0 and PumaCircleBlend-v0 (the arm starting exactly on the
circle, as `puma-gym compare` runs them), nominal and with friction, beside ``osc`` and
``osc_adaptive`` (osc with an online friction estimate, never told the friction). Target: with
friction, after the start, mean <= 0.3 mm over the seeds and each
seed <= 0.5 mm; nominally no worse than osc by more than 0.05 mm.

Writes ``docs/results/residual_osc.md``, the validation curves of every seed as
``docs/results/residual_osc_curves.png`` and their data as ``docs/results/residual_osc_curves.csv``.
``--report-only`` rewrites them from the runs in ``--out``.

    python experiments/train_residual_osc.py [--timesteps 30000] [--seeds 0 1 2] [--jobs 2]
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
from _common import RESULTS_DIR, read_curve, run_trainings, write_results

import puma_gym  # noqa: F401  (registers the envs)
from puma_gym.baselines.registry import load_residual, residual_from
from puma_gym.baselines.train_config import TrainConfig
from puma_gym.config import parse
from puma_gym.rollout import CONDITIONS, run_episode
from puma_gym.tasks.transient import START_TRANSIENT, after_start

TRAIN_ENV = "PumaCircle-v0"
TEST_ENVS = ("PumaCircle-v0", "PumaCircleBlend-v0")
BASE = "osc"
REFERENCES = ("osc", "osc_adaptive")
TARGET_MEAN, TARGET_SEED, NOMINAL_MARGIN = 0.3, 0.5, 0.05  # mm, after the start
CURVES = "residual_osc_curves"


@dataclass
class Args:
    timesteps: int = 30_000
    seeds: list[int] = field(default_factory=lambda: [0, 1, 2])
    jobs: int = 2
    eval_every: int = 2_500
    eval_seeds: list[int] = field(default_factory=lambda: list(TrainConfig.eval_seeds))  # validation episodes
    max_steps: int = 0  # test episodes cut after this many control steps (0: whole; the smoke test's budget)
    out: str = "runs/residual_osc"
    docs: str = ""  # folder for the results page and figures (default docs/results, and README's headline)
    report_only: bool = False


def test_errors(task: str, condition: str, policy: str, model: str | None, max_steps: int) -> dict[str, float]:
    """A test episode's RMS tool position error, whole and after the start, in mm."""
    build = None
    if model is not None:
        loaded = load_residual(model)
        build = lambda env: residual_from(loaded, env)  # noqa: E731
    kwargs = {"max_steps": max_steps} if max_steps else {}
    episode = run_episode(task, policy, 0, condition=condition, build=build, **kwargs)
    late = episode.error[after_start(episode.time)]
    whole = float(np.sqrt(np.mean(episode.error**2)))
    return {"whole": 1e3 * whole, "after": 1e3 * float(np.sqrt(np.mean(late**2))) if late.size else float("nan")}


def train_all(args: Args) -> dict:
    configs = [
        TrainConfig(env_id=TRAIN_ENV, base=BASE, friction_scale=1.0, timesteps=args.timesteps, seed=seed,
                    eval_every=args.eval_every, eval_seeds=tuple(args.eval_seeds), out=args.out, progress=False)
        for seed in args.seeds
    ]  # fmt: skip
    results, hours = run_trainings(configs, args.jobs)
    groups = [(task, condition) for task in TEST_ENVS for condition in CONDITIONS]
    references = {
        name: {f"{t}|{c}": test_errors(t, c, name, None, args.max_steps) for t, c in groups} for name in REFERENCES
    }
    runs = [
        {
            "seed": r["config"]["seed"],
            "chosen_at": r["best"]["steps"],
            "minutes": r["minutes"],
            "curve": r["learning_curve"],
            "model": r["model"],
            "test": {f"{t}|{c}": test_errors(t, c, "residual", r["model"], args.max_steps) for t, c in groups},
        }
        for r in results
    ]
    saved = {"runs": runs, "references": references, "hours": hours, "timesteps": args.timesteps, "seeds": args.seeds,
             "jobs": args.jobs, "eval_seeds": args.eval_seeds, "max_steps": args.max_steps}  # fmt: skip
    Path(args.out).mkdir(parents=True, exist_ok=True)
    (Path(args.out) / "results.json").write_text(json.dumps(saved, indent=1))
    return saved


def write_curves(
    saved: dict,
    folder: Path,
    name: str = CURVES,
    title: str = f"residual on osc, {TRAIN_ENV} with friction: validation",
    target: float | None = TARGET_MEAN,
) -> None:
    """Every seed's validation curve (``name``.csv) and the figure (``name``.png): the score against
    agent steps and wall time, with the ``target`` line (mm) if given."""
    rows = [
        {"seed": run["seed"], **{k: row[k] for k in ("steps", "minutes", "rms_error", "rms_after_start")}}
        for run in saved["runs"]
        for row in read_curve(run["curve"])
    ]
    with (folder / f"{name}.csv").open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=["seed", "steps", "minutes", "rms_error", "rms_after_start"])
        writer.writeheader()
        writer.writerows(rows)
    figure = Figure(figsize=(12, 4.5), layout="constrained")
    by_steps, by_minutes = figure.subplots(1, 2, sharey=True)
    curves = [[r for r in rows if r["seed"] == seed] for seed in saved["seeds"]]
    length = min(len(c) for c in curves)
    steps = np.array([float(r["steps"]) for r in curves[0][:length]])
    scores = np.array([[1e3 * float(r["rms_after_start"]) for r in c[:length]] for c in curves])
    for k, (curve, score) in enumerate(zip(curves, scores)):
        by_steps.plot(steps, score, color=f"C{k}", linewidth=0.8, label=f"seed {curve[0]['seed']}")
        by_minutes.plot([float(r["minutes"]) for r in curve[:length]], score, color=f"C{k}", linewidth=0.8)
    mean, std = scores.mean(axis=0), scores.std(axis=0)
    by_steps.plot(steps, mean, color="k", linewidth=2, label=f"mean of {len(curves)} seeds")
    by_steps.fill_between(steps, mean - std, mean + std, color="k", alpha=0.15)
    for ax, label in ((by_steps, "agent steps"), (by_minutes, "wall time of the run [min]")):
        if target is not None:
            ax.axhline(target, color="C3", linestyle="--", linewidth=1, label=f"target {target} mm")
        ax.set(xlabel=label, yscale="log", title=title)
        ax.grid(True, alpha=0.3)
    by_steps.legend(loc="best", fontsize=8)
    by_steps.set_ylabel(f"validation RMS after {START_TRANSIENT:g} s [mm]")
    figure.savefig(folder / f"{name}.png", dpi=110)


def test_rows(references: dict, tests: list[dict]) -> list[str]:
    """The table rows of the test episodes (``test_errors`` by "task|condition"): osc's and osc_adaptive's
    RMS after the start (whole episode in brackets), each seed's model's as mean +- std and per seed."""
    rows = []
    for key in references["osc"]:
        task, condition = key.split("|")
        after, whole = ([test[key][part] for test in tests] for part in ("after", "whole"))
        osc, adaptive = (f"{references[n][key]['after']:.3f} ({references[n][key]['whole']:.3f})" for n in REFERENCES)
        seeds = ", ".join(f"{v:.3f}" for v in after)
        rows.append(f"| {task} | {condition} | {osc} | {adaptive} | {cell(after)} ({cell(whole)}) | {seeds} |")
    return rows


def target_verdict(references: dict, tests: list[dict]) -> str:
    """The tracking residual's targets in words, for the seeds' ``test_errors``: with friction (mean and each
    seed after the start) and nominally (within ``NOMINAL_MARGIN`` of osc)."""
    friction = [test[f"{TRAIN_ENV}|friction"]["after"] for test in tests]
    nominal = [test[f"{TRAIN_ENV}|nominal"]["after"] for test in tests]
    osc_nominal = references["osc"][f"{TRAIN_ENV}|nominal"]["after"]
    met = np.mean(friction) <= TARGET_MEAN and max(friction) <= TARGET_SEED
    nominal_ok = max(nominal) <= osc_nominal + NOMINAL_MARGIN
    return (
        f"mean <= {TARGET_MEAN} mm and each seed <= {TARGET_SEED} mm: {'met' if met else 'missed'} (mean "
        f"{np.mean(friction):.3f} mm, worst seed {max(friction):.3f} mm); nominally within {NOMINAL_MARGIN} mm of "
        f"osc: {'yes' if nominal_ok else 'no'} (worst seed {max(nominal):.3f} mm, osc {osc_nominal:.3f} mm)"
    )


def cell(values: list[float]) -> str:
    return f"{np.mean(values):.3f} +- {np.std(values):.3f}"


def main() -> None:
    args = parse(Args, description=__doc__)
    saved = json.loads((Path(args.out) / "results.json").read_text()) if args.report_only else train_all(args)
    runs = saved["runs"]
    lines = [
        f"{saved['timesteps']:,} agent steps per run (agent at 50 Hz, action_repeat 10), seeds {saved['seeds']}, "
        f"{saved['jobs']} runs in parallel, {saved['hours']:.2f} h in all; trained on {TRAIN_ENV} with the "
        f"documented joint friction; each seed's checkpoint chosen on the validation episodes (reset seeds "
        f"{saved['eval_seeds']}, 0.01 rad start noise) by the RMS after the first {START_TRANSIENT:g} s. Reported "
        "on the test episodes, the default ones (no start noise, as `puma-gym compare` runs them): RMS tool "
        f"position error in mm after the first {START_TRANSIENT:g} s, and over the whole episode in brackets "
        "(its start transient is the same for every policy).",
        "",
        "| task | condition | osc | osc_adaptive | residual on osc, mean +- std | per seed | chosen at step |",
        "|---|---|---|---|---|---|---|",
    ]
    chosen = ", ".join(str(r["chosen_at"]) for r in runs)
    lines += [f"{row} {chosen} |" for row in test_rows(saved["references"], [r["test"] for r in runs])]
    verdict = target_verdict(saved["references"], [r["test"] for r in runs])
    lines += [
        "",
        f"Target with friction after the start: {verdict}. Seeds chosen at step 0 are the untrained agent "
        "(= osc: no gain).",
        "",
        "Tried beside this run: the same residual trained with the friction drawn per episode over 0-2x "
        "([random_friction.md](random_friction.md)): it learns no single friction, so it is worse than this "
        "one at 1x and worse than osc without friction; a residual that sees one state cannot tell whether "
        "there is friction. Trained over 0-2x while also observing the torque the nominal model did not "
        "explain ([residual_disturbance.md](residual_disturbance.md)), it tells them apart in part: its "
        "page has the same four episodes; nominally it is closer to osc than this one, still not within the "
        "margin. Observing the error in mm as well ([residual_error_view.md](residual_error_view.md)), it "
        "meets every condition on these episodes, nominally and with friction (bundled as residual_sac_osc); "
        "osc_adaptive, which estimates the friction from what it observes over time, meets them too.",
        "",
        f"![validation curves]({CURVES}.png) (data: [{CURVES}.csv]({CURVES}.csv))",
    ]
    folder = Path(args.docs) if args.docs else RESULTS_DIR
    folder.mkdir(parents=True, exist_ok=True)
    write_curves(saved, folder)
    references = saved["references"]
    key = f"{TRAIN_ENV}|friction"
    after = [r["test"][key]["after"] for r in runs]
    headline = (
        f"{TRAIN_ENV} with friction, RMS after {START_TRANSIENT:g} s: osc {references['osc'][key]['after']:.3f} mm, "
        f"residual SAC on osc {cell(after)} mm ({len(runs)} seeds), osc_adaptive "
        f"{references['osc_adaptive'][key]['after']:.3f} mm"
    )
    print(write_results("residual_osc", "A residual on osc", "\n".join(lines), headline, args.docs).read_text())


if __name__ == "__main__":
    main()
