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

    python -m benchmarks.bench_min_time_headroom [--pairs 25] [--test-pairs 0] [--jobs 2]
"""

from __future__ import annotations

import functools
import itertools
from dataclasses import asdict, dataclass
from typing import Any

import gymnasium as gym
import numpy as np

import puma_gym  # noqa: F401  (registers the envs)
from benchmarks import pages
from benchmarks._common import (
    ARRIVING,
    ROOT,
    against_half,
    bank_score,
    bank_scorecard,
    gap_cells,
    gap_interval,
    scorecard_records,
)
from puma_gym import formulas
from puma_gym.baselines import make_policy, register_policy
from puma_gym.baselines.goal_policies import FEEDBACK_KP, FEEDBACK_KV
from puma_gym.config import parse
from puma_gym.tasks.min_time import TIME_LIMIT_FACTOR
from puma_gym.tasks.observation import GOAL_OBSERVATION_SIZE, GOAL_OBSERVATION_SLICES
from puma_gym.validation import check_rows

ENV_ID = "PumaReachMinTime-v0"
FRICTION = 1.0  # the documented joint friction, unmodelled by time_optimal's plan
BOUNDS = (0.2, 1.0)  # of the torque limits: the residual agent's range, and the motors' whole range
SIGN_SMOOTHING = 0.01  # rad/s: tanh(qd / this) for Coulomb's sign
# The parameters each design is chosen from, on the validation pairs.
GRIDS: dict[str, dict[str, tuple]] = {
    "friction feedforward": {},
    "terminal stiffness": {"omega": (60.0, 90.0, 120.0, 180.0, 240.0), "radius": (0.05, 0.2, 0.5)},
    "terminal PTOS": {"alpha": (0.5, 0.8, 0.95), "rate": (120.0, 200.0, 300.0, 400.0), "radius": (0.05, 0.2, 0.5)},
}
SCORECARDS = ROOT / "runs" / "min_time_headroom"  # each policy's scorecard (not committed; or in --out)
_Q, _QD, _GOAL = (GOAL_OBSERVATION_SLICES[k] for k in ("q", "qd", "goal"))


@dataclass
class Args:
    pairs: int = 25  # validation pairs the parameters are chosen on
    test_pairs: int = 0  # test pairs scored (0: all of the split)
    grid_values: int = 0  # the first this many values of each parameter's grid (0: all; a smoke test takes 1)
    jobs: int = 2
    out: str = ""  # folder for the results page (default docs/results, and its headline blocks)


# Each correction: (nominal parameters, q, qd, q - goal; base = the base's torque, N m, and the design's
# own parameters) -> the torque to add, (3,) N m.
def friction_feedforward(params: Any, q: np.ndarray, qd: np.ndarray, error: np.ndarray, *, base=None) -> np.ndarray:
    return np.array(params.friction_viscous) * qd + np.array(params.friction_coulomb) * np.tanh(qd / SIGN_SMOOTHING)


def terminal_stiffness(params, q, qd, error, *, base=None, omega: float, radius: float) -> np.ndarray:
    if np.max(np.abs(error)) >= radius:
        return np.zeros(3)
    command = -(omega**2 - FEEDBACK_KP) * error - (2 * omega - FEEDBACK_KV) * qd
    return np.array(formulas.mass_matrix(params, q.tolist(), formulas.MATH)) @ command


def terminal_ptos(params, q, qd, error, *, alpha: float, rate: float, radius: float, base: np.ndarray) -> np.ndarray:
    if np.max(np.abs(error)) >= radius:
        return np.zeros(3)
    inertia = np.diag(np.array(formulas.mass_matrix(params, q.tolist(), formulas.MATH)))
    reachable = np.sqrt(2 * alpha * np.array(params.torque_limits) / inertia * np.abs(error))
    linear = (rate / 4) * np.abs(error)  # Kp / Kv with Kp = Kv^2 / 4
    speed = -np.sign(error) * np.minimum(reachable, linear)
    torque = formulas.inverse_dynamics(params, q.tolist(), qd.tolist(), (rate * (speed - qd)).tolist(), formulas.MATH)
    return np.array(torque) - base  # the servo's torque in place of the base's


CORRECTIONS = {"friction feedforward": friction_feedforward, "terminal stiffness": terminal_stiffness,
               "terminal PTOS": terminal_ptos}  # fmt: skip


class Corrected:
    """``time_optimal`` plus a hand-built correction bounded to +-``bound`` of the torque limits
    (SB3's ``predict``, one observation (16,) or a batch (n, 16))."""

    def __init__(self, env: gym.Env, design: str, bound: float, parameters: dict[str, float]) -> None:
        self.base = make_policy("time_optimal", env)
        self.params, self.bound, self.parameters = self.base.robot.params, bound, parameters
        self.correction = CORRECTIONS[design]
        self.limits = np.array(self.params.torque_limits)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        batch, single = check_rows(observation, "observation", GOAL_OBSERVATION_SIZE)
        _, _, torque = self.base.predict_torque(batch, state, episode_start)
        actions = []
        for row, base in zip(batch.astype(float), np.atleast_2d(torque)):
            q, qd = row[_Q], row[_QD]
            extra = self.correction(self.params, q, qd, q - row[_GOAL], base=base, **self.parameters)
            extra = np.clip(extra, -self.bound * self.limits, self.bound * self.limits)
            actions.append(np.clip((base + extra) / self.limits, -1.0, 1.0))
        actions = np.array(actions, dtype=np.float32)
        return (actions[0] if single else actions), state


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


def best_point(points: list[dict[str, Any]]) -> dict[str, Any]:
    """The grid point with the least validation score (the first of equals)."""
    return min(points, key=lambda point: point["score"])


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


def render(records: dict[str, Any]) -> tuple[str, str]:
    """(headline, body) of the page: each design's chosen grid point, its test scores against half of time_optimal's."""
    args = records["args"]
    base_gap, base_arrived = records["time_optimal"]["score"], records["time_optimal"]["success"]
    rows = []  # (name, design, bound, parameters, validation gap, arrivals)
    for design in records["designs"]:
        point = best_point(design["grid"])
        rows.append((design["name"], design["design"], design["bound"], dict(point["parameters"]), point["score"],
                     point["success"]))  # fmt: skip
    scores = {name: card["aggregates"] for name, card in records["test_bank"].items()}
    gaps = {name: card["gaps"] for name, card in records["test_bank"].items()}

    def cells(name: str) -> str:
        return f"{gap_cells(scores[name]['friction'], gaps[name]['friction'])} | " + gap_cells(
            scores[name]["nominal"], gaps[name]["nominal"]
        )

    base_gaps = gaps["time_optimal"]["friction"]
    half = gap_interval([pages.figure(g) / 2 for g in base_gaps])
    lines = [
        f"{ENV_ID}; each correction added to `time_optimal`'s torque at every control step (the residual "
        "agent decides every 10), bounded to +-bound of the torque limits, the sum clipped to the limits. "
        f"Parameters chosen on the first {args['pairs']} validation pairs with friction (mean gap, a failure at its "
        f"time limit of {records['time_limit_factor']:g} x the optimum); scored on the test bank"
        + (f" (its first {args['test_pairs']} pairs)" if args["test_pairs"] else "")
        + " by `puma-gym evaluate --protocol min_time` (test means over the arrived pairs, with their 95 % "
        "stratified-bootstrap intervals). What a design is compared with, with friction: half of time_optimal's "
        f"mean gap, {half}.",
        "",
        "| policy | bound | chosen parameters | validation gap, arrivals | test, friction: mean gap (arrived) "
        "| median | success | test, nominal: mean gap | median | success |",
        "|---|---|---|---|---|---|---|---|---|---|",
        f"| time_optimal | - | - | {100 * base_gap:+.1f} %, {base_arrived:.0%} | {cells('time_optimal')} |",
    ]
    for name, design, bound, parameters, gap, arrived in rows:
        chosen = ", ".join(f"{k} {v:g}" for k, v in parameters.items()) or "-"
        lines.append(f"| + {design} | {bound:g} | {chosen} | {100 * gap:+.1f} %, {arrived:.0%} | {cells(name)} |")
    lines.append(f"| time_optimal_oracle | - | - | - | {cells('time_optimal_oracle')} |")
    # The best design is the one best on the validation pairs, as its parameters were chosen.
    best = min(rows, key=lambda r: r[4])
    bounded = min((r for r in rows if r[2] == BOUNDS[0]), key=lambda r: r[4])

    def friction(name: str) -> str:
        return gap_interval(gaps[name]["friction"])

    def versus(name: str) -> str:
        aggregate = scores[name]["friction"]
        word = against_half(aggregate, gaps[name]["friction"], base_gaps)
        return f"{friction(name)}, {aggregate['success_rate']:.0%} arrive: {word} half of time_optimal's"

    lines += [
        "",
        f"Against half of time_optimal's gap, {half} (a design counted only with at least {ARRIVING:.0%} of the "
        "test pairs arriving; below, above or not distinguishable by the two 95 % intervals), "
        f"the corrections best on the validation pairs: within the residual agent's range ({BOUNDS[0]:g}), "
        f"{bounded[1]}, {versus(bounded[0])}; with any bound, {best[1]} at {best[2]:g}, {versus(best[0])}. "
        f"The oracle, planned with the friction: {friction('time_optimal_oracle')}.",
    ]
    headline = (
        f"mean gaps over the test bank with friction [95 % intervals]: time_optimal {friction('time_optimal')}; the "
        f"best hand-built correction on its torque within the residual's range {BOUNDS[0]:g} {friction(bounded[0])} "
        f"({bounded[1]}), with the motors' whole range {friction(best[0])} ({best[1]}); half of time_optimal's gap "
        f"{half}; the oracle {friction('time_optimal_oracle')}"
    )
    return headline, "\n".join(lines)


def main() -> None:
    args = parse(Args, description=__doc__)
    title = "What a correction on time_optimal can gain with friction"
    renderer = "benchmarks.bench_min_time_headroom:render"
    print(pages.write_page("min_time_headroom", title, measure(args), renderer, args.out or None).read_text())


if __name__ == "__main__":
    main()
