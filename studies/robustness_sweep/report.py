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
from puma_gym.sweep.figures import curves, survival_table, tolerance
from puma_gym.sweep.spec import AXES

# The policies the headline names: the best analytic tracker, its adaptive form, the learned residual on it.
HEADLINE_POLICIES = ("osc", "osc_adaptive", "residual_sac_osc")
HEADLINE_TASK = "PumaCircle-v0"
HEADLINE_AXES = ("friction_scale", "action_delay")
AXIS_WORDS = {
    "friction_scale": lambda v: f"{v:g}x the documented friction",
    "action_delay": lambda v: f"an action delay of {v:g} control steps",
}


def _store_rows(cells: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The cells as the sweep's tables read store rows (the condition as its JSON text)."""
    return [{**cell, "condition": json.dumps(cell["condition"], sort_keys=True)} for cell in cells]


def _interval(values: list[float]) -> str:
    """The mean over the seeds [95 % interval]; one figure where every seed's episode is the same."""
    finite = [v for v in values if v is not None and math.isfinite(v)]
    if len(finite) < len(values) or not values:
        return "diverged" if values else "-"
    if min(finite) == max(finite):
        return f"{finite[0]:.3g} (one episode)"
    stats = aggregate([np.array(finite)])
    low, high = stats.mean_ci
    return f"{stats.mean:.3g} [{low:.3g}, {high:.3g}]"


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
        + ", ".join(f"{task} {tolerance(task):g} {units[task]}" for task in sorted(units))
        + "), every smaller value included; '-': not even the nominal model.",
        "",
        survival_table(rows),
        "",
        "The RMS tracking error, mean over the seeds [95 % bootstrap interval], at each axis's nominal point and "
        "its largest value; one figure where the seeds' episodes are the same (the course's circle starts "
        "on its reference: its reset draws nothing):",
    ]
    for task in sorted(units):
        swept = sorted({p for (t, _, p) in table if t == task})  # the policies for this task
        header = " | ".join(f"{axis} {max(table[(task, axis, swept[0])]):g}" for axis in axes)
        lines += ["", f"{task} ({units[task]}):", "", f"| policy | nominal | {header} |",
                  "|---" * (2 + len(axes)) + "|"]  # fmt: skip
        for policy in swept:
            nominal = table[(task, axes[0], policy)][float(AXES[axes[0]])] if axes else []
            cells = [_interval(table[(task, axis, policy)][max(table[(task, axis, policy)])]) for axis in axes]
            lines.append(f"| {policy} | {_interval(nominal)} | " + " | ".join(cells) + " |")
    lines += ["", *(f"![{name[:-4]}]({name})" for name in records["figures"])]
    # The headline: the error at the ends of the two axes a learned correction meets first, the
    # friction it was trained across and a delay it never saw.
    ends = [axis for axis in HEADLINE_AXES if axis in axes]
    named = [p for p in HEADLINE_POLICIES if any((HEADLINE_TASK, axis, p) in table for axis in ends)]
    parts = []
    for axis in ends:
        value = max(table[(HEADLINE_TASK, axis, named[0])]) if named else None
        cells = ", ".join(f"{p} {_interval(table[(HEADLINE_TASK, axis, p)][value])}" for p in named)
        parts.append(f"at {AXIS_WORDS[axis](value)}: {cells}")
    headline = (
        f"{HEADLINE_TASK}, RMS tracking error in {units.get(HEADLINE_TASK, 'mm')} (the mean over {len(seeds)} "
        "reset seeds [95 % CI], or one episode where every seed's is the same), " + "; ".join(parts)
        if parts
        else f"{len(rows)} cells of {', '.join(sorted(units))}"
    )
    return headline, "\n".join(lines)
