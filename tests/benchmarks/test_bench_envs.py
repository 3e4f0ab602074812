"""benchmarks/bench_envs.py runs end to end on a tiny budget (its figures are not tested)."""

import pytest
from script_runs import page, run_main

pytestmark = pytest.mark.heavy  # scripts run end to end, seconds each


def test_bench_envs(tmp_path):
    run_main("benchmarks.bench_envs", "--steps", "300", "--repeat", "1", "--out", str(tmp_path))
    assert "Reacher-v5 (anchor)" in page(tmp_path, "envs") and "ratio of medians" in page(tmp_path, "envs")
