"""Figures of the comparison run (the seed report's figures 7-14), saved as PNG headless."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from puma_gym.models import JOINT_NAMES
from puma_gym.rollout import ERROR_SCALE, Episode, error_metric
from puma_gym.trajectories.plots import save_figure

DPI = 110


def _error_axis_label(task: str) -> tuple[float, str]:
    unit = error_metric(task)[1]
    what = "joint error |q - q_ref|" if unit == "mrad" else "tool position error"
    return ERROR_SCALE[unit], f"{what} [{unit}]"


def plot_episode(episode: Episode, path: Path) -> Figure:
    """Joint angles, torques with their limits, the tool path and the tracking error of one rollout."""
    figure = Figure(figsize=(12, 8.5), layout="constrained")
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
    """Every policy's tool path and tracking error on one task and condition."""
    figure = Figure(figsize=(12, 5), layout="constrained")
    plane, errors = figure.subplots(1, 2)
    first = episodes[0]
    plane.plot(first.x_reference[:, 0], first.x_reference[:, 1], "k--", linewidth=1, label="desired")
    scale, label = _error_axis_label(first.task)
    for k, episode in enumerate(episodes):
        plane.plot(episode.x[:, 0], episode.x[:, 1], color=f"C{k}", label=episode.policy)
        errors.semilogy(episode.time, np.maximum(episode.error * scale, 1e-6), color=f"C{k}", label=episode.policy)
    plane.set(xlabel="x [m]", ylabel="z [m]", title="tool path", aspect="equal")
    errors.set(xlabel="time [s]", ylabel=label, title="tracking error (log scale)")
    for ax in (plane, errors):
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best")
    figure.suptitle(f"{first.task}, {first.condition}: all policies (seed {first.seed})")
    return save_figure(figure, path, DPI)
