"""benchmarks/bench_evaluation.py runs end to end on a tiny budget (its figures are not tested)."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.heavy
def test_the_evaluation_benchmark_writes_its_page(tmp_path):
    script = ROOT / "benchmarks" / "bench_evaluation.py"
    command = [sys.executable, str(script), "--compare-runs", "0", "--references", "8", "--alone", "4"]
    command += ["--out", str(tmp_path)]
    result = subprocess.run(command, capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert result.returncode == 0, result.stderr[-2000:]
    page = (tmp_path / "evaluation.md").read_text()
    assert page.startswith("## Evaluation engine") and "\nMeasured " in page and "\nHeadline: " in page
    assert "8 PumaTrack-v0 test references" in page and "speed-up of the batches" in page
