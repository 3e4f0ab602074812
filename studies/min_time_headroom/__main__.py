"""What a correction added to time_optimal's torque can gain with friction: hand-built residuals.

How much can a residual on ``time_optimal``'s torque gain at all? This page measures what the
corrections a control engineer would build buy, added to ``time_optimal``'s torque at every
control step, each bounded to +-``bound`` of the torque limits (0.2: the residual agent's range;
1: anything the motors give) before the sum is clipped to the limits:

- ``friction feedforward``: the documented friction at the measured speed, b qd + c tanh(qd / 0.01)
  (model knowledge, as the oracle has; the others know only the nominal model);
- ``terminal stiffness``: within ``radius`` of the goal (every joint), the computed-torque feedback
  stiffened from 30 rad/s to omega rad/s (critical): M(q) (-(omega^2 - 900) e - (2 omega - 60) qd);
- ``terminal PTOS``: within ``radius``, the proximate time-optimal servo (Workman 1987): computed
  torque towards the speed v*(e) = -sign(e) min(sqrt(2 alpha a e), Kp / Kv e), a = the limit over
  M_ii, with the rate gain Kv (Kp = Kv^2 / 4).

Each design's parameters are chosen on the first ``--pairs`` validation pairs of the goal bank with
friction (the mean gap, a failure at its time limit: the training study's criterion); the chosen
ones are scored on the test bank, nominal and with friction, by ``puma-gym evaluate``'s
``min_time`` protocol beside ``time_optimal`` and ``time_optimal_oracle``; with friction, the page
compares their mean gaps (each with its 95 % interval) with half of time_optimal's. Writes
``docs/results/min_time_headroom.md``.

    python -m studies.min_time_headroom [--pairs 25] [--test-pairs 0] [--jobs 2]
"""

from __future__ import annotations

import functools
import itertools
from dataclasses import asdict, dataclass
from typing import Any

import gymnasium as gym

import puma_gym  # noqa: F401  (registers the envs)
from benchmarks import pages
from benchmarks._common import ROOT, bank_score, bank_scorecard, scorecard_records
from puma_gym.baselines import make_policy, register_policy
from puma_gym.config import parse
from puma_gym.tasks.min_time import TIME_LIMIT_FACTOR
from studies.min_time_headroom.corrections import Corrected
from studies.min_time_headroom.report import BOUNDS, ENV_ID, best_point

FRICTION = 1.0  # the documented joint friction, unmodelled by time_optimal's plan
# The parameters each design is chosen from, on the validation pairs.
GRIDS: dict[str, dict[str, tuple]] = {
    "friction feedforward": {},
    "terminal stiffness": {"omega": (60.0, 90.0, 120.0, 180.0, 240.0), "radius": (0.05, 0.2, 0.5)},
    "terminal PTOS": {"alpha": (0.5, 0.8, 0.95), "rate": (120.0, 200.0, 300.0, 400.0), "radius": (0.05, 0.2, 0.5)},
}
SCORECARDS = ROOT / "runs" / "min_time_headroom"  # each policy's scorecard (not committed; or in --out)


@dataclass
class Args:
    pairs: int = 25  # validation pairs the parameters are chosen on
    test_pairs: int = 0  # test pairs scored (0: all of the split)
    grid_values: int = 0  # the first this many values of each parameter's grid (0: all; a smoke test takes 1)
    jobs: int = 2
    out: str = ""  # folder for the results page (default docs/results, and its headline blocks)


def validation_score(policy: Any, pairs: int) -> tuple[float, float]:
    """(mean gap with friction over the first ``pairs`` validation pairs, a failure at its time limit;
    the fraction that arrived): the training study's criterion (``rl.training.evaluate``)."""
    result = bank_score(policy, pairs, friction_scale=FRICTION)
    return result["score"], result["success"]


def grid_scores(design: str, bound: float, pairs: int, values: int = 0) -> list[dict[str, Any]]:
    """Every grid point of ``design`` (from the first ``values`` of each parameter's; 0: all): its
    parameters, validation score and arrivals."""
    grid = {name: options[: values or None] for name, options in GRIDS[design].items()}
    points = []
    for values in itertools.product(*grid.values()):
        parameters = dict(zip(grid, values))
        env = gym.make(ENV_ID, friction_scale=FRICTION, bank="validation")  # the policy's robot is read from it
        score, arrived = validation_score(Corrected(env, design, bound, parameters), pairs)
        env.close()
        # The parameters as (name, value) pairs: the records file sorts a dict's keys, the page keeps the grid's order.
        points.append({"parameters": list(parameters.items()), "score": score, "success": arrived})
    return points


def measure(args: Args) -> dict[str, Any]:
    """The validation score of every grid point of every design and bound, and the test bank's scorecards of the
    chosen ones, time_optimal and the oracle."""
    base_env = gym.make(ENV_ID)
    base_gap, base_arrived = validation_score(make_policy("time_optimal", base_env), args.pairs)
    base_env.close()
    designs = []
    for design, bound in itertools.product(GRIDS, BOUNDS):
        points = grid_scores(design, bound, args.pairs, args.grid_values)
        name = f"headroom_{design.replace(' ', '_')}_{bound:g}"
        factory = functools.partial(
            Corrected, design=design, bound=bound, parameters=dict(best_point(points)["parameters"])
        )
        register_policy(name, factory, objective="min_time", description=f"time_optimal + {design}, bound {bound:g}")
        designs.append({"name": name, "design": design, "bound": bound, "grid": points})
    scores = {
        name: scorecard_records(bank_scorecard(name, args.out, SCORECARDS, args.test_pairs, args.jobs))
        for name in ("time_optimal", "time_optimal_oracle", *(d["name"] for d in designs))
    }
    return pages.jsonable({"args": asdict(args), "time_limit_factor": TIME_LIMIT_FACTOR,
                           "time_optimal": {"score": base_gap, "success": base_arrived}, "designs": designs,
                           "test_bank": scores})  # fmt: skip


def main() -> None:
    args = parse(Args, description=__doc__)
    title = "What a correction on time_optimal can gain with friction"
    renderer = "studies.min_time_headroom.report:render"
    print(pages.write_page("min_time_headroom", title, measure(args), renderer, args.out or None).read_text())


if __name__ == "__main__":
    main()
