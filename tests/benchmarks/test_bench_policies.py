"""benchmarks/bench_policies.py runs end to end on a tiny budget (its figures are not tested)."""

import pytest
from benchmark_runs import page, run

pytestmark = pytest.mark.heavy  # scripts in subprocesses, seconds each


def test_bench_policies(tmp_path):
    pytest.importorskip("stable_baselines3")
    run("bench_policies.py", "--number", "100", "--repeat", "1", "--out", str(tmp_path))
    assert "| osc |" in page(tmp_path, "policies") and "batch of 256" in page(tmp_path, "policies")
