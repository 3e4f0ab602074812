"""``puma-gym plan``: minimum-time home -> ready by cubic, CasADi and path parameterisation (and toppra)."""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from puma_gym.config import option
from puma_gym.models import keyframes
from puma_gym.planning.path_parameterization import JointPath, min_time_path
from puma_gym.planning.plots import plot_plan
from puma_gym.planning.point_to_point import min_time_point_to_point
from puma_gym.planning.references import min_time_motion
from puma_gym.planning.results import fastest_feasible_cubic
from puma_gym.robot import Puma
from puma_gym.trajectories import cubic, min_duration
from puma_gym.validation import check_count


@dataclass
class PlanConfig:
    """What ``puma-gym plan`` takes."""

    start: str = option("home", "named start configuration (home, ready)")
    goal: str = option("ready", "named goal configuration (home, ready)")
    intervals: int = option(100, "shooting intervals of the minimum-time problem")
    margin: float = option(0.95, "fraction of the torque limits to plan within")
    out: str = option("out/plan", "folder for the figures")
    plots: bool = option(True, "only print")

    def __post_init__(self) -> None:
        named = keyframes()
        if self.start not in named or self.goal not in named:
            raise ValueError(f"start and goal must be one of {sorted(named)}, got {self.start!r}, {self.goal!r}")
        self.intervals = check_count(self.intervals, "intervals", 2)


def plan_report(config: PlanConfig) -> str:
    """Durations of start -> goal by cubic, CasADi minimum time and path parameterisation (and toppra)."""
    robot = Puma()
    named = keyframes()
    start, goal = np.array(named[config.start]), np.array(named[config.goal])
    margin = config.margin
    computetf = min_duration(start, goal, robot.velocity_limits, robot.acceleration_limits)
    fastest = fastest_feasible_cubic(robot, start, goal, torque_margin=margin)
    began = time.perf_counter()
    optimum = min_time_point_to_point(robot, start, goal, intervals=config.intervals, torque_margin=margin)
    optimum_wall = time.perf_counter() - began
    if not optimum.success:
        raise ValueError(f"the minimum-time problem failed: {optimum.status.name} ({optimum.message})")
    # The minimum-time task's optimum: the motors' full torque limits and no velocity limit (the
    # motors have none), what PumaReachMinTime-v0 reports as info["optimal_time"] for this move.
    began = time.perf_counter()
    task_optimum = min_time_motion(robot, start, goal)
    task_wall = time.perf_counter() - began
    line = np.linspace(start, goal, 5)
    grid = 4 * config.intervals + 1
    began = time.perf_counter()
    topp = min_time_path(robot, line, gridpoints=grid, torque_margin=margin)
    topp_wall = time.perf_counter() - began
    # Wall time of each whole call (the first CasADi call of a session also builds its NLP).
    rows = [
        ("computeTf cubic (velocity and acceleration limits)", computetf, ""),
        (f"fastest cubic within {margin:.0%} of the torque limits and the velocity limits", fastest, ""),
        (
            f"CasADi minimum time, free path ({config.intervals} intervals), {margin:.0%} torque + velocity limits",
            optimum.duration,
            f"{optimum_wall:.3f} ({optimum.iterations} it.)",
        ),
        (
            "CasADi minimum time, the plant's limits (100 % torque, no velocity limit): the task's",
            task_optimum.duration,
            f"{task_wall:.3f} ({task_optimum.iterations} it.)",
        ),
        (
            f"straight joint line, CasADi path parameterisation ({grid} grid points)",
            topp.duration,
            f"{topp_wall:.3f} ({topp.iterations} it.)",
        ),
    ]
    toppra_result = _toppra_line(robot, line, grid, margin)
    if toppra_result is not None:
        rows.append(
            ("straight joint line, toppra (same path, grid and limits)", toppra_result[0], f"{toppra_result[1]:.3f}")
        )
    lines = [
        f"{config.start} -> {config.goal}: minimum-time motion from rest to rest. The trajectory generators' "
        f"optimum plans within {margin:.0%} of the torque limits and the velocity limits ('vs optimum' is against "
        "it); the minimum-time task's plans at the plant's own limits, so it is shorter.",
        "",
    ]
    width = max(len(name) for name, _, _ in rows)
    lines.append(f"  {'trajectory':<{width}} {'duration (s)':>12} {'vs optimum':>11} {'wall (s)':>10}")
    for name, duration, wall in rows:
        versus = "-" if duration == optimum.duration else f"{100 * (duration / optimum.duration - 1):+.1f} %"
        lines.append(f"  {name:<{width}} {duration:>12.4f} {versus:>11} {wall:>10}")
    if config.plots:
        out = Path(config.out)
        title = (
            f"minimum time {config.start} -> {config.goal} ({optimum.duration:.3f} s) "
            f"vs fastest cubic ({fastest:.3f} s)"
        )
        plot_plan(
            optimum, robot, out / "plan_min_time.png", margin=margin, compare=cubic(start, goal, fastest), title=title
        )
        plot_plan(topp, robot, out / "plan_straight_line.png", margin=margin, title="straight joint line, time optimal")
        lines += ["", f"figures written to {out}/: plan_min_time.png, plan_straight_line.png"]
    return "\n".join(lines)


def _toppra_line(robot: Puma, line: np.ndarray, grid: int, margin: float) -> tuple[float, float] | None:
    """toppra's duration and the time of its whole call on the same path, grid and limits; None without toppra."""
    from puma_gym.planning.toppra_reference import toppra_duration

    try:
        return toppra_duration(robot, JointPath(line), np.linspace(0.0, 1.0, grid), torque_margin=margin)
    except ImportError:
        return None
