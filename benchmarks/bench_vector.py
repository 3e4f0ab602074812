"""Throughput of the native batched vector env beside one env, Gymnasium's generic vector envs and the physics.

Measured in one run on PumaCircle-v0 with random pre-drawn actions: one `gym.make` env (the
anchor: every rate is given as its ratio to this env's), `gym.make_vec` sync x 8 and async x 2
workers, the native env at several N, and the ceiling, `mujoco.rollout` of the same N models with
the same controls and nothing else (its thread pool on every core). On 2 threads at N = 256, the
native env beside the bare ``mujoco.batch.Batch`` stepping the same model the same substeps with
nothing else (the physics it cannot avoid: what is left is the env's own cost), as its share of
the bare batch's steps/s. Also the wall time of stable-baselines3's PPO for `--ppo-steps` env steps
on the native env (N = 64), on SB3's SubprocVecEnv of 2 single envs and on its DummyVecEnv of 64.

    python -m benchmarks.bench_vector [--steps 40000] [--sizes 1 16 64 256 1024] [--ppo-steps 100000]
"""

from __future__ import annotations

import os
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from matplotlib.figure import Figure
from mujoco import rollout

import puma_gym  # noqa: F401  (registers the envs)
from benchmarks import pages
from puma_gym.config import parse
from puma_gym.vector import as_sb3_vec_env, make_vector_env

ENV_ID = "PumaCircle-v0"


@dataclass
class Args:
    steps: int = 40_000  # env steps per timing (in total over the batch)
    sizes: list[int] = field(default_factory=lambda: [1, 16, 64, 256, 1024])
    repeat: int = 3  # timings; the best is reported
    ppo_steps: int = 100_000  # 0 skips the PPO comparison
    seed: int = 0
    out: str = ""  # folder for the results page (default docs/results, and README's headline)


def step_rates(run, steps: int, repeat: int) -> list[float]:
    """Steps per second in each of ``repeat`` timings of ``run()``, which takes ``steps`` env steps (a page
    gives the best)."""
    rates = []
    for _ in range(repeat):
        start = time.perf_counter()
        run()
        rates.append(steps / (time.perf_counter() - start))
    return rates


def single_rate(args: Args, actions: np.ndarray) -> list[float]:
    env = gym.make(ENV_ID)
    env.reset(seed=args.seed)

    def run():
        for k in range(args.steps):
            *_, terminated, truncated, _ = env.step(actions[k % len(actions), 0])
            if terminated or truncated:
                env.reset()

    return step_rates(run, args.steps, args.repeat)


def vector_rate(venv, count: int, args: Args, actions: np.ndarray) -> list[float]:
    venv.reset(seed=args.seed)
    batches = max(1, args.steps // count)

    def run():
        for k in range(batches):
            venv.step(actions[k % len(actions), :count])

    rates = step_rates(run, batches * count, args.repeat)
    venv.close()
    return rates


def ceiling_rate(count: int, args: Args, actions: np.ndarray) -> list[float]:
    """Control steps per second of ``mujoco.rollout`` alone: N models, the same controls, frame_skip substeps."""
    env = gym.make(ENV_ID).unwrapped
    model, skip = env.model, env.frame_skip
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.zeros((count, mujoco.mj_stateSize(model, spec)))
    mujoco.mj_getState(model, env.data, state[0], spec)
    state[:] = state[0]
    controls = np.repeat((actions[:, :count] * env.robot.torque_limits)[:, :, None, :], skip, axis=2)
    out = np.zeros((count, skip, state.shape[1]))
    batches = max(1, args.steps // count)
    threads = os.cpu_count() or 1
    with rollout.Rollout(nthread=threads) as pool:
        datas = [mujoco.MjData(model) for _ in range(threads)]

        def run():
            current = state.copy()
            for k in range(batches):
                pool.rollout(model, datas, current, controls[k % len(controls)], nstep=skip, state=out)
                current = out[:, -1]

        return step_rates(run, batches * count, args.repeat)


def bare_batch_rate(count: int, args: Args, actions: np.ndarray, threads: int) -> list[float]:
    """Control steps per second of ``mujoco.batch.Batch`` alone on ``threads`` threads: the same model,
    the same controls, ``frame_skip`` substeps per step, no stage computed after it, nothing read."""
    from mujoco.batch import Batch

    env = gym.make(ENV_ID).unwrapped
    batch = Batch(env.model, count, nthread=threads)
    ctrl = batch.bind("ctrl")
    scale = env.robot.torque_limits / env.model.actuator_gear[:, 0]
    batches = max(1, args.steps // count)

    def run():
        for k in range(batches):
            ctrl[:] = actions[k % len(actions), :count] * scale
            batch.step(nstep=env.frame_skip)

    return step_rates(run, batches * count, args.repeat)


def ppo_seconds(make_env, args: Args) -> float:
    """Wall time of SB3 PPO for ``ppo_steps`` env steps (2048 samples per update, one epoch)."""
    from stable_baselines3 import PPO

    venv = make_env()
    model = PPO(
        "MlpPolicy", venv, n_steps=2048 // venv.num_envs, batch_size=256, n_epochs=1, seed=args.seed, device="cpu"
    )
    start = time.perf_counter()
    model.learn(args.ppo_steps)
    elapsed = time.perf_counter() - start
    venv.close()
    return elapsed


def measure(args: Args) -> dict[str, Any]:
    """Steps/s of every env in each timing (the 2-thread pair in each round), and PPO's wall times."""
    import torch

    torch.set_num_threads(1)
    # Seeding: the same pre-drawn uniform actions for every env and batch.
    largest = max(max(args.sizes), 8)
    actions = np.random.default_rng(args.seed).uniform(-1, 1, (64, largest, 3)).astype(np.float32)
    single = single_rate(args, actions)
    generic = [
        {"name": "gym.make_vec sync x 8 (Gymnasium's generic)", "count": 8,
         "rates": vector_rate(gym.make_vec(ENV_ID, 8, vectorization_mode="sync"), 8, args, actions)},
        {"name": "gym.make_vec async x 2 workers", "count": 2,
         "rates": vector_rate(gym.make_vec(ENV_ID, 2, vectorization_mode="async"), 2, args, actions)},
    ]  # fmt: skip
    native = [{"n": n, "rates": vector_rate(make_vector_env(ENV_ID, n), n, args, actions)} for n in args.sizes]
    ceiling = [{"n": n, "rates": ceiling_rate(n, args, actions)} for n in args.sizes]
    # The env's overhead on 2 threads: native and bare batch timed alternately at N = 256.
    at = 256 if 256 in args.sizes else max(args.sizes)
    two_native, two_bare = [], []
    for _ in range(args.repeat):
        two_native.append(vector_rate(make_vector_env(ENV_ID, at, num_threads=2), at, args, actions))
        two_bare.append(bare_batch_rate(at, args, actions, threads=2))
    records = {"args": asdict(args), "cores": os.cpu_count(), "frame_skip": gym.make(ENV_ID).unwrapped.frame_skip,
               "single": single, "generic": generic, "native": native, "ceiling": ceiling, "two_threads_at": at,
               "two_threads_native": two_native, "two_threads_bare": two_bare, "ppo_seconds": []}  # fmt: skip
    if args.ppo_steps:
        from stable_baselines3.common.env_util import make_vec_env
        from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

        setups = {
            "native PumaVectorEnv, N = 64": lambda: as_sb3_vec_env(
                make_vector_env(ENV_ID, 64, autoreset_mode="same_step")
            ),
            "SB3 SubprocVecEnv of 2 single envs": lambda: make_vec_env(
                f"puma_gym:{ENV_ID}", 2, seed=args.seed, vec_env_cls=SubprocVecEnv
            ),
            "SB3 DummyVecEnv of 64 single envs": lambda: make_vec_env(
                ENV_ID, 64, seed=args.seed, vec_env_cls=DummyVecEnv
            ),
        }
        records["ppo_seconds"] = [{"setup": name, "seconds": ppo_seconds(make, args)} for name, make in setups.items()]
    return records


def best(rows: list[dict], key: str) -> dict:
    """{row[key]: its best timing} of rows of timings."""
    return {row[key]: max(row["rates"]) for row in rows}


def render(records: dict[str, Any]) -> tuple[str, str]:
    """(headline, body) of the page: each env's best timing against one env's and the physics'."""
    args, at = records["args"], records["two_threads_at"]
    single, native, ceiling = max(records["single"]), best(records["native"], "n"), best(records["ceiling"], "n")
    two_native_best = max(max(rates) for rates in records["two_threads_native"])
    two_bare_best = max(max(rates) for rates in records["two_threads_bare"])
    lines = [
        f"{ENV_ID}, random pre-drawn actions, {args['steps']:,} env steps per timing, best of {args['repeat']}; "
        f"{records['cores']} cores (the native env and the ceiling use all of them).",
        "",
        "| env | N | steps/s (total) | vs single env | vs physics ceiling at N |",
        "|---|---|---|---|---|",
        f"| single `gym.make` env (anchor) | 1 | {single:,.0f} | 1.00x | - |",
    ]
    for row in records["generic"]:
        rate = max(row["rates"])
        lines.append(f"| {row['name']} | {row['count']} | {rate:,.0f} | {rate / single:.2f}x | - |")
    sizes = list(native)
    for n in sizes:
        lines.append(
            f"| native `PumaVectorEnv` | {n} | {native[n]:,.0f} | {native[n] / single:.2f}x | "
            f"{native[n] / ceiling[n]:.0%} |"
        )
    for n in sizes:
        lines.append(
            f"| physics ceiling: `mujoco.rollout` | {n} | {ceiling[n]:,.0f} | {ceiling[n] / single:.2f}x | 100% |"
        )
    lines += [
        "",
        f"On 2 threads at N = {at}, the native env against the bare `mujoco.batch.Batch` (the same model, "
        f"controls and {records['frame_skip']} substeps per step; no stage after it, nothing read), "
        f"timed alternately, best of {args['repeat']} rounds each:",
        "",
        "| | steps/s (total) | share of the bare batch |",
        "|---|---|---|",
        f"| native `PumaVectorEnv`, num_threads=2 | {two_native_best:,.0f} | {two_native_best / two_bare_best:.0%} |",
        f"| bare `mujoco.batch.Batch`, nthread=2 | {two_bare_best:,.0f} | 100% |",
    ]
    lines += ["", "![steps/s against N](vector_throughput.png)"]

    ppo_text = ""
    if records["ppo_seconds"]:
        seconds = {row["setup"]: row["seconds"] for row in records["ppo_seconds"]}
        lines += [
            "",
            f"stable-baselines3 PPO, {args['ppo_steps']:,} env steps (2048 samples per update, batch 256, one epoch, "
            "torch on 1 thread):",
            "",
            "| vector env | wall time (s) |",
            "|---|---|",
            *(f"| {name} | {value:.1f} |" for name, value in seconds.items()),
        ]
        native_ppo = seconds["native PumaVectorEnv, N = 64"]
        dummy_ppo = seconds["SB3 DummyVecEnv of 64 single envs"]
        ppo_text = (
            f"; SB3 PPO for {args['ppo_steps']:,} steps in {native_ppo:.0f} s, {dummy_ppo / native_ppo:.1f}x faster "
            f"than on SB3's DummyVecEnv of 64 ({dummy_ppo:.0f} s)"
        )
    headline = (
        f"the native vector env steps {native[at]:,.0f} steps/s at N = {at}, {native[at] / single:.1f}x one env "
        f"({single:,.0f}); on 2 threads {two_native_best / two_bare_best:.0%} of the bare mujoco.batch.Batch "
        f"({two_bare_best:,.0f} steps/s){ppo_text}"
    )
    return headline, "\n".join(lines)


def main() -> None:
    args = parse(Args, description=__doc__)
    records = measure(args)
    plot(records, (Path(args.out) if args.out else pages.RESULTS_DIR) / "vector_throughput.png")
    page = pages.write_page("vector", "Batched vector env", records, "benchmarks.bench_vector:render", args.out or None)
    print(page.read_text())


def plot(records: dict[str, Any], path: Path) -> None:
    """The page's figure: the best steps/s against N, the native env's and the physics ceiling's."""
    native, ceiling, single = best(records["native"], "n"), best(records["ceiling"], "n"), max(records["single"])
    sizes = list(native)
    figure = Figure(figsize=(6.5, 4.2), layout="constrained")
    ax = figure.subplots()
    ax.plot(sizes, [native[n] for n in sizes], "o-", label="native PumaVectorEnv")
    ax.plot(sizes, [ceiling[n] for n in sizes], "s--", label="physics ceiling (mujoco.rollout)")
    ax.axhline(single, color="k", linewidth=1, label="one gym.make env")
    ax.set(xscale="log", yscale="log", xlabel="N (arms per batch)", ylabel="env steps per second", title=ENV_ID)
    ax.grid(True, alpha=0.3, which="both")
    ax.legend(loc="best")
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=110)


if __name__ == "__main__":
    main()
