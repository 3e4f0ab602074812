"""studies/adaptive_friction runs end to end on a tiny budget (its figures are not tested)."""

import pytest
from script_runs import page, run_main

pytestmark = pytest.mark.heavy  # scripts run end to end, seconds each


def test_adaptive_friction(tmp_path):
    run_main("studies.adaptive_friction", "--scales", "0", "1", "--laps", "0.2", "--out", str(tmp_path))
    text = page(tmp_path, "adaptive")
    assert "| 1 | elbow |" in text and "| 0 | " in text
    assert "| friction shape | " in text and "unexplained by the estimate" in text
    assert (tmp_path / "adaptive_convergence.png").stat().st_size > 10_000
