"""The conditions, the one description of an episode, and the protocols: fixed, named, versioned sets of episodes.

``CONDITIONS`` is the one table of the conditions every face runs (compare, evaluate, sweep):
nominal, the model the controllers know, and friction, the documented joint friction they do not
model. ``EpisodeSpec`` is what an episode is to the engine: a task, a condition's label and the
env kwargs that make it, the reset seed and options, the bank index, the step cut. A protocol says
which episodes, split into ``validation`` (to choose a model on) and ``test`` (to report, on
episodes that chose nothing); changing any of them is a new version, so two scorecards of the same
protocol name and version scored the same episodes.

- ``tracking`` (version 2): PumaTrack-v0 and PumaTrackJoint-v0 on every reference of the bank's
  split (``puma_gym.tasks.reference_bank``), nominal and with friction.
- ``course`` (version 1): the course's three tracking ids once each, nominal and with friction:
  the course's own episodes, not held out (one split, ``test``).
- ``min_time`` (version 1): PumaReachMinTime-v0 on every pair of the goal bank's split.
- ``overview`` (version 1): what ``puma-gym compare`` runs by default, a quick look, not held out:
  PumaReach-v0, PumaCircle-v0 and the minimum-time task's default goal once each, and the first
  ``OVERVIEW_REFERENCES`` test references of PumaTrack-v0, nominal and with friction (the 20 s of
  PumaCircleBlend-v0, a quarter of its time, are the course protocol's and ``--tasks``').
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from puma_gym.registration import REGISTRATIONS
from puma_gym.tasks import MIN_TIME, TRACKING

# The documented conditions: nominal (the model the controllers know) and the joint friction they
# do not model (friction_scale 1). Written once: compare, evaluate and the sweeps read it here.
CONDITIONS: dict[str, dict[str, Any]] = {"nominal": {}, "friction": {"friction_scale": 1.0}}


@dataclass(frozen=True)
class EpisodeSpec:
    """One episode: ``reset(seed=seed, options=options)`` of ``task`` made with ``env_kwargs`` (the
    condition's and, on a bank, the split's), labelled ``condition``; ``index`` is the bank's
    episode (a reference or a pair; None off a bank); ``max_steps`` cuts it (None: the env's length)."""

    task: str
    condition: str
    seed: int = 0
    index: int | None = None
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    options: dict[str, Any] | None = None
    max_steps: int | None = None

    @property
    def group(self) -> tuple[str, str]:
        """The (task, condition) the scorecard aggregates it in."""
        return self.task, self.condition

    @property
    def vector_group(self) -> str:
        """What episodes must share to run in one vector env: the task, its kwargs and the cut."""
        return json.dumps([self.task, self.env_kwargs, self.max_steps], sort_keys=True)

    def describe(self) -> dict[str, Any]:
        return {
            "task": self.task,
            "condition": self.condition,
            "seed": self.seed,
            "index": self.index,
            "env_kwargs": self.env_kwargs,
            "options": self.options,
            "max_steps": self.max_steps,
        }


def condition_episode(task: str, condition: str, seed: int = 0, max_steps: int | None = None) -> EpisodeSpec:
    """The episode of ``task`` under the named ``condition`` (a key of ``CONDITIONS``) from ``seed``."""
    if condition not in CONDITIONS:
        raise ValueError(f"condition must be one of {sorted(CONDITIONS)}, got {condition!r}")
    return EpisodeSpec(task, condition, seed, env_kwargs=dict(CONDITIONS[condition]), max_steps=max_steps)


def bank_episode(task: str, condition: str, split: str, index: int) -> EpisodeSpec:
    """Episode ``index`` of the ``split`` of ``task``'s bank under ``condition`` (reset seed 0: a bank
    episode draws nothing), made with the split argument and picked with the reset option the id's
    registration names."""
    registration = REGISTRATIONS[task]
    kwargs = {**CONDITIONS[condition], registration.split_argument: split}
    return EpisodeSpec(task, condition, 0, index, kwargs, {registration.episode_option: index})


@dataclass(frozen=True)
class Protocol:
    """A named, versioned evaluation: its episodes per split, and what it is compared with.

    ``references`` are registered policies the scorecard puts beside the scored one; ``held_out``
    says whether its test episodes chose nothing (False for the course's own episodes);
    ``episodes(split)`` lists the split's episodes in order, ``source(split)`` where they come from.
    """

    name: str
    version: int
    description: str
    objective: str
    tasks: tuple[str, ...]
    splits: tuple[str, ...]
    references: tuple[str, ...]
    episodes: Callable[[str], list[EpisodeSpec]]
    source: Callable[[str], dict[str, Any]] = lambda split: {}
    held_out: bool = True
    conditions: dict[str, dict[str, Any]] = field(default_factory=lambda: dict(CONDITIONS))

    def check_split(self, split: str) -> str:
        if split not in self.splits:
            raise ValueError(f"split must be one of {list(self.splits)} for the {self.name} protocol, got {split!r}")
        return split


# The tracking banks' ids and the space of each one's references.
TRACKING_BANKS = {"PumaTrack-v0": "task", "PumaTrackJoint-v0": "joint"}


def _references(task: str, split: str):
    # Imported here: a protocol that does not use the bank does not load it.
    from puma_gym.tasks.reference_bank import load_references

    return load_references(split, space=TRACKING_BANKS[task])


def _tracking_episodes(split: str) -> list[EpisodeSpec]:
    return [
        bank_episode(task, condition, split, k)
        for task in TRACKING_BANKS
        for condition in CONDITIONS
        for k in range(len(_references(task, split)))
    ]


def _bank_record(bank: Any, split: str, count: int) -> dict[str, Any]:
    return {"split": split, "version": bank.version, "sha256": bank.sha256, "episodes": count}


def _tracking_source(split: str) -> dict[str, Any]:
    banks = {task: _references(task, split) for task in TRACKING_BANKS}
    return {"reference_banks": {task: _bank_record(bank, split, len(bank)) for task, bank in banks.items()}}


COURSE_TASKS = ("PumaReach-v0", "PumaCircle-v0", "PumaCircleBlend-v0")
COURSE_SEED = 0


def _course_episodes(split: str) -> list[EpisodeSpec]:
    return [condition_episode(task, condition, COURSE_SEED) for task in COURSE_TASKS for condition in CONDITIONS]


MIN_TIME_TASK = "PumaReachMinTime-v0"


def _goal_bank(split: str):
    from puma_gym.tasks.goal_bank import load_bank

    return load_bank(split)


def _min_time_episodes(split: str) -> list[EpisodeSpec]:
    # Seed 0 for every pair: a bank episode starts at rest at its pair's start, the seed draws nothing.
    return [
        bank_episode(MIN_TIME_TASK, condition, split, pair.index)
        for condition in CONDITIONS
        for pair in _goal_bank(split).pairs
    ]


def _min_time_source(split: str) -> dict[str, Any]:
    bank = _goal_bank(split)
    return {"goal_bank": {"split": split, "version": bank.version, "sha256": bank.sha256, "pairs": len(bank.pairs)}}


# The overview's PumaTrack-v0 references: the first of the test split, which take in each family.
OVERVIEW_REFERENCES = 4
OVERVIEW_TASKS = ("PumaReach-v0", "PumaCircle-v0", MIN_TIME_TASK)


def _overview_episodes(split: str) -> list[EpisodeSpec]:
    single = [condition_episode(task, c, COURSE_SEED) for task in OVERVIEW_TASKS for c in CONDITIONS]
    track = [bank_episode("PumaTrack-v0", c, "test", k) for c in CONDITIONS for k in range(OVERVIEW_REFERENCES)]
    return single + track


def _overview_source(split: str) -> dict[str, Any]:
    bank = _references("PumaTrack-v0", "test")
    return {"reference_banks": {"PumaTrack-v0": _bank_record(bank, "test", OVERVIEW_REFERENCES)}}


PROTOCOLS = {
    "tracking": Protocol(
        name="tracking",
        version=2,
        description=(
            "PumaTrack-v0 (task space, mm) and PumaTrackJoint-v0 (joint space, mrad) on every reference of "
            "the reference bank's split (256 each), nominal and with joint friction; scored by the tracking "
            "error (RMS, max, final, RMS after the start transient) and the success rate"
        ),
        objective=TRACKING,
        tasks=tuple(TRACKING_BANKS),
        splits=("validation", "test"),
        references=("computed_torque",),
        episodes=_tracking_episodes,
        source=_tracking_source,
    ),
    "course": Protocol(
        name="course",
        version=1,
        description=(
            "the course's three tracking tasks (PumaReach-v0 from reset seed 0, the two circles), once each, "
            "nominal and with joint friction: the course's own episodes, not held out; scored as tracking"
        ),
        objective=TRACKING,
        tasks=COURSE_TASKS,
        splits=("test",),
        references=("computed_torque",),
        episodes=_course_episodes,
        source=lambda split: {"seeds": {task: [COURSE_SEED] for task in COURSE_TASKS}},
        held_out=False,
    ),
    "min_time": Protocol(
        name="min_time",
        version=1,
        description=(
            "PumaReachMinTime-v0 on every pair of the goal bank's split, nominal and with joint "
            "friction; scored by the success rate (settled arrival), the optimality gap against the "
            "plant's optimum and against the nominal one, and the normalised score T*/T"
        ),
        objective=MIN_TIME,
        tasks=(MIN_TIME_TASK,),
        splits=("validation", "test"),
        references=("time_optimal", "time_optimal_oracle"),
        episodes=_min_time_episodes,
        source=_min_time_source,
    ),
}

# What ``puma-gym compare`` runs by default: a quick look at every bundled policy, not a protocol
# to report on (its tasks mix both objectives; the test splits are evaluate's).
OVERVIEW = Protocol(
    name="overview",
    version=1,
    description=(
        f"PumaReach-v0, PumaCircle-v0 and PumaReachMinTime-v0's default goal once each, and the first "
        f"{OVERVIEW_REFERENCES} test references of PumaTrack-v0, nominal and with joint friction: a quick "
        "overview, not held out"
    ),
    objective="mixed",
    tasks=(*OVERVIEW_TASKS, "PumaTrack-v0"),
    splits=("test",),
    references=(),
    episodes=_overview_episodes,
    source=_overview_source,
    held_out=False,
)


def register_protocol(protocol: Protocol, *, overwrite: bool = False) -> Protocol:
    """Add a protocol of your own (its episodes on any registered id, a task of your own too), after
    which ``puma-gym evaluate`` scores it by name like the built-in ones.

    Raises:
        ValueError: for a name that is taken (unless ``overwrite``) or not lower-case letters, digits
            and underscores, a split it does not list, or a task that is not a registered id.
    """
    if not isinstance(protocol, Protocol):
        raise ValueError(f"protocol must be a Protocol, got {type(protocol).__name__}")
    if not re.fullmatch(r"[a-z][a-z0-9_]*", protocol.name):
        raise ValueError(f"a protocol's name must be lower-case letters, digits and _, got {protocol.name!r}")
    if protocol.name in PROTOCOLS and not overwrite:
        raise ValueError(f"the protocol {protocol.name!r} exists: pass overwrite=True to replace it")
    unknown = [task for task in protocol.tasks if task not in REGISTRATIONS]
    if unknown:
        raise ValueError(f"a protocol's tasks must be registered ids, got {unknown}")
    PROTOCOLS[protocol.name] = protocol
    return protocol


def check_protocol(name: str | None) -> Protocol:
    if name is None:
        raise ValueError(f"protocol must be given: one of {list(PROTOCOLS)}")
    if name not in PROTOCOLS:
        raise ValueError(f"protocol must be one of {list(PROTOCOLS)}, got {name!r}")
    return PROTOCOLS[name]
