"""The min_time_headroom page, computed from its records alone.

``render(records)`` gives the page's headline and body: each design's grid point chosen on the
validation pairs, and its test bank scores, nominal and with friction, against half of
``time_optimal``'s mean gap with friction.
"""

from __future__ import annotations

from typing import Any

from benchmarks import pages
from benchmarks._common import ARRIVING, against_half, gap_cells, gap_interval

ENV_ID = "PumaReachMinTime-v0"
BOUNDS = (0.2, 1.0)  # of the torque limits: the residual agent's range, and the motors' whole range


def best_point(points: list[dict[str, Any]]) -> dict[str, Any]:
    """The grid point with the least validation score (the first of equals)."""
    return min(points, key=lambda point: point["score"])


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
