"""benchmarks/bench_render.py runs end to end on a tiny budget (its figures are not tested)."""

import pytest
from script_runs import page, run_main

pytestmark = pytest.mark.heavy  # scripts run end to end, seconds each


def test_bench_render(tmp_path):
    run_main("benchmarks.bench_render", "--frames", "2", "--repeat", "1", "--size", "64", "--out", str(tmp_path))
    assert "| fast |" in page(tmp_path, "rendering")
