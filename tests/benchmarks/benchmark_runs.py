"""What the benchmarks' smoke tests share: run a script from the repository's root, read the page it wrote.

Each writes its results page into a temporary folder here; only a full run writes docs/results/.
"""

import subprocess
import sys
from pathlib import Path

from benchmarks import pages

ROOT = Path(__file__).resolve().parents[2]


def run(script, *args, folder="benchmarks"):
    # A benchmark runs from the repository's root as a module of the benchmarks package, an experiment as
    # a file (so does a benchmark that still imports _common as a file's neighbour).
    path = ROOT / folder / script
    module = folder == "benchmarks" and "from _common import" not in path.read_text()
    command = ["-m", f"benchmarks.{path.stem}"] if module else [str(path)]
    result = subprocess.run([sys.executable, *command, *args], capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert result.returncode == 0, result.stderr[-2000:]
    return result.stdout


def page(tmp_path, name):
    path = tmp_path / f"{name}.md"
    text = path.read_text()
    assert text.startswith("## ") and "\nMeasured " in text and "\nHeadline: " in text
    if path.with_suffix(".json").is_file():  # a page written from its records is their render
        assert pages.page_problems(path) == []
    return text
