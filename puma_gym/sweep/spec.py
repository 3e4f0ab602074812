"""What a sweep evaluates: conditions (env kwargs of model mismatch) x tasks x policies x seeds, or
conditions x a protocol's episodes x policies.

Each cell is one episode of the engine (``Cell.episode``, labelled by its condition's JSON). With
``"protocol"`` (and ``"split"``, default validation, and ``"episodes"``, the first N of each task,
default all) instead of tasks and seeds, the cells are the protocol's nominal episodes (its bank
references, say) under each condition of the grid.

A spec comes from a JSON or TOML file, ``{"tasks": [...], "policies": [...], "seeds": [...],
"conditions": [{"friction_scale": 2.0}, {"payload": 1.0, "action_delay": 2}, ...]}``, or with a
``"grid"`` of axes instead of ``"conditions"`` (each axis varied on its own around the nominal
model; ``"product": true`` crosses them), or is the default spec. Every name and value is checked
before any cell runs.
"""

from __future__ import annotations

import itertools
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from puma_gym.baselines import POLICIES
from puma_gym.envs.arguments import RANGES
from puma_gym.evaluation.protocols import EpisodeSpec, check_protocol
from puma_gym.registration import REGISTRATIONS
from puma_gym.rollout import task_objective
from puma_gym.validation import is_real

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

# The axes a condition may set: env kwargs of model mismatch and sensing, and their nominal values.
AXES = {
    "payload": 0.0,
    "friction_scale": 0.0,
    "friction_shape": 0.0,
    "observation_noise": 0.0,
    "action_delay": 0,
    "torque_limit_scale": 1.0,
}
DEFAULT_GRID = {
    "payload": [0.0, 1.0, 2.0, 3.0, 4.0, 5.0],  # kg at the tool
    "friction_scale": [0.0, 0.5, 1.0, 1.5, 2.0, 3.0],  # times the documented joint friction
    "observation_noise": [0.0, 1e-4, 2e-4, 5e-4, 1e-3],  # rad on q, rad/s on qd
    "action_delay": [0, 1, 2, 3, 4, 5],  # control steps of 2 ms
}
DEFAULT_TASKS = ("PumaCircle-v0", "PumaReach-v0")
DEFAULT_SEEDS = (0, 1, 2)


@dataclass(frozen=True)
class Cell:
    """One episode to evaluate: a condition (env kwargs), a task (env id), a policy and a reset seed;
    ``base`` is the protocol episode it runs under the condition (None: the task's own from the seed)."""

    condition: tuple[tuple[str, float], ...]
    task: str
    policy: str
    seed: int
    base: EpisodeSpec | None = None

    @property
    def kwargs(self) -> dict[str, Any]:
        return dict(self.condition)

    @property
    def episode(self) -> EpisodeSpec:
        """The cell's episode: labelled by its condition's env kwargs as JSON."""
        label = json.dumps(self.kwargs, sort_keys=True)
        if self.base is None:
            return EpisodeSpec(self.task, label, self.seed, env_kwargs=self.kwargs)
        kept = {k: v for k, v in self.base.env_kwargs.items() if k not in AXES}  # the split, not the mismatch
        return EpisodeSpec(self.task, label, self.seed, self.base.index, {**kept, **self.kwargs}, self.base.options)


@dataclass(frozen=True)
class SweepSpec:
    """The cells of a sweep: every condition crossed with every task, policy (where it is for the task) and seed."""

    tasks: tuple[str, ...]
    policies: tuple[str, ...]
    seeds: tuple[int, ...]
    conditions: tuple[tuple[tuple[str, float], ...], ...]
    episodes: tuple[EpisodeSpec, ...] | None = None  # a protocol's (nominal) episodes instead of tasks x seeds

    def cells(self) -> list[Cell]:
        if self.episodes is not None:
            return [
                Cell(condition, base.task, policy, base.seed, base)
                for condition in self.conditions
                for base in self.episodes
                for policy in self.policies
                if POLICIES[policy].runs_on(base.task)
            ]
        return [
            Cell(condition, task, policy, seed)
            for condition in self.conditions
            for task in self.tasks
            for policy in self.policies
            if POLICIES[policy].runs_on(task)
            for seed in self.seeds
        ]


def one_axis_at_a_time(grid: dict[str, list]) -> list[dict[str, float]]:
    """The nominal model, then each axis's other values with the rest nominal (the nominal point once)."""
    conditions: list[dict[str, float]] = [{}]
    for axis, values in grid.items():
        conditions += [{axis: value} for value in values if value != AXES[axis]]
    return conditions


def crossed(grid: dict[str, list]) -> list[dict[str, float]]:
    """Every combination of the axes' values (nominal values left out of the kwargs)."""
    names = list(grid)
    return [
        {name: value for name, value in zip(names, values) if value != AXES[name]}
        for values in itertools.product(*(grid[name] for name in names))
    ]


def default_spec() -> SweepSpec:
    """Payload 0-5 kg, friction 0-3x, observation noise 0-1e-3, delay 0-5 steps, one at a time,
    on PumaCircle-v0 and PumaReach-v0, every registered policy that can run here, 3 seeds."""
    policies = [name for name, spec in POLICIES.items() if spec.available()]
    return build_spec(
        {"tasks": list(DEFAULT_TASKS), "policies": policies, "seeds": list(DEFAULT_SEEDS), "grid": DEFAULT_GRID}
    )


def load_spec(path: str | Path) -> SweepSpec:
    """A spec from a JSON (``.json``) or TOML (``.toml``) file; ValueError naming what is wrong."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"config must name an existing JSON or TOML file, got {str(path)!r}")
    text = path.read_text()
    try:
        data = tomllib.loads(text) if path.suffix == ".toml" else json.loads(text)
    except (ValueError, tomllib.TOMLDecodeError) as error:
        raise ValueError(
            f"config {str(path)!r} is not valid {'TOML' if path.suffix == '.toml' else 'JSON'}: {error}"
        ) from None
    return build_spec(data)


def build_spec(data: dict[str, Any]) -> SweepSpec:
    """Check a spec's names and values (before any cell runs) and expand its grid."""
    if not isinstance(data, dict):
        raise ValueError(
            "a sweep config must be a table (JSON object) of tasks, policies, seeds and conditions or grid"
        )
    unknown = set(data) - {"tasks", "policies", "seeds", "conditions", "grid", "product", "protocol", "split",
                           "episodes"}  # fmt: skip
    if unknown:
        raise ValueError(
            f"unknown sweep config keys {sorted(unknown)}: use tasks, policies, seeds (or protocol, split, "
            "episodes), conditions or grid"
        )
    available = [name for name, spec in POLICIES.items() if spec.available()]
    episodes = _protocol_episodes(data) if "protocol" in data else None
    default_tasks = list(DEFAULT_TASKS) if episodes is None else list(dict.fromkeys(e.task for e in episodes))
    tasks = _names(data.get("tasks", default_tasks), sweep_tasks(), "tasks")
    policies = _names(data.get("policies", available), available, "policies")
    seeds = data.get("seeds", list(DEFAULT_SEEDS))
    if (
        not isinstance(seeds, list)
        or not seeds
        or not all(isinstance(s, int) and not isinstance(s, bool) for s in seeds)
    ):
        raise ValueError(f"seeds must be a non-empty list of integers, got {seeds!r}")
    if ("conditions" in data) == ("grid" in data):
        raise ValueError("give exactly one of conditions (a list of env kwargs) and grid (axes: values)")
    if "grid" in data:
        grid = data["grid"]
        if not isinstance(grid, dict) or not grid:
            raise ValueError(f"grid must be a non-empty table of axes and their values, got {grid!r}")
        for axis, values in grid.items():
            _axis(axis)
            if not isinstance(values, list) or not values:
                raise ValueError(f"grid axis {axis!r} must have a non-empty list of values, got {values!r}")
        conditions = crossed(grid) if data.get("product", False) else one_axis_at_a_time(grid)
    else:
        conditions = data["conditions"]
        if not isinstance(conditions, list) or not conditions or not all(isinstance(c, dict) for c in conditions):
            raise ValueError(f"conditions must be a non-empty list of tables of env kwargs, got {conditions!r}")
    checked = []
    for condition in conditions:
        for axis, value in condition.items():
            _axis(axis)
            RANGES[axis].check(value, f"condition {axis}")
        checked.append(tuple(sorted((axis, _plain(value)) for axis, value in condition.items())))
    unique = tuple(dict.fromkeys(checked))
    spec = SweepSpec(tuple(tasks), tuple(policies), tuple(seeds), unique, episodes)
    if not spec.cells():
        raise ValueError(f"none of the policies {policies} is for the tasks {tasks}: the sweep has no cell")
    return spec


def sweep_tasks() -> tuple[str, ...]:
    """The ids a sweep runs: those whose objective is scored by a tracking error (its figures' metric),
    the ids of ``register_task`` too."""
    return tuple(env_id for env_id, entry in REGISTRATIONS.items() if not entry.objective.arrives)


def _protocol_episodes(data: dict[str, Any]) -> tuple[EpisodeSpec, ...]:
    """The nominal episodes of the config's protocol and split (the first ``episodes`` of each task)."""
    if "tasks" in data or "seeds" in data:
        raise ValueError("give tasks and seeds, or a protocol (with split and episodes), not both")
    protocol = check_protocol(data["protocol"])
    if any(task_objective(task).arrives for task in protocol.tasks):
        raise ValueError(f"protocol must be a tracking protocol for a sweep (its figures are the tracking error), "
                         f"got {protocol.name!r}")  # fmt: skip
    split = protocol.check_split(data.get("split", protocol.splits[0]))
    count = data.get("episodes")
    if count is not None and (not isinstance(count, int) or isinstance(count, bool) or count < 1):
        raise ValueError(f"episodes must be an integer >= 1, got {count!r}")
    nominal = [spec for spec in protocol.episodes(split) if spec.condition == "nominal"]
    kept, seen = [], {}
    for spec in nominal:
        seen[spec.task] = seen.get(spec.task, 0) + 1
        if count is None or seen[spec.task] <= count:
            kept.append(spec)
    return tuple(kept)


def _names(values: object, allowed, what: str) -> list[str]:
    allowed = list(allowed)
    if not isinstance(values, list) or not values or any(v not in allowed for v in values):
        raise ValueError(f"{what} must be a non-empty list of {allowed}, got {values!r}")
    return list(values)


def _axis(axis: str) -> None:
    if axis not in AXES:
        raise ValueError(f"unknown axis {axis!r}: a condition may set {sorted(AXES)}")


def _plain(value: object) -> float | int:
    if not is_real(value) or not math.isfinite(value):
        raise ValueError(f"condition values must be finite numbers, got {value!r}")
    return int(value) if isinstance(value, int) else float(value)
