"""benchmarks/bench_planners.py runs end to end on a tiny budget (its figures are not tested)."""

import pytest
from script_runs import page, run_main

pytestmark = pytest.mark.heavy  # scripts run end to end, seconds each


def test_bench_planners(tmp_path):
    pytest.importorskip("toppra")
    run_main("benchmarks.bench_planners", "--repeat", "1", "--out", str(tmp_path))
    assert "circle, 3 laps" in page(tmp_path, "planners")
