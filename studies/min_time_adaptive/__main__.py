"""time_optimal_adaptive on the goal bank: the friction measured in mid-motion, the rest replanned.

``time_optimal_adaptive`` (``puma_gym.baselines.adaptive_planning``) tracks ``time_optimal``'s
nominal plan for its first ``ESTIMATE_STEPS`` control steps, fits the scale of the model file's
friction to the torque the nominal model does not explain, and replans the rest of the motion with
it when the fit explains that torque. This script:

1. scores the number of measured steps on the first ``--pairs`` validation pairs with friction
   (the training study's criterion: the mean gap, a failure at its time limit), chooses the best
   (scores equal at the page's 0.1 point go to the longer window, which averages more samples) and
   says whether the choice is the registered ``ESTIMATE_STEPS``;
2. scores ``time_optimal``, ``time_optimal_adaptive`` and ``time_optimal_oracle`` on the test bank,
   nominal and with friction, by ``puma-gym evaluate --protocol min_time``: with friction the adaptive
   policy's mean gap against half of time_optimal's (each mean with its 95 % interval);
3. runs the three on the first ``--axis-pairs`` test pairs at other friction scales, with the
   estimates the adaptive policy made against the plant's scale, and under two mismatches it is
   not built for (a payload, weaker motors), which it reads as friction.

Writes ``docs/results/min_time_adaptive.md``.

    python -m studies.min_time_adaptive [--pairs 25] [--test-pairs 0] [--axis-pairs 50] [--jobs 2]
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

import gymnasium as gym

import puma_gym  # noqa: F401  (registers the envs)
from benchmarks import pages
from benchmarks._common import ROOT, bank_score, bank_scorecard, scorecard_records
from puma_gym.baselines import make_policy
from puma_gym.baselines.adaptive_planning import ESTIMATE_STEPS, AdaptivePlanPolicy
from puma_gym.config import parse
from studies.min_time_adaptive.report import ENV_ID, POLICIES

FRICTION = 1.0  # the protocol's friction condition: the model file's friction
STEP_GRID = (3, 5, 10, 20)  # control steps measured before the replan, chosen from on validation
AXIS = (0.5, 1.0, 2.0, 4.0)  # friction scales of the axis table
# Mismatches it is not built for, each with the friction: what the fit's check keeps it from.
OTHER_MISMATCHES = {
    "a 2 kg payload": {"payload": 2.0},
    "motors at 80 % of their limits": {"torque_limit_scale": 0.8},
    "a 1-step action delay": {"action_delay": 1},
    "observation noise 5e-4": {"observation_noise": 5e-4},
}
SCORECARDS = ROOT / "runs" / "min_time_adaptive"


@dataclass
class Args:
    pairs: int = 25  # validation pairs the number of measured steps is chosen on
    test_pairs: int = 0  # test pairs scored (0: the protocol's 250)
    axis_pairs: int = 50  # test pairs of the friction-axis and mismatch tables
    axis: list[float] = field(default_factory=lambda: list(AXIS))
    jobs: int = 2
    out: str = ""  # a folder for the page and the scorecards instead of docs/results (the tests)


def plant_run(name: str, pairs: int, split: str, steps: int | None = None, **env_kwargs: float) -> list[dict]:
    """``name`` (or, with ``steps``, the adaptive policy measuring that many) on the first ``pairs``
    pairs of ``split`` of the plant ``env_kwargs``, one episode at a time: each pair's {"gap" (inf: no
    arrival), "score": bank_score's, "success", "fit": the adaptive policy's fitted scale where it
    replanned, else None}."""
    env = gym.make(ENV_ID, bank=split, **env_kwargs)
    if steps is None:
        policy = make_policy(name, env)
    else:  # as the registry builds it, but for the window
        unwrapped = env.unwrapped
        policy = AdaptivePlanPolicy(unwrapped.nominal_robot, unwrapped.dt, unwrapped.model.opt.timestep, steps)
    env.close()
    results = []
    for k in range(pairs):
        result = bank_score(policy, [k], split, **env_kwargs)
        replanned = isinstance(policy, AdaptivePlanPolicy) and policy.replanned[0]
        results.append({"gap": result["gap"], "score": result["score"], "success": result["success"],
                        "fit": float(policy.fits[0].scale) if replanned else None})  # fmt: skip
    return results


def measure(args: Args) -> dict[str, Any]:
    """Every pair's figures of every validation window, policy and plant; the test bank's scorecards."""
    probe = gym.make(ENV_ID)
    milliseconds = 1e3 * probe.unwrapped.dt
    probe.close()
    validation = [
        {"steps": steps, "pairs": plant_run("", args.pairs, "validation", steps, friction_scale=FRICTION)}
        for steps in STEP_GRID
    ]
    scores = {
        name: scorecard_records(bank_scorecard(name, args.out, SCORECARDS, args.test_pairs, args.jobs))
        for name in POLICIES
    }
    axis = [
        {"scale": scale, "policy": n, "pairs": plant_run(n, args.axis_pairs, "test", friction_scale=scale)}
        for scale in args.axis
        for n in POLICIES
    ]
    others = [
        {"mismatch": label, "policy": n,
         "pairs": plant_run(n, args.axis_pairs, "test", friction_scale=FRICTION, **kwargs)}
        for label, kwargs in OTHER_MISMATCHES.items()
        for n in POLICIES
    ]  # fmt: skip
    run = {"control_step_ms": milliseconds, "estimate_steps": ESTIMATE_STEPS}
    return pages.jsonable({"args": asdict(args), **run, "validation": validation, "test_bank": scores, "axis": axis,
                           "mismatches": others})  # fmt: skip


def main() -> None:
    args = parse(Args, description=__doc__)
    title = "time_optimal_adaptive: the friction measured, the motion replanned"
    renderer = "studies.min_time_adaptive.report:render"
    print(pages.write_page("min_time_adaptive", title, measure(args), renderer, args.out or None).read_text())


if __name__ == "__main__":
    main()
