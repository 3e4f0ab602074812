"""benchmarks/bench_sweep.py runs end to end on a tiny budget (its figures are not tested)."""

import pytest
from benchmark_runs import page, run

pytestmark = pytest.mark.heavy  # scripts in subprocesses, seconds each


@pytest.mark.xdist_group("sweep")  # beside tests/sweep's Ray test, never at the same time: one Ray instance
def test_bench_sweep(tmp_path):
    run("bench_sweep.py", "--scaling-cells", "12", "--ray-cells", "6", "--out", str(tmp_path))
    assert "| local, 2 workers |" in page(tmp_path, "sweep_engines")
