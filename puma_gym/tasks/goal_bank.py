"""The minimum-time task's goal banks: fixed, versioned (start, goal) pairs with their optima, in three splits.

A bank pair is a move between two configurations at rest, each inside the joint limits by
``MARGIN`` on every joint and holdable against gravity with ``HOLDING_HEADROOM`` of the nominal
torque limits to spare, that is not trivial (some joint moves at least ``SHORTEST_MOVE``). Its
optimum, the minimum time of the rest-to-rest motion, is solved offline for every plant of
``PLANTS`` (nominal, and with the documented friction), so a reset from a bank costs no solve.
The splits never mix: ``train`` for learning, ``validation`` for choosing checkpoints, ``test``
for the figures; each is drawn from its own seeded stream and no pair appears in two.

The bank file (``BANK_FILE``, JSON) records its version, the rule, the plants, the solver's
options and a sha256 of its content, which ``load_bank`` checks (and which must equal
``BANK_SHA256``, so an edited file is refused). ``python -m puma_gym.tasks.goal_bank`` regenerates it.
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import hashlib
import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from puma_gym.robot import Puma
from puma_gym.workers import fresh_pool

BANK_FILE = Path(__file__).resolve().parent / "banks" / "min_time_v1.json"
BANK_VERSION = 1
BANK_SHA256 = "e2ac7735a9cef01887e8bfea2fae2be795eecb13e8bae22b1041e883282bd46a"  # the bundled file's content
SPLITS = ("train", "validation", "test")
SPLIT_SIZES = {"train": 2000, "validation": 250, "test": 250}
SPLIT_SEEDS = {"train": 101, "validation": 202, "test": 303}  # one stream per split
# The plants whose optimum every pair carries: env kwargs beyond the nominal model.
PLANTS: dict[str, dict[str, float]] = {"nominal": {}, "friction": {"friction_scale": 1.0}}
MARGIN = 0.1  # rad inside each joint limit, for start and goal
HOLDING_HEADROOM = 0.9  # |G(q)| <= this fraction of the nominal torque limits, at start and goal
SHORTEST_MOVE = 0.2  # rad: the largest joint displacement of a pair is at least this
DT = 0.002  # s, the control period the action delay's steps are counted in (the envs' default)


@dataclass(frozen=True)
class BankPair:
    """One move: ``start`` and ``goal`` (3,) rad at rest, and its minimum time (s) per plant name."""

    index: int
    start: np.ndarray
    goal: np.ndarray
    optimal_time: Mapping[str, float]


@dataclass(frozen=True)
class GoalBank:
    """One split of the bank: its pairs, with what the file says of how they were made."""

    split: str
    version: int
    pairs: tuple[BankPair, ...]
    rule: str
    plants: Mapping[str, Mapping[str, float]]
    solver: Mapping[str, Any]
    sha256: str

    def __len__(self) -> int:
        return len(self.pairs)

    def __getitem__(self, index: int) -> BankPair:
        return self.pairs[index]


RULE = (
    f"start and goal at rest, each joint at least {MARGIN} rad inside its limits, both holdable against "
    f"gravity with |G(q)| <= {HOLDING_HEADROOM} x the nominal torque limits, and the largest joint move "
    f"at least {SHORTEST_MOVE} rad; pairs every plant's planner solves"
)


def load_bank(split: str, path: str | Path | None = None) -> GoalBank:
    """The ``split`` of the bank file (default ``BANK_FILE``).

    Raises:
        ValueError: for a split not in ``SPLITS``, a missing file, or a file whose content does not
            match its checksum (or, for the bundled file, ``BANK_SHA256``).
    """
    if split not in SPLITS:
        raise ValueError(f"split must be one of {list(SPLITS)}, got {split!r}")
    return _load(str(BANK_FILE if path is None else Path(path).expanduser().resolve()))[split]


@functools.lru_cache(maxsize=4)
def _load(path: str) -> dict[str, GoalBank]:
    file = Path(path)
    if not file.is_file():
        raise ValueError(f"no goal bank at {file}: generate it with `python -m puma_gym.tasks.goal_bank`")
    data = json.loads(file.read_text())
    stated = data.get("sha256")
    actual = content_sha256(data)
    if stated != actual or (file == BANK_FILE and BANK_SHA256 and actual != BANK_SHA256):
        raise ValueError(f"the goal bank {file} fails its checksum (sha256 {actual}, expected {stated}): it was edited")
    banks = {}
    for split in SPLITS:
        pairs = tuple(
            BankPair(k, np.array(row["start"]), np.array(row["goal"]), dict(row["optimal_time"]))
            for k, row in enumerate(data["splits"][split])
        )
        banks[split] = GoalBank(split, data["version"], pairs, data["rule"], data["plants"], data["solver"], actual)
    return banks


def content_sha256(data: Mapping[str, Any]) -> str:
    """The sha256 of a bank's content: everything but the checksum, as canonical JSON."""
    content = {key: value for key, value in data.items() if key != "sha256"}
    return hashlib.sha256(json.dumps(content, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


def plant_key(friction_scale: float, payload: float, torque_limit_scale: float, action_delay: int) -> str | None:
    """The ``PLANTS`` name of an env's plant, or None when the bank holds no optimum for it."""
    for name, kwargs in PLANTS.items():
        if (friction_scale, payload, torque_limit_scale, action_delay) == (kwargs.get("friction_scale", 0.0), 0, 1, 0):
            return name
    return None


# ---------------------------------------------------------------- making the bank
def draw_pairs(rng: np.random.Generator, count: int, robot: Puma, exclude: set[tuple] | None = None) -> list:
    """``count`` (start, goal) pairs by ``RULE`` (before the solver's say), drawn from ``rng``."""
    limits = robot.joint_limits
    low, high = limits[:, 0] + MARGIN, limits[:, 1] - MARGIN
    holdable = HOLDING_HEADROOM * robot.torque_limits
    seen = set() if exclude is None else exclude
    pairs = []
    while len(pairs) < count:
        start, goal = rng.uniform(low, high), rng.uniform(low, high)
        if np.max(np.abs(goal - start)) < SHORTEST_MOVE:
            continue
        if not all(np.all(np.abs(robot.gravity(q)) <= holdable) for q in (start, goal)):
            continue
        key = (*start.tolist(), *goal.tolist())
        if key in seen:
            continue
        seen.add(key)
        pairs.append((start, goal))
    return pairs


def solve_pair(start: np.ndarray, goal: np.ndarray) -> dict[str, float] | None:
    """The pair's optimum (s) on every plant, or None if a planner fails on it."""
    from puma_gym.planning.references import plant_min_time_motion

    robot = Puma()
    optima = {}
    for name, kwargs in PLANTS.items():
        plan = plant_min_time_motion(robot, start, goal, friction_scale=kwargs.get("friction_scale", 0.0), dt=DT)
        if not plan.success:
            return None
        optima[name] = float(plan.duration)
    return optima


def solver_record() -> dict[str, Any]:
    """What a re-solve needs to reproduce the optima: the planner, its options per plant, IPOPT's
    options and the versions."""
    import casadi

    from puma_gym.planning.point_to_point import FRICTION_SMOOTHING, PointToPointOptions
    from puma_gym.planning.results import ipopt_options

    options = {
        name: dataclasses.asdict(
            PointToPointOptions(
                torque_margin=1.0,
                velocity_limits=False,
                friction_scale=kwargs.get("friction_scale", 0.0),
                friction_smoothing=FRICTION_SMOOTHING,
            )
        )
        for name, kwargs in PLANTS.items()
    }
    defaults = PointToPointOptions()
    return {
        "planner": "puma_gym.planning.references.plant_min_time_motion",
        "options": options,
        "ipopt": ipopt_options(defaults.max_iterations, defaults.tolerance),
        "casadi": casadi.__version__,
        "model": "the bundled puma560_planar.xml (puma_gym.Puma())",
    }


def generate(path: Path = BANK_FILE, sizes: Mapping[str, int] = SPLIT_SIZES, jobs: int = 2, log=print) -> str:
    """Draw and solve every split and write the bank file; returns its sha256."""
    robot = Puma()
    seen: set[tuple] = set()
    splits = {}
    with fresh_pool(jobs) as pool:
        for split in SPLITS:
            rng = np.random.default_rng(SPLIT_SEEDS[split])
            rows = []
            while len(rows) < sizes[split]:
                candidates = draw_pairs(rng, sizes[split] - len(rows), robot, seen)
                for (start, goal), optima in zip(candidates, pool.map(solve_pair, *zip(*candidates), chunksize=8)):
                    if optima is not None:  # a pair some planner fails on is redrawn
                        rows.append({"start": start.tolist(), "goal": goal.tolist(), "optimal_time": optima})
                log(f"{split}: {len(rows)} / {sizes[split]} pairs")
            splits[split] = rows
    data = {
        "version": BANK_VERSION,
        "rule": RULE,
        "plants": PLANTS,
        "solver": solver_record(),
        "seeds": SPLIT_SEEDS,
        "splits": splits,
    }
    data["sha256"] = content_sha256(data)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, sort_keys=True, separators=(",", ":")) + "\n")
    return data["sha256"]


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description="Generate the minimum-time goal bank (" + RULE + ").")
    parser.add_argument("--out", default=str(BANK_FILE), help="the bank file to write")
    parser.add_argument("--jobs", type=int, default=2, help="worker processes")
    for split in SPLITS:
        parser.add_argument(f"--{split}", type=int, default=SPLIT_SIZES[split], help=f"pairs in {split}")
    args = parser.parse_args(argv)
    sizes = {split: getattr(args, split) for split in SPLITS}
    if any(size < 1 for size in sizes.values()) or args.jobs < 1:
        raise SystemExit("every split needs at least 1 pair and --jobs at least 1")
    digest = generate(Path(args.out), sizes, args.jobs)
    print(f"wrote {args.out}: sha256 {digest}")


if __name__ == "__main__":
    main()


__all__ = ["BANK_FILE", "PLANTS", "SPLITS", "BankPair", "GoalBank", "load_bank", "plant_key"]
