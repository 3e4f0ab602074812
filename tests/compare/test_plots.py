"""The comparison's figures: every panel compare writes has data, legends stay off the data, and the
minimum-time figure draws what the episodes and the planner say."""

import math

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg

import puma_gym.compare.plots as plots
from puma_gym import Puma
from puma_gym.compare import CompareConfig, compare
from puma_gym.models import keyframes
from puma_gym.planning.references import plant_min_time_motion
from puma_gym.tasks.min_time import POSITION_TOLERANCE


@pytest.fixture
def drawn(monkeypatch):
    """Every figure the comparison saves, by file name."""
    figures = {}
    save = plots.save_figure

    def keep(figure, path, dpi):
        figures[path.name] = figure
        return save(figure, path, dpi)

    monkeypatch.setattr(plots, "save_figure", keep)
    return figures


def data_lines(ax):
    """The lines drawn in data coordinates with at least two distinct finite points (not axhline/axvline,
    whose transform is blended with the axes', nor a marker alone)."""
    lines = []
    for line in ax.get_lines():
        if line.get_transform() != ax.transData:
            continue
        points = np.asarray(line.get_xydata(), dtype=float)
        points = points[np.all(np.isfinite(points), axis=1)]
        if len(np.unique(points, axis=0)) >= 2:
            lines.append(line)
    return lines


def check_every_panel_has_data_and_no_legend_covers_it(figures, out):
    written = {path.name for path in out.glob("*.png")}
    assert written and set(figures) == written  # every figure written was checked
    for name, figure in figures.items():
        FigureCanvasAgg(figure).draw()  # lay it out as saved, to measure where legend and panels are
        renderer = figure.canvas.get_renderer()
        legends = figure.legends
        for ax in figure.axes:
            assert data_lines(ax), f"{name}: the panel {ax.get_title()!r} is empty"
            if "overlay" in name or "MinTime" in name:
                assert ax.get_legend() is None, f"{name}: {ax.get_title()!r} has a legend inside"
                for legend in legends:
                    box = legend.get_window_extent(renderer)
                    assert not box.overlaps(ax.get_window_extent(renderer)), f"{name}: the legend covers a panel"
        if "overlay" in name or "MinTime" in name:
            assert len(legends) == 1


@pytest.mark.heavy
def test_every_panel_of_the_tracking_figures_has_data(tmp_path, drawn):
    config = CompareConfig(
        tasks=["PumaReach-v0", "PumaCircle-v0"], policies=["joint_pd", "osc"], seeds=[0], max_steps=60,
        out=str(tmp_path), jobs=1,
    )  # fmt: skip
    compare(config)
    check_every_panel_has_data_and_no_legend_covers_it(drawn, tmp_path)
    assert len(drawn) == 2 * 2 + 2 * 2  # per task: two overlays, one figure per policy (nominal)


@pytest.mark.heavy
def test_the_minimum_time_figures_show_paths_arrivals_and_torques_against_the_optimum(tmp_path, drawn):
    policies = ["time_optimal", "joint_pd_computetf"]  # one arrives, the other does not
    result = compare(
        CompareConfig(tasks=["PumaReachMinTime-v0"], policies=policies, seeds=[0], out=str(tmp_path), jobs=1)
    )
    check_every_panel_has_data_and_no_legend_covers_it(drawn, tmp_path)
    assert len(drawn) == 2 + 2
    robot, ready, home = Puma(), np.array(keyframes()["ready"]), np.array(keyframes()["home"])
    for condition, friction in (("nominal", 0.0), ("friction", 1.0)):
        # The plant's optimum, solved here from the task's documented start and goal (home -> ready).
        optimum = plant_min_time_motion(robot, home, ready, friction_scale=friction)
        assert optimum.success
        figure = drawn[f"PumaReachMinTime-v0_{condition}_overlay.png"]
        plane, distance, *torques = figure.axes
        episodes = [result.episodes[("PumaReachMinTime-v0", condition, p)][0] for p in policies]
        assert "distance to the goal" in distance.get_title() and "tracking" not in distance.get_title()
        # The tool path of each policy from the start, as the pose of its joint angles, and the optimum's.
        paths = data_lines(plane)
        optimum_path = next(line for line in paths if line.get_linestyle() == "--")
        np.testing.assert_allclose(optimum_path.get_xydata()[0], robot.pose(home)[:2], atol=1e-12)
        np.testing.assert_allclose(optimum_path.get_xydata()[-1], robot.pose(ready)[:2], atol=1e-9)
        for episode in episodes:
            expected = np.array([robot.pose(q)[:2] for q in [home, *episode.q]])
            assert any(
                len(line.get_xydata()) == len(expected) and np.allclose(line.get_xydata(), expected, atol=1e-9)
                for line in paths
            ), episode.policy
        # The distance to the goal: the largest joint error, on a log axis, the band at the tolerance.
        assert distance.get_yscale() == "log"
        for episode in episodes:
            expected = np.max(np.abs(episode.q - ready), axis=1) * 1e3
            drawn_curve = [line for line in data_lines(distance) if len(line.get_xdata()) == len(episode.time)]
            assert any(
                np.allclose(line.get_ydata(), np.maximum(expected, plots.DISTANCE_FLOOR)) for line in drawn_curve
            )
        band = [patch for patch in distance.patches]
        assert len(band) == 1 and band[0].get_bbox().y1 == pytest.approx(POSITION_TOLERANCE * 1e3)
        vertical = [line.get_xdata()[0] for line in distance.get_lines() if line.get_transform() != distance.transData]
        first = episodes[0]
        assert first.optimal_time == pytest.approx(optimum.duration, abs=1e-6)
        # The plant's optimal time, and the nominal one beside it where they differ by more than half
        # a step (on home -> ready friction moves the optimum by 0.4 ms only: one line).
        apart = abs(first.nominal_optimal_time - first.optimal_time) > first.time[0] / 2
        expected = [first.optimal_time] + ([first.nominal_optimal_time] if apart else [])
        assert vertical == expected and first.nominal_optimal_time == pytest.approx(
            plant_min_time_motion(robot, home, ready).duration, abs=1e-6
        )
        # Each arrival marked at its time to the goal, and only the arrivals.
        markers = [line for line in distance.get_lines() if line.get_marker() == "o"]
        arrived = [e for e in episodes if math.isfinite(e.time_to_goal)]
        assert len(markers) == len(arrived) >= 1
        for marker, episode in zip(markers, arrived):
            assert marker.get_xdata()[0] == pytest.approx(episode.time_to_goal, abs=1e-12)
            assert marker.get_ydata()[0] < POSITION_TOLERANCE * 1e3  # it arrived inside the band
        # Torques: applied and demanded per policy against both limits of each joint.
        for joint, ax in enumerate(torques):
            limits = sorted(line.get_ydata()[0] for line in ax.get_lines() if line.get_transform() != ax.transData)
            assert limits == pytest.approx([-robot.torque_limits[joint], robot.torque_limits[joint]])
            curves = [line.get_ydata() for line in data_lines(ax)]
            for episode in episodes:
                for torque in (episode.applied_torque, episode.demanded_torque):
                    assert any(np.array_equal(curve, torque[:, joint]) for curve in curves)
        texts = [text.get_text() for text in figure.legends[0].get_texts()]
        assert any(t.startswith("joint_pd_computetf: no arrival") for t in texts)
        assert any(t.startswith("time_optimal: arrived") for t in texts)


def test_a_bank_pair_with_friction_shows_the_plants_optimum_and_the_nominal_time_beside_it(tmp_path):
    from puma_gym.rollout import run_episode
    from puma_gym.tasks.goal_bank import load_bank

    pair = load_bank("test").pairs[0]  # friction lengthens its optimum by 22 ms
    kwargs = {"condition": "friction", "env_kwargs": {"bank": "test"}, "options": {"pair": 0}}
    episodes = [run_episode("PumaReachMinTime-v0", p, 0, **kwargs) for p in ("time_optimal", "time_optimal_oracle")]
    figure = plots.plot_overlay(episodes, tmp_path / "bank.png")
    plane, distance, *_ = figure.axes
    vertical = [line.get_xdata()[0] for line in distance.get_lines() if line.get_transform() != distance.transData]
    assert vertical == [pair.optimal_time["friction"], pair.optimal_time["nominal"]]
    robot = Puma()
    optimum = next(line for line in data_lines(plane) if line.get_linestyle() == "--").get_xydata()
    np.testing.assert_allclose(optimum[[0, -1]], [robot.pose(pair.start)[:2], robot.pose(pair.goal)[:2]], atol=1e-9)
    # The drawn optimum is the stored one: its duration, re-solved here, to the bank's 1e-6 s.
    plan = plant_min_time_motion(robot, pair.start, pair.goal, friction_scale=1.0)
    assert plan.duration == pytest.approx(pair.optimal_time["friction"], abs=1e-6)
