"""Command-line options from dataclasses: each field is one flag, typed and documented once.

As CleanRL's ``Args``: a run's options are one dataclass (``CompareConfig``, ``TrainConfig``, ...),
and ``add_options`` turns its fields into argparse flags, so no option is typed twice. A field's
help is ``option(default, "help")``'s; a bool that defaults to True becomes ``--no-<name>``.
"""

from __future__ import annotations

import argparse
import dataclasses
import types
import typing
from collections.abc import Sequence
from typing import Any, TypeVar

Config = TypeVar("Config")


def option(default: Any, help: str, *, flag: str | None = None, cli: bool = True, factory: bool = False) -> Any:
    """A dataclass field with its command-line help; ``flag`` overrides the flag's name, ``cli=False``
    keeps it off the command line, ``factory`` makes ``default`` a default factory (for lists)."""
    metadata = {"help": help, "flag": flag, "cli": cli}
    if factory:
        return dataclasses.field(default_factory=default, metadata=metadata)
    return dataclasses.field(default=default, metadata=metadata)


def _base_type(annotation: Any) -> tuple[Any, bool, bool]:
    """(element type, optional, sequence) of a field annotation like ``int | None`` or ``list[str]``."""
    optional = False
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        members = [a for a in typing.get_args(annotation) if a is not type(None)]
        optional = len(members) < len(typing.get_args(annotation))
        annotation = members[0]
        origin = typing.get_origin(annotation)
    if origin in (list, tuple):
        return typing.get_args(annotation)[0], optional, True
    return annotation, optional, False


def add_options(parser: argparse.ArgumentParser, config_type: type) -> None:
    """One flag per field of the dataclass ``config_type`` (``--field-name``), with its type and help."""
    hints = typing.get_type_hints(config_type)
    for field in dataclasses.fields(config_type):
        metadata = field.metadata
        if not metadata.get("cli", True):
            continue
        default = field.default if field.default is not dataclasses.MISSING else field.default_factory()
        kind, _, sequence = _base_type(hints[field.name])
        flag = metadata.get("flag") or "--" + field.name.replace("_", "-")
        text = metadata.get("help", "")
        if kind is bool:
            if default:
                parser.add_argument(
                    "--no-" + flag[2:], dest=field.name, action="store_false", help=text or f"not {field.name}"
                )
            else:
                parser.add_argument(flag, dest=field.name, action="store_true", help=text)
            continue
        shown = " ".join(map(str, default)) if sequence and default is not None else default
        parser.add_argument(
            flag,
            dest=field.name,
            type=kind,
            nargs="+" if sequence else None,
            default=default,
            help=text if default is None else (f"{text} (default: {shown})" if text else f"default: {shown}"),
        )


def from_namespace(config_type: type[Config], namespace: argparse.Namespace) -> Config:
    """The dataclass ``config_type`` from the parsed flags (fields off the command line keep their defaults)."""
    hints = typing.get_type_hints(config_type)
    values = {}
    for field in dataclasses.fields(config_type):
        if field.metadata.get("cli", True) and hasattr(namespace, field.name):
            value = getattr(namespace, field.name)
            if typing.get_origin(_strip_optional(hints[field.name])) is tuple and value is not None:
                value = tuple(value)
            values[field.name] = value
    return config_type(**values)


def _strip_optional(annotation: Any) -> Any:
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        members = [a for a in typing.get_args(annotation) if a is not type(None)]
        return members[0]
    return annotation


def parse(config_type: type[Config], argv: Sequence[str] | None = None, description: str | None = None) -> Config:
    """Parse ``argv`` into ``config_type``: what a script's main does (the benchmarks use it)."""
    parser = argparse.ArgumentParser(description=description, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_options(parser, config_type)
    return from_namespace(config_type, parser.parse_args(argv))
