"""Cost of a policy's predict per observation, one at a time and in a batch of 256, and of `puma-gym compare`.

Targets: predict at most 30 us per call on one observation; the bare `puma-gym compare` under 45 s on
this 2-core machine, timed ``--compare-runs`` times (a fresh process each, as a user runs it; the
median and every run reported: the machine is shared). A batch of n observations goes through one
vectorised call (the analytic controllers evaluate numpy over the batch axis), so the
per-observation figure for n = 256 is the batch's time / 256. The anchor is a stable-baselines3
SAC MlpPolicy (2 x 256, the SB3 default) predicting on the same observations in the same run:
what a learned policy costs.

    python -m benchmarks.bench_policies [--number 2000] [--batch 256] [--skip-compare]
"""

from __future__ import annotations

import re
import statistics
import subprocess
import sys
import time
from dataclasses import asdict, dataclass
from typing import Any

import gymnasium as gym
import numpy as np

import puma_gym  # noqa: F401  (registers the ids)
from benchmarks import pages
from benchmarks._common import timings_us
from puma_gym.baselines import POLICIES, ControllerPolicy, make_policy
from puma_gym.compare import CompareConfig, default_policies, runs_for
from puma_gym.config import parse
from puma_gym.rollout import TASK_NAMES
from puma_gym.tasks import TRACKING

TARGET_US = 30.0
COMPARE_TARGET_S = 45.0


@dataclass
class Args:
    number: int = 2000  # single-observation calls per timing (batches: number // 20)
    repeat: int = 5
    batch: int = 256
    seed: int = 0
    skip_compare: bool = False
    compare_runs: int = 3  # timings of the bare `puma-gym compare`
    out: str = ""  # folder for the results page (default docs/results, and README's headline)


def observations(args: Args) -> np.ndarray:
    """(500, 37) observations of one seeded OSC rollout of PumaCircle-v0."""
    env = gym.make("PumaCircle-v0")
    observation, _ = env.reset(seed=args.seed)
    tracker = make_policy("osc", env)
    rows = []
    for _ in range(500):
        observation, *_ = env.step(tracker.predict(observation)[0])
        rows.append(observation)
    return np.array(rows)


def per_observation_us(policy, samples: np.ndarray, count: int, args: Args) -> list[float]:
    """Microseconds per observation of ``predict`` on ``count`` observations at a time (state passed back),
    in each of ``repeat`` timings."""
    batches = [samples[k : k + count] for k in range(0, len(samples) - count + 1, max(1, count // 4))]
    if count == 1:
        batches = [row for row in samples]
    state = [None]
    index = [0]

    def call():
        batch = batches[index[0] % len(batches)]
        index[0] += 1
        _, state[0] = policy.predict(batch, state[0], deterministic=True)

    number = args.number if count == 1 else max(5, args.number // 20)
    return [us / count for us in timings_us(call, number, args.repeat)]


def measure(args: Args) -> dict[str, Any]:
    """Each policy's per-observation timings, one at a time and in a batch, and the bare compare's wall times."""
    # Seeding: observations from one seeded rollout; batches are windows of it.
    samples = observations(args)
    tiled = np.concatenate([samples] * (args.batch // len(samples) + 2))
    env = gym.make("PumaCircle-v0")
    rows = []
    # The tracking policies (the minimum-time ones plan at an episode's start: bench_min_time.py).
    policies = {name: make_policy(name, env) for name in default_policies() if POLICIES[name].objective == TRACKING}
    try:
        import torch
        from stable_baselines3 import SAC

        torch.set_num_threads(1)
        policies[f"anchor: SB3 SAC MlpPolicy (torch {torch.__version__}, 1 thread)"] = SAC(
            "MlpPolicy", env, seed=args.seed, device="cpu"
        )
    except ImportError:
        rows.append({"policy": "anchor: stable-baselines3 not installed"})
    for name, policy in policies.items():
        one = per_observation_us(policy, samples, 1, args)
        many = per_observation_us(policy, tiled, args.batch, args)
        rows.append({"policy": name, "analytic": isinstance(policy, ControllerPolicy), "one_us": one, "batch_us": many})
    records = {"args": asdict(args), "policies": rows, "compare": None}
    if not args.skip_compare:
        timings = []
        for _ in range(args.compare_runs):
            start = time.perf_counter()
            result = subprocess.run(
                [sys.executable, "-m", "puma_gym.cli", "compare", "--out", "out/compare"],
                check=True,
                capture_output=True,
                text=True,
            )
            timings.append(time.perf_counter() - start)
        printed = re.search(r"in ([0-9.]+) s", result.stdout.strip().splitlines()[-1])
        records["compare"] = {
            "seconds": timings,
            "printed": printed.group(1) if printed else None,  # the last run's own account of its wall time
            "episodes": len(runs_for(TASK_NAMES, ("nominal", "friction"), default_policies(), (0, 1, 2))),
            "jobs": CompareConfig().jobs,
        }
    return records


def render(records: dict[str, Any]) -> tuple[str, str]:
    """(headline, body) of the page: each policy's least disturbed timing, and the compare's median run."""
    args = records["args"]
    rows, figures = [], {}
    for row in records["policies"]:
        name = row["policy"]
        if "one_us" not in row:
            rows.append(f"| {name} | - | - | - |")
            continue
        one, many = min(row["one_us"]), min(row["batch_us"])
        figures[name] = (one, many)
        analytic = row["analytic"]
        target = f"{TARGET_US:.0f} ({'ok' if one <= TARGET_US else 'missed'})" if analytic else "-"
        label = name if analytic or name.startswith("anchor") else f"{name} (agent every 10 steps, base every step)"
        rows.append(f"| {label} | {one:.1f} | {many:.2f} | {target} |")
    lines = [
        f"`predict` on PumaCircle-v0 observations: one at a time, and {args['batch']} at a time in one call "
        f"(time per observation); minimum of {args['repeat']} timings.",
        "",
        f"| policy | one observation (us) | batch of {args['batch']} (us per observation) | target, one (us) |",
        "|---|---|---|---|",
        *rows,
    ]
    compare_text = ""
    if records["compare"] is not None:
        compare = records["compare"]
        timings, printed = compare["seconds"], compare["printed"]
        elapsed = statistics.median(timings)
        verdict = "ok" if max(timings) <= COMPARE_TARGET_S else "missed"
        compare_text = f"; the bare `puma-gym compare` takes {elapsed:.1f} s (median of {len(timings)})"
        lines += [
            "",
            f"Bare `puma-gym compare` ({compare['episodes']} episodes, tables and figures, {compare['jobs']} "
            f"processes), {len(timings)} runs, each a new process: {', '.join(f'{t:.1f}' for t in timings)} s, "
            f"median {elapsed:.1f} s (target {COMPARE_TARGET_S:.0f} s for every run: {verdict})"
            + (f"; the last run printed its own wall time as {printed} s." if printed else "."),
        ]
    osc, sac = figures.get("osc", (0, 0)), next((v for k, v in figures.items() if k.startswith("anchor")), None)
    headline = (
        f"OSC predicts in {osc[0]:.1f} us on one observation and {osc[1]:.2f} us per observation in a batch of "
        f"{args['batch']}" + (f" (SB3 SAC: {sac[0]:.0f} and {sac[1]:.1f} us)" if sac else "") + compare_text
    )
    return headline, "\n".join(lines)


def main() -> None:
    args = parse(Args, description=__doc__)
    page = pages.write_page("policies", "Policies", measure(args), "benchmarks.bench_policies:render", args.out or None)
    print(page.read_text())


if __name__ == "__main__":
    main()
