"""Cost of a policy's predict per observation, one at a time and in a batch of 256.

A batch of n observations goes through one vectorised call (the analytic controllers evaluate numpy
over the batch axis), so the per-observation figure for n = 256 is the batch's time / 256. The
anchor is a stable-baselines3 SAC MlpPolicy (2 x 256, the SB3 default) predicting on the same
observations in the same run, what a learned policy costs: the page gives each policy's time as its
ratio to the anchor's. The bare `puma-gym compare` is timed by ``benchmarks.bench_evaluation``.

    python -m benchmarks.bench_policies [--number 2000] [--batch 256]
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import gymnasium as gym
import numpy as np

import puma_gym  # noqa: F401  (registers the ids)
from benchmarks import pages
from benchmarks._common import timings_us
from puma_gym.baselines import POLICIES, ControllerPolicy, make_policy
from puma_gym.compare import default_policies
from puma_gym.config import parse
from puma_gym.tasks import TRACKING


@dataclass
class Args:
    number: int = 2000  # single-observation calls per timing (batches: number // 20)
    repeat: int = 5
    batch: int = 256
    seed: int = 0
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
    """Each policy's per-observation timings, one at a time and in a batch."""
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
        learned = name in POLICIES and POLICIES[name].model is None  # a residual agent: acts every 10 steps
        rows.append({"policy": name, "analytic": isinstance(policy, ControllerPolicy), "learned": learned,
                     "one_us": one, "batch_us": many})  # fmt: skip
    return {"args": asdict(args), "policies": rows}


def render(records: dict[str, Any]) -> tuple[str, str]:
    """(headline, body) of the page: each policy's least disturbed timing, and its ratio to the SB3 anchor's
    (records of older runs may hold a timing of `puma-gym compare`: bench_evaluation's page has it now)."""
    args = records["args"]
    timed = [row for row in records["policies"] if "one_us" in row]
    figures = {row["policy"]: (min(row["one_us"]), min(row["batch_us"])) for row in timed}
    sac = next((v for k, v in figures.items() if k.startswith("anchor")), None)

    def ratio(value: float, anchor: float | None) -> str:
        return "-" if anchor is None else f"{value / anchor:.2f}x"

    rows = []
    for row in records["policies"]:
        name = row["policy"]
        if "one_us" not in row:
            rows.append(f"| {name} | - | - | - | - |")
            continue
        one, many = figures[name]
        # Records before "learned" was kept: every policy but the analytic ones and the anchor was learned.
        learned = row.get("learned", not (row["analytic"] or name.startswith("anchor")))
        label = f"{name} (agent every 10 steps, base every step)" if learned else name
        rows.append(
            f"| {label} | {one:.1f} | {ratio(one, sac and sac[0])} | {many:.2f} | {ratio(many, sac and sac[1])} |"
        )
    lines = [
        f"`predict` on PumaCircle-v0 observations: one at a time, and {args['batch']} at a time in one call "
        f"(time per observation); minimum of {args['repeat']} timings. The anchor is an SB3 SAC MlpPolicy "
        "predicting on the same observations in the same run: each time is also given as its ratio to the "
        "anchor's (below 1x, faster than the learned policy).",
        "",
        f"| policy | one observation (us) | / SAC's, one | batch of {args['batch']} (us per observation) | "
        "/ SAC's, batch |",
        "|---|---|---|---|---|",
        *rows,
    ]
    osc = figures.get("osc", (0, 0))
    headline = f"OSC predicts in {osc[0]:.1f} us on one observation and {osc[1]:.2f} us per observation in a batch "
    anchor = f", {osc[0] / sac[0]:.2f}x and {osc[1] / sac[1]:.2f}x the time of an SB3 SAC MlpPolicy" if sac else ""
    headline += f"of {args['batch']}{anchor}" + (f" ({sac[0]:.0f} and {sac[1]:.1f} us)" if sac else "")
    return headline, "\n".join(lines)


def main() -> None:
    args = parse(Args, description=__doc__)
    page = pages.write_page("policies", "Policies", measure(args), "benchmarks.bench_policies:render", args.out or None)
    print(page.read_text())


if __name__ == "__main__":
    main()
