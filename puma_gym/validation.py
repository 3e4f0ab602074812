"""Argument checks every layer shares, so that each error names the argument and its range.

A bool is never accepted as a number (``True`` is an ``int`` in Python, but never a meant value).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

_REAL_TYPES = (int, float, np.integer, np.floating)
_INTEGER_TYPES = (int, np.integer)


def is_real(value: object) -> bool:
    """Whether ``value`` is a Python or numpy real scalar other than a bool (finite or not)."""
    return isinstance(value, _REAL_TYPES) and not isinstance(value, bool)


def is_integer(value: object) -> bool:
    """Whether ``value`` is a Python or numpy integer other than a bool."""
    return isinstance(value, _INTEGER_TYPES) and not isinstance(value, bool)


def check_count(value: object, name: str, minimum: int = 1) -> int:
    """``value`` as an int >= ``minimum``, or a ValueError naming ``name`` and the range."""
    if not (is_integer(value) and value >= minimum):
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def check_finite(value: object, name: str) -> float:
    """``value`` as a finite float, or a ValueError naming ``name``."""
    if not is_real(value):
        raise ValueError(f"{name} must be a number, got {value!r}")
    number = float(value)
    if not math.isfinite(number):
        raise ValueError(f"{name} must be finite, got {number}")
    return number


def check_positive(value: object, name: str) -> float:
    """``value`` as a finite float > 0, or a ValueError naming ``name``."""
    number = check_finite(value, name)
    if number <= 0.0:
        raise ValueError(f"{name} must be > 0, got {number}")
    return number


def check_number(value: object, name: str, *, minimum: float = 0.0, strict: bool = False) -> float:
    """A finite number >= ``minimum`` (> if ``strict``), or a ValueError naming ``name`` and the range."""
    if not is_real(value):
        raise ValueError(f"{name} must be a number, got {value!r}")
    number = float(value)
    ok = math.isfinite(number) and (number > minimum if strict else number >= minimum)
    if not ok:
        raise ValueError(f"{name} must be a finite number {'>' if strict else '>='} {minimum:g}, got {value!r}")
    return number


def check_vector(
    value: object,
    name: str,
    dim: int | None = None,
    *,
    low: float | None = None,
    high: float | None = None,
    strict_low: bool = False,
    unit: str = "",
) -> np.ndarray:
    """``value`` as a finite float64 array of shape (dim,) (any length if None), each entry within
    [low, high] (``strict_low``: > low) where given; else a ValueError naming ``name`` and the range."""
    array = np.asarray(value)
    if array.dtype.kind not in "iuf":
        raise ValueError(f"{name} must be real numbers, got dtype {array.dtype}")
    if array.ndim != 1 or (dim is not None and array.shape != (dim,)):
        expected = f"({dim},)" if dim is not None else "(n,)"
        raise ValueError(f"{name} must have shape {expected}, got shape {array.shape}")
    array = array.astype(np.float64)
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite, got {array}")
    _check_bounds(array, name, low, high, strict_low, unit)
    return array


def check_rows(value: object, name: str, width: int) -> tuple[np.ndarray, bool]:
    """``value`` of shape (width,) or (n, width), finite, as a float64 (n, width) array and whether it
    was a single row; else a ValueError naming ``name``. The batch form of ``check_vector``."""
    array = np.asarray(value)
    if array.dtype.kind not in "iuf" or array.ndim not in (1, 2) or array.shape[-1:] != (width,):
        raise ValueError(f"{name} must have shape ({width},) or (n, {width}), got {array.shape} {array.dtype}")
    array = array.astype(np.float64, copy=False)
    if not np.all(np.isfinite(array)):
        bad = np.flatnonzero(~np.all(np.isfinite(np.atleast_2d(array)), axis=1))
        raise ValueError(f"{name} must be finite" + (f" (rows {bad.tolist()} are not)" if array.ndim == 2 else ""))
    return np.atleast_2d(array), array.ndim == 1


def check_triple(value: object, name: str) -> list[float]:
    """``value`` as 3 finite Python floats, or a ValueError naming ``name``: the per-step fast path."""
    if type(value) is np.ndarray and value.shape == (3,) and value.dtype.kind in "fiu":
        values = [float(v) for v in value.tolist()]
        if math.isfinite(values[0]) and math.isfinite(values[1]) and math.isfinite(values[2]):
            return values
    return check_vector(value, name, 3).tolist()


def _check_bounds(array: np.ndarray, name: str, low, high, strict_low: bool, unit: str) -> None:
    below = (array <= low if strict_low else array < low) if low is not None else np.zeros(array.shape, bool)
    above = array > high if high is not None else np.zeros(array.shape, bool)
    if np.any(below | above):
        if high is None:
            wanted = f"{'>' if strict_low else '>='} {low:g}"
        elif low is None:
            wanted = f"<= {high:g}"
        else:
            wanted = f"in {'(' if strict_low else '['}{low:g}, {high:g}]"
        raise ValueError(f"{name} must be finite numbers {wanted}{' ' + unit if unit else ''}, got {array.tolist()}")


@dataclass(frozen=True)
class Interval:
    """The accepted range of a numeric argument, stated once and used for the check and the docs.

    ``str(Interval(0, 10, "kg"))`` is "[0, 10] kg"; ``open_low`` excludes the lower end
    ("(0, 1] m"); ``integer`` accepts integers only (a bool is never a number).
    """

    low: float
    high: float
    unit: str = ""
    open_low: bool = False
    integer: bool = False

    def __str__(self) -> str:
        text = f"{'(' if self.open_low else '['}{self.low:g}, {self.high:g}]"
        return f"{text} {self.unit}" if self.unit else text

    def contains(self, value: float) -> bool:
        above = value > self.low if self.open_low else value >= self.low
        return above and value <= self.high

    def check(self, value: object, name: str) -> float | int:
        """``value`` (float, or int if ``integer``) if it lies in the interval, else a ValueError naming ``name``."""
        kind_ok = is_integer(value) if self.integer else is_real(value)
        if not kind_ok or not math.isfinite(value) or not self.contains(value):
            raise ValueError(f"{name} must be {'an integer' if self.integer else 'a number'} in {self}, got {value!r}")
        return int(value) if self.integer else float(value)
