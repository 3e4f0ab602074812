"""studies/compare_table runs end to end on a tiny budget (its figures are not tested)."""

import pytest
from study_runs import page, run_module

pytestmark = pytest.mark.heavy  # scripts in subprocesses, seconds each


def test_compare_table(tmp_path):
    run_module("studies.compare_table", "--max-steps", "20", "--jobs", "1", "--out", str(tmp_path))
    assert "| PumaCircle-v0 | friction | osc |" in page(tmp_path, "compare")
