"""benchmarks/bench_trajectories.py runs end to end on a tiny budget (its figures are not tested)."""

import pytest
from benchmark_runs import page, run

pytestmark = pytest.mark.heavy  # scripts in subprocesses, seconds each


def test_bench_trajectories(tmp_path):
    run("bench_trajectories.py", "--number", "50", "--repeat", "1", "--out", str(tmp_path))
    assert "joint-space circle" in page(tmp_path, "trajectories")
