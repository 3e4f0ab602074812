"""Which episodes a comparison rolls out, and how: one per seed, once for a seed-independent task,
a batch for many seeds, on worker processes."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from concurrent.futures import as_completed

from puma_gym.baselines import POLICIES
from puma_gym.baselines.policy_workers import policy_pool
from puma_gym.registration import REGISTRATIONS
from puma_gym.rollout import Episode, make_env, resolve_task, run_batch, run_episode


def default_policies() -> list[str]:
    """The registered policies that can run here (a learned one needs the rl extra and its model)."""
    return [name for name, spec in POLICIES.items() if spec.available()]


def runs_for(tasks: Sequence[str], conditions: Sequence[str], policies: Sequence[str], seeds: Sequence[int]):
    """Every (task, condition, policy, seed), skipping policies that are not for a task."""
    return [
        (t, c, p, s)
        for t in tasks
        for c in conditions
        for p in policies
        if POLICIES[p].runs_on(resolve_task(t)[0])
        for s in seeds
    ]


def seed_independent(task: str) -> bool:
    """Whether ``task``'s episodes (by default) do not depend on the reset seed.

    The policies act deterministically, so such a task's seeds give bit-identical episodes.
    """
    env = make_env(task)
    independent = env.unwrapped.seed_independent
    env.close()
    return independent


# A (task, condition, policy) with at least this many seeds to roll out runs them as one batch
# (the native vector env and one predict per step): from about 8 seeds that is the faster way
# (benchmarked in tests' terms: equal episodes to round-off).
BATCH_MIN_SEEDS = 8


def run_all(
    runs: Sequence[tuple[str, str, str, int]], max_steps: int | None, jobs: int, progress=None
) -> list[Episode]:
    """The episode of every (task, condition, policy, seed), on ``jobs`` processes, in order.

    Seeds of a ``seed_independent`` task are rolled out once and the episode reused for the
    others (relabelled with their seed): the same result for a fraction of the time. A group of
    at least ``BATCH_MIN_SEEDS`` seeds of one (task, condition, policy) is rolled out as one batch
    (``rollout.run_batch``), the others one by one (``rollout.run_episode``). ``progress`` wraps
    the iterator of finished units (e.g. a tqdm bar); the episodes come back in the order of ``runs``.
    """
    progress = progress or (lambda items, total: items)
    independent = {task: seed_independent(task) for task in {run[0] for run in runs}}
    seeds: dict[tuple[str, str, str], list[int]] = {}
    for task, condition, policy, seed in runs:
        group = seeds.setdefault((task, condition, policy), [])
        if seed not in group and not (independent[task] and group):
            group.append(seed)
    units = []  # (function, args, kwargs): one episode, or one batch of a group's seeds
    for (task, condition, policy), group in seeds.items():
        if len(group) >= BATCH_MIN_SEEDS and REGISTRATIONS[resolve_task(task)[0]].native_vector:
            units.append((run_batch, (task, policy, group), {"condition": condition, "max_steps": max_steps}))
        else:
            units += [(run_episode, (task, policy, s), {"condition": condition, "max_steps": max_steps}) for s in group]
    finished: list[list[Episode]] = [[] for _ in units]
    if jobs <= 1:
        for k, (function, args, kwargs) in enumerate(progress(units, len(units))):
            finished[k] = _as_list(function(*args, **kwargs))
    else:
        with policy_pool(jobs, {policy for _, _, policy, _ in runs}) as pool:
            futures = {pool.submit(function, *args, **kwargs): k for k, (function, args, kwargs) in enumerate(units)}
            for future in progress(as_completed(futures), len(units)):
                finished[futures[future]] = _as_list(future.result())
    rolled = {(e.task, e.condition, e.policy, e.seed): e for episodes in finished for e in episodes}
    result = []
    for task, condition, policy, seed in runs:
        key = (task, condition, policy, seed if not independent[task] else seeds[(task, condition, policy)][0])
        result.append(dataclasses.replace(rolled[key], seed=seed))
    return result


def _as_list(result: Episode | list[Episode]) -> list[Episode]:
    return result if isinstance(result, list) else [result]
