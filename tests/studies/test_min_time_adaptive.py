"""studies/min_time_adaptive runs end to end on a tiny budget (its figures are not tested)."""

import pytest
from script_runs import page, run_main

pytestmark = pytest.mark.heavy  # scripts run end to end, seconds each


def test_min_time_adaptive(tmp_path):
    run_main("studies.min_time_adaptive", "--pairs", "1", "--test-pairs", "1", "--axis-pairs", "1", "--axis", "2",
        "--jobs", "1", "--out", str(tmp_path))  # fmt: skip
    text = page(tmp_path, "min_time_adaptive")
    assert "| 20 | 40 |" in text and "| time_optimal_adaptive |" in text and "| 2 | +" in text
    assert "With friction, time_optimal_adaptive's mean gap" in text and "| a 2 kg payload |" in text
    assert "| a 1-step action delay |" in text
