"""The robustness sweep's page, computed from its cells' records alone.

``render(records)`` gives the page's headline and body: per task and policy the largest value of
each axis it survives (the sweep's survival rule: the median RMS error over the seeds within the
task's tolerance, every smaller value included), and per task, axis and policy the mean RMS error
over the seeds at the axis's nominal point and at its largest value, each with its 95 %
bootstrap interval (``puma_gym.evaluation.statistics``), then the figures the run drew.
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

from puma_gym.evaluation.statistics import aggregate
from puma_gym.sweep.figures import TOLERANCES, curves, survival_table
from puma_gym.sweep.spec import AXES

# The policies the headline names: the best analytic tracker, its adaptive form, the learned residual on it.
HEADLINE_POLICIES = ("osc", "osc_adaptive", "residual_sac_osc")
HEADLINE_TASK = "PumaCircle-v0"


def _store_rows(cells: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The cells as the sweep's tables read store rows (the condition as its JSON text)."""
    return [{**cell, "condition": json.dumps(cell["condition"], sort_keys=True)} for cell in cells]


def _interval(values: list[float]) -> str:
    finite = [v for v in values if v is not None and math.isfinite(v)]
    if len(finite) < len(values):
        return "diverged"
    stats = aggregate([np.array(finite)])
    low, high = stats.mean_ci
    return f"{stats.mean:.3g} [{low:.3g}, {high:.3g}]"


def survived(points: dict[float, list], tolerance: float, axis: str) -> float | None:
    """The largest value of ``axis`` (away from nominal) up to which the median stays within ``tolerance``."""
    last = None
    for value in sorted(points, reverse=axis == "torque_limit_scale"):
        if np.median(points[value]) > tolerance:
            break
        last = value
    return last


def render(records: dict[str, Any]) -> tuple[str, str]:
    """(headline, body) of the sweep's page."""
    rows = _store_rows(records["cells"])
    done = [r for r in rows if r["status"] == "done"]
    table = curves(rows)
    units = {r["task"]: r["unit"] for r in done}
    seeds = sorted({r["seed"] for r in done})
    policies = sorted({r["policy"] for r in done})
    axes = [axis for axis in AXES if any(k[1] == axis and len(v) > 1 for k, v in table.items())]
    lines = [
        f"{len(rows)} cells ({len(done)} done): {', '.join(sorted(units))}; {len(policies)} policies; reset seeds "
        f"{seeds}; {', '.join(axes)} one at a time around the nominal model. The run took "
        f"{records['seconds']:.0f} s on {records['args']['workers']} local workers ({records['ran']} cells run in "
        "it, the rest resumed from the store).",
        "",
        "The largest mismatch each policy survives: the largest value of each axis up to which the median RMS "
        "tracking error over the seeds stays within the tolerance ("
        + ", ".join(f"{task} {TOLERANCES[task]:g} {units[task]}" for task in sorted(units))
        + "), every smaller value included; '-': not even the nominal model.",
        "",
        survival_table(rows),
        "",
        "The RMS tracking error, mean over the seeds [95 % bootstrap interval], at each axis's nominal point and "
        "its largest value:",
    ]
    for task in sorted(units):
        header = " | ".join(f"{axis} {max(table[(task, axis, policies[0])]):g}" for axis in axes)
        lines += ["", f"{task} ({units[task]}):", "", f"| policy | nominal | {header} |",
                  "|---" * (2 + len(axes)) + "|"]  # fmt: skip
        for policy in policies:
            nominal = table[(task, axes[0], policy)][float(AXES[axes[0]])] if axes else []
            cells = [_interval(table[(task, axis, policy)][max(table[(task, axis, policy)])]) for axis in axes]
            lines.append(f"| {policy} | {_interval(nominal)} | " + " | ".join(cells) + " |")
    lines += ["", *(f"![{name[:-4]}]({name})" for name in records["figures"])]
    tolerance = TOLERANCES[HEADLINE_TASK]
    named = [p for p in HEADLINE_POLICIES if (HEADLINE_TASK, axes[0] if axes else "", p) in table]
    reached = []
    for policy in named:
        values = [survived(table[(HEADLINE_TASK, axis, policy)], tolerance, axis) for axis in axes]
        reached.append(f"{policy} " + ", ".join(f"{a} {'-' if v is None else f'{v:g}'}" for a, v in zip(axes, values)))
    headline = (
        f"{HEADLINE_TASK}, the largest mismatch within {tolerance:g} mm (the median over {len(seeds)} seeds): "
        + ("; ".join(reached) or "none of " + ", ".join(HEADLINE_POLICIES) + " swept")
    )
    return headline, "\n".join(lines)
