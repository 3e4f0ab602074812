"""Figures of the comparison run (the course report's figures 7-14), saved as PNG headless.

A tracking task's figures show the tool path against the reference and the tracking error; the
minimum-time task's show what its score is made of: each policy's tool path beside the optimum's,
the distance to the goal against the tolerance band with each policy's arrival and the optimum's
time, and the torques against their limits. Legends sit outside the axes, so no curve's end is hidden.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from puma_gym.evaluation.protocols import CONDITIONS
from puma_gym.models import JOINT_NAMES
from puma_gym.robot import Puma
from puma_gym.rollout import ERROR_SCALE, Episode, error_metric, task_objective
from puma_gym.tasks.min_time import POSITION_TOLERANCE
from puma_gym.trajectories.plots import save_figure

DPI = 110
# The figures' margins are fixed, not solved by matplotlib's constrained layout, which doubles the cost
# of drawing one (the quick overview of compare draws eight): (left, right, bottom, top) as fractions
# of the figure, the legend in the strip right of the axes.
OVERLAY_MARGINS = (0.06, 0.80, 0.11, 0.87)
MIN_TIME_MARGINS = (0.05, 0.72, 0.07, 0.92)
MRAD = 1e3  # rad to mrad
# The log axis of the distance to the goal stops here (mrad): the optimum reaches the goal exactly.
DISTANCE_FLOOR = 0.05


def is_min_time(task: str) -> bool:
    """Whether ``task`` (an id or a variant) is scored by its time to the goal, not a tracking error."""
    return task_objective(task).arrives


def _error_axis_label(task: str) -> tuple[float, str]:
    unit = error_metric(task)[1]
    what = "joint error |q - q_ref|" if unit == "mrad" else "tool position error"
    return ERROR_SCALE[unit], f"{what} [{unit}]"


def plot_episode(episode: Episode, path: Path) -> Figure:
    """One rollout: for a tracking task its joint angles, torques, tool path and tracking error;
    for the minimum-time task ``plot_overlay``'s figure of this policy alone."""
    if is_min_time(episode.task):
        return _min_time_figure([episode], path, f"{episode.policy}, {episode.condition} (seed {episode.seed})")
    figure = Figure(figsize=(12, 8.5))
    figure.subplots_adjust(left=0.07, right=0.97, bottom=0.07, top=0.92, wspace=0.22, hspace=0.28)
    (angles, torques), (plane, errors) = figure.subplots(2, 2)
    t = episode.time
    for k, name in enumerate(JOINT_NAMES):
        angles.plot(t, episode.q[:, k], color=f"C{k}", label=name)
        angles.plot(t, episode.q_reference[:, k], color=f"C{k}", linestyle="--", linewidth=1)
        torques.plot(t, episode.applied_torque[:, k], color=f"C{k}", label=name)
        for sign in (1, -1):
            torques.axhline(sign * episode.torque_limits[k], color=f"C{k}", linestyle=":", linewidth=1)
    angles.set(xlabel="time [s]", ylabel="joint angle [rad]", title="joint angles (dashed: reference)")
    torques.set(xlabel="time [s]", ylabel="applied torque [N m]", title="torques (dotted: limits)")
    angles.legend(loc="best")
    torques.legend(loc="best")
    plane.plot(episode.x_reference[:, 0], episode.x_reference[:, 1], "k--", linewidth=1, label="desired")
    plane.plot(episode.x[:, 0], episode.x[:, 1], color="C3", label="actual")
    plane.set(xlabel="x [m]", ylabel="z [m]", title="tool path in the x-z plane", aspect="equal")
    plane.legend(loc="best")
    scale, label = _error_axis_label(episode.task)
    errors.plot(t, episode.error * scale, color="C4")
    errors.set(xlabel="time [s]", ylabel=label, title="tracking error")
    for ax in (angles, torques, plane, errors):
        ax.grid(True, alpha=0.3)
    figure.suptitle(f"{episode.task}, {episode.policy}, {episode.condition} (seed {episode.seed})")
    return save_figure(figure, path, DPI)


def plot_overlay(episodes: Sequence[Episode], path: Path) -> Figure:
    """Every policy on one task, condition and seed: for a tracking task the tool paths and tracking
    errors; for the minimum-time task paths beside the optimum's, distances to the goal and torques."""
    first = episodes[0]
    if is_min_time(first.task):
        return _min_time_figure(episodes, path, f"{first.condition}: all policies (seed {first.seed})")
    figure = Figure(figsize=(13, 5))
    _margins(figure, OVERLAY_MARGINS, wspace=0.25)
    plane, errors = figure.subplots(1, 2)
    plane.plot(first.x_reference[:, 0], first.x_reference[:, 1], "k--", linewidth=1, label="desired")
    scale, label = _error_axis_label(first.task)
    for k, episode in enumerate(episodes):
        plane.plot(episode.x[:, 0], episode.x[:, 1], color=f"C{k}", label=episode.policy)
        errors.semilogy(episode.time, np.maximum(episode.error * scale, 1e-6), color=f"C{k}", label=episode.policy)
    plane.set(xlabel="x [m]", ylabel="z [m]", title="tool path", aspect="equal")
    errors.set(xlabel="time [s]", ylabel=label, title="tracking error (log scale)")
    for ax in (plane, errors):
        ax.grid(True, alpha=0.3)
    _legend(figure, OVERLAY_MARGINS, *plane.get_legend_handles_labels())
    figure.suptitle(f"{first.task}, {first.condition}: all policies (seed {first.seed})")
    return save_figure(figure, path, DPI)


def _margins(figure: Figure, margins: tuple[float, float, float, float], **spacing: float) -> None:
    left, right, bottom, top = margins
    figure.subplots_adjust(left=left, right=right, bottom=bottom, top=top, **spacing)


def _legend(figure: Figure, margins: tuple[float, float, float, float], *args, **kwargs) -> None:
    """The figure's legend in the strip right of its axes, from the top of the axes down."""
    _, right, _, top = margins
    figure.legend(*args, loc="upper left", bbox_to_anchor=(right + 0.01, top), **kwargs)


def goal_distance(episode: Episode) -> np.ndarray:
    """The distance to the goal at each step (N,), rad: the largest joint's |q - goal|, the norm the
    success rule bounds (every joint within ``POSITION_TOLERANCE``), so its band is exact."""
    return np.max(np.abs(episode.q - episode.q_reference), axis=1)


def _arrival_label(episode: Episode) -> str:
    if episode.time_to_goal is None or not math.isfinite(episode.time_to_goal):
        return f"{episode.policy}: no arrival"
    return f"{episode.policy}: arrived {episode.time_to_goal:.3f} s ({100 * episode.optimality_gap:+.1f} %)"


def _optimum(episode: Episode):
    """The minimum-time motion of the episode's plant from its start to its goal (the plan behind its
    ``optimal_time``: solved at the reset, or stored in the goal bank), or None."""
    # The planner (imported in _solved) pulls in CasADi, which the tracking figures do not need.
    if episode.start is None or not episode.optimal_time:
        return None
    friction = CONDITIONS[episode.condition].get("friction_scale", 0.0)
    return _solved(tuple(episode.start), tuple(episode.q_reference[0]), friction)


@functools.lru_cache(maxsize=16)
def _solved(start: tuple[float, ...], goal: tuple[float, ...], friction: float):
    """The plant's minimum-time motion, solved once per process for every figure of the same move."""
    from puma_gym.planning.references import plant_min_time_motion

    plan = plant_min_time_motion(Puma(), np.array(start), np.array(goal), friction_scale=friction)
    return plan.trajectory() if plan.success else None


def _min_time_figure(episodes: Sequence[Episode], path: Path, subtitle: str) -> Figure:
    """The minimum-time figure of ``episodes`` (one task, condition and seed: one start and goal)."""
    from puma_gym.trajectories.task_space import to_task_space

    first = episodes[0]
    robot = Puma()
    figure = Figure(figsize=(16, 8.5))
    left, right, bottom, top = MIN_TIME_MARGINS
    grid = figure.add_gridspec(2, 6, left=left, right=right, bottom=bottom, top=top, wspace=1.2, hspace=0.3)
    plane = figure.add_subplot(grid[0, :2])
    distance = figure.add_subplot(grid[0, 2:])
    torques = [figure.add_subplot(grid[1, 2 * k : 2 * k + 2], sharex=distance) for k in range(3)]
    optimum = _optimum(first)
    handles = []
    if optimum is not None:
        times, points = to_task_space(optimum, robot).sample(first.time[0])
        plane.plot(points.q[:, 0], points.q[:, 1], color="black", linestyle="--", linewidth=1.5)
        reached = np.max(np.abs(optimum.at(times).q - first.q_reference[0]), axis=1) * MRAD
        keep = reached > DISTANCE_FLOOR
        distance.semilogy(times[keep], reached[keep], color="black", linestyle="--", linewidth=1.5)
        handles.append(Line2D([], [], color="black", linestyle="--", label="the plant's optimum"))
    if first.optimal_time:
        distance.axvline(first.optimal_time, color="black", linestyle=":", linewidth=1.5)
        label = f"the plant's optimal time {first.optimal_time:.3f} s"
        handles.append(Line2D([], [], color="black", linestyle=":", label=label))
    nominal = first.nominal_optimal_time
    if nominal and first.optimal_time and abs(nominal - first.optimal_time) > first.time[0] / 2:
        distance.axvline(nominal, color="grey", linestyle="-.", linewidth=1)
        handles.append(Line2D([], [], color="grey", linestyle="-.", label=f"nominal optimal time {nominal:.3f} s"))
    for k, episode in enumerate(episodes):
        color = f"C{k}"
        start = robot.pose(episode.start)[None, :2] if episode.start is not None else np.empty((0, 2))
        tool = np.vstack([start, episode.x[:, :2]])
        plane.plot(tool[:, 0], tool[:, 1], color=color)
        gap = np.maximum(goal_distance(episode) * MRAD, DISTANCE_FLOOR)
        distance.semilogy(episode.time, gap, color=color)
        if episode.time_to_goal is not None and math.isfinite(episode.time_to_goal):
            at = int(np.argmin(np.abs(episode.time - episode.time_to_goal)))
            distance.plot(episode.time[at], gap[at], "o", color=color, markersize=8, markeredgecolor="black")
        for j, ax in enumerate(torques):
            ax.plot(episode.time, episode.applied_torque[:, j], color=color, linewidth=1.5)
            ax.plot(episode.time, episode.demanded_torque[:, j], color=color, linestyle="--", linewidth=0.8)
        handles.append(Line2D([], [], color=color, label=_arrival_label(episode)))
    goal_pose = first.x_reference[0]
    if first.start is not None:
        plane.plot(*robot.pose(first.start)[:2], "s", color="grey", markersize=8)
    plane.plot(goal_pose[0], goal_pose[1], "*", color="black", markersize=14)
    plane.set(xlabel="x [m]", ylabel="z [m]", title="tool path (square: start, star: goal)", aspect="equal")
    band = POSITION_TOLERANCE * MRAD
    distance.axhspan(DISTANCE_FLOOR, band, color="tab:green", alpha=0.15)
    distance.set(
        xlabel="time [s]",
        ylabel="max over joints |q - q_goal| [mrad]",
        title="distance to the goal (log scale)",
        ylim=(DISTANCE_FLOOR, None),
    )
    for j, ax in enumerate(torques):
        for sign in (1, -1):
            ax.axhline(sign * first.torque_limits[j], color="black", linestyle=":", linewidth=1)
        limit = first.torque_limits[j]
        ax.set(
            xlabel="time [s]",
            ylabel="torque [N m]",
            title=f"{JOINT_NAMES[j]} torque",
            ylim=(-1.15 * limit, 1.15 * limit),
        )
    for ax in (plane, distance, *torques):
        ax.grid(True, alpha=0.3)
    handles += [
        Patch(color="tab:green", alpha=0.3, label=f"goal band: every joint within {band:g} mrad"),
        Line2D(
            [],
            [],
            marker="o",
            color="grey",
            markeredgecolor="black",
            linestyle="",
            label="arrival: the start of the final stay in the band",
        ),
        Line2D([], [], color="grey", label="applied torque"),
        Line2D([], [], color="grey", linestyle="--", linewidth=0.8, label="demanded torque"),
        Line2D([], [], color="black", linestyle=":", linewidth=1, label="torque limits"),
    ]
    _legend(figure, MIN_TIME_MARGINS, handles=handles)
    figure.suptitle(f"{first.task}, {subtitle}")
    return save_figure(figure, path, DPI)
