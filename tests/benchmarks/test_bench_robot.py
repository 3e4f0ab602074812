"""benchmarks/bench_robot.py runs end to end on a tiny budget (its figures are not tested)."""

import pytest
from benchmark_runs import page, run

pytestmark = pytest.mark.heavy  # scripts in subprocesses, seconds each


def test_bench_robot(tmp_path):
    run("bench_robot.py", "--number", "200", "--repeat", "1", "--out", str(tmp_path))
    assert "| mass_matrix |" in page(tmp_path, "robot")
