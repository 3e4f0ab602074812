"""The engine's one entry: run policies' episodes, resumably, and hand back one record per episode.

``run(requests, ...)`` takes what each face asks for (``Request``: a policy, its episodes, which
to keep whole, its training seed), leaves out the episodes a ``store`` has done, cuts the rest
into units (``scheduler.plan``: batches for a policy that takes them), runs them
(``scheduler.execute``: here, on spawned workers or on Ray, one progress bar) and writes each
record to the store as it arrives. The result holds every request's records in the order of its
episodes (those done before read back from the store) and the episodes kept whole.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from puma_gym.evaluation.policies import PolicySource
from puma_gym.evaluation.protocols import EpisodeSpec
from puma_gym.evaluation.scheduler import Progress, execute, key_of, plan
from puma_gym.evaluation.store import Store
from puma_gym.rollout import Episode


@dataclass
class Request:
    """``policy``'s episodes ``specs``; ``keep`` (one bool per spec, None: none) says which to hand back
    whole; ``policy_seed`` labels one training seed of a learned policy scored with others;
    ``figures`` (a path per spec, or None) where the worker draws ``draw(episode, path)``."""

    policy: PolicySource
    specs: Sequence[EpisodeSpec]
    keep: Sequence[bool] | None = None
    policy_seed: int | None = None
    figures: Sequence[str | None] | None = None
    draw: Callable[[Episode, Path], Any] | None = None

    def record_keys(self) -> list[str]:
        return [key_of(self.policy, spec, self.policy_seed) for spec in self.specs]


@dataclass
class Results:
    """Per request, its records in the order of its episodes and the episodes kept (by spec position);
    ``ran``, ``done`` and ``failed`` count the episodes run now."""

    records: list[list[dict[str, Any]]]
    kept: list[dict[int, Episode]] = field(default_factory=list)
    ran: int = 0
    done: int = 0
    failed: int = 0


def run(
    requests: Sequence[Request],
    jobs: int = 1,
    *,
    engine: str = "local",
    address: str | None = None,
    store: Store | None = None,
    catch: bool = False,
    batch: bool = True,
    description: str = "episodes",
    quiet: bool = False,
) -> Results:
    """Run ``requests`` (see the module); ``catch`` records a failing unit's episodes as failed
    instead of raising; ``batch`` False runs every episode on its own env."""
    done = store.done() if store is not None else set()
    keys = [request.record_keys() for request in requests]
    work = []
    for request, request_keys in zip(requests, keys):
        keep = list(request.keep) if request.keep is not None else [False] * len(request.specs)
        figures = list(request.figures) if request.figures is not None else [None] * len(request.specs)
        pending = [n for n, key in enumerate(request_keys) if key not in done]
        work += plan(request.policy, [request.specs[n] for n in pending], [keep[n] for n in pending],
                     batch=batch, policy_seed=request.policy_seed, figures=[figures[n] for n in pending],
                     draw=request.draw)  # fmt: skip
    progress = Progress(sum(len(unit.specs) for unit in work), description, quiet)
    by_key: dict[str, dict[str, Any]] = {}
    episodes: dict[str, Episode] = {}
    for _, outcomes in execute(work, jobs, engine=engine, address=address, catch=catch, progress=progress):
        for outcome in outcomes:
            by_key[outcome.record["key"]] = outcome.record
            if store is not None:
                store.record(outcome.record)
            if outcome.episode is not None:
                episodes[outcome.record["key"]] = outcome.episode
    if store is not None and done:
        wanted = {key for request_keys in keys for key in request_keys if key not in by_key}
        by_key |= {row["key"]: row for row in store.rows(keys=wanted)}
    return Results(
        records=[[by_key[key] for key in request_keys] for request_keys in keys],
        kept=[{n: episodes[key] for n, key in enumerate(request_keys) if key in episodes} for request_keys in keys],
        ran=progress.done + progress.failed,
        done=progress.done,
        failed=progress.failed,
    )
