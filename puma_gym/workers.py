"""Worker processes for the rollouts, the sweeps, the trainings and the goal bank: started fresh.

A forked worker inherits this process's memory but not its threads. A thread pool started here
before the fork (MuJoCo's ``mujoco.batch.Batch``, torch's) is then a husk in the child: using or
destroying it deadlocks the worker (a hung or ``BrokenProcessPool`` run in the parent), and Python
3.12 warns at every fork of a threaded process. So every pool spawns its workers: a fresh
interpreter that imports what it runs. ``puma_gym.baselines.policy_workers`` adds what a fresh
interpreter does not know: the policies this process registered.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor

from puma_gym.validation import check_count


def fresh_pool(jobs: int, initializer: Callable[..., None] | None = None, initargs: tuple = ()) -> ProcessPoolExecutor:
    """A pool of ``jobs`` spawned worker processes, each running ``initializer(*initargs)`` first."""
    return ProcessPoolExecutor(
        max_workers=check_count(jobs, "jobs"),
        mp_context=multiprocessing.get_context("spawn"),
        initializer=initializer,
        initargs=initargs,
    )
