"""Training on the native vector env beside today's single-env training, on the same agent-step budget.

The residual SAC on ``osc`` with the joint friction (PumaCircle-v0, the learned-baselines study's
run), trained three ways for ``--timesteps`` agent steps, one after the other in this process
(torch on one thread): one env (``n_envs=1``, one gradient step per agent step: today's
training); ``--n-envs`` arms in one ``PumaVectorEnv`` with as many gradient steps per batch step
(the same updates per agent step); and the same arms with one gradient step per batch step (a
replay ratio of 1 / n_envs). Reported: wall time, agent steps per second, and the validation
score (RMS after the start transient on the evaluation seeds) of the last and of the best
checkpoint. Writes ``docs/results/training.md``.

    python benchmarks/bench_training.py [--timesteps 10000] [--n-envs 16]
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass

from _common import write_results

from puma_gym.baselines.train_config import TrainConfig
from puma_gym.config import parse


@dataclass
class Args:
    timesteps: int = 10_000
    n_envs: int = 16
    eval_every: int = 2_500
    seed: int = 0
    out: str = ""  # folder for the results page (default docs/results, and README's headline)


def main() -> None:
    from puma_gym.baselines.training import train

    args = parse(Args, description=__doc__)
    setups = {
        "one env (today)": (1, 1),
        f"native vector env, {args.n_envs} arms, {args.n_envs} gradient steps per batch step": (
            args.n_envs,
            args.n_envs,
        ),
        f"native vector env, {args.n_envs} arms, 1 gradient step per batch step": (args.n_envs, 1),
    }
    rows, figures = [], {}
    with tempfile.TemporaryDirectory() as folder:
        for name, (n_envs, gradient_steps) in setups.items():
            config = TrainConfig(base="osc", friction_scale=1.0, timesteps=args.timesteps, seed=args.seed,
                                 eval_every=args.eval_every, n_envs=n_envs, gradient_steps=gradient_steps,
                                 out=folder, progress=False)  # fmt: skip
            result = train(config)
            seconds = 60 * result["minutes"]
            last = 1e3 * result["history"][-1]["rms_after_start"]
            best = 1e3 * result["best"]["rms_after_start"]
            figures[name] = (seconds, args.timesteps / seconds, last, best)
            rows.append(
                f"| {name} | {seconds:.0f} | {args.timesteps / seconds:,.0f} | {last:.3f} | {best:.3f} "
                f"(step {result['best']['steps']}) |"
            )
    lines = [
        f"Residual SAC on osc, PumaCircle-v0 with the joint friction, {args.timesteps:,} agent steps (agent at 50 Hz), "
        f"seed {args.seed}, validation every {args.eval_every:,} agent steps on the evaluation seeds (its time is "
        "inside the wall time). Score: RMS tool position error after the first 0.2 s, mm.",
        "",
        "| training | wall time (s) | agent steps/s | last checkpoint (mm) | best checkpoint (mm) |",
        "|---|---|---|---|---|",
        *rows,
    ]
    one, same, fewer = figures.values()
    headline = (
        f"{args.timesteps:,} agent steps of the residual on osc, seed {args.seed}, best validation RMS after 0.2 s: "
        f"one env {one[0]:.0f} s, {one[3]:.3f} mm; {args.n_envs} arms {same[0]:.0f} s, {same[3]:.3f} mm; "
        f"1/{args.n_envs} of the updates {fewer[0]:.0f} s, {fewer[3]:.3f} mm"
    )
    print(write_results("training", "Training on the vector env", "\n".join(lines), headline, args.out).read_text())


if __name__ == "__main__":
    main()
