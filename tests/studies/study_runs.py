"""What the studies' smoke tests share: run a study from the repository's root, read the page it wrote.

Each writes its results page into a temporary folder here; only a full run writes docs/results/.
"""

from pathlib import Path

from in_process import run_main

from benchmarks import pages

ROOT = Path(__file__).resolve().parents[2]


def run_module(module, *args):
    # A study runs as a module of the studies package (python -m studies.<name>), here in this process.
    return run_main(module, *args)


def page(tmp_path, name):
    path = tmp_path / f"{name}.md"
    text = path.read_text()
    assert text.startswith("## ") and "\nMeasured " in text and "\nHeadline: " in text
    if path.with_suffix(".json").is_file():  # a page written from its records is their render
        assert pages.page_problems(path) == []
    return text
