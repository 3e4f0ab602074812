"""Solve times of the CasADi planners beside toppra's, on this machine in the same run.

Timed: point-to-point home -> ready with 100 intervals from a cold start (a fresh process:
building the NLP and solving it, imports excluded) and warm (the NLP built, a new solve); the
minimum-time parameterisation of the straight joint line and of 3 laps of the circle. The anchor
is toppra, solving the path problems on the same path, grid and limits in the same run: the page
gives each solve time as its ratio to toppra's (toppra has no free-path point-to-point problem; its
figure for home -> ready is the straight joint line).

    python -m benchmarks.bench_planners [--repeat 5]
"""

from __future__ import annotations

import subprocess
import sys
import time
from dataclasses import asdict, dataclass
from typing import Any

import casadi
import numpy as np

from benchmarks import pages
from puma_gym import Puma
from puma_gym.config import parse
from puma_gym.models import keyframes
from puma_gym.planning import JointPath, PointToPointPlanner, min_time_path
from puma_gym.planning.circle import circle_joint_path
from puma_gym.planning.references import min_time_motion
from puma_gym.planning.toppra_reference import toppra_duration
from puma_gym.trajectories import course as tasks

READY = list(keyframes()["ready"])
COLD = """
import time, numpy as np
from puma_gym import Puma
from puma_gym.planning import min_time_point_to_point
robot = Puma()
start = time.perf_counter()
result = min_time_point_to_point(robot, np.zeros(3), np.array({ready}), intervals=100)
print(time.perf_counter() - start, result.duration, result.status.name)
"""


@dataclass
class Args:
    repeat: int = 5
    seed: int = 0  # nothing random here; kept for the scripts' common interface
    out: str = ""  # folder for the results page (default docs/results, and README's headline)


def timed(repeat: int, function) -> tuple[list[float], object]:
    """The wall time (s) of each of ``repeat`` calls of ``function``, and the last call's result."""
    times, result = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        result = function()
        times.append(time.perf_counter() - start)
    return times, result


def measure(args: Args) -> dict[str, Any]:
    """Every solve's wall time (s) and the duration it found, toppra's beside them, and `puma-gym plan`'s report."""
    robot = Puma()
    colds = []
    for _ in range(args.repeat):
        output = subprocess.run(
            [sys.executable, "-c", COLD.format(ready=READY)], capture_output=True, text=True, check=True
        )
        elapsed, duration, _ = output.stdout.split()
        colds.append(float(elapsed))
    rows = [{"problem": "point to point home -> ready, 100 intervals, cold (build + solve)", "seconds": colds,
             "duration": float(duration)}]  # fmt: skip
    planner = PointToPointPlanner(robot)
    warm, plan = timed(args.repeat, lambda: planner.solve(np.zeros(3), np.array(READY)))
    rows.append({"problem": "point to point home -> ready, 100 intervals, warm (solve)", "seconds": warm,
                 "duration": plan.duration})  # fmt: skip

    line = np.linspace(np.zeros(3), READY, 5)
    topp_line, line_plan = timed(args.repeat, lambda: min_time_path(robot, line, gridpoints=401))
    rows.append({"problem": "straight joint line home -> ready, 401 grid points", "seconds": topp_line,
                 "duration": line_plan.duration})  # fmt: skip
    line_grid = np.linspace(0.0, 1.0, 401)
    toppra_line = [toppra_duration(robot, JointPath(line), line_grid) for _ in range(args.repeat)]
    rows.append({"problem": "  toppra, same path, grid and limits", "toppra": toppra_line})

    path = circle_joint_path(robot, tasks.CIRCLE_CENTER, tasks.CIRCLE_RADIUS, tasks.BLEND_LAPS)
    waypoints, knots = path.waypoints, path.knots
    laps, laps_plan = timed(
        args.repeat, lambda: min_time_path(robot, waypoints, knots=knots, gridpoints=path.gridpoints)
    )
    rows.append({"problem": f"circle, 3 laps through IK, {path.gridpoints} grid points", "seconds": laps,
                 "duration": laps_plan.duration})  # fmt: skip
    grid = np.linspace(0.0, 1.0, path.gridpoints)
    toppra_laps = [toppra_duration(robot, JointPath(waypoints, knots), grid) for _ in range(args.repeat)]
    rows.append({"problem": "  toppra, same path, grid and limits", "toppra": toppra_laps})
    from puma_gym.planning.report import PlanConfig, plan_report

    # Two optima, each with its limits: the generators' (95 % torque + velocity limits, the planner's
    # defaults) and the minimum-time task's (the plant's full torque, no velocity limit).
    task_optimum = min_time_motion(robot, np.zeros(3), np.array(READY)).duration
    return {"args": asdict(args), "casadi": casadi.__version__, "rows": rows,
            "plan_report": plan_report(PlanConfig(plots=False)), "task_optimum": task_optimum}  # fmt: skip


def _row(row: dict) -> tuple[float, float]:
    """(solve time, duration) of a row: its fastest solve, or toppra's fastest (duration, seconds) run."""
    if "toppra" in row:
        duration, seconds = min(row["toppra"], key=lambda run: run[1])
        return seconds, duration
    return min(row["seconds"]), row["duration"]


def render(records: dict[str, Any]) -> tuple[str, str]:
    """(headline, body) of the page: each problem's fastest solve, and its ratio to toppra's (the anchor)."""
    args, rows = records["args"], records["rows"]
    lines = [
        f"CasADi {records['casadi']} with IPOPT, torque margin 0.95, best of {args['repeat']}; the anchor is toppra "
        "on the same path, grid and limits in the same run (for the free-path point-to-point problem, which "
        "toppra does not solve, its time on the straight joint line home -> ready).",
        "",
        "| problem | solve time (s) | / toppra's solve time | duration found (s) |",
        "|---|---|---|---|",
    ]
    # Each row's anchor: the toppra row that follows its path; before the first, the straight line's.
    anchors, anchor = [], None
    for row in reversed(rows):
        anchor = _row(row)[0] if "toppra" in row else anchor
        anchors.append(anchor)
    for row, anchor in zip(rows, reversed(anchors)):
        elapsed, duration = _row(row)
        lines.append(f"| {row['problem']} | {elapsed:.3f} | {elapsed / anchor:.2f}x | {duration:.4f} |")
    lines += ["", "`puma-gym plan --no-plots` in the same run (wall time of each whole call):", "", "```"]
    lines += [records["plan_report"], "```"]
    (warm, plan_duration), (laps, laps_duration), toppra_laps = _row(rows[1]), _row(rows[4]), _row(rows[5])
    task_optimum = records["task_optimum"]
    headline = (
        f"home -> ready {plan_duration:.4f} s at 95 % torque + velocity limits, {task_optimum:.4f} s at the "
        f"plant's (the task's), warm solve {warm:.3f} s ({warm / _row(rows[3])[0]:.2f}x toppra's time on the straight "
        f"joint line); TOPP of 3 circle laps {laps_duration:.4f} s in "
        f"{laps:.3f} s, {laps / toppra_laps[0]:.2f}x toppra's time on the same path ({toppra_laps[1]:.4f} s in "
        f"{toppra_laps[0]:.3f} s)"
    )
    return headline, "\n".join(lines)


def main() -> None:
    args = parse(Args, description=__doc__)
    page = pages.write_page("planners", "Planners", measure(args), "benchmarks.bench_planners:render", args.out or None)
    print(page.read_text())


if __name__ == "__main__":
    main()
