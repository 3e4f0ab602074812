"""Evaluating one cell: its episode, scored with the comparison's metrics, keyed by what defines it.

A cell's key is the sha256 of its full config (condition, task, policy, seed) and the package
version, so a rerun of the same sweep finds the cells it has already done, and a new version of
the package evaluates them anew. A cell is a pure function of its config: the same row on any
engine, worker or machine (wall time and worker aside).
"""

from __future__ import annotations

import hashlib
import json
import os
import socket
import time
import traceback
from typing import Any

import puma_gym
from puma_gym.compare.summaries import summarize
from puma_gym.rollout import run_episode
from puma_gym.sweep.spec import Cell

METRICS = (
    "rms_error",
    "max_error",
    "final_error",
    "success",
    "peak_torque_shoulder",
    "peak_torque_elbow",
    "peak_torque_wrist",
    "saturated_fraction",
    "effort",
    "diverged",
)


def cell_key(cell: Cell) -> str:
    """The hex sha256 of the cell's config and the package version."""
    config = {**cell.describe(), "version": puma_gym.__version__}
    return hashlib.sha256(json.dumps(config, sort_keys=True).encode()).hexdigest()


def evaluate(cell: Cell) -> dict[str, Any]:
    """Run the cell's episode; its row for the store: status done with the metrics, or failed with the traceback."""
    row: dict[str, Any] = {"key": cell_key(cell), **_identity(cell), "worker": f"{socket.gethostname()}:{os.getpid()}"}
    start = time.perf_counter()
    try:
        episode = run_episode(cell.task, cell.policy, cell.seed, env_kwargs=cell.kwargs)
        summary = summarize([episode])
        row.update(
            status="done",
            unit=summary.unit,
            rms_error=summary.rms_error,
            max_error=summary.max_error,
            final_error=summary.final_error,
            success=summary.success_rate,
            peak_torque_shoulder=summary.peak_torque[0],
            peak_torque_elbow=summary.peak_torque[1],
            peak_torque_wrist=summary.peak_torque[2],
            saturated_fraction=summary.saturated_fraction,
            effort=summary.effort,
            diverged=summary.diverged,
            error=None,
        )
    except Exception:  # recorded, and the sweep goes on
        row.update(status="failed", unit=None, error=traceback.format_exc(), **dict.fromkeys(METRICS))
    row["wall_time"] = time.perf_counter() - start
    return row


def _identity(cell: Cell) -> dict[str, Any]:
    return {
        "condition": json.dumps(cell.kwargs, sort_keys=True),
        "task": cell.task,
        "policy": cell.policy,
        "seed": cell.seed,
    }
