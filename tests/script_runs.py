"""What the smoke tests of the benchmarks and the studies share: running a script's ``python -m``
entry point inside the test's own process, and reading the page it wrote.

The smoke tests run each script end to end on a tiny budget; a fresh interpreter per script would pay
the imports of MuJoCo, CasADi, torch and stable-baselines3 again each time (seconds). Here the
script runs as ``__main__`` in this process (``runpy``, the way ``python -m`` runs it), with its
command line in ``sys.argv`` and its output captured, and everything it may leave behind is put back
afterwards: the registries it adds to (policies, tasks, protocols), the environment, the warning
filters, torch's thread count. Its C libraries compile unoptimised (the tests check what they
compute, not how fast). Each script writes its page into the test's temporary folder (``--out``);
only a full run writes docs/results/.
"""

from __future__ import annotations

import contextlib
import io
import os
import runpy
import sys
import warnings
from pathlib import Path

from benchmarks import pages
from puma_gym.baselines import POLICIES
from puma_gym.evaluation.protocols import PROTOCOLS
from puma_gym.planning import compiled
from puma_gym.tasks import TASKS

REGISTRIES = (POLICIES, TASKS, PROTOCOLS)
ROOT = Path(__file__).resolve().parents[1]


def run_main(module: str, *args: object) -> str:
    """Run ``python -m module args...`` here; its standard output. A non-zero exit fails the test."""
    saved = [dict(registry) for registry in REGISTRIES]
    argv, environment, flags = sys.argv, dict(os.environ), compiled.COMPILE_FLAGS
    # torch's threads as this process has them (a fresh import starts with one per core).
    threads = sys.modules["torch"].get_num_threads() if "torch" in sys.modules else os.cpu_count()
    sys.argv = [module, *(str(a) for a in args)]
    compiled.COMPILE_FLAGS = ("-fPIC", "-shared", "-O0")
    output = io.StringIO()
    try:
        with warnings.catch_warnings(), contextlib.redirect_stdout(output):
            try:
                runpy.run_module(module, run_name="__main__", alter_sys=True)
            except SystemExit as stop:
                said = output.getvalue()[-2000:]
                assert stop.code in (None, 0), f"python -m {module} exited with {stop.code}: {said}"
    finally:
        sys.argv, compiled.COMPILE_FLAGS = argv, flags
        os.environ.clear()
        os.environ.update(environment)
        for registry, before in zip(REGISTRIES, saved):
            registry.clear()
            registry.update(before)
        if "torch" in sys.modules:
            sys.modules["torch"].set_num_threads(threads)
    return output.getvalue()


def page(tmp_path: Path, name: str) -> str:
    """The page ``name`` a script wrote into ``tmp_path``, checked to be a page and, where it has
    records, their render."""
    path = tmp_path / f"{name}.md"
    text = path.read_text()
    assert text.startswith("## ") and "\nMeasured " in text and "\nHeadline: " in text
    if path.with_suffix(".json").is_file():
        assert pages.page_problems(path) == []
    return text
