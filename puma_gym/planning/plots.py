"""Figure of a plan: joint angles, velocities with their limits and torques with their limits."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from puma_gym.models import JOINT_NAMES
from puma_gym.planning.results import PlanResult
from puma_gym.robot import Puma
from puma_gym.trajectories import Trajectory
from puma_gym.trajectories.plots import save_figure

DPI = 110


def plot_plan(
    plan: PlanResult,
    robot: Puma,
    path: str | Path,
    *,
    title: str = "",
    margin: float = 1.0,
    compare: Trajectory | None = None,
) -> Figure:
    """q, qd and tau of ``plan`` at its nodes, the limits dotted (torque limits times ``margin``
    dashed), and optionally another trajectory (e.g. the fastest cubic) in thin lines."""
    figure = Figure(figsize=(11, 8.5), layout="constrained")
    axes = figure.subplots(3, 1, sharex=True)
    times = plan.times
    if compare is not None:
        other_t, other = compare.sample(compare.duration / 400)
        other_tau = np.array([robot.inverse_dynamics(*s) for s in zip(other.q, other.qd, other.qdd)])
    for k, name in enumerate(JOINT_NAMES):
        color = f"C{k}"
        axes[0].plot(times, plan.q[:, k], color=color, label=name)
        axes[1].plot(times, plan.qd[:, k], color=color)
        axes[2].plot(times, plan.tau[:, k], color=color)  # the torque at the nodes
        for sign in (1, -1):
            axes[1].axhline(sign * robot.velocity_limits[k], color=color, linestyle=":", linewidth=1)
            axes[2].axhline(sign * robot.torque_limits[k], color=color, linestyle=":", linewidth=1)
            if margin < 1.0:
                axes[2].axhline(sign * margin * robot.torque_limits[k], color=color, linestyle="--", linewidth=0.8)
        if compare is not None:
            axes[0].plot(other_t, other.q[:, k], color=color, linewidth=0.8, alpha=0.6)
            axes[1].plot(other_t, other.qd[:, k], color=color, linewidth=0.8, alpha=0.6)
            axes[2].plot(other_t, other_tau[:, k], color=color, linewidth=0.8, alpha=0.6)
    axes[0].set_ylabel("joint angle [rad]")
    axes[1].set_ylabel("joint velocity [rad/s]")
    axes[2].set_ylabel("joint torque [N m]")
    axes[2].set_xlabel("time [s]")
    axes[0].legend(loc="best")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    note = " (thin: the comparison trajectory)" if compare is not None else ""
    figure.suptitle((title or "minimum-time plan") + f"; limits dotted, plan margin dashed{note}")
    return save_figure(figure, path, DPI)
