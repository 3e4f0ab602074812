"""studies/adaptive_friction runs end to end on a tiny budget (its figures are not tested)."""

import pytest
from study_runs import page, run_module

pytestmark = pytest.mark.heavy  # scripts in subprocesses, seconds each


def test_adaptive_friction(tmp_path):
    run_module("studies.adaptive_friction", "--scales", "0", "1", "--laps", "0.2", "--out", str(tmp_path))
    text = page(tmp_path, "adaptive")
    assert "| 1 | elbow |" in text and "| 0 | " in text
    assert "| friction shape | " in text and "unexplained by the estimate" in text
    assert (tmp_path / "adaptive_convergence.png").stat().st_size > 10_000
