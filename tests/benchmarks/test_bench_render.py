"""benchmarks/bench_render.py runs end to end on a tiny budget (its figures are not tested)."""

import pytest
from benchmark_runs import page, run

pytestmark = pytest.mark.heavy  # scripts in subprocesses, seconds each


def test_bench_render(tmp_path):
    run("bench_render.py", "--frames", "2", "--repeat", "1", "--size", "64", "--out", str(tmp_path))
    assert "| fast |" in page(tmp_path, "rendering")
