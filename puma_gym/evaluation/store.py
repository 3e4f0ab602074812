"""The results store: an SQLite database with one row per episode record, committed record by record.

One table, ``episodes``: ``key`` (text primary key, the hash of the episode and the policy,
``record_key``), ``status`` (``done`` or ``failed``), the condition (its label: a name of
``CONDITIONS``, or a sweep's JSON of env kwargs), task, policy, reset seed, the bank's episode
index, the policy's training seed, one column per metric of ``summaries.METRICS``, the unit, the
wall time, the worker and, for a failed episode, its traceback. A run that is killed and started
again runs only the episodes that are not done; an episode is never written twice.
"""

from __future__ import annotations

import csv
import hashlib
import json
import sqlite3
from pathlib import Path
from typing import Any

import puma_gym
from puma_gym.evaluation.protocols import EpisodeSpec
from puma_gym.evaluation.summaries import METRICS

IDENTITY = ("condition", "task", "policy", "seed", "index", "policy_seed")
COLUMNS = ("key", "status", *IDENTITY, *METRICS, "unit", "wall_time", "worker", "error")
_TYPES = {"key": "TEXT PRIMARY KEY", "status": "TEXT NOT NULL"}
_TEXT = {"condition", "task", "policy", "unit", "worker", "error"}
_INTEGER = {"seed", "index", "policy_seed", "diverged", "steps", "steps_after_start", "saturated_steps",
            "joint_limit_steps", "fallbacks"}  # fmt: skip
_QUOTED = {"index": '"index"'}  # an SQL keyword


def record_key(spec: EpisodeSpec, policy: dict[str, Any], policy_seed: int | None = None) -> str:
    """The hex sha256 of the episode ``spec``, the policy (its scorecard entry), its training seed and
    the package version: a rerun finds what it has done, a new version of the package runs it anew."""
    identity = {**spec.describe(), "policy": policy, "policy_seed": policy_seed, "version": puma_gym.__version__}
    return hashlib.sha256(json.dumps(identity, sort_keys=True).encode()).hexdigest()


def check_writable(path: str | Path) -> Path:
    """``path`` as a store that can be written (its folder made), or a ValueError saying why not."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with sqlite3.connect(path) as connection:
            connection.execute("CREATE TABLE IF NOT EXISTS _probe (x)")
            connection.execute("DROP TABLE _probe")
    except (OSError, sqlite3.Error) as error:
        raise ValueError(f"store must be a writable SQLite file, {str(path)!r} is not: {error}") from None
    return path


def _column(name: str) -> str:
    return _QUOTED.get(name, name)


class Store:
    """The ``episodes`` table of one SQLite file (WAL journal: a kill never leaves a half-written row)."""

    def __init__(self, path: str | Path) -> None:
        self.path = check_writable(path)
        self._connection = sqlite3.connect(self.path)
        self._connection.execute("PRAGMA journal_mode=WAL")
        kinds = {c: _TYPES.get(c, "TEXT" if c in _TEXT else "INTEGER" if c in _INTEGER else "REAL") for c in COLUMNS}
        columns = ", ".join(f"{_column(c)} {kinds[c]}" for c in COLUMNS)
        self._connection.execute(f"CREATE TABLE IF NOT EXISTS episodes ({columns})")
        # A store written by an older version lacks the metrics added since: add them (its rows keep NULL).
        present = {row[1] for row in self._connection.execute("PRAGMA table_info(episodes)")}
        for column in COLUMNS:
            if column not in present:
                self._connection.execute(f"ALTER TABLE episodes ADD COLUMN {_column(column)} {kinds[column]}")
        self._connection.commit()

    def done(self) -> set[str]:
        """Keys of the episodes done (a failed one runs again)."""
        return {row[0] for row in self._connection.execute("SELECT key FROM episodes WHERE status = 'done'")}

    def record(self, row: dict[str, Any]) -> None:
        """Write one episode's row (replacing an earlier failure of it) and commit."""
        values = [row.get(column) for column in COLUMNS]
        placeholders = ", ".join("?" for _ in COLUMNS)
        names = ", ".join(_column(c) for c in COLUMNS)
        with self._connection:
            self._connection.execute(f"INSERT OR REPLACE INTO episodes ({names}) VALUES ({placeholders})", values)

    def rows(self, status: str | None = None, keys: set[str] | None = None) -> list[dict[str, Any]]:
        """Every row (or those of ``status``, or of ``keys``), in the order of condition, task, policy,
        policy seed, index and seed."""
        query = f"SELECT {', '.join(_column(c) for c in COLUMNS)} FROM episodes"
        arguments: tuple = ()
        if status is not None:
            query, arguments = query + " WHERE status = ?", (status,)
        query += ' ORDER BY condition, task, policy, policy_seed, "index", seed'
        rows = [dict(zip(COLUMNS, values)) for values in self._connection.execute(query, arguments)]
        return rows if keys is None else [row for row in rows if row["key"] in keys]

    def export(self, kind: str, path: str | Path) -> Path:
        """Write the table as ``csv`` (the standard library) or ``parquet`` (pandas and pyarrow, only then imported)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        rows = self.rows()
        if kind == "csv":
            with path.open("w", newline="") as handle:
                writer = csv.DictWriter(handle, fieldnames=COLUMNS)
                writer.writeheader()
                writer.writerows(rows)
        elif kind == "parquet":
            try:
                import pandas as pd
            except ImportError as error:
                raise ValueError(
                    f"--export parquet needs pandas and pyarrow (pip install pandas pyarrow): {error}"
                ) from None
            pd.DataFrame(rows, columns=list(COLUMNS)).to_parquet(path)
        else:
            raise ValueError(f"export must be csv or parquet, got {kind!r}")
        return path

    def close(self) -> None:
        self._connection.close()
