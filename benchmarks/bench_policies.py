"""Cost of a policy's predict, and the wall time of the bare `puma-gym compare`.

Targets (issue 5): predict at most 30 us per call; the bare `puma-gym compare` under 60 s on this
2-core machine. The anchor for predict is a stable-baselines3 SAC MlpPolicy (2 x 256, the SB3
default) predicting on the same observations in the same run: what a learned policy costs.

    python benchmarks/bench_policies.py [--number 5000] [--skip-compare]
"""

from __future__ import annotations

import platform
import subprocess
import sys
import time
from dataclasses import dataclass
from datetime import date

import gymnasium as gym
import numpy as np
from _common import parse_options, per_call_us

import puma_gym
from puma_gym.baselines import ControllerPolicy, make_policy
from puma_gym.compare import default_policies, runs_for

TARGET_US = 30.0
COMPARE_TARGET_S = 60.0


@dataclass
class Args:
    number: int = 5000  # calls per timing
    repeat: int = 5
    seed: int = 0
    skip_compare: bool = False


def main() -> None:
    args = parse_options(Args, __doc__)

    # Seeding: observations from one seeded OSC rollout of PumaCircle-v0.
    env = gym.make("PumaCircle-v0")
    observation, _ = env.reset(seed=args.seed)
    tracker = make_policy("osc", env)
    observations = []
    for _ in range(500):
        observation, *_ = env.step(tracker.predict(observation)[0])
        observations.append(observation)

    def predict_us(policy) -> float:
        samples = iter(observations * (args.number * args.repeat // len(observations) + 2))
        return per_call_us(lambda: policy.predict(next(samples), deterministic=True), args.number, args.repeat)

    print(f"# Policy cost ({date.today().isoformat()}, Python {platform.python_version()}, numpy {np.__version__})")
    print(f"predict on one PumaCircle-v0 observation, minimum of {args.repeat} timings of {args.number} calls\n")
    print("| policy | predict (us) | target (us) |")
    print("|---|---|---|")
    for name in default_policies():
        policy = make_policy(name, env)
        cost = predict_us(policy)
        if isinstance(policy, ControllerPolicy):
            print(f"| {name} | {cost:.1f} | {TARGET_US:.0f} ({'ok' if cost <= TARGET_US else 'MISSED'}) |")
        else:  # a learned policy: the analytic policies' target does not apply
            print(f"| {name} (agent every {policy.action_repeat} calls, base every call) | {cost:.1f} | - |")
    try:
        import torch
        from stable_baselines3 import SAC

        torch.set_num_threads(1)
        sac = SAC("MlpPolicy", env, seed=args.seed, device="cpu")
        print(f"| anchor: SB3 {sac.__class__.__name__} MlpPolicy (torch {torch.__version__}, 1 thread) | "
              f"{predict_us(sac):.1f} | - |")  # fmt: skip
    except ImportError:
        print("| anchor: stable-baselines3 not installed | - | - |")

    if not args.skip_compare:
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "puma_gym.cli", "compare", "--out", "out/compare"], check=True,
                       capture_output=True)  # fmt: skip
        elapsed = time.perf_counter() - start
        runs = len(runs_for(puma_gym.ENV_IDS, ("nominal", "friction"), default_policies(), (0, 1, 2)))
        print(f"\nbare `puma-gym compare` ({runs} episodes, tables and figures): {elapsed:.1f} s "
              f"(target {COMPARE_TARGET_S:.0f} s: {'ok' if elapsed <= COMPARE_TARGET_S else 'MISSED'})")  # fmt: skip


if __name__ == "__main__":
    main()
