"""How a task documents itself: the prose and the Arguments rows the env pages are generated from."""

from __future__ import annotations

import inspect
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field


@dataclass(frozen=True)
class Argument:
    """One row of an Arguments table: the kwarg, its type, what it accepts and what it does."""

    name: str
    kind: str
    accepts: str
    meaning: str


@dataclass(frozen=True)
class TaskDoc:
    """A task's part of its env page (Gymnasium's MuJoCo v5 layout); the env adds the common parts."""

    summary: str
    description: str
    starting_state: str
    success: str
    length: str
    arguments: tuple[Argument, ...]
    notes: str = ""
    # The env's common arguments this task refuses away from their default: name -> why.
    refused: dict[str, str] = field(default_factory=dict)


def defaults_of(function: Callable) -> dict[str, object]:
    """The keyword defaults of ``function``'s signature."""
    return {
        name: parameter.default
        for name, parameter in inspect.signature(function).parameters.items()
        if parameter.default is not inspect.Parameter.empty
    }


def arguments_table(arguments: Sequence[Argument], defaults: dict[str, object]) -> str:
    """The Markdown Arguments table of ``arguments`` with each default from ``defaults``."""
    lines = ["| Parameter | Type | Default | Accepts | Description |", "|---|---|---|---|---|"]
    for argument in arguments:
        default = defaults[argument.name]
        lines.append(
            f"| `{argument.name}` | {argument.kind} | `{default!r}` | {argument.accepts} | {argument.meaning} |"
        )
    return "\n".join(lines)
