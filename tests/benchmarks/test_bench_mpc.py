"""benchmarks/bench_mpc.py runs end to end on a tiny budget (its figures are not tested)."""

import pytest
from script_runs import page, run_main

pytestmark = pytest.mark.heavy  # scripts run end to end, seconds each


def test_bench_mpc(tmp_path):
    run_main("benchmarks.bench_mpc", "--laps", "0.05", "--out", str(tmp_path))
    text = page(tmp_path, "mpc")
    assert "| friction | mpc_offset_free |" in text and "| nominal | mpc told the friction |" in text
