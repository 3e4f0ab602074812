"""What the benchmark scripts share: dataclass options on the command line, and per-call timing."""

from __future__ import annotations

import argparse
import timeit
from collections.abc import Callable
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
