"""The results store: an SQLite database with one row per cell, committed cell by cell.

One table, ``cells``: ``key`` (text primary key, the cell's hash), ``status`` (``done`` or
``failed``), the condition (JSON), task, policy and seed, one column per metric, the unit, the
wall time, the worker and, for a failed cell, its traceback. A sweep that is killed and started
again runs only the cells that are not done; a cell is never written twice.
"""

from __future__ import annotations

import csv
import sqlite3
from pathlib import Path
from typing import Any

from puma_gym.sweep.cells import METRICS

COLUMNS = ("key", "status", "condition", "task", "policy", "seed", *METRICS, "unit", "wall_time", "worker", "error")
_TYPES = {"key": "TEXT PRIMARY KEY", "status": "TEXT NOT NULL", "seed": "INTEGER", "diverged": "INTEGER"}
_TEXT = {"condition", "task", "policy", "unit", "worker", "error"}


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


class Store:
    """The ``cells`` table of one SQLite file (WAL journal: a kill never leaves a half-written row)."""

    def __init__(self, path: str | Path) -> None:
        self.path = check_writable(path)
        self._connection = sqlite3.connect(self.path)
        self._connection.execute("PRAGMA journal_mode=WAL")
        columns = ", ".join(f"{c} {_TYPES.get(c, 'TEXT' if c in _TEXT else 'REAL')}" for c in COLUMNS)
        self._connection.execute(f"CREATE TABLE IF NOT EXISTS cells ({columns})")
        self._connection.commit()

    def done(self) -> set[str]:
        """Keys of the cells done (a failed cell runs again)."""
        return {row[0] for row in self._connection.execute("SELECT key FROM cells WHERE status = 'done'")}

    def record(self, row: dict[str, Any]) -> None:
        """Write one cell's row (replacing an earlier failure of it) and commit."""
        values = [row.get(column) for column in COLUMNS]
        placeholders = ", ".join("?" for _ in COLUMNS)
        with self._connection:
            self._connection.execute(
                f"INSERT OR REPLACE INTO cells ({', '.join(COLUMNS)}) VALUES ({placeholders})", values
            )

    def rows(self, status: str | None = None) -> list[dict[str, Any]]:
        """Every row (or those of ``status``), in the order of condition, task, policy and seed."""
        query = f"SELECT {', '.join(COLUMNS)} FROM cells"
        arguments: tuple = ()
        if status is not None:
            query, arguments = query + " WHERE status = ?", (status,)
        query += " ORDER BY condition, task, policy, seed"
        return [dict(zip(COLUMNS, values)) for values in self._connection.execute(query, arguments)]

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
