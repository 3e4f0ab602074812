"""benchmarks/bench_training.py runs end to end on a tiny budget (its figures are not tested)."""

import pytest
from script_runs import page, run_main

pytestmark = pytest.mark.heavy  # scripts run end to end, seconds each


def test_bench_training(tmp_path):
    pytest.importorskip("stable_baselines3")
    run_main(
        "benchmarks.bench_training", "--timesteps", "20", "--eval-every", "20", "--n-envs", "2", "--out", str(tmp_path)
    )
    text = page(tmp_path, "training")
    assert "| one env (anchor) |" in text and "| native vector env, 2 arms, 2 gradient steps per batch step |" in text
