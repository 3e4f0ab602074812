"""studies/compare_table runs end to end on a tiny budget (its figures are not tested)."""

import pytest
from script_runs import page, run_main

pytestmark = pytest.mark.heavy  # scripts run end to end, seconds each


def test_compare_table(tmp_path):
    run_main("studies.compare_table", "--max-steps", "20", "--jobs", "1", "--out", str(tmp_path))
    assert "| PumaCircle-v0 | friction | osc |" in page(tmp_path, "compare")
