"""benchmarks/bench_sweep.py runs end to end on a tiny budget (its figures are not tested)."""

import pytest
from script_runs import page, run_main

pytestmark = pytest.mark.heavy  # scripts run end to end, seconds each


@pytest.mark.xdist_group("sweep")  # beside tests/sweep's Ray test, never at the same time: one Ray instance
def test_bench_sweep(tmp_path):
    run_main("benchmarks.bench_sweep", "--scaling-cells", "12", "--ray-cells", "6", "--out", str(tmp_path))
    assert "| local, 2 workers |" in page(tmp_path, "sweep_engines")
