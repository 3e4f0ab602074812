"""Every benchmark script runs end to end on a tiny budget (the figures themselves are not tested)."""

import subprocess
import sys
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"


def run(script, *args, cwd=None):
    result = subprocess.run(
        [sys.executable, str(BENCHMARKS / script), *args], capture_output=True, text=True, cwd=cwd, timeout=300
    )
    assert result.returncode == 0, result.stderr[-2000:]
    return result.stdout


def test_bench_robot():
    assert "| mass_matrix |" in run("bench_robot.py", "--number", "200", "--repeat", "1")


def test_bench_trajectories():
    assert "joint-space circle" in run("bench_trajectories.py", "--number", "50", "--repeat", "1")


def test_bench_envs():
    assert "Reacher-v5 (anchor)" in run("bench_envs.py", "--steps", "300", "--repeat", "1")


def test_bench_policies():
    pytest.importorskip("stable_baselines3")
    assert "| osc |" in run("bench_policies.py", "--number", "100", "--repeat", "1", "--skip-compare")


def test_bench_planners():
    pytest.importorskip("toppra")
    assert "circle, 3 laps" in run("bench_planners.py", "--repeat", "1")


def test_train_residual(tmp_path):
    pytest.importorskip("stable_baselines3")
    out = run(
        "train_residual.py", "--timesteps", "100", "--eval-every", "50", "--seeds", "0", "--jobs", "2",
        "--out", str(tmp_path / "runs"), "--docs", str(tmp_path / "docs"),
    )  # fmt: skip
    assert "| friction | residual |" in out
    assert (tmp_path / "docs" / "residual_learning_curves.png").stat().st_size > 10_000


def test_bench_render(tmp_path):
    out = run("bench_render.py", "--frames", "2", "--repeat", "1", "--size", "64", "--out", str(tmp_path))
    assert "| fast |" in out and (tmp_path / "rendering.md").read_text().startswith("## Rendering")
