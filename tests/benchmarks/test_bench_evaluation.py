"""benchmarks/bench_evaluation.py runs end to end on a tiny budget (its figures are not tested)."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.heavy
def test_the_evaluation_benchmark_writes_its_page(tmp_path):
    command = [sys.executable, "-m", "benchmarks.bench_evaluation", "--compare-runs", "0", "--references", "8"]
    command += ["--alone", "4"]
    command += ["--out", str(tmp_path)]
    result = subprocess.run(command, capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert result.returncode == 0, result.stderr[-2000:]
    page = (tmp_path / "evaluation.md").read_text()
    assert page.startswith("## Evaluation engine") and "\nMeasured " in page and "\nHeadline: " in page
    assert "8 PumaTrack-v0 test references" in page and "speed-up of the batches" in page
    records = json.loads((tmp_path / "evaluation.json").read_text())["records"]["batches"]
    assert len(records["batch"]["rms_error"]) == 8 and len(records["alone"]["rms_error"]) == 4
    # The batches' episodes are the ones one by one: the same errors, to round-off.
    assert records["batch"]["rms_error"][:4] == pytest.approx(records["alone"]["rms_error"], rel=1e-9)
