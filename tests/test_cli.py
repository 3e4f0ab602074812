"""The puma-gym command line."""

import subprocess
import sys

import pytest

from puma_gym.cli import main


def test_robot_report_prints_the_named_configurations_and_singularities(capsys):
    assert main(["robot"]) == 0
    out = capsys.readouterr().out
    assert "ready q = (0.096, 0.967, -1.061) rad" in out
    assert "x = 0.7987 m, z = 0.3469 m, alpha = 0.0020 rad" in out
    assert "det J = 0 at elbow = 1.617633 rad" in out
    assert "(-pi/2, pi/2, 0)" in out and "144.4" in out


def test_bad_model_path_is_reported_without_a_traceback(capsys, tmp_path):
    assert main(["robot", "--model", str(tmp_path / "missing.xml")]) == 2
    err = capsys.readouterr().err
    assert "puma-gym robot: error: xml_path must name an existing MJCF file" in err
    assert "Traceback" not in err


def test_console_script_entry_point_runs():
    result = subprocess.run([sys.executable, "-m", "puma_gym.cli", "robot"], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert "singularities" in result.stdout


@pytest.mark.heavy
def test_trajectories_command_prints_table_2_and_writes_figures(capsys, tmp_path):
    assert main(["trajectories", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "-2pi/25" in out and "-8pi/125" in out and "4pi/125" in out  # Table 2 as fractions of pi
    assert "beta(17.5) = 5.7500 pi" in out and "beta(20) = 6.0000 pi, beta_dot = 0.0000 rad/s" in out
    assert "x_d(1.25 s) = [0.6, 0.55]" in out
    for name in ("via_spline_joints.png", "blend_beta.png", "circle_path.png", "blend_circle_joints.png"):
        assert (tmp_path / name).stat().st_size > 5_000


def test_plan_command_prints_durations_side_by_side(capsys, tmp_path):
    assert main(["plan", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    for row in ("computeTf cubic", "fastest cubic", "CasADi minimum time", "straight joint line, CasADi"):
        assert row in out
    assert "0.8516" in out  # the computeTf duration home -> ready
    assert (tmp_path / "plan_min_time.png").stat().st_size > 20_000
    # The minimum-time task's optimum beside the generators': the one PumaReachMinTime-v0 reports.
    import gymnasium as gym

    _, info = gym.make("PumaReachMinTime-v0").reset(seed=0)
    task_line = next(line for line in out.splitlines() if "the plant's limits" in line)
    assert f"{info['optimal_time']:.4f}" in task_line and "no velocity limit" in task_line
    assert "95% torque + velocity limits" in out


def test_plan_command_reports_bad_names(capsys):
    assert main(["plan", "--goal", "moon", "--no-plots"]) == 2
    assert "start and goal must be one of ['home', 'ready'], got 'home', 'moon'" in capsys.readouterr().err


def test_a_command_whose_extra_is_missing_says_how_to_install_it(monkeypatch, capsys):
    # As if torch were not installed: the runner's module cannot be imported.
    monkeypatch.setitem(sys.modules, "torch", None)
    monkeypatch.delitem(sys.modules, "puma_gym.rl.training", raising=False)
    assert main(["train", "--timesteps", "10", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "puma-gym train: error: train needs the rl extra: pip install torch==2.13.0" in err
    assert "Traceback" not in err


def test_the_commands_run_their_packages_functions():
    from puma_gym.cli import COMMANDS

    assert COMMANDS["compare"].run == "puma_gym.compare:report"
    assert COMMANDS["train"].run == "puma_gym.rl.training:report"
    assert all(not command.run.startswith("puma_gym.cli:") for command in COMMANDS.values())
