"""benchmarks/bench_planner.py runs end to end on a tiny budget (its figures are not tested)."""

import pytest
from benchmark_runs import page, run

pytestmark = pytest.mark.heavy  # scripts in subprocesses, seconds each


def test_bench_planner(tmp_path):
    run("bench_planner.py", "--goals", "1", "--repeat", "1", "--out", str(tmp_path))
    text = page(tmp_path, "planner_speed")
    assert "| friction | CasADi VM |" in text and "| compiled, first ever (empty cache: generate and compile) |" in text
