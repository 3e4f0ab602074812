"""The scorecard's JSON schema (``scorecard.schema.json``, shipped with the package) and a validator.

The validator is a small, hand-written subset of JSON Schema (draft 2020-12): the keywords the
scorecard's schema uses (type, const, enum, properties, required, additionalProperties, items,
minItems, minimum, maximum, pattern, anyOf, allOf, if/then, local $ref), so the core package needs
no JSON Schema library. An unknown keyword is an error, not silently ignored: the schema cannot
grow a rule this validator would skip. The tests hold it to ``jsonschema`` on valid and broken
scorecards.
"""

from __future__ import annotations

import functools
import json
import re
from pathlib import Path
from typing import Any

SCHEMA_PATH = Path(__file__).resolve().parent / "scorecard.schema.json"
SCHEMA_VERSION = 2

_TYPES = {
    "object": lambda v: isinstance(v, dict),
    "array": lambda v: isinstance(v, list),
    "string": lambda v: isinstance(v, str),
    "boolean": lambda v: isinstance(v, bool),
    "null": lambda v: v is None,
    # JSON has one number type; a bool is not one (Python's bool is an int).
    "integer": lambda v: isinstance(v, int) and not isinstance(v, bool),
    "number": lambda v: isinstance(v, (int, float)) and not isinstance(v, bool),
}
_ANNOTATIONS = {"$schema", "title", "description", "$defs"}


@functools.cache
def scorecard_schema() -> dict[str, Any]:
    """The scorecard's JSON schema, as shipped."""
    return json.loads(SCHEMA_PATH.read_text())


def validate(instance: Any, schema: dict[str, Any] | None = None) -> None:
    """Raise a ValueError naming the first place where ``instance`` breaks ``schema`` (default: the scorecard's)."""
    root = scorecard_schema() if schema is None else schema
    error = _error(instance, root, root, "$")
    if error is not None:
        raise ValueError(f"the scorecard does not follow its schema: {error}")


def is_valid(instance: Any, schema: dict[str, Any] | None = None) -> bool:
    try:
        validate(instance, schema)
    except ValueError:
        return False
    return True


def _resolve(reference: str, root: dict[str, Any]) -> dict[str, Any]:
    if not reference.startswith("#/"):
        raise ValueError(f"only local references are supported, got {reference!r}")
    node: Any = root
    for part in reference[2:].split("/"):
        node = node[part]
    return node


def _error(value: Any, schema: dict[str, Any] | bool, root: dict[str, Any], path: str) -> str | None:
    """The first violation of ``schema`` by ``value`` at ``path``, or None."""
    if schema is True or schema == {}:
        return None
    if schema is False:
        return f"{path} is not allowed"
    unknown = set(schema) - _ANNOTATIONS - set(_KEYWORDS)
    if unknown:
        raise ValueError(f"the schema uses keywords this validator does not implement: {sorted(unknown)}")
    for keyword in _ORDER:
        if keyword in schema:
            error = _KEYWORDS[keyword](value, schema, root, path)
            if error is not None:
                return error
    return None


def _type(value, schema, root, path):
    kinds = schema["type"] if isinstance(schema["type"], list) else [schema["type"]]
    if not any(_TYPES[kind](value) for kind in kinds):
        return f"{path} must be of type {' or '.join(kinds)}, got {value!r}"
    return None


def _const(value, schema, root, path):
    return None if _same(value, schema["const"]) else f"{path} must be {schema['const']!r}, got {value!r}"


def _enum(value, schema, root, path):
    if any(_same(value, option) for option in schema["enum"]):
        return None
    return f"{path} must be one of {schema['enum']}, got {value!r}"


def _same(a: Any, b: Any) -> bool:
    # JSON equality: true is not 1.
    return type(a) is type(b) and a == b if isinstance(a, bool) or isinstance(b, bool) else a == b


def _required(value, schema, root, path):
    if isinstance(value, dict):
        missing = [key for key in schema["required"] if key not in value]
        if missing:
            return f"{path} lacks {missing}"
    return None


def _properties(value, schema, root, path):
    if isinstance(value, dict):
        for key, sub in schema["properties"].items():
            if key in value:
                error = _error(value[key], sub, root, f"{path}.{key}")
                if error is not None:
                    return error
    return None


def _additional(value, schema, root, path):
    if isinstance(value, dict):
        extra = schema["additionalProperties"]
        for key in value:
            if key in schema.get("properties", {}):
                continue
            if extra is False:
                return f"{path} has the unexpected entry {key!r}"
            error = _error(value[key], extra, root, f"{path}.{key}")
            if error is not None:
                return error
    return None


def _items(value, schema, root, path):
    if isinstance(value, list):
        for k, item in enumerate(value):
            error = _error(item, schema["items"], root, f"{path}[{k}]")
            if error is not None:
                return error
    return None


def _min_items(value, schema, root, path):
    if isinstance(value, list) and len(value) < schema["minItems"]:
        return f"{path} must hold at least {schema['minItems']} items, got {len(value)}"
    return None


def _bound(value, schema, root, path, keyword, holds):
    if _TYPES["number"](value) and not holds(value, schema[keyword]):
        return f"{path} must be {'>=' if keyword == 'minimum' else '<='} {schema[keyword]}, got {value!r}"
    return None


def _pattern(value, schema, root, path):
    if isinstance(value, str) and re.search(schema["pattern"], value) is None:
        return f"{path} must match {schema['pattern']!r}, got {value!r}"
    return None


def _any_of(value, schema, root, path):
    if any(_error(value, sub, root, path) is None for sub in schema["anyOf"]):
        return None
    return f"{path} matches none of its allowed forms, got {value!r}"


def _all_of(value, schema, root, path):
    for sub in schema["allOf"]:
        error = _error(value, sub, root, path)
        if error is not None:
            return error
    return None


def _if(value, schema, root, path):
    branch = "then" if _error(value, schema["if"], root, path) is None else "else"
    return _error(value, schema[branch], root, path) if branch in schema else None


def _ref(value, schema, root, path):
    return _error(value, _resolve(schema["$ref"], root), root, path)


_KEYWORDS = {
    "type": _type,
    "const": _const,
    "enum": _enum,
    "required": _required,
    "properties": _properties,
    "additionalProperties": _additional,
    "items": _items,
    "minItems": _min_items,
    "minimum": lambda v, s, r, p: _bound(v, s, r, p, "minimum", lambda a, b: a >= b),
    "maximum": lambda v, s, r, p: _bound(v, s, r, p, "maximum", lambda a, b: a <= b),
    "pattern": _pattern,
    "anyOf": _any_of,
    "allOf": _all_of,
    "if": _if,
    "then": lambda v, s, r, p: None,  # read by "if"
    "else": lambda v, s, r, p: None,  # read by "if"
    "$ref": _ref,
}
_ORDER = tuple(_KEYWORDS)
