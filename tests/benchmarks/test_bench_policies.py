"""benchmarks/bench_policies.py runs end to end on a tiny budget (its figures are not tested)."""

import pytest
from script_runs import page, run_main

pytestmark = pytest.mark.heavy  # scripts run end to end, seconds each


def test_bench_policies(tmp_path):
    pytest.importorskip("stable_baselines3")
    run_main("benchmarks.bench_policies", "--number", "100", "--repeat", "1", "--out", str(tmp_path))
    assert "| osc |" in page(tmp_path, "policies") and "batch of 256" in page(tmp_path, "policies")
