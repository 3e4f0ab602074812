"""benchmarks/bench_planners.py runs end to end on a tiny budget (its figures are not tested)."""

import pytest
from benchmark_runs import page, run

pytestmark = pytest.mark.heavy  # scripts in subprocesses, seconds each


def test_bench_planners(tmp_path):
    pytest.importorskip("toppra")
    run("bench_planners.py", "--repeat", "1", "--out", str(tmp_path))
    assert "circle, 3 laps" in page(tmp_path, "planners")
