"""Environment throughput: PumaCircle-v0 beside Gymnasium's Reacher-v5, measured in the same run.

The anchor is Gymnasium's Reacher-v5 with the same frame_skip (2): every env through
``gymnasium.make`` with random actions is given as its steps/s and their ratio to Reacher-v5's, both
by one statistic: the median over interleaved rounds (anchor and tasks timed alternately, so the
shared machine's load hits both), the ratio being of those medians; the best round of each is shown
beside it. Also reported:
the other puma_gym tasks, ``make_vec`` with 8 synchronous envs, and the raw ``mj_step`` ceiling of each model (the
physics alone, frame_skip steps per control step), so the Python overhead is visible.

    python -m benchmarks.bench_envs [--steps 20000] [--repeat 5]
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np

import puma_gym
from benchmarks import pages
from puma_gym.config import parse


@dataclass
class Args:
    steps: int = 20000  # control steps per timing
    repeat: int = 5  # interleaved timing rounds
    seed: int = 0
    out: str = ""  # folder for the results page (default docs/results, and README's headline)


def steps_per_second(env: gym.Env, actions: np.ndarray, args: Args) -> float:
    """One timing of ``steps`` env steps (auto-reset on episode end)."""
    env.reset(seed=args.seed)
    start = time.perf_counter()
    for k in range(args.steps):
        _, _, terminated, truncated, _ = env.step(actions[k % len(actions)])
        if terminated or truncated:
            env.reset()
    return args.steps / (time.perf_counter() - start)


def vector_steps_per_second(env_id: str, count: int, args: Args) -> list[float]:
    """Total steps per second of ``make_vec`` sync x ``count``, one per timing."""
    envs = gym.make_vec(env_id, count, vectorization_mode="sync")
    rng = np.random.default_rng(args.seed)
    actions = rng.uniform(-1, 1, size=(1000, count, 3)).astype(np.float32)
    rates = []
    for _ in range(args.repeat):
        envs.reset(seed=args.seed)
        start = time.perf_counter()
        for k in range(args.steps // count):
            envs.step(actions[k % len(actions)])
        rates.append((args.steps // count) * count / (time.perf_counter() - start))
    envs.close()
    return rates


def mj_step_ceiling(env: gym.Env, args: Args) -> list[float]:
    """Control steps per second of the bare physics, mj_step(nstep=frame_skip) and nothing else, one per timing."""
    model, data = env.unwrapped.model, env.unwrapped.data
    skip = env.unwrapped.frame_skip
    rates = []
    for _ in range(args.repeat):
        start = time.perf_counter()
        for _ in range(args.steps):
            mujoco.mj_step(model, data, nstep=skip)
        rates.append(args.steps / (time.perf_counter() - start))
    return rates


def measure(args: Args) -> dict[str, Any]:
    """Every env's steps/s in each interleaved round, its bare physics' in each timing, and make_vec's."""
    # Seeding: the same pre-drawn uniform actions for every env (drawing them is not timed).
    rng = np.random.default_rng(args.seed)
    actions = rng.uniform(-1, 1, size=(1000, 3)).astype(np.float32)

    reacher_actions = rng.uniform(-1, 1, size=(1000, 2)).astype(np.float32)
    envs = {"Reacher-v5 (anchor)": (gym.make("Reacher-v5", frame_skip=2), reacher_actions)}
    envs.update({env_id: (gym.make(env_id), actions) for env_id in puma_gym.ENV_IDS})
    # Interleave the timings (Reacher, then each task, repeat times) so that the load of this
    # shared machine hits anchor and tasks alike; report each env's best and the median ratio.
    rates = {name: [] for name in envs}
    for _ in range(args.repeat):
        for name, (env, env_actions) in envs.items():
            rates[name].append(steps_per_second(env, env_actions, args))
    rows = [
        {"env": name, "rates": rates[name], "ceiling": mj_step_ceiling(env, args)} for name, (env, _) in envs.items()
    ]
    return {"args": asdict(args), "envs": rows, "vector": vector_steps_per_second("PumaCircle-v0", 8, args)}


def render(records: dict[str, Any]) -> tuple[str, str]:
    """(headline, body) of the page: each env's median over the rounds against the anchor's, its best round."""
    args = records["args"]
    medians = {row["env"]: float(np.median(row["rates"])) for row in records["envs"]}
    anchor = medians["Reacher-v5 (anchor)"]
    rows = [(row["env"], medians[row["env"]], max(row["rates"]), max(row["ceiling"])) for row in records["envs"]]
    vector = max(records["vector"])
    lines = [
        f"`gymnasium.make`, random actions (pre-drawn), frame_skip 2, {args['repeat']} interleaved rounds of "
        f"{args['steps']} steps with auto-reset (anchor and tasks timed alternately, so the shared machine's load "
        "hits both); the anchor is Gymnasium's Reacher-v5 with the same frame_skip, the ceiling `mj_step` alone. "
        "One statistic for every row: the median over the rounds, and the ratio of those medians.",
        "",
        "| env | steps/s (median of rounds) | vs Reacher-v5 (ratio of medians) | best round | "
        "mj_step ceiling (control steps/s) |",
        "|---|---|---|---|---|",
    ]
    for name, median, best, ceiling in rows:
        lines.append(f"| {name} | {median:,.0f} | {median / anchor:.2f}x | {best:,.0f} | {ceiling:,.0f} |")
    lines.append(f"| PumaCircle-v0, make_vec sync x 8 (total, best) | {vector:,.0f} | {vector / anchor:.2f}x | - | - |")
    circle = next(r for r in rows if r[0] == "PumaCircle-v0")
    headline = (
        f"PumaCircle-v0 steps at {circle[1]:,.0f} steps/s, {circle[1] / anchor:.2f}x Gymnasium's Reacher-v5 "
        f"({anchor:,.0f} steps/s; medians of {args['repeat']} interleaved rounds)"
    )
    return headline, "\n".join(lines)


def main() -> None:
    args = parse(Args, description=__doc__)
    page = pages.write_page("envs", "Environments", measure(args), "benchmarks.bench_envs:render", args.out or None)
    print(page.read_text())


if __name__ == "__main__":
    main()
