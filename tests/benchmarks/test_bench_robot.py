"""benchmarks/bench_robot.py runs end to end on a tiny budget (its figures are not tested)."""

import pytest
from script_runs import page, run_main

pytestmark = pytest.mark.heavy  # scripts run end to end, seconds each


def test_bench_robot(tmp_path):
    run_main("benchmarks.bench_robot", "--number", "200", "--repeat", "1", "--out", str(tmp_path))
    assert "| mass_matrix |" in page(tmp_path, "robot")
