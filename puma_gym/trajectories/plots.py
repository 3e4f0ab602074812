"""Figures of references (matplotlib, saved as PNG; no display needed).

Each function draws one figure, writes it to ``path`` (folders are created) and returns the
``Figure``. They use matplotlib's
object-oriented ``Figure`` (no pyplot), so they work headless and leave no global state.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from puma_gym.trajectories.base import TASK, Trajectory
from puma_gym.trajectories.polynomial import PiecewisePolynomial

DPI = 120


def _units(trajectory: Trajectory, k: int) -> tuple[str, str, str]:
    unit = trajectory.space.units[k] or "-"
    return unit, f"{unit}/s", f"{unit}/s$^2$"


def save_figure(figure: Figure, path: str | Path, dpi: int = DPI) -> Figure:
    """Write ``figure`` to ``path`` (its folder created if needed) at ``dpi``; return the figure."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=dpi)
    return figure


def _marks(trajectory: Trajectory, marks: np.ndarray | None) -> np.ndarray:
    if marks is not None:
        return np.asarray(marks, dtype=float)
    if isinstance(trajectory, PiecewisePolynomial):
        return trajectory.knots
    return np.array([0.0, trajectory.duration])


def plot_positions(
    trajectory: Trajectory, path: str | Path, *, title: str = "", marks: np.ndarray | None = None
) -> Figure:
    """Each coordinate against time, one panel each, with dots at ``marks`` (default: the knots).

    For the via-point spline these are the course report's figures 4-6.
    """
    times, point = trajectory.sample()
    marks = _marks(trajectory, marks)
    marked = trajectory.at(marks).q
    figure = Figure(figsize=(7, 2.2 * trajectory.dim), layout="constrained")
    axes = figure.subplots(trajectory.dim, 1, sharex=True, squeeze=False)[:, 0]
    for k, ax in enumerate(axes):
        name, (unit, _, _) = trajectory.space.coordinates[k], _units(trajectory, k)
        ax.plot(times, point.q[:, k], color="C0")
        ax.plot(marks, marked[:, k], "o", color="C3", label="knots / via points")
        ax.set_ylabel(f"{name} [{unit}]")
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="best")
    axes[-1].set_xlabel("time [s]")
    figure.suptitle(title or f"{trajectory.space.name}-space positions")
    return save_figure(figure, path)


def plot_derivatives(trajectory: Trajectory, path: str | Path, *, title: str = "") -> Figure:
    """Position, velocity and acceleration of every coordinate (rows) against time."""
    times, point = trajectory.sample()
    figure = Figure(figsize=(3.6 * trajectory.dim, 7), layout="constrained")
    axes = figure.subplots(3, trajectory.dim, sharex=True, squeeze=False)
    for k in range(trajectory.dim):
        name, units = trajectory.space.coordinates[k], _units(trajectory, k)
        for row, (values, label, unit) in enumerate(
            zip((point.q, point.qd, point.qdd), ("position", "velocity", "acceleration"), units)
        ):
            ax = axes[row, k]
            ax.plot(times, values[:, k], color=f"C{k}")
            ax.set_ylabel(f"{name} {label} [{unit}]")
            ax.grid(True, alpha=0.3)
        axes[-1, k].set_xlabel("time [s]")
    figure.suptitle(title or f"{trajectory.space.name}-space trajectory")
    return save_figure(figure, path)


def plot_path_parameter(
    path_trajectory: Trajectory, path: str | Path, *, title: str = "", acceleration_bound: float | None = None
) -> Figure:
    """The path angle beta, its rate and its acceleration against time (the course report's figures 15-16)."""
    times, point = path_trajectory.sample()
    figure = Figure(figsize=(7, 7), layout="constrained")
    axes = figure.subplots(3, 1, sharex=True)
    labels = (r"$\beta$ [rad]", r"$\dot\beta$ [rad/s]", r"$\ddot\beta$ [rad/s$^2$]")
    for ax, values, label in zip(axes, (point.q, point.qd, point.qdd), labels):
        ax.plot(times, values[:, 0], color="C0")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    if acceleration_bound is not None:
        for sign, label in ((1, "bound"), (-1, "_nolegend_")):
            axes[2].axhline(sign * acceleration_bound, color="C3", linestyle="--", label=label)
        axes[2].legend(loc="best")
    axes[-1].set_xlabel("time [s]")
    figure.suptitle(title or "path parameter")
    return save_figure(figure, path)


def plot_task_path(trajectory: Trajectory, path: str | Path, *, title: str = "") -> Figure:
    """The tool's path in the x-z plane (equal axes, z up) with start and direction marked."""
    if trajectory.space is not TASK:
        raise ValueError("trajectory must be a task-space trajectory (x, z, alpha)")
    _, point = trajectory.sample()
    figure = Figure(figsize=(5.5, 5), layout="constrained")
    ax = figure.subplots()
    ax.plot(point.q[:, 0], point.q[:, 1], color="C0", label="path")
    ax.plot(*point.q[0, :2], "o", color="C2", label="start")
    quarter = len(point.q) // 8
    if quarter > 0:
        ax.annotate(
            "",
            xy=point.q[quarter + 1, :2],
            xytext=point.q[quarter, :2],
            arrowprops={"arrowstyle": "-|>", "color": "C3", "lw": 2},
        )
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best")
    ax.set_title(title or "tool path")
    return save_figure(figure, path)
