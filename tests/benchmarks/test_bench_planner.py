"""benchmarks/bench_planner.py runs end to end on a tiny budget (its figures are not tested)."""

import pytest
from script_runs import page, run_main

pytestmark = pytest.mark.heavy  # scripts run end to end, seconds each


def test_bench_planner(tmp_path):
    run_main("benchmarks.bench_planner", "--goals", "1", "--repeat", "1", "--out", str(tmp_path))
    text = page(tmp_path, "planner_speed")
    assert "| friction | CasADi VM |" in text and "| compiled, first ever (empty cache: generate and compile) |" in text
    assert "| friction | FATROP, compiled |" in text and "| FATROP, compiled, cached |" in text
    assert "FATROP against IPOPT, both compiled" in text
