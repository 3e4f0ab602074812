"""Where and how the episodes run: units of work, on local spawned processes or as Ray tasks, with one progress bar.

``plan`` cuts a policy's episodes into ``Work``: for a policy that takes batches
(``PolicySource.takes_batches``), the episodes of one task, condition and kwargs, once there are
``BATCH_MIN`` of them, as batches of at most ``BATCH_SIZE`` arms of the native vector env;
otherwise one episode each. ``execute``
runs the work in this process (``jobs`` 1), on ``jobs`` spawned worker processes that know the
policies registered here (``policy_workers.policy_pool``), or as Ray tasks (an existing cluster,
or a local Ray instance), and yields each unit's outcomes as it finishes, so a store keeps all
that finished before a kill. A unit's outcome is each episode's record (``summaries.episode_record``,
status done) and, where the work asked to keep it, the whole ``Episode``; where it names a figure
for an episode, the worker draws it there (``draw(episode, path)``); a unit that raises is
re-raised, or, with ``catch``, recorded as failed with its traceback while the rest goes on.
"""

from __future__ import annotations

import functools
import os
import socket
import sys
import time
import traceback
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from puma_gym.baselines.policy_workers import policy_payload, policy_pool, run_with_policies
from puma_gym.evaluation.policies import PolicySource, load_builder
from puma_gym.evaluation.protocols import EpisodeSpec
from puma_gym.evaluation.store import record_key
from puma_gym.evaluation.summaries import METRICS, episode_record
from puma_gym.registration import REGISTRATIONS
from puma_gym.rollout import Episode, resolve_task, run_spec, run_specs

ENGINES = ("local", "ray")
# A batch of the vector env pays a fixed cost per step: from about 16 arms it is the faster way,
# and the cost per arm keeps falling up to a bank split's 256 (osc on PumaTrack-v0, one physics
# thread, CPU per arm and step: 146 us alone, 184 us in a batch of 8, 98 us of 16, 17 us of 256).
# A larger group is cut into batches of at most BATCH_SIZE arms.
BATCH_MIN = 16
BATCH_SIZE = 256


@dataclass(frozen=True)
class Work:
    """One unit: ``policy``'s episodes ``specs``, run as one batch of the vector env (``batched``) or
    one by one; ``keep`` says which to send back whole; ``policy_seed`` labels a learned policy's seed;
    ``figures`` a path per spec (None: none) where ``draw(episode, path)`` draws its episode."""

    policy: PolicySource
    specs: tuple[EpisodeSpec, ...]
    keep: tuple[bool, ...]
    batched: bool = False
    policy_seed: int | None = None
    figures: tuple[str | None, ...] | None = None
    draw: Callable[[Episode, Path], Any] | None = None


@dataclass
class Outcome:
    """An episode's record (status ``done``, or ``failed`` with ``error``) and, if kept, the episode."""

    record: dict[str, Any]
    episode: Episode | None = None


def plan(
    policy: PolicySource,
    specs: Sequence[EpisodeSpec],
    keep: Sequence[bool] | None = None,
    *,
    batch: bool = True,
    policy_seed: int | None = None,
    figures: Sequence[str | None] | None = None,
    draw: Callable[[Episode, Path], Any] | None = None,
) -> list[Work]:
    """The units of ``policy``'s episodes ``specs`` (``keep``: which to send back whole; ``figures``:
    where ``draw`` draws which)."""
    keep = [False] * len(specs) if keep is None else list(keep)
    paths = [None] * len(specs) if figures is None else list(figures)
    groups: dict[tuple[str, str], list[int]] = {}
    for n, spec in enumerate(specs):
        groups.setdefault((spec.vector_group, spec.condition), []).append(n)
    units = []
    for members in groups.values():
        native = REGISTRATIONS[resolve_task(specs[members[0]].task)[0]].native_vector
        batched = batch and policy.takes_batches and native and len(members) >= BATCH_MIN
        size = BATCH_SIZE if batched else 1
        for start in range(0, len(members), size):
            chunk = members[start : start + size]
            drawn = tuple(paths[n] for n in chunk)
            units.append(Work(policy, tuple(specs[n] for n in chunk), tuple(keep[n] for n in chunk), batched,
                              policy_seed, drawn if any(drawn) else None, draw if any(drawn) else None))  # fmt: skip
    return units


@functools.lru_cache(maxsize=64)
def policy_entry(policy: PolicySource) -> dict[str, Any]:
    """``policy.describe()`` once per process (a zip's sha256 is read from the file)."""
    return policy.describe()


def key_of(policy: PolicySource, spec: EpisodeSpec, policy_seed: int | None = None) -> str:
    """The store key of ``policy``'s episode ``spec``."""
    return record_key(spec, policy_entry(policy), policy_seed)


def _identity(work: Work, spec: EpisodeSpec) -> dict[str, Any]:
    return {
        "key": key_of(work.policy, spec, work.policy_seed),
        "condition": spec.condition,
        "task": spec.task,
        "policy": work.policy.label,
        "seed": spec.seed,
        "index": spec.index,
        "policy_seed": work.policy_seed,
        "worker": f"{socket.gethostname()}:{os.getpid()}",
    }


def run_work(work: Work, catch: bool = False) -> list[Outcome]:
    """Roll out ``work`` (in whichever process runs it): its outcomes, in the order of its specs."""
    start = time.perf_counter()
    try:
        build = load_builder(work.policy)
        if work.batched:
            episodes = run_specs(work.specs, work.policy.label, build=build)
        else:
            episodes = [run_spec(spec, work.policy.label, build=build) for spec in work.specs]
    except Exception:
        if not catch:
            raise
        seconds = (time.perf_counter() - start) / len(work.specs)
        return [Outcome(failed(work, spec, traceback.format_exc(), seconds)) for spec in work.specs]
    outcomes = []
    for n, (spec, kept, episode) in enumerate(zip(work.specs, work.keep, episodes)):
        if work.figures is not None and work.figures[n] is not None:
            work.draw(episode, Path(work.figures[n]))
        record = {**episode_record(episode), **_identity(work, spec), "status": "done", "error": None}
        outcomes.append(Outcome(record, episode if kept else None))
    return outcomes


def failed(work: Work, spec: EpisodeSpec, error: str, seconds: float | None = None) -> dict[str, Any]:
    """The record of an episode of ``work`` that did not run: status failed, ``error`` said, no metric."""
    return {**dict.fromkeys(METRICS), **_identity(work, spec), "status": "failed", "unit": None,
            "error": error, "wall_time": seconds}  # fmt: skip


def execute(
    work: Sequence[Work],
    jobs: int = 1,
    *,
    engine: str = "local",
    address: str | None = None,
    catch: bool = False,
    progress: Progress | None = None,
) -> Iterator[tuple[Work, list[Outcome]]]:
    """Run every unit of ``work`` and yield (unit, its outcomes) as each finishes (in order with ``jobs`` 1).

    Raises:
        ValueError: for an unknown engine, when Ray is asked for and not installed or its cluster cannot
            be reached, or when a worker process dies (``puma_gym.workers.WORKER_DIED``).
    """
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {ENGINES}, got {engine!r}")
    progress = progress or Progress(sum(len(w.specs) for w in work), quiet=True)
    required = {w.policy.spec for w in work if w.policy.kind == "registered"}
    with progress:
        if engine == "ray":
            finished = _ray(work, jobs, address, catch, required)
        elif jobs <= 1 or len(work) <= 1:
            finished = ((unit, run_work(unit, catch)) for unit in work)
        else:
            finished = _local(work, jobs, catch, required)
        for unit, outcomes in finished:
            progress.add(outcomes)
            yield unit, outcomes


def _local(work: Sequence[Work], jobs: int, catch: bool, required: set[str]) -> Iterator[tuple[Work, list[Outcome]]]:
    with policy_pool(min(jobs, len(work)), required) as pool:
        futures = {pool.submit(run_work, unit, catch): unit for unit in work}
        for future in as_completed(futures):
            yield futures[future], future.result()


def _ray(
    work: Sequence[Work], workers: int, address: str | None, catch: bool, required: set[str]
) -> Iterator[tuple[Work, list[Outcome]]]:
    """The units as Ray tasks: on the cluster at ``address``, or on a local Ray instance of ``workers`` CPUs."""
    try:
        import ray
    except ImportError as error:
        raise ValueError(f"--engine ray needs the ray extra (pip install -e '.[ray]'): {error}") from None
    # Before Ray starts: a policy the work needs that cannot be pickled is refused first.
    payload, removed, tasks = policy_payload(required)
    started_here = not ray.is_initialized()
    if started_here:
        try:
            if address:
                ray.init(address=address, log_to_driver=False)
            else:
                ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
        except (ConnectionError, RuntimeError, ValueError) as error:
            raise ValueError(f"cannot start Ray at {address or 'a local instance'}: {error}") from None
    # A lost worker's unit is retried, then recorded as failed; each task installs this process's policies.
    remote = ray.remote(max_retries=3)(run_with_policies)
    try:
        shared = ray.put(payload)
        pending = {remote.remote(shared, removed, tasks, run_work, unit, catch): unit for unit in work}
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            for reference in done:
                unit = pending.pop(reference)
                try:
                    outcomes = ray.get(reference)
                except Exception as error:  # the task could not be run (e.g. its worker was lost for good)
                    if not catch:
                        raise
                    message = f"{type(error).__name__}: {error}"
                    outcomes = [Outcome(failed(unit, spec, message) | {"worker": "ray"}) for spec in unit.specs]
                yield unit, outcomes
    finally:
        if started_here:
            ray.shutdown()


class Progress:
    """The one progress bar (tqdm, on stderr): episodes finished, done and failed, and the ETA;
    quiet when asked or when stderr is not a terminal."""

    def __init__(self, total: int, description: str = "episodes", quiet: bool = False) -> None:
        self.total, self.description, self.quiet = total, description, quiet
        self.done = self.failed = 0
        self._bar = None

    def __enter__(self) -> Progress:
        if not self.quiet and sys.stderr.isatty():
            from tqdm import tqdm

            self._bar = tqdm(total=self.total, unit="episode", desc=self.description, smoothing=0.05, leave=False)
        return self

    def __exit__(self, *exc: object) -> None:
        if self._bar is not None:
            self._bar.close()

    def add(self, outcomes: Sequence[Outcome]) -> None:
        for outcome in outcomes:
            if outcome.record["status"] == "done":
                self.done += 1
            else:
                self.failed += 1
        if self._bar is not None:
            self._bar.set_postfix(done=self.done, failed=self.failed, refresh=False)
            self._bar.update(len(outcomes))
