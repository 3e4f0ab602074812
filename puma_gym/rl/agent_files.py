"""A saved agent's files: the SB3 zip and its sidecar JSON beside it (its sha256, env, base policy,
scale, ...). Free of torch and of the rest of the package, so that the rl registry can find a sidecar without
importing torch."""

from __future__ import annotations

from pathlib import Path

SIDECAR_SUFFIX = ".json"


def sidecar_path(model: str | Path) -> Path:
    """The sidecar JSON of the model zip ``model``: the same path with ``SIDECAR_SUFFIX``."""
    return Path(model).with_suffix(SIDECAR_SUFFIX)
