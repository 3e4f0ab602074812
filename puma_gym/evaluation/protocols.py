"""The evaluation protocols: fixed, named and versioned sets of episodes a policy is scored on.

A protocol says which tasks, under which conditions, from which episodes (reset seeds, or a goal
bank's pairs), split into ``validation`` (to choose a model on) and ``test`` (to report, on
episodes that chose nothing). Changing any of it is a new version: two scorecards of the same
protocol name and version scored the same episodes.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from puma_gym.tasks import MIN_TIME, TRACKING


@dataclass(frozen=True)
class EpisodeSpec:
    """One episode of a protocol: ``reset(seed=seed, options=options)`` of ``task`` under ``condition``
    (made with ``env_kwargs``); ``pair`` is the goal bank's pair index (None off a bank)."""

    task: str
    condition: str
    seed: int
    pair: int | None = None
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    options: dict[str, Any] | None = None

    @property
    def group(self) -> tuple[str, str]:
        """The (task, condition) the scorecard aggregates it in."""
        return self.task, self.condition


@dataclass(frozen=True)
class Protocol:
    """A named, versioned evaluation: its episodes per split, and what it is compared with.

    ``conditions`` are the env kwargs of each condition, fixed here (a test holds them equal to
    ``rollout.CONDITIONS``); ``references`` are registered policies the scorecard's figure and
    table put beside the scored one; ``episodes(split)`` lists the split's episodes in order.
    """

    name: str
    version: int
    description: str
    objective: str
    tasks: tuple[str, ...]
    conditions: dict[str, dict[str, Any]]
    splits: tuple[str, ...]
    references: tuple[str, ...]
    episodes: Callable[[str], list[EpisodeSpec]]
    # Where its episodes come from, for the scorecard (the bank's version and checksum, say).
    source: Callable[[str], dict[str, Any]] = lambda split: {}

    def check_split(self, split: str) -> str:
        if split not in self.splits:
            raise ValueError(f"split must be one of {list(self.splits)} for the {self.name} protocol, got {split!r}")
        return split


# The documented conditions: nominal (the model the controllers know) and the joint friction they
# do not model (friction_scale 1).
CONDITIONS = {"nominal": {}, "friction": {"friction_scale": 1.0}}

# Tracking: each split's reset seeds, disjoint from the seeds training (0, 1, ...; evaluation
# 1000-1002) and compare (0, 1, 2 and s + 1000 k) use by default. The circles do not depend on the
# seed (no start noise): one episode each is the whole task.
TRACKING_SEEDS = {"validation": tuple(range(100_000, 100_020)), "test": tuple(range(200_000, 200_020))}
TRACKING_TASKS = {"PumaReach-v0": None, "PumaCircle-v0": 1, "PumaCircleBlend-v0": 1}  # seeds used (None: all)


def _tracking_episodes(split: str) -> list[EpisodeSpec]:
    seeds = TRACKING_SEEDS[split]
    return [
        EpisodeSpec(task, condition, seed)
        for task, count in TRACKING_TASKS.items()
        for condition in CONDITIONS
        for seed in seeds[:count]
    ]


def _tracking_source(split: str) -> dict[str, Any]:
    return {"seeds": {task: list(TRACKING_SEEDS[split][:count]) for task, count in TRACKING_TASKS.items()}}


MIN_TIME_TASK = "PumaReachMinTime-v0"


def _bank(split: str):
    # Imported here: the tracking protocol needs no bank.
    from puma_gym.tasks.goal_bank import load_bank

    return load_bank(split)


def _min_time_episodes(split: str) -> list[EpisodeSpec]:
    # One seed for every pair: a bank episode starts at rest at its pair's start, the seed draws nothing.
    return [
        EpisodeSpec(MIN_TIME_TASK, condition, 0, pair.index, {"bank": split}, {"pair": pair.index})
        for condition in CONDITIONS
        for pair in _bank(split).pairs
    ]


def _min_time_source(split: str) -> dict[str, Any]:
    bank = _bank(split)
    return {"goal_bank": {"split": split, "version": bank.version, "sha256": bank.sha256, "pairs": len(bank.pairs)}}


PROTOCOLS = {
    "tracking": Protocol(
        name="tracking",
        version=1,
        description=(
            "the three tracking tasks (PumaReach-v0 over 20 reset seeds per split, the two circles "
            "once each: their episodes do not depend on the seed), nominal and with joint friction; "
            "scored by the tracking error (RMS, max, final) and the success rate"
        ),
        objective=TRACKING,
        tasks=tuple(TRACKING_TASKS),
        conditions=CONDITIONS,
        splits=("validation", "test"),
        references=("computed_torque",),
        episodes=_tracking_episodes,
        source=_tracking_source,
    ),
    "min_time": Protocol(
        name="min_time",
        version=1,
        description=(
            "PumaReachMinTime-v0 on every pair of the goal bank's split, nominal and with joint "
            "friction; scored by the success rate (settled arrival) and the optimality gap against the "
            "plant's optimum and against the nominal one"
        ),
        objective=MIN_TIME,
        tasks=(MIN_TIME_TASK,),
        conditions=CONDITIONS,
        splits=("validation", "test"),
        references=("time_optimal", "time_optimal_oracle"),
        episodes=_min_time_episodes,
        source=_min_time_source,
    ),
}


def check_protocol(name: str | None) -> Protocol:
    if name is None:
        raise ValueError(f"protocol must be given: one of {list(PROTOCOLS)}")
    if name not in PROTOCOLS:
        raise ValueError(f"protocol must be one of {list(PROTOCOLS)}, got {name!r}")
    return PROTOCOLS[name]
