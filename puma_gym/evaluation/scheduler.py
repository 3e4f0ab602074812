"""Where the cells run: local worker processes (the default) or Ray tasks (an existing cluster, or a
local Ray instance). Each engine hands every finished cell's row to the store as it arrives, so a
killed sweep keeps all it finished; the cells are independent, so the engine changes nothing in them.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from concurrent.futures import as_completed
from typing import Any

from puma_gym.baselines.policy_workers import policy_payload, policy_pool, run_with_policies
from puma_gym.sweep.cells import evaluate
from puma_gym.sweep.spec import Cell

ENGINES = ("local", "ray")
Record = Callable[[dict[str, Any]], None]


def progress_bar(total: int, quiet: bool):
    """A tqdm bar of cells with the done and failed counts and the ETA (quiet when not on a terminal)."""
    from tqdm import tqdm

    return tqdm(total=total, unit="cell", desc="sweep", disable=quiet or not sys.stderr.isatty(), smoothing=0.05)


def run_local(cells: list[Cell], workers: int, record: Record, quiet: bool = False) -> None:
    """The cells on ``workers`` processes of this machine (one: in this process)."""
    with _Progress(len(cells), quiet) as bar:
        if workers == 1:
            for cell in cells:
                bar.add(record, evaluate(cell))
            return
        with policy_pool(workers, {cell.policy for cell in cells}) as pool:
            for future in as_completed([pool.submit(evaluate, cell) for cell in cells]):
                bar.add(record, future.result())


def run_ray(cells: list[Cell], workers: int, record: Record, address: str | None, quiet: bool = False) -> None:
    """The cells as Ray tasks: on the cluster at ``address``, or on a local Ray instance of ``workers`` CPUs.

    Raises:
        ValueError: when Ray is not installed (it is the ``ray`` extra) or the cluster cannot be reached.
    """
    try:
        import ray
    except ImportError as error:
        raise ValueError(f"--engine ray needs the ray extra (pip install -e '.[ray]'): {error}") from None
    # Before Ray starts: a policy the cells need that cannot be pickled is refused first.
    payload, removed = policy_payload({cell.policy for cell in cells})
    started_here = not ray.is_initialized()
    if started_here:
        try:
            if address:
                ray.init(address=address, log_to_driver=False)
            else:
                ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
        except (ConnectionError, RuntimeError, ValueError) as error:
            raise ValueError(f"cannot start Ray at {address or 'a local instance'}: {error}") from None
    # A lost worker's cell is retried, then recorded as failed; each task installs this process's policies.
    remote = ray.remote(max_retries=3)(run_with_policies)
    try:
        with _Progress(len(cells), quiet) as bar:
            shared = ray.put(payload)
            pending = {remote.remote(shared, removed, evaluate, cell): cell for cell in cells}
            while pending:
                finished, _ = ray.wait(list(pending), num_returns=1)
                for reference in finished:
                    cell = pending.pop(reference)
                    try:
                        row = ray.get(reference)
                    except Exception as error:  # the task could not be run (e.g. its worker was lost for good)
                        row = _lost(cell, error)
                    bar.add(record, row)
    finally:
        if started_here:
            ray.shutdown()


def _lost(cell: Cell, error: BaseException) -> dict[str, Any]:
    from puma_gym.sweep.cells import METRICS, _identity, cell_key

    return {
        "key": cell_key(cell),
        **_identity(cell),
        "status": "failed",
        **dict.fromkeys(METRICS),
        "error": f"{type(error).__name__}: {error}",
        "worker": "ray",
    }


class _Progress:
    """Counts done and failed cells on the progress bar while recording them."""

    def __init__(self, total: int, quiet: bool) -> None:
        self._bar = progress_bar(total, quiet)
        self.done = self.failed = 0

    def __enter__(self) -> _Progress:
        return self

    def __exit__(self, *exc: object) -> None:
        self._bar.close()

    def add(self, record: Record, row: dict[str, Any]) -> None:
        record(row)
        if row["status"] == "done":
            self.done += 1
        else:
            self.failed += 1
        self._bar.set_postfix(done=self.done, failed=self.failed, refresh=False)
        self._bar.update(1)
