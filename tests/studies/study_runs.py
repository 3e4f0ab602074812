"""What the studies' smoke tests share: run a study from the repository's root, read the page it wrote.

Each writes its results page into a temporary folder here; only a full run writes docs/results/.
"""

import subprocess
import sys
from pathlib import Path

from benchmarks import pages

ROOT = Path(__file__).resolve().parents[2]


def run_module(module, *args):
    # A study runs from the repository's root as a module of the studies package.
    command = [sys.executable, "-m", module, *args]
    result = subprocess.run(command, capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert result.returncode == 0, result.stderr[-2000:]
    return result.stdout


def page(tmp_path, name):
    path = tmp_path / f"{name}.md"
    text = path.read_text()
    assert text.startswith("## ") and "\nMeasured " in text and "\nHeadline: " in text
    if path.with_suffix(".json").is_file():  # a page written from its records is their render
        assert pages.page_problems(path) == []
    return text
