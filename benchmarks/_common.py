"""What the benchmark scripts share: dataclass options on the command line, per-call timing, results pages."""

from __future__ import annotations

import argparse
import os
import platform
import timeit
from collections.abc import Callable
from datetime import date
from importlib import metadata
from pathlib import Path
from typing import TypeVar

Options = TypeVar("Options")


def parse_options(options_type: type[Options], description: str | None) -> Options:
    """``options_type`` (a dataclass with defaults) from ``--field-name`` flags.

    A bool field becomes a switch (its default must be False), a list field takes one or more
    values of its first default's type, any other field one value of its default's type.
    """
    parser = argparse.ArgumentParser(description=description, formatter_class=argparse.RawDescriptionHelpFormatter)
    for name, default in vars(options_type()).items():
        flag = "--" + name.replace("_", "-")
        if isinstance(default, bool):
            parser.add_argument(flag, dest=name, action="store_true")
        elif isinstance(default, list):
            parser.add_argument(flag, dest=name, type=type(default[0]), nargs="+", default=default)
        else:
            parser.add_argument(flag, dest=name, type=type(default), default=default)
    return options_type(**vars(parser.parse_args()))


def per_call_us(function: Callable[[], object], number: int, repeat: int) -> float:
    """Microseconds per call: the minimum over ``repeat`` timings of ``number`` calls (the least disturbed)."""
    return min(timeit.repeat(function, number=number, repeat=repeat)) / number * 1e6


RESULTS_DIR = Path(__file__).resolve().parents[1] / "docs" / "results"


def machine() -> str:
    """This machine, as a results table states it: CPU, cores, OS, Python and the key libraries."""
    cpu = platform.processor() or "unknown CPU"
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.is_file():
        names = [line.split(":", 1)[1].strip() for line in cpuinfo.read_text().splitlines() if "model name" in line]
        cpu = names[0] if names else cpu
    installed = {d.metadata["Name"].lower() for d in metadata.distributions()}
    versions = [f"{name} {metadata.version(name)}" for name in ("numpy", "mujoco", "gymnasium") if name in installed]
    return (
        f"{cpu}, {os.cpu_count()} cores, {platform.system()} {platform.machine()}, Python {platform.python_version()}, "
        + ", ".join(versions)
    )


def write_results(name: str, title: str, body: str, out: Path | None = None) -> Path:
    """Write ``body`` (Markdown) as ``docs/results/<name>.md`` under a heading with the date and machine.

    The page is what the docs include; it is only ever written by the script that measured it.
    """
    folder = RESULTS_DIR if out is None else Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.md"
    header = f"## {title}\n\nMeasured {date.today().isoformat()} on {machine()}.\n\n"
    path.write_text(header + body.rstrip() + "\n")
    return path
