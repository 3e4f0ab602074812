"""benchmarks/bench_trajectories.py runs end to end on a tiny budget (its figures are not tested)."""

import pytest
from script_runs import page, run_main

pytestmark = pytest.mark.heavy  # scripts run end to end, seconds each


def test_bench_trajectories(tmp_path):
    run_main("benchmarks.bench_trajectories", "--number", "50", "--repeat", "1", "--out", str(tmp_path))
    assert "joint-space circle" in page(tmp_path, "trajectories")
