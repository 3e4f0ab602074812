"""Worker processes that know the policies registered here: for the comparison, the evaluation and
the local sweeps.

A spawned worker (``puma_gym.workers``) imports the package and so knows only the bundled
policies. Each worker of ``policy_pool`` is handed, before any work, the policies this process
registered, replaced or removed since it imported the package (``register_policy``), pickled by
value with cloudpickle, so that a lambda or a class defined in a script travels too.
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor

import cloudpickle

from puma_gym.baselines.registry import POLICIES, policy_changes
from puma_gym.workers import fresh_pool


def policy_pool(jobs: int) -> ProcessPoolExecutor:
    """A pool of ``jobs`` spawned workers whose ``POLICIES`` equal this process's.

    Raises:
        ValueError: for a bad ``jobs``, or a policy registered here that cannot be pickled
            (cloudpickle's reason in the message).
    """
    changed, removed = policy_changes()
    try:
        payload = cloudpickle.dumps(changed)
    except Exception as error:  # cloudpickle raises whatever the object's reducer raises
        raise ValueError(
            f"the policies {sorted(changed)} registered here cannot be sent to worker processes ({error}): "
            "run with jobs=1, or register a factory that pickles"
        ) from None
    return fresh_pool(jobs, _install_policies, (payload, removed))


def _install_policies(payload: bytes, removed: tuple[str, ...]) -> None:
    """In a worker: make its ``POLICIES`` the parent's."""
    POLICIES.update(cloudpickle.loads(payload))
    for name in removed:
        POLICIES.pop(name, None)
