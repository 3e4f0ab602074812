"""Worker processes that know the policies registered here: for the comparison, the evaluation and
the sweeps (local or on Ray).

A spawned worker (``puma_gym.workers``) imports the package and so knows only the bundled
policies and the built-in ids. Each worker of ``policy_pool``, and each Ray task of a sweep, is
handed the policies this process registered, replaced or removed since it imported the package
(``register_policy``) and the tasks it registered (``puma_gym.registration.register_task``),
pickled with cloudpickle: a lambda or a class defined in a script by value, so that it travels
too; one imported from a module by reference (the workers import that module).
"""

from __future__ import annotations

import contextlib
import sys
import warnings
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import cloudpickle

from puma_gym.baselines.registry import BUNDLED_NAMES, POLICIES, policy_changes
from puma_gym.registration import register_task, task_changes
from puma_gym.workers import fresh_pool


def policy_payload(required: Iterable[str] = ()) -> tuple[bytes, tuple[str, ...], bytes]:
    """What a worker needs to make its ``POLICIES`` and its ids this process's: (the policies added or
    replaced, pickled; the bundled names removed; the tasks registered here, pickled).

    A policy added here that cannot be pickled is left out with a warning, unless its name is in
    ``required`` (the policies the work runs by name): one script-local registration that the
    workers cannot receive does not stop a comparison of other policies. A bundled name replaced
    by one that cannot be pickled is always refused: the workers would run the bundled policy under
    its name (a residual's base, say, built by name in the worker).

    Raises:
        ValueError: if a policy in ``required``, or a replaced bundled one, cannot be pickled
            (cloudpickle's reason in the message).
    """
    changed, removed = policy_changes()
    required, sent = set(required), {}
    for name, spec in changed.items():
        try:
            sent[name] = cloudpickle.dumps(spec)
        except Exception as error:  # cloudpickle raises whatever the object's reducer raises
            if name in required or name in BUNDLED_NAMES:
                raise ValueError(
                    f"the policy {name!r} registered here cannot be sent to worker processes ({error}): "
                    "run with jobs=1, or register a factory that pickles"
                ) from None
            warnings.warn(
                f"the policy {name!r} registered here cannot be sent to worker processes ({error}); "
                "the workers run without it",
                stacklevel=2,
            )
    try:
        tasks = cloudpickle.dumps(task_changes())
    except Exception as error:  # a task builder or objective that does not pickle
        raise ValueError(
            f"a task registered here cannot be sent to worker processes ({error}): run with jobs=1 (one "
            "worker), or define its builder and objective in a module the workers can import"
        ) from None
    return cloudpickle.dumps(sent), removed, tasks


def install_policies(payload: bytes, removed: tuple[str, ...], tasks: bytes | None = None) -> None:
    """In a worker: make its ``POLICIES`` and its ids the parent's (``policy_payload``'s)."""
    for env_id, registration in (cloudpickle.loads(tasks) if tasks else {}).items():
        register_task(env_id, registration, overwrite=True)
    try:
        changed = {name: cloudpickle.loads(spec) for name, spec in cloudpickle.loads(payload).items()}
    except Exception as error:  # e.g. a factory's module that this worker cannot import
        print(
            f"puma_gym: a policy registered by the parent cannot be rebuilt in this worker: {error!r}", file=sys.stderr
        )
        raise
    POLICIES.update(changed)
    for name in removed:
        POLICIES.pop(name, None)


def run_with_policies(
    payload: bytes, removed: tuple[str, ...], tasks: bytes, function: Callable[..., Any], *args: Any
) -> Any:
    """``function(*args)`` after ``install_policies``: a Ray task's form of ``policy_pool``'s initializer."""
    install_policies(payload, removed, tasks)
    return function(*args)


@contextlib.contextmanager
def policy_pool(jobs: int, required: Iterable[str] = ()) -> Iterator[ProcessPoolExecutor]:
    """``puma_gym.workers.fresh_pool`` of ``jobs`` workers whose ``POLICIES`` equal this process's
    (but for a registration that does not pickle and is not ``required``: ``policy_payload``).

    Raises:
        ValueError: as ``policy_payload`` and ``fresh_pool`` do.
    """
    with fresh_pool(jobs, install_policies, policy_payload(required)) as pool:
        yield pool
