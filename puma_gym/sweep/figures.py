"""The robustness curves of a sweep and the largest mismatch each policy survives.

Per task, one panel per axis: the task's tracking error (RMS) against the axis value for every
policy, the median over seeds as a line and the min-max band around it, on a log scale where the
errors span more than a decade. Each panel is the nominal model plus that axis's values (the other
axes nominal), as a one-axis-at-a-time grid has them.
"""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from puma_gym.rollout import registration
from puma_gym.sweep.spec import AXES

AXIS_LABELS = {
    "payload": "payload [kg]",
    "friction_scale": "joint friction [x documented]",
    "observation_noise": "observation noise std [rad, rad/s]",
    "action_delay": "action delay [control steps of 2 ms]",
    "torque_limit_scale": "torque limits [x nominal]",
}


def tolerance(task: str) -> float | None:
    """The error a policy must keep to "survive" a mismatch on ``task``, in the table's unit (mm, mrad):
    its registration's ``survival_tolerance`` (None: it has none)."""
    return registration(task).survival_tolerance


def curves(rows: list[dict[str, Any]], metric: str = "rms_error") -> dict[tuple[str, str, str], dict[float, list]]:
    """{(task, axis, policy): {axis value: [metric over seeds, or a protocol's episodes]}} of the done
    cells on one axis (or nominal)."""
    table: dict[tuple[str, str, str], dict[float, list]] = defaultdict(lambda: defaultdict(list))
    for row in rows:
        if row["status"] != "done":
            continue
        condition = json.loads(row["condition"])
        if len(condition) > 1:
            continue  # a crossed condition belongs to no single axis
        axes = list(condition) or list(AXES)  # the nominal model is every axis's nominal point
        for axis in axes:
            value = condition.get(axis, AXES[axis])
            table[(row["task"], axis, row["policy"])][float(value)].append(row[metric])
    return table


def plot_sweep(rows: list[dict[str, Any]], folder: str | Path) -> list[Path]:
    """One figure per task, ``sweep_<task>.png`` in ``folder``; returns their paths."""
    table = curves(rows)
    units = {row["task"]: row["unit"] for row in rows if row["status"] == "done"}
    paths = []
    for task in sorted({key[0] for key in table}):
        axes_present = [
            axis for axis in AXES if any(k[0] == task and k[1] == axis and len(v) > 1 for k, v in table.items())
        ]
        if not axes_present:
            continue
        figure = Figure(figsize=(4.2 * len(axes_present), 3.8), layout="constrained")
        panels = np.atleast_1d(figure.subplots(1, len(axes_present), sharey=True))
        for panel, axis in zip(panels, axes_present):
            policies = sorted(p for (t, a, p) in table if t == task and a == axis)
            for k, policy in enumerate(policies):
                points = table[(task, axis, policy)]
                values = sorted(points)
                median = [np.median(points[v]) for v in values]
                low, high = [np.min(points[v]) for v in values], [np.max(points[v]) for v in values]
                panel.plot(values, median, "o-", color=f"C{k}", label=policy, markersize=3)
                panel.fill_between(values, low, high, color=f"C{k}", alpha=0.2)
            spread = [
                x for (t, a, _), points in table.items() if t == task and a == axis for v in points.values() for x in v
            ]
            finite = [x for x in spread if np.isfinite(x) and x > 0]
            if finite and max(finite) / min(finite) > 10:
                panel.set_yscale("log")
            limit = tolerance(task)
            panel.axhline(np.nan if limit is None else limit, color="k", linestyle=":", linewidth=1)
            panel.set(xlabel=AXIS_LABELS[axis])
            panel.grid(True, alpha=0.3)
        panels[0].set_ylabel(f"RMS tracking error [{units.get(task, '')}]")
        panels[-1].legend(loc="best", fontsize=8)
        figure.suptitle(f"{task}: median over seeds, min-max band; dotted: the survival tolerance")
        path = Path(folder) / f"sweep_{task}.png"
        path.parent.mkdir(parents=True, exist_ok=True)
        figure.savefig(path, dpi=100)
        paths.append(path)
    return paths


def survival_table(rows: list[dict[str, Any]]) -> str:
    """Markdown: per task and policy, the largest value of each axis up to which the median RMS error
    stays within the task's tolerance (every smaller value included); '-' if not even nominal."""
    table = curves(rows)
    units = {row["task"]: row["unit"] for row in rows if row["status"] == "done"}
    axes = [axis for axis in AXES if any(k[1] == axis and len(v) > 1 for k, v in table.items())]
    lines = [
        "| task | tolerance | policy | " + " | ".join(AXIS_LABELS[a] for a in axes) + " |",
        "|---" * (3 + len(axes)) + "|",
    ]
    for task, policy in sorted({(t, p) for (t, _, p) in table}):
        limit = tolerance(task)
        limit = np.inf if limit is None else limit
        cells = []
        for axis in axes:
            points = table.get((task, axis, policy), {})
            survived = None
            # Along the axis away from nominal (torque limits get weaker as the value drops).
            for value in sorted(points, reverse=axis == "torque_limit_scale"):
                if np.median(points[value]) > limit:
                    break
                survived = value
            cells.append("-" if survived is None else f"{survived:g}")
        lines.append(f"| {task} | {limit:g} {units.get(task, '')} | {policy} | " + " | ".join(cells) + " |")
    return "\n".join(lines)
