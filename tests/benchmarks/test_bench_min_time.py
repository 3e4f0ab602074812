"""benchmarks/bench_min_time.py runs end to end on a tiny budget (its figures are not tested)."""

import pytest
from script_runs import page, run_main

pytestmark = pytest.mark.heavy  # scripts run end to end, seconds each


def test_bench_min_time(tmp_path):
    run_main("benchmarks.bench_min_time", "--pairs", "1", "--policies", "time_optimal", "time_optimal_oracle",
             "--goals", "1", "--vector-steps", "2048", "--repeat", "1", "--out", str(tmp_path))  # fmt: skip
    text = page(tmp_path, "min_time")
    assert "| time_optimal | nominal | +1.7 % | 100.0 % |" in text and "| anchor: toppra, home -> ready" in text
    assert "| native `PumaVectorEnv` | 256 |" in text and "from the bank" in text
