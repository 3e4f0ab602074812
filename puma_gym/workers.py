"""Worker processes for the rollouts, the sweeps, the trainings and the goal bank: started fresh.

A forked worker inherits this process's memory but not its threads. A thread pool started here
before the fork (MuJoCo's ``mujoco.batch.Batch``, torch's) is then a husk in the child: using or
destroying it deadlocks the worker (a hung or ``BrokenProcessPool`` run in the parent), and Python
3.12 warns at every fork of a threaded process. So every pool spawns its workers: a fresh
interpreter that imports what it runs, and the script that started it (``if __name__ ==
"__main__":`` keeps a script's work out of its workers). ``puma_gym.baselines.policy_workers`` adds
what a fresh interpreter does not know: the policies this process registered.
"""

from __future__ import annotations

import contextlib
import multiprocessing
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool

from puma_gym.validation import check_count

WORKER_DIED = (
    "a worker process died before finishing its work (its error is printed above). The workers are "
    'spawned and import the script that started them: start the work under `if __name__ == "__main__":`, '
    "register policies they can unpickle, or run with jobs=1"
)


@contextlib.contextmanager
def fresh_pool(
    jobs: int, initializer: Callable[..., None] | None = None, initargs: tuple = ()
) -> Iterator[ProcessPoolExecutor]:
    """A pool of ``jobs`` spawned worker processes, each running ``initializer(*initargs)`` first,
    shut down on leaving the ``with`` block.

    Raises:
        ValueError: for a bad ``jobs``, or when a worker dies (``WORKER_DIED``).
    """
    pool = ProcessPoolExecutor(
        max_workers=check_count(jobs, "jobs"),
        mp_context=multiprocessing.get_context("spawn"),
        initializer=initializer,
        initargs=initargs,
    )
    try:
        with pool:
            yield pool
    except BrokenProcessPool as error:
        raise ValueError(WORKER_DIED) from error
