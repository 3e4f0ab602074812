"""benchmarks/bench_vector.py runs end to end on a tiny budget (its figures are not tested)."""

import pytest
from script_runs import page, run_main

pytestmark = pytest.mark.heavy  # scripts run end to end, seconds each


def test_bench_vector(tmp_path):
    pytest.importorskip("stable_baselines3")
    run_main(
        "benchmarks.bench_vector",
        "--steps",
        "500",
        "--repeat",
        "1",
        "--sizes",
        "1",
        "4",
        "--ppo-steps",
        "2048",
        "--out",
        str(tmp_path),
    )
    assert "| native `PumaVectorEnv` | 4 |" in page(tmp_path, "vector")
    assert "| bare `mujoco.batch.Batch`, nthread=2 |" in page(tmp_path, "vector")
    assert (tmp_path / "vector_throughput.png").stat().st_size > 10_000
