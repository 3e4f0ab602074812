"""What the benchmark scripts share: per-call timing, the machine line, and the results pages.

Each script measures, then ``write_results`` writes its table to ``docs/results/<name>.md`` under
the date and this machine, and its one-line headline into README.md between the markers
``<!-- results:<name> -->`` and ``<!-- /results:<name> -->``: the figures are only ever written by
the script that measured them (a test keeps README and pages in agreement).
"""

from __future__ import annotations

import csv
import os
import platform
import re
import timeit
from collections.abc import Callable
from datetime import date
from importlib import metadata
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS_DIR = ROOT / "docs" / "results"
README = ROOT / "README.md"
HEADLINE = "Headline: "


def per_call_us(function: Callable[[], object], number: int, repeat: int) -> float:
    """Microseconds per call: the minimum over ``repeat`` timings of ``number`` calls (the least disturbed)."""
    return min(timeit.repeat(function, number=number, repeat=repeat)) / number * 1e6


def machine() -> str:
    """This machine, as a results page states it: CPU, cores, OS, Python and the key libraries."""
    cpu = platform.processor() or "unknown CPU"
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.is_file():
        names = [line.split(":", 1)[1].strip() for line in cpuinfo.read_text().splitlines() if "model name" in line]
        cpu = names[0] if names else cpu
    installed = {d.metadata["Name"].lower() for d in metadata.distributions()}
    versions = [f"{name} {metadata.version(name)}" for name in ("numpy", "mujoco", "gymnasium") if name in installed]
    return (
        f"{cpu}, {os.cpu_count()} cores, {platform.system()} {platform.machine()}, "
        f"Python {platform.python_version()}, " + ", ".join(versions)
    )


def read_curve(path: str | Path) -> list[dict[str, str]]:
    """The rows of a learning curve CSV (``puma-gym train``'s learning_curve.csv), as strings."""
    with open(path) as handle:
        return list(csv.DictReader(handle))


def write_results(name: str, title: str, body: str, headline: str, out: str | Path | None = None) -> Path:
    """Write ``docs/results/<name>.md`` (or into ``out``) and, for docs/results, README's headline.

    ``headline`` is one sentence with the figures a reader needs first, the anchor beside them.
    """
    folder = RESULTS_DIR if not out else Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.md"
    stamp = f"Measured {date.today().isoformat()} on {machine()}."
    page = f"## {title}\n\n{stamp}\n\n{HEADLINE}{headline}\n\n{body.rstrip()}\n"
    if not out:  # README first: a page is never left without its headline
        update_readme(name, readme_line(name, headline))
    path.write_text(page)
    return path


def readme_line(name: str, headline: str) -> str:
    """What README.md shows between the ``results:<name>`` markers."""
    return f"{headline} ({date.today().isoformat()}, [details](docs/results/{name}.md))"


def update_readme(name: str, line: str) -> None:
    """Replace README's text between the ``results:<name>`` markers with ``line``."""
    text = README.read_text()
    pattern = re.compile(rf"(<!-- results:{name} -->)(.*?)(<!-- /results:{name} -->)", re.S)
    if not pattern.search(text):
        raise ValueError(f"README.md has no <!-- results:{name} --> ... <!-- /results:{name} --> block")
    README.write_text(pattern.sub(lambda m: f"{m.group(1)}{line}{m.group(3)}", text))
