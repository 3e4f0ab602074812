"""Training on the native vector env beside single-env training, for the same number of agent steps.

The residual SAC on ``osc`` with the joint friction (PumaCircle-v0, the learned-baselines study's
run), trained three ways for ``--timesteps`` agent steps, one after the other in this process
(torch on one thread): one env (``n_envs=1``, one gradient step per agent step: the default
training, the anchor); ``--n-envs`` arms in one ``PumaVectorEnv`` with as many gradient steps per batch step
(the same updates per agent step); and the same arms with one gradient step per batch step (a
replay ratio of 1 / n_envs). Reported: wall time, agent steps per second, and the validation
score (RMS after the start transient on the evaluation seeds) of the last and of the best
checkpoint, each wall time also as its ratio to the one env's. Writes ``docs/results/training.md``.

    python -m benchmarks.bench_training [--timesteps 10000] [--n-envs 16]
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import asdict, dataclass
from typing import Any

from benchmarks import pages
from puma_gym.config import parse
from puma_gym.rl.train_config import TrainConfig


@dataclass
class Args:
    timesteps: int = 10_000
    n_envs: int = 16
    eval_every: int = 2_500
    seed: int = 0
    out: str = ""  # folder for the results page (default docs/results, and README's headline)


def applicable(checkpoint: dict[str, float]) -> dict[str, float]:
    """A checkpoint's figures without those a tracking task has not (its gap and success are NaN)."""
    return {k: v for k, v in checkpoint.items() if not (isinstance(v, float) and math.isnan(v))}


def measure(args: Args) -> dict[str, Any]:
    """Each training's wall time (s) and its validation curve (every checkpoint's scores, by agent step)."""
    from puma_gym.rl.training import train

    setups = {
        "one env (anchor)": (1, 1),
        f"native vector env, {args.n_envs} arms, {args.n_envs} gradient steps per batch step": (
            args.n_envs,
            args.n_envs,
        ),
        f"native vector env, {args.n_envs} arms, 1 gradient step per batch step": (args.n_envs, 1),
    }
    runs = []
    with tempfile.TemporaryDirectory() as folder:
        for name, (n_envs, gradient_steps) in setups.items():
            config = TrainConfig(base="osc", friction_scale=1.0, timesteps=args.timesteps, seed=args.seed,
                                 eval_every=args.eval_every, n_envs=n_envs, gradient_steps=gradient_steps,
                                 out=folder, progress=False)  # fmt: skip
            result = train(config)
            history = [applicable(row) for row in result["history"]]
            runs.append({"training": name, "n_envs": n_envs, "gradient_steps": gradient_steps,
                         "seconds": 60 * result["minutes"], "history": history,
                         "best": applicable(result["best"])})  # fmt: skip
    return pages.jsonable({"args": asdict(args), "runs": runs})


def render(records: dict[str, Any]) -> tuple[str, str]:
    """(headline, body) of the page: each training's wall time, and its last and best checkpoint's RMS."""
    args = records["args"]
    rows, figures = [], {}
    anchor = records["runs"][0]["seconds"]  # the one env's
    for run in records["runs"]:
        name, seconds = run["training"], run["seconds"]
        last = 1e3 * run["history"][-1]["rms_after_start"]
        best = 1e3 * run["best"]["rms_after_start"]
        figures[name] = (seconds, args["timesteps"] / seconds, last, best)
        rows.append(
            f"| {name} | {seconds:.0f} | {seconds / anchor:.2f}x | {args['timesteps'] / seconds:,.0f} | {last:.3f} | "
            f"{best:.3f} (step {run['best']['steps']}) |"
        )
    lines = [
        f"Residual SAC on osc, PumaCircle-v0 with the joint friction, {args['timesteps']:,} agent steps (agent at "
        f"50 Hz), seed {args['seed']}, validation every {args['eval_every']:,} agent steps on the evaluation seeds "
        "(its time is inside the wall time). Score: RMS tool position error after the first 0.2 s, mm.",
        "",
        "| training | wall time (s) | / one env's | agent steps/s | last checkpoint (mm) | best checkpoint (mm) |",
        "|---|---|---|---|---|---|",
        *rows,
    ]
    one, same, fewer = figures.values()
    n_envs = args["n_envs"]
    lines += [
        "",
        "The checkpoints' RMS is one seed's: it shows what each way of training reached in this run, it does not "
        "rank them (that takes several seeds).",
    ]
    headline = (
        f"{args['timesteps']:,} agent steps of the residual on osc: one env {one[1]:,.0f} agent steps/s; {n_envs} arms "
        f"of the native vector env {same[1]:,.0f} ({one[0] / same[0]:.2f}x one env's), with 1/{n_envs} of the "
        f"updates {fewer[1]:,.0f} ({one[0] / fewer[0]:.2f}x)"
    )
    return headline, "\n".join(lines)


def main() -> None:
    args = parse(Args, description=__doc__)
    title, renderer = "Training on the vector env", "benchmarks.bench_training:render"
    print(pages.write_page("training", title, measure(args), renderer, args.out or None).read_text())


if __name__ == "__main__":
    main()
