"""The tracking MPC on the course circle: its time per control step beside osc's predict, a whole
episode's wall time, its fallbacks, and what it tracks.

PumaCircle-v0 (the course circle, 2500 control steps of 2 ms) with the nominal plant and with the
documented friction: every policy's ``predict`` is timed at every control step of its own episode
(median and 95th percentile), the whole episode (env steps and predicts) by the wall clock, and the
RMS tool error after the 0.2 s start transient is the env's ``position_error``. The anchor is
``osc``'s predict in the same run. The MPCs: ``mpc`` on the nominal model, ``mpc`` told the friction
(a declared model), ``mpc_offset_free`` (never told it) and ``mpc_oracle`` (the plant's model).

    python -m benchmarks.bench_mpc [--laps 1]
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from typing import Any

import gymnasium as gym
import numpy as np

import puma_gym  # noqa: F401  (registers the ids)
from benchmarks import pages
from puma_gym.baselines import make_policy
from puma_gym.config import parse

TRANSIENT = 0.2  # s: the start transient left out of the RMS
# (label, policy, declared model) of every row; osc first: the anchor.
POLICIES = (
    ("osc", "osc", None),
    ("osc_adaptive", "osc_adaptive", None),
    ("mpc", "mpc", None),
    ("mpc told the friction", "mpc", {"friction_scale": 1.0}),
    ("mpc_offset_free", "mpc_offset_free", None),
    ("mpc_oracle", "mpc_oracle", None),
)
PLANTS = {"nominal": {}, "friction": {"friction_scale": 1.0}}


@dataclass
class Args:
    laps: float = 1.0  # laps of the circle per episode (1: the course's 5 s)
    seed: int = 0
    out: str = ""  # folder for the results page (default docs/results)


def episode(policy_name: str, model: dict | None, plant: dict[str, float], args: Args) -> dict[str, Any]:
    """One episode of ``policy_name``: its predict times (us), wall time (s), RMS after the transient (mm)."""
    env = gym.make("PumaCircle-v0", laps=args.laps, **plant)
    policy = make_policy(policy_name, env, model=model)
    observation, _ = env.reset(seed=args.seed)
    predicts, errors, done = [], [], False
    start = time.perf_counter()
    while not done:
        before = time.perf_counter()
        action, _ = policy.predict(observation, deterministic=True)
        predicts.append(round(1e6 * (time.perf_counter() - before), 1))
        observation, _, terminated, truncated, info = env.step(action)
        done = terminated or truncated
        if info["time"] > TRANSIENT:
            errors.append(info["position_error"])
    wall = time.perf_counter() - start
    env.close()
    return {
        "predict_us": predicts,
        "wall_s": wall,
        "steps": len(predicts),
        "rms_mm": 1e3 * float(np.sqrt(np.mean(np.square(errors)))),
        "fallbacks": int(getattr(policy, "fallbacks", 0)),
    }


def measure(args: Args) -> dict[str, Any]:
    rows = []
    for plant, kwargs in PLANTS.items():
        for label, name, model in POLICIES:
            rows.append({"plant": plant, "policy": label, **episode(name, model, kwargs, args)})
    return {"args": asdict(args), "rows": rows}


def render(records: dict[str, Any]) -> tuple[str, str]:
    rows = records["rows"]
    median = {(r["plant"], r["policy"]): float(np.median(r["predict_us"])) for r in rows}
    table = []
    for r in rows:
        times = np.asarray(r["predict_us"])
        anchor = median[(r["plant"], "osc")]
        table.append(
            f"| {r['plant']} | {r['policy']} | {r['rms_mm']:.3g} | {np.median(times):.0f} | "
            f"{np.percentile(times, 95):.0f} | {np.median(times) / anchor:.0f}x | {r['wall_s']:.2f} | "
            f"{r['fallbacks'] / r['steps']:.1%} |"
        )
    laps = records["args"]["laps"]
    lines = [
        f"PumaCircle-v0, {laps:g} lap(s) of the course circle ({rows[0]['steps']} control steps of 2 ms), one "
        f"episode per row (the circle's reset draws nothing); RMS tool error after the {TRANSIENT} s start "
        "transient. Every predict is timed (median and 95th percentile over the episode's control steps, "
        "each also as its ratio to osc's median in the same run); the episode's wall time holds the env's "
        "steps and the predicts; a fallback is a control step whose QP failed.",
        "",
        "| plant | policy | RMS after 0.2 s (mm) | predict median (us) | 95th percentile (us) | / osc's | "
        "episode wall (s) | fallbacks |",
        "|---|---|---|---|---|---|---|---|",
        *table,
    ]
    rms = {(r["plant"], r["policy"]): r["rms_mm"] for r in rows}
    wall = {(r["plant"], r["policy"]): r["wall_s"] for r in rows}
    headline = (
        f"mpc tracks the course circle at {rms['nominal', 'mpc']:.3g} mm nominally (osc {rms['nominal', 'osc']:.3g}), "
        f"{rms['friction', 'mpc']:.3g} mm with the friction it is not told (osc {rms['friction', 'osc']:.4g}), "
        f"{rms['friction', 'mpc_offset_free']:.3g} mm offset-free "
        f"(osc_adaptive {rms['friction', 'osc_adaptive']:.3g}); "
        f"{median['nominal', 'mpc'] / 1e3:.2f} ms median per control step, an episode in {wall['nominal', 'mpc']:.1f} s"
    )
    return headline, "\n".join(lines)


def main() -> None:
    args = parse(Args, description=__doc__)
    page = pages.write_page("mpc", "Model-predictive tracking", measure(args), "benchmarks.bench_mpc:render",
                            args.out or None)  # fmt: skip
    print(page.read_text())


if __name__ == "__main__":
    main()
