"""benchmarks/bench_training.py runs end to end on a tiny budget (its figures are not tested)."""

import pytest
from benchmark_runs import page, run

pytestmark = pytest.mark.heavy  # scripts in subprocesses, seconds each


def test_bench_training(tmp_path):
    pytest.importorskip("stable_baselines3")
    run("bench_training.py", "--timesteps", "20", "--eval-every", "20", "--n-envs", "2", "--out", str(tmp_path))
    text = page(tmp_path, "training")
    assert "| one env (anchor) |" in text and "| native vector env, 2 arms, 2 gradient steps per batch step |" in text
