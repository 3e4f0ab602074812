"""A residual SAC on ``osc`` trained across the friction axis, run through the robustness sweep's friction grid.

Trains the residual agent on the ``osc`` base on PumaCircle-v0 with the joint friction drawn per
training episode uniformly from ``--friction-range`` (``RandomFriction``: 0-2x the documented
friction), one run per seed (``--jobs`` at a time). Each seed's checkpoint is chosen on the
validation episodes (the evaluation seeds' starts, 0.01 rad of start noise, each at the range's
ends and middle) by the pooled RMS error after the start transient. The chosen models are then
run, beside ``osc`` and ``osc_adaptive``, on the test episodes: the default robustness sweep's
friction grid (``puma_gym.sweep.spec.DEFAULT_GRID``) on PumaCircle-v0's default episodes (no start
noise), scored as the sweep scores a cell (``evaluation.summaries.summarize``) and by the sweep's
survival rule (``sweep.figures.survival_table``: the largest scale up to which the median RMS stays
within the task's tolerance). Target: below ``osc`` at every scale
above 0, and surviving at least as far.

Writes ``docs/results/<name>.md`` (``--name``, default random_friction), the validation curves of every
seed as ``docs/results/<name>_curves.png`` and their data as ``<name>_curves.csv``. With
``--observe-disturbance`` the agent also observes the torque the nominal model did not explain, and the
page adds the tracking residual's test episodes and targets. ``--report-only`` rewrites them from the
runs in ``--out`` (default runs/<name>).

    python experiments/train_random_friction.py [--timesteps 30000] [--seeds 0 1 2] [--jobs 2]
"""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from _common import RESULTS_DIR, run_trainings, write_results
from train_residual_osc import TEST_ENVS, target_verdict, test_errors, test_rows, write_curves

import puma_gym  # noqa: F401  (registers the envs)
from puma_gym.baselines.agent_files import sidecar_path
from puma_gym.baselines.registry import PRETRAINED, load_residual, residual_from
from puma_gym.baselines.train_config import TrainConfig
from puma_gym.config import parse
from puma_gym.evaluation.summaries import summarize
from puma_gym.rollout import CONDITIONS, run_episode
from puma_gym.sweep.figures import TOLERANCES, survival_table
from puma_gym.sweep.spec import DEFAULT_GRID, DEFAULT_SEEDS
from puma_gym.tasks.transient import START_TRANSIENT

TASK = "PumaCircle-v0"
BASE = "osc"
REFERENCES = ("osc", "osc_adaptive")
GRID = tuple(DEFAULT_GRID["friction_scale"])


@dataclass
class Args:
    timesteps: int = 30_000
    seeds: list[int] = field(default_factory=lambda: [0, 1, 2])
    jobs: int = 2
    eval_every: int = 2_500
    friction_range: list[float] = field(default_factory=lambda: [0.0, 2.0])
    eval_seeds: list[int] = field(default_factory=lambda: list(TrainConfig.eval_seeds))  # validation episodes
    grid: list[float] = field(default_factory=lambda: list(GRID))  # the test friction scales
    max_steps: int = 0  # test episodes cut after this many control steps (0: whole; the smoke test's budget)
    observe_disturbance: bool = False  # the agent also observes the unexplained torque (baselines.disturbance)
    # The training reward's error normaliser s_e (m, m, rad; empty: the task's 5 cm, 5 cm, 0.5 rad). Only
    # the agent's reward changes: checkpoints are chosen, and the models scored, by the RMS error.
    tracking_scale: list[float] = field(default_factory=list)
    error_gain: float = 0.0  # the agent also observes the error times this (baselines.error_view; 0: not)
    name: str = "random_friction"  # the results page's name (its figures: NAME_curves.png / .csv)
    out: str = ""  # the runs' folder (default runs/<name>: another page never overwrites this one's runs)
    docs: str = ""  # folder for the results page and figures (default docs/results, and README's headline)
    report_only: bool = False


def sweep_rows(policy: str, model: str | None, grid: list[float], max_steps: int) -> list[dict]:
    """The sweep's rows of ``policy`` (or the residual ``model``) at every friction scale of ``grid``
    and every sweep seed: RMS over the episode and after the start (mm), and whether it diverged."""
    build = None
    if model is not None:
        loaded = load_residual(model)
        build = lambda env: residual_from(loaded, env)  # noqa: E731
    rows = []
    for scale in grid:
        condition = {"friction_scale": scale} if scale else {}  # the sweep's nominal point is {}
        for seed in DEFAULT_SEEDS:
            kwargs = {"max_steps": max_steps} if max_steps else {}
            episode = run_episode(TASK, policy, seed, env_kwargs=condition, build=build, **kwargs)
            summary = summarize([episode])
            rows.append({"status": "done", "task": TASK, "condition": json.dumps(condition), "policy": policy,
                         "seed": seed, "unit": summary.unit, "rms_error": summary.rms_error,
                         "rms_after_start": summary.rms_after_start, "diverged": summary.diverged})  # fmt: skip
    return rows


def training_reward(args: Args) -> dict:
    """The env kwargs of the agent's reward: ``tracking_scale`` if given (three numbers), else none."""
    if not args.tracking_scale:
        return {}
    if len(args.tracking_scale) != 3:
        raise ValueError(f"tracking_scale must be 3 numbers (m, m, rad), got {args.tracking_scale!r}")
    return {"tracking_scale": tuple(float(v) for v in args.tracking_scale)}


def train_all(args: Args) -> dict:
    configs = [
        TrainConfig(env_id=TASK, base=BASE, friction_range=tuple(args.friction_range), timesteps=args.timesteps,
                    seed=seed, eval_every=args.eval_every, eval_seeds=tuple(args.eval_seeds), out=args.out,
                    observe_disturbance=args.observe_disturbance, progress=False, env_kwargs=training_reward(args),
                    error_gain=args.error_gain or None)
        for seed in args.seeds
    ]  # fmt: skip
    results, hours = run_trainings(configs, args.jobs)
    references = {name: sweep_rows(name, None, args.grid, args.max_steps) for name in REFERENCES}
    groups = [(task, condition) for task in TEST_ENVS for condition in CONDITIONS]
    default_references = {
        name: {f"{t}|{c}": test_errors(t, c, name, None, args.max_steps) for t, c in groups} for name in REFERENCES
    }
    runs = [
        {"seed": r["config"]["seed"], "chosen_at": r["best"]["steps"], "minutes": r["minutes"],
         "curve": r["learning_curve"], "model": r["model"],
         "test": sweep_rows(f"residual (seed {r['config']['seed']})", r["model"], args.grid, args.max_steps),
         "default_episodes": {f"{t}|{c}": test_errors(t, c, "residual", r["model"], args.max_steps)
                              for t, c in groups}}
        for r in results
    ]  # fmt: skip
    saved = {"runs": runs, "references": references, "hours": hours, "timesteps": args.timesteps, "seeds": args.seeds,
             "jobs": args.jobs, "eval_seeds": args.eval_seeds, "friction_range": args.friction_range,
             "validation_friction": list(configs[0].validation_friction), "grid": args.grid,
             "max_steps": args.max_steps, "observe_disturbance": args.observe_disturbance,
             "tracking_scale": args.tracking_scale, "error_gain": args.error_gain or None,
             "default_references": default_references}  # fmt: skip
    Path(args.out).mkdir(parents=True, exist_ok=True)
    (Path(args.out) / "results.json").write_text(json.dumps(saved, indent=1))
    return saved


def by_scale(rows: list[dict], metric: str) -> dict[float, float]:
    """{friction scale: the median of ``metric`` over the sweep seeds} (the sweep's statistic)."""
    values: dict[float, list[float]] = {}
    for row in rows:
        values.setdefault(float(json.loads(row["condition"]).get("friction_scale", 0.0)), []).append(row[metric])
    return {scale: float(np.median(v)) for scale, v in values.items()}


def default_episode_lines(saved: dict) -> list[str]:
    """The tracking residual's table for these models, if the run measured it:
    the default episodes of PumaCircle-v0 and PumaCircleBlend-v0, nominal and with friction, RMS after
    the start (whole episode in brackets), beside osc and osc_adaptive; and its targets' verdict."""
    if "default_references" not in saved:
        return []
    references, runs = saved["default_references"], saved["runs"]
    lines = [
        "The test episodes of the tracking residual ([residual_osc.md](residual_osc.md)): each task's default "
        f"episode, RMS in mm after the first {START_TRANSIENT:g} s (whole episode in brackets):",
        "",
        "| task | condition | osc | osc_adaptive | residual on osc, mean +- std | per seed |",
        "|---|---|---|---|---|---|",
    ]
    tests = [run["default_episodes"] for run in runs]
    return [
        *lines,
        *test_rows(references, tests),
        "",
        f"The tracking residual's target with friction: {target_verdict(references, tests)}.",
        "",
    ]


def bundled(runs: list[dict]) -> tuple[str, int] | None:
    """(the bundled model's name, the index in ``runs`` of its run) if one of ``runs``' model zips is
    a ``PRETRAINED`` model (the same sha256 as that model's zip), else None."""
    from puma_gym.baselines.residual_agent import sha256  # the rl extra, as training is

    bundles = {sha256(model.path): name for name, model in PRETRAINED.items() if model.present()}
    for index, run in enumerate(runs):
        path = Path(run["model"])
        name = bundles.get(sha256(path)) if path.is_file() else None
        if name is not None:
            return name, index
    return None


def validation_scores(runs: list[dict]) -> list[float]:
    """Each run's best validation score (its sidecar's, mm), NaN where the sidecar is missing."""
    scores = []
    for run in runs:
        sidecar = sidecar_path(run["model"])
        scores.append(1e3 * json.loads(sidecar.read_text())["eval"]["score"] if sidecar.is_file() else float("nan"))
    return scores


def main() -> None:
    args = parse(Args, description=__doc__)
    args.out = args.out or f"runs/{args.name}"
    saved = json.loads((Path(args.out) / "results.json").read_text()) if args.report_only else train_all(args)
    runs, references = saved["runs"], saved["references"]
    low, high = saved["friction_range"]
    curves = f"{args.name}_curves"
    observed = (
        " The agent also observes the torque the nominal model did not explain over its last agent step "
        "(`observe_disturbance`, puma_gym/baselines/disturbance.py)."
        if saved.get("observe_disturbance")
        else ""
    )
    fine = saved.get("tracking_scale") or []
    rewarded = (
        f" The agent's reward normalises the tracking error by s_e = ({', '.join(f'{v:g}' for v in fine)}) m, m, rad "
        "(`tracking_scale`; the task's is 0.05, 0.05, 0.5): the same reward, finer at the errors that are left; "
        "the checkpoints are chosen and the models scored by the RMS error, not by the reward."
        if fine
        else ""
    )
    if saved.get("error_gain"):
        rewarded += (
            f" It also observes the tracking error and its rate times {saved['error_gain']:g} (`error_gain`, "
            "puma_gym/baselines/error_view.py), where the raw ones are 1e-4 of its other inputs."
        )
    metrics = {"rms_after_start": f"after the first {START_TRANSIENT:g} s", "rms_error": "over the whole episode"}
    lines = [
        f"{saved['timesteps']:,} agent steps per run (agent at 50 Hz, action_repeat 10), seeds {saved['seeds']}, "
        f"{saved['jobs']} runs in parallel, {saved['hours']:.2f} h in all; trained on {TASK} with friction_scale "
        f"drawn per episode uniformly from [{low:g}, {high:g}]; each seed's checkpoint chosen on the validation "
        f"episodes (reset seeds {saved['eval_seeds']}, 0.01 rad start noise, each at friction "
        f"{', '.join(f'{v:g}' for v in saved['validation_friction'])}) by the pooled RMS after the first "
        f"{START_TRANSIENT:g} s. Reported on the test episodes: the default robustness sweep's friction grid on "
        f"{TASK}'s default episodes (no start noise), the sweep's seeds {list(DEFAULT_SEEDS)}, median over them as "
        f"the sweep takes it. RMS tool position error in mm.{observed}{rewarded}",
    ]
    verdicts = []
    osc_after = by_scale(references["osc"], "rms_after_start")
    adaptive_after = by_scale(references["osc_adaptive"], "rms_after_start")
    seed_after = [by_scale(run["test"], "rms_after_start") for run in runs]
    for metric, words in metrics.items():
        ref = {name: by_scale(references[name], metric) for name in REFERENCES}
        seeds = [by_scale(run["test"], metric) for run in runs]
        lines += [
            "",
            f"RMS {words}:",
            "",
            "| friction scale | osc | osc_adaptive | residual on osc, mean +- std | per seed |",
            "|---|---|---|---|---|",
        ]
        for scale in saved["grid"]:
            values = [s[float(scale)] for s in seeds]
            lines.append(
                f"| {scale:g} | {ref['osc'][float(scale)]:.3f} | {ref['osc_adaptive'][float(scale)]:.3f} | "
                f"{np.mean(values):.3f} +- {np.std(values):.3f} | {', '.join(f'{v:.3f}' for v in values)} |"
            )
    rows = [row for name in REFERENCES for row in references[name]] + [row for run in runs for row in run["test"]]
    for scale in saved["grid"]:
        if scale > 0:
            mean = np.mean([s[float(scale)] for s in seed_after])
            verdicts.append((scale, mean < osc_after[float(scale)]))
    below = [scale for scale, ok in verdicts if not ok]
    lines += [
        "",
        f"Survival (the sweep's rule: the largest scale up to which the median RMS over the whole episode stays "
        f"within {TOLERANCES[TASK]:g} mm, every smaller scale included):",
        "",
        survival_table(rows),
        "",
        f"Target: the residual's mean below osc's at every scale above 0 (after the start): "
        f"{'met' if not below else 'missed at ' + ', '.join(f'{s:g}' for s in below)}; chosen at steps "
        f"{', '.join(str(r['chosen_at']) for r in runs)} (step 0 is the untrained agent, = osc: no gain).",
        "",
        *default_episode_lines(saved),
        f"![validation curves]({curves}.png) (data: [{curves}.csv]({curves}.csv))",
    ]
    folder = Path(args.docs) if args.docs else RESULTS_DIR
    folder.mkdir(parents=True, exist_ok=True)
    views = [word for word, shown in (("the disturbance", observed), ("the error in mm", saved.get("error_gain")))
             if shown]  # fmt: skip
    kind = "residual SAC on osc" + (f" observing {' and '.join(views)}" if views else "")
    write_curves(saved, folder, curves, f"{kind}, friction {low:g}-{high:g}x: validation", target=None)
    top = float(max(saved["grid"]))
    shown = [v for v in (0.0, 1.0, top) if v in {float(g) for g in saved["grid"]}]  # nominal, documented, worst
    seeds_at = [[s[v] for s in seed_after] for v in shown]
    residual_words = " / ".join(f"{np.mean(v):.3f} +- {np.std(v):.3f}" for v in seeds_at)
    headline = (
        f"{TASK}, friction drawn per episode from [{low:g}, {high:g}]x: RMS after {START_TRANSIENT:g} s at "
        f"{' / '.join(f'{v:g}x' for v in shown)}: {kind} {residual_words} mm ({len(runs)} seeds), osc "
        f"{' / '.join(f'{osc_after[v]:.3f}' for v in shown)} mm, osc_adaptive "
        f"{' / '.join(f'{adaptive_after[v]:.3f}' for v in shown)} mm"
    )
    shipped = bundled(runs)
    if shipped is not None:
        name, index = shipped
        own = " / ".join(f"{s[v]:.3f}" for s, v in ((seed_after[index], v) for v in shown))
        headline += f"; bundled as {name}: seed {runs[index]['seed']}, {own} mm"
        chosen = validation_scores(runs)
        known = [v for v in chosen if np.isfinite(v)]
        best = "the best" if known and chosen[index] == min(known) else "not known to be the best"
        lines += ["", f"Bundled as `{name}`: seed {runs[index]['seed']}, {best} seed on the validation episodes "
                  f"(their RMS after the start: {', '.join(f'{v:.3f}' for v in chosen)} mm)."]  # fmt: skip
    title = "A residual across the friction axis" + (f", observing {' and '.join(views)}" if views else "")
    text = write_results(args.name, title, "\n".join(lines), headline, args.docs)
    print(text.read_text())


if __name__ == "__main__":
    main()
