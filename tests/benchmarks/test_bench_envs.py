"""benchmarks/bench_envs.py runs end to end on a tiny budget (its figures are not tested)."""

import pytest
from benchmark_runs import page, run

pytestmark = pytest.mark.heavy  # scripts in subprocesses, seconds each


def test_bench_envs(tmp_path):
    run("bench_envs.py", "--steps", "300", "--repeat", "1", "--out", str(tmp_path))
    assert "Reacher-v5 (anchor)" in page(tmp_path, "envs") and "ratio of medians" in page(tmp_path, "envs")
