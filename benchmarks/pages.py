"""Results pages tied to their data: a page is what its renderer computes from the raw records its script wrote.

A script measures, then calls ``write_page(name, title, records, renderer)``. The records (what it
measured, per episode or per timing, as JSON) go to ``<folder>/<name>.json`` beside the machine,
the versions and the date they were measured on; the page ``<folder>/<name>.md`` is
``render_page`` of that file: the title, the machine line, the headline and the body that
``renderer`` ("module:function", a pure function of the records returning (headline, body))
computes. README.md and docs/*.md quote a page's headline between ``<!-- results:<name> -->``
markers. ``page_problems`` recomputes a page and every block quoting it from the records; the
suite runs it on every page, so a hand edit of a page or of a block fails.

``python -m benchmarks.pages [name ...]`` renders pages again from the records they have (the
machine and date kept): after a renderer's wording changed, without measuring again.
"""

from __future__ import annotations

import importlib
import json
import math
import os
import platform
import re
from collections.abc import Callable, Iterable
from datetime import date
from importlib import metadata
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
RESULTS_DIR = ROOT / "docs" / "results"
README = ROOT / "README.md"
HEADLINE = "Headline: "
# The libraries a page's figures depend on, named on every page (those installed).
VERSIONED = ("numpy", "mujoco", "gymnasium", "casadi", "torch", "stable-baselines3")

Renderer = Callable[[dict[str, Any]], tuple[str, str]]


def machine_record() -> dict[str, Any]:
    """This machine as a page states it: CPU, cores, OS, Python, the libraries' versions and today's date."""
    cpu = platform.processor() or "unknown CPU"
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.is_file():
        names = [line.split(":", 1)[1].strip() for line in cpuinfo.read_text().splitlines() if "model name" in line]
        cpu = names[0] if names else cpu
    installed = {_normalized(d.metadata["Name"]) for d in metadata.distributions()}
    return {
        "date": date.today().isoformat(),
        "cpu": cpu,
        "cores": os.cpu_count(),
        "os": f"{platform.system()} {platform.machine()}",
        "python": platform.python_version(),
        "versions": {name: metadata.version(name) for name in VERSIONED if _normalized(name) in installed},
        # What else the machine was running: timings on a loaded shared machine are slower, so say so.
        "load_average": round(os.getloadavg()[0], 1) if hasattr(os, "getloadavg") else None,
    }


def _normalized(name: str) -> str:
    """A distribution's name as PEP 503 compares them ("stable_baselines3" is "stable-baselines3")."""
    return re.sub(r"[-_.]+", "-", name).lower()


def machine_line(machine: dict[str, Any]) -> str:
    """``machine_record`` as the sentence under a page's title."""
    versions = ", ".join(f"{name} {version}" for name, version in machine["versions"].items())
    load = machine.get("load_average")
    busy = f" (load average {load:g} as the run started)" if load is not None else ""
    return (
        f"Measured {machine['date']} on {machine['cpu']}, {machine['cores']} cores{busy}, {machine['os']}, "
        f"Python {machine['python']}, {versions}."
    )


def renderer_named(name: str) -> Renderer:
    """The function ``"package.module:function"`` names (imported from the repository's root)."""
    module, _, function = name.partition(":")
    if not function:
        raise ValueError(f"renderer must be 'module:function', got {name!r}")
    return getattr(importlib.import_module(module), function)


def render_page(document: dict[str, Any]) -> tuple[str, str]:
    """(page, headline) of a records file's content: its renderer run on its records."""
    headline, body = renderer_named(document["renderer"])(document["records"])
    stamp = machine_line(document["measured"])
    page = f"## {document['title']}\n\n{stamp}\n\n{HEADLINE}{headline}\n\n{body.rstrip()}\n"
    return page, headline


def jsonable(value: Any) -> Any:
    """``value`` as records hold it: numpy scalars and arrays as Python numbers and lists, tuples as lists,
    an infinity as the string "inf" or "-inf" (a scorecard's convention: a failure's gap is inf); a NaN
    is left for ``write_page`` to refuse."""
    if hasattr(value, "tolist") and not isinstance(value, str):  # numpy scalars and arrays
        value = value.tolist()
    if isinstance(value, float) and math.isinf(value):
        return "inf" if value > 0 else "-inf"
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    return value


def figure(value: float | str | None) -> float | None:
    """A number of the records as a float: ``jsonable``'s "inf" and "-inf" read back (None stays None)."""
    if value is None:
        return None
    return {"inf": math.inf, "-inf": -math.inf}.get(value, value) if isinstance(value, str) else float(value)


def _strict(value: Any) -> Any:
    """``value`` with every non-finite float refused: records are strict JSON (a NaN is a bug, not a figure)."""
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError(f"a record holds the non-finite number {value!r}: write it as null or a string")
    if isinstance(value, dict):
        return {str(k): _strict(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_strict(v) for v in value]
    return value


def write_page(
    name: str,
    title: str,
    records: dict[str, Any],
    renderer: str,
    folder: str | Path | None = None,
    measured: dict[str, Any] | None = None,
    root: Path = ROOT,
) -> Path:
    """Write ``<folder>/<name>.json`` (the records, the machine, the renderer) and the page
    ``<folder>/<name>.md`` rendered from it; in ``root``'s docs/results (the default folder) also
    every README/docs block of ``root`` that quotes it. ``measured`` (default: this machine, today)
    is when and where the records were measured: a page re-rendered from old records keeps theirs."""
    results = root / "docs" / "results"
    target = results if folder is None else Path(folder)
    target.mkdir(parents=True, exist_ok=True)
    document = {
        "name": name,
        "title": title,
        "renderer": renderer,
        "measured": measured or machine_record(),
        "records": _strict(records),
    }
    text = json.dumps(document, indent=1, sort_keys=True, allow_nan=False) + "\n"
    (target / f"{name}.json").write_text(text)
    page, headline = render_page(json.loads(text))  # rendered from what a test reads back
    path = target / f"{name}.md"
    path.write_text(page)
    if target.resolve() == results.resolve():
        update_blocks(name, headline, document["measured"]["date"], root)
    return path


def rerender(page: Path, root: Path = ROOT) -> Path:
    """``page`` rendered again from its records, with the machine and date they were measured on (and
    its blocks, for a page of ``root``'s docs/results): what a renderer's new wording makes of old data."""
    document = read_document(page)
    return write_page(document["name"], document["title"], document["records"], document["renderer"],
                      folder=page.parent, measured=document["measured"], root=root)  # fmt: skip


def read_document(page: Path) -> dict[str, Any]:
    """The records file beside ``page`` (``<name>.json``)."""
    return json.loads(page.with_suffix(".json").read_text())


def documents(root: Path = ROOT) -> list[Path]:
    """The pages that may quote a results page's headline: README.md and docs/*.md."""
    return [root / "README.md", *sorted((root / "docs").glob("*.md"))]


def block_line(name: str, headline: str, day: str, document: Path, results: Path = RESULTS_DIR) -> str:
    """What ``document`` shows between the ``results:<name>`` markers: the headline, its date, a link."""
    link = Path(os.path.relpath(results / f"{name}.md", document.parent)).as_posix()
    return f"{headline} ({day}, [details]({link}))"


def block_pattern(name: str) -> re.Pattern:
    return re.compile(rf"(<!-- results:{re.escape(name)} -->)(.*?)(<!-- /results:{re.escape(name)} -->)", re.S)


def update_blocks(name: str, headline: str, day: str, root: Path = ROOT) -> int:
    """Every document's ``results:<name>`` block set to ``block_line``; how many documents had one."""
    updated = 0
    for document in documents(root):
        text = document.read_text()
        pattern = block_pattern(name)
        if pattern.search(text):
            line = block_line(name, headline, day, document, root / "docs" / "results")
            document.write_text(pattern.sub(lambda m, line=line: f"{m.group(1)}{line}{m.group(3)}", text))
            updated += 1
    return updated


def page_problems(page: Path, quoting: Iterable[Path] = ()) -> list[str]:
    """What differs between ``page`` (and the blocks in ``quoting`` that quote it) and what its
    renderer computes from its records; empty when the page is its data's."""
    records = page.with_suffix(".json")
    if not records.is_file():
        return [f"{page.name}: no records file {records.name} beside it"]
    document = read_document(page)
    expected, headline = render_page(document)
    problems = [] if page.read_text() == expected else [f"{page.name}: differs from what its records render"]
    for quoted in quoting:
        for match in block_pattern(page.stem).finditer(quoted.read_text()):
            line = block_line(page.stem, headline, document["measured"]["date"], quoted, page.parent)
            if match.group(2) != line:
                problems.append(f"{quoted.name}: its results:{page.stem} block differs from {page.name}'s headline")
    return problems


def main(names: list[str]) -> None:
    """Render again the named pages of docs/results (default: every one that has records)."""
    chosen = [RESULTS_DIR / f"{name}.md" for name in names] or [
        page for page in sorted(RESULTS_DIR.glob("*.md")) if page.with_suffix(".json").is_file()
    ]
    for page in chosen:
        print(rerender(page))


if __name__ == "__main__":
    import sys

    main(sys.argv[1:])
