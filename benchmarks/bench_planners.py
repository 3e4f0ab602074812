"""Solve times of the CasADi planners beside toppra's, on this machine in the same run.

Targets: point-to-point home -> ready under 1 s from a cold start with 100 intervals
(a fresh process: building the NLP and solving it, imports excluded) and under 0.3 s warm (the
NLP built, a new solve); the time-optimal parameterisation of 3 laps of the circle under 1 s.
toppra solves the path problems on the same path, grid and limits (it has no free-path
point-to-point problem; its figure for home -> ready is the straight joint line).

    python benchmarks/bench_planners.py [--repeat 5]
"""

from __future__ import annotations

import subprocess
import sys
import time
from dataclasses import dataclass

import casadi
import numpy as np
from _common import write_results

from puma_gym import Puma
from puma_gym.config import parse
from puma_gym.models import keyframes
from puma_gym.planning import JointPath, PointToPointPlanner, time_optimal_path
from puma_gym.planning.circle import circle_joint_path
from puma_gym.planning.references import min_time_motion
from puma_gym.planning.toppra_reference import toppra_duration
from puma_gym.trajectories import seed as tasks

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


def best_of(repeat: int, function) -> tuple[float, object]:
    times, result = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        result = function()
        times.append(time.perf_counter() - start)
    return min(times), result


def main() -> None:
    args = parse(Args, description=__doc__)
    robot = Puma()
    rows = []

    colds = []
    for _ in range(args.repeat):
        output = subprocess.run(
            [sys.executable, "-c", COLD.format(ready=READY)], capture_output=True, text=True, check=True
        )
        elapsed, duration, _ = output.stdout.split()
        colds.append(float(elapsed))
    rows.append(("point to point home -> ready, 100 intervals, cold (build + solve)", min(colds), float(duration), 1.0))
    planner = PointToPointPlanner(robot)
    warm, plan = best_of(args.repeat, lambda: planner.solve(np.zeros(3), np.array(READY)))
    rows.append(("point to point home -> ready, 100 intervals, warm (solve)", warm, plan.duration, 0.3))

    line = np.linspace(np.zeros(3), READY, 5)
    topp_line, line_plan = best_of(args.repeat, lambda: time_optimal_path(robot, line, gridpoints=401))
    rows.append(("straight joint line home -> ready, 401 grid points", topp_line, line_plan.duration, None))
    line_grid = np.linspace(0.0, 1.0, 401)
    toppra_line = min(
        (toppra_duration(robot, JointPath(line), line_grid) for _ in range(args.repeat)), key=lambda r: r[1]
    )
    rows.append(("  toppra, same path, grid and limits", toppra_line[1], toppra_line[0], None))

    path = circle_joint_path(robot, tasks.CIRCLE_CENTER, tasks.CIRCLE_RADIUS, tasks.BLEND_LAPS)
    waypoints, knots = path.waypoints, path.knots
    laps, laps_plan = best_of(
        args.repeat, lambda: time_optimal_path(robot, waypoints, knots=knots, gridpoints=path.gridpoints)
    )
    rows.append((f"circle, 3 laps through IK, {path.gridpoints} grid points", laps, laps_plan.duration, 1.0))
    grid = np.linspace(0.0, 1.0, path.gridpoints)
    toppra_laps = min(
        (toppra_duration(robot, JointPath(waypoints, knots), grid) for _ in range(args.repeat)), key=lambda r: r[1]
    )
    rows.append(("  toppra, same path, grid and limits", toppra_laps[1], toppra_laps[0], None))

    lines = [
        f"CasADi {casadi.__version__} with IPOPT, torque margin 0.95, best of {args.repeat}; toppra on the same "
        "path, grid and limits in the same run.",
        "",
        "| problem | solve time (s) | target (s) | duration found (s) |",
        "|---|---|---|---|",
    ]
    for name, elapsed, duration, target in rows:
        verdict = "-" if target is None else f"{target:g} ({'ok' if elapsed <= target else 'missed'})"
        lines.append(f"| {name} | {elapsed:.3f} | {verdict} | {duration:.4f} |")
    from puma_gym.planning.report import PlanConfig, plan_report

    lines += ["", "`puma-gym plan --no-plots` in the same run (wall time of each whole call):", "", "```"]
    lines += [plan_report(PlanConfig(plots=False)), "```"]
    # Two optima, each with its limits: the generators' (95 % torque + velocity limits, the planner's
    # defaults) and the minimum-time task's (the plant's full torque, no velocity limit).
    task_optimum = min_time_motion(robot, np.zeros(3), np.array(READY)).duration
    headline = (
        f"home -> ready {plan.duration:.4f} s at 95 % torque + velocity limits, {task_optimum:.4f} s at the "
        f"plant's (the task's), warm solve {warm:.3f} s; TOPP of 3 circle laps "
        f"{laps_plan.duration:.4f} s in {laps:.3f} s (toppra: {toppra_laps[0]:.4f} s in {toppra_laps[1]:.3f} s)"
    )
    print(write_results("planners", "Planners", "\n".join(lines), headline, args.out).read_text())


if __name__ == "__main__":
    main()
