"""Trajectory figures: written as PNG headless, axes labelled with units."""

import math

import pytest

from puma_gym.trajectories import circle, cubic_via, parabolic_blend
from puma_gym.trajectories.plots import plot_derivatives, plot_path_parameter, plot_positions, plot_task_path

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def labels(figure):
    return [(ax.get_xlabel(), ax.get_ylabel()) for ax in figure.axes]


def assert_png(path):
    assert path.read_bytes()[:8] == PNG_SIGNATURE
    assert path.stat().st_size > 5_000


def test_via_spline_positions_figure(tmp_path):
    spline = cubic_via([[0, 0, 0], [-math.pi / 4, math.pi / 2, 0], [-math.pi / 2, math.pi / 4, 0]], [0, 2.5, 5])
    figure = plot_positions(spline, tmp_path / "nested" / "via.png", title="seed figures 4-6")
    assert_png(tmp_path / "nested" / "via.png")
    assert [y for _, y in labels(figure)] == ["shoulder [rad]", "elbow [rad]", "wrist [rad]"]
    assert labels(figure)[-1][0] == "time [s]"


def test_blend_figure_draws_beta_rate_and_bound(tmp_path):
    profile = parabolic_blend(6 * math.pi, 2 * math.pi / 5, 2 * math.pi / 25)
    figure = plot_path_parameter(profile, tmp_path / "blend.png", acceleration_bound=2 * math.pi / 25)
    assert_png(tmp_path / "blend.png")
    ylabels = [y for _, y in labels(figure)]
    assert ylabels == [r"$\beta$ [rad]", r"$\dot\beta$ [rad/s]", r"$\ddot\beta$ [rad/s$^2$]"]
    bounds = sorted(line.get_ydata()[0] for line in figure.axes[2].lines if line.get_linestyle() == "--")
    assert bounds == [-2 * math.pi / 25, 2 * math.pi / 25]


@pytest.mark.heavy
def test_task_trajectory_figures(tmp_path):
    task = circle((0.6, 0.35), 0.2, period=5.0)
    figure = plot_derivatives(task, tmp_path / "circle.png")
    assert_png(tmp_path / "circle.png")
    ylabels = [y for _, y in labels(figure)]
    assert "x position [m]" in ylabels and "z velocity [m/s]" in ylabels and "alpha acceleration [rad/s$^2$]" in ylabels
    figure = plot_task_path(task, tmp_path / "path.png")
    assert_png(tmp_path / "path.png")
    assert labels(figure) == [("x [m]", "z [m]")]


def test_task_path_figure_refuses_joint_trajectories(tmp_path):
    spline = cubic_via([[0, 0, 0], [1, 1, 1]], [0, 1])
    with pytest.raises(ValueError, match="task-space"):
        plot_task_path(spline, tmp_path / "x.png")
