"""The tracking tasks' reference banks: fixed, versioned references in three splits, for two spaces.

A bank reference is a harmonic path (``puma_gym.trajectories.harmonic``) stored as its family and
numbers, not as samples, so it is an analytic trajectory with exact derivatives. Every one lasts
``DURATION`` s and starts and ends at rest (its phase ramps over ``RAMP`` s at each end).
Task-space references (for ``PumaTrack-v0``) are circles (varied centre, radius, period,
direction and hand angle), 1:2 figure-eights (varied size, orientation, period) and smooth random
curves (a few random harmonics on x and z and a small variation of the hand angle), a third of
each; the arm follows their joint image through the closed-form IK, elbow down. Joint-space
references (for ``PumaTrackJoint-v0``) are smooth random joint curves: a few random harmonics per
joint about a random configuration the motors can hold.

Every reference obeys ``RULE``, checked with the nominal model (no friction) at every
``CHECK_PERIOD`` of its whole length (``first_violation``): in reach on the elbow-down branch,
the elbow at least ``ELBOW_MARGIN`` from straight, every joint ``JOINT_MARGIN`` inside its limits
and within its velocity limit, and the inverse-dynamics torque within ``TORQUE_FRACTION`` of the
torque limits, which leaves room for the documented friction and for feedback. A draw that breaks
it is redrawn. The splits never mix: ``train`` for learning, ``validation`` for choosing,
``test`` for the figures; each split of each space has its own seeded stream, and no reference is
in two splits.

The bank file (``BANK_FILE``, JSON) records its version, the rule and its constants, the seeds and
a sha256 of its content, which ``load_references`` checks (and which must equal ``BANK_SHA256``,
so an edited file is refused). ``python -m puma_gym.tasks.reference_bank`` regenerates it.
"""

from __future__ import annotations

import argparse
import functools
import hashlib
import json
import math
import time
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from puma_gym import formulas
from puma_gym.models import JOINT_NAMES
from puma_gym.robot import Puma, elbow_sign
from puma_gym.trajectories import JOINT, TASK, Trajectory
from puma_gym.trajectories.harmonic import HarmonicTrajectory, figure_eight, harmonic_circle, harmonic_path

BANK_FILE = Path(__file__).resolve().parent / "banks" / "tracking_v1.json"
BANK_VERSION = 1
BANK_SHA256 = "fe22ef3f523fd6254e095988c5fbf28091c1074059884b0e50836862116808b3"  # the bundled file's content
SPACES = ("task", "joint")
SPLITS = ("train", "validation", "test")
SPLIT_SIZES = {"train": 2000, "validation": 256, "test": 256}
# One stream per space and split.
SPLIT_SEEDS = {
    "task": {"train": 7101, "validation": 7202, "test": 7303},
    "joint": {"train": 8101, "validation": 8202, "test": 8303},
}
FAMILIES = {"task": ("circle", "figure_eight", "fourier"), "joint": ("fourier",)}
DURATION = 4.0  # s, every reference (2000 control steps of 2 ms)
RAMP = 0.5  # s, the phase's ramp from rest and back to rest
ELBOW = "down"  # the IK branch of the task-space references' joint images
CHECK_PERIOD = 0.002  # s between the points the rule is checked at (the envs' control period)
TORQUE_FRACTION = 0.7  # |inverse dynamics| <= this fraction of the torque limits, nominal model
JOINT_MARGIN = 0.1  # rad inside each joint limit
ELBOW_MARGIN = 0.25  # rad: the elbow this far from straight, |det J| >= sin(ELBOW_MARGIN) l1 l2
DECIMALS = 6  # the stored numbers are rounded to this many decimals before they are checked
BOUNDS = ("workspace", "singularity", "joint limit", "velocity limit", "torque bound")

RULE = (
    f"every reference lasts {DURATION:g} s, starts and ends at rest, and at every {1e3 * CHECK_PERIOD:g} ms "
    f"of it, with the nominal model (no friction): its tool pose is in reach on the elbow-{ELBOW} branch "
    f"(task space), the elbow at least {ELBOW_MARGIN} rad from straight (|det J| >= sin({ELBOW_MARGIN}) l1 l2), "
    f"every joint at least {JOINT_MARGIN} rad inside its limits and within its velocity limit, and the "
    f"inverse-dynamics torque M qdd + C qd + G within {TORQUE_FRACTION} x the torque limits"
)


# ---------------------------------------------------------------- the rule
@dataclass(frozen=True)
class Violation:
    """The first point at which a reference breaks the rule: the bound (one of ``BOUNDS``), the time
    (s) and a sentence naming the value and the limit."""

    bound: str
    time: float
    message: str


def check_times(duration: float) -> np.ndarray:
    """The times the rule is checked at: every ``CHECK_PERIOD`` from 0 to ``duration``, end included."""
    count = math.floor(duration / CHECK_PERIOD + 1e-9)
    times = np.arange(count + 1) * CHECK_PERIOD
    return times if times[-1] >= duration - 1e-12 else np.append(times, duration)


def first_violation(reference: Trajectory, robot: Puma) -> Violation | None:
    """Where ``reference`` (task or joint space) first breaks ``RULE`` on ``robot`` (the nominal
    model), or None if it never does. Ties at one time are reported in ``BOUNDS`` order."""
    times = check_times(reference.duration)
    params = robot.params
    found: list[tuple[int, int, str]] = []  # (first index, bound order, message)
    with np.errstate(all="ignore"):  # out of reach or singular points give nan: they count as broken
        if reference.space is TASK:
            x, xd, xdd = reference.at(times)
            solution = formulas.inverse_kinematics(params, tuple(x.T), elbow_sign(ELBOW), formulas.NUMPY)
            q = np.stack(solution.q, axis=1)
            qd, qdd = (
                np.stack(v, axis=1) for v in formulas.joint_rates(solution.kinematics, tuple(xd.T), tuple(xdd.T))
            )
            kinematics = solution.kinematics
            out = ~(np.abs(solution.cos_elbow) <= 1.0) | ~np.logical_and.reduce(solution.within_limits)
            if out.any():
                k = int(np.argmax(out))
                reason = (
                    f"the wrist {solution.reach[k]:.4f} m from the shoulder, beyond the arm's reach"
                    if not abs(solution.cos_elbow[k]) <= 1.0
                    else f"joint angles {np.round(q[k], 4).tolist()} rad on the elbow-{ELBOW} branch, outside "
                    f"the joint limits"
                )
                found.append((k, 0, f"the pose (x, z, alpha) = {_rounded(x[k])} needs {reason}"))
        elif reference.space is JOINT:
            q, qd, qdd = reference.at(times)
            kinematics = formulas.kinematics(params, tuple(q.T), formulas.NUMPY)
        else:
            raise ValueError(
                f"reference must be a task-space or joint-space Trajectory, got space {reference.space.name!r}"
            )
        (l1, _), (l2, _), _ = params.dh_links
        straightness = np.abs(formulas.jacobian_determinant(kinematics)) / (l1 * l2)  # |sin| of the elbow's bend
        bent = straightness >= math.sin(ELBOW_MARGIN)
        if not bent.all():
            k = int(np.argmin(bent))
            found.append((
                k, 1,
                f"the elbow at q = {_rounded(q[k])} rad is {math.asin(min(1.0, straightness[k])):.4f} rad from "
                f"straight, less than {ELBOW_MARGIN} rad",
            ))  # fmt: skip
        limits = robot.joint_limits
        low, high = limits[:, 0] + JOINT_MARGIN, limits[:, 1] - JOINT_MARGIN
        found += _first_out(q, low, high, 2, "angle", "rad", f"the joint limits shrunk by {JOINT_MARGIN} rad")
        speed = robot.velocity_limits
        found += _first_out(qd, -speed, speed, 3, "speed", "rad/s", "the velocity limits")
        torque = np.stack(
            formulas.inverse_dynamics(params, tuple(q.T), tuple(qd.T), tuple(qdd.T), formulas.NUMPY), axis=1
        )
        bound = TORQUE_FRACTION * robot.torque_limits
        found += _first_out(torque, -bound, bound, 4, "torque", "N m", f"{TORQUE_FRACTION} x the torque limits")
    if not found:
        return None
    k, order, message = min(found)
    return Violation(
        BOUNDS[order], float(times[k]), f"breaks the rule at t = {times[k]:.3f} s ({BOUNDS[order]}): {message}"
    )


def _first_out(values, low, high, order, what, unit, bounds) -> list[tuple[int, int, str]]:
    inside = (values >= low) & (values <= high)  # nan is outside
    if inside.all():
        return []
    k, j = divmod(int(np.argmin(inside.ravel())), values.shape[1])
    value, interval = f"{values[k, j]:.4g} {unit}", f"[{low[j]:.4g}, {high[j]:.4g}]"
    return [(k, order, f"the {JOINT_NAMES[j]} {what} is {value}, outside {interval}, {bounds}")]


def _rounded(values: np.ndarray) -> str:
    return "(" + ", ".join(f"{v:.4f}" for v in values) + ")"


# ---------------------------------------------------------------- rows and their trajectories
_ROW_KEYS = {
    "circle": {"family", "center", "radius", "period", "direction", "start_angle", "alpha"},
    "figure_eight": {"family", "center", "width", "height", "period", "orientation", "start_phase", "alpha"},
    "fourier": {"family", "center", "harmonics"},
}
DIRECTIONS = ("counterclockwise", "clockwise")


def reference_from_row(row: Mapping[str, Any], space: str = "task") -> HarmonicTrajectory:
    """The trajectory of a bank row (``space`` "task" or "joint"), lasting ``DURATION`` s.

    Row formats (numbers in m, rad, s; ``harmonics`` is one list per coordinate of
    [amplitude, angular frequency rad/s, phase rad] terms of the phase, which runs like time but
    for its ramps; ``center`` of ``fourier`` is (x, z, alpha) or (q1, q2, q3)):
    ``{"family": "circle", "center": [x, z], "radius", "period", "direction", "start_angle", "alpha"}``;
    ``{"family": "figure_eight", "center": [x, z], "width", "height", "period", "orientation",
    "start_phase", "alpha"}``; ``{"family": "fourier", "center": [3 numbers], "harmonics": [3 lists]}``.

    Raises:
        ValueError: naming what is wrong with the row (family, keys, values).
    """
    if space not in SPACES:
        raise ValueError(f"space must be one of {list(SPACES)}, got {space!r}")
    if not isinstance(row, Mapping):
        raise ValueError(f"a reference row must be a dict, got {type(row).__name__}")
    family = row.get("family")
    if family not in FAMILIES[space]:
        raise ValueError(
            f"a {space}-space reference row's family must be one of {list(FAMILIES[space])}, got {family!r}"
        )
    keys = set(row)
    if keys != _ROW_KEYS[family]:
        missing, unknown = sorted(_ROW_KEYS[family] - keys), sorted(keys - _ROW_KEYS[family])
        raise ValueError(
            f"a {family!r} row needs the keys {sorted(_ROW_KEYS[family])}: missing {missing}, unknown {unknown}"
        )
    timing = {"duration": DURATION, "ramp": RAMP}
    if family == "fourier":
        center, harmonics = row["center"], row["harmonics"]
        if not (isinstance(center, (list, tuple)) and len(center) == 3):
            raise ValueError(f"a fourier row's center must be 3 numbers, got {center!r}")
        if not (isinstance(harmonics, (list, tuple)) and len(harmonics) == 3):
            raise ValueError(f"a fourier row's harmonics must be 3 lists (one per coordinate), got {harmonics!r}")
        return harmonic_path(center, harmonics, space=TASK if space == "task" else JOINT, **timing)
    center = row["center"]
    if not (isinstance(center, (list, tuple)) and len(center) == 2):
        raise ValueError(f"a {family} row's center must be 2 numbers (x, z), got {center!r}")
    if family == "circle":
        if row["direction"] not in DIRECTIONS:
            raise ValueError(f"a circle row's direction must be one of {list(DIRECTIONS)}, got {row['direction']!r}")
        return harmonic_circle(
            tuple(center), row["radius"], row["period"], clockwise=row["direction"] == "clockwise",
            start_angle=row["start_angle"], alpha=row["alpha"], **timing,
        )  # fmt: skip
    return figure_eight(
        tuple(center), row["width"], row["height"], row["period"], orientation=row["orientation"],
        start_phase=row["start_phase"], alpha=row["alpha"], **timing,
    )  # fmt: skip


# ---------------------------------------------------------------- the bank
@dataclass(frozen=True)
class BankReference:
    """One reference of a bank: its index in its split, its family and its row (the stored numbers)."""

    index: int
    family: str
    row: Mapping[str, Any]
    space: str
    split: str

    def trajectory(self) -> HarmonicTrajectory:
        """The reference as a trajectory (task or joint space, as its bank)."""
        return reference_from_row(self.row, self.space)


@dataclass(frozen=True)
class ReferenceBank:
    """One split of one space's bank: its references, with what the file says of how they were made."""

    split: str
    space: str
    version: int
    references: tuple[BankReference, ...]
    rule: str
    constants: Mapping[str, Any]
    sha256: str

    def __len__(self) -> int:
        return len(self.references)

    def __getitem__(self, index: int) -> BankReference:
        return self.references[index]

    def __iter__(self) -> Iterator[BankReference]:
        return iter(self.references)


def load_references(split: str, space: str = "task", path: str | Path | None = None) -> ReferenceBank:
    """The ``split`` of the ``space`` ("task" or "joint") bank in the bank file (default ``BANK_FILE``).

    Raises:
        ValueError: for a split not in ``SPLITS`` or a space not in ``SPACES``, a missing file, or a
            file whose content does not match its checksum (or, for the bundled file, ``BANK_SHA256``).
    """
    if split not in SPLITS:
        raise ValueError(f"split must be one of {list(SPLITS)}, got {split!r}")
    if space not in SPACES:
        raise ValueError(f"space must be one of {list(SPACES)}, got {space!r}")
    file = BANK_FILE if path is None else Path(path).expanduser().resolve()
    if not file.is_file():
        raise ValueError(f"no reference bank at {file}: generate it with `python -m puma_gym.tasks.reference_bank`")
    status = file.stat()  # a file rewritten in place is read again
    return _load(str(file), status.st_mtime_ns, status.st_size)[space][split]


@functools.lru_cache(maxsize=4)
def _load(path: str, modified: int, size: int) -> dict[str, dict[str, ReferenceBank]]:
    file = Path(path)
    data = json.loads(file.read_text())
    stated = data.get("sha256")
    actual = content_sha256(data)
    if stated != actual or (file == BANK_FILE and BANK_SHA256 and actual != BANK_SHA256):
        raise ValueError(
            f"the reference bank {file} fails its checksum (sha256 {actual}, expected {stated}): it was edited"
        )
    constants = MappingProxyType(dict(data["constants"]))
    banks: dict[str, dict[str, ReferenceBank]] = {}
    for space in SPACES:
        banks[space] = {}
        for split in SPLITS:
            references = tuple(
                BankReference(k, row["family"], MappingProxyType(row), space, split)
                for k, row in enumerate(data["spaces"][space][split])
            )
            banks[space][split] = ReferenceBank(
                split, space, data["version"], references, data["rule"], constants, actual
            )
    return banks


def content_sha256(data: Mapping[str, Any]) -> str:
    """The sha256 of a bank's content: everything but the checksum, as canonical JSON."""
    content = {key: value for key, value in data.items() if key != "sha256"}
    return hashlib.sha256(json.dumps(content, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


def constants_record() -> dict[str, Any]:
    """The rule's numbers, as the file records them."""
    return {
        "duration": DURATION,
        "ramp": RAMP,
        "elbow": ELBOW,
        "check_period": CHECK_PERIOD,
        "torque_fraction": TORQUE_FRACTION,
        "joint_margin": JOINT_MARGIN,
        "elbow_margin": ELBOW_MARGIN,
        "decimals": DECIMALS,
        "model": "the bundled puma560_planar.xml (puma_gym.Puma()), no friction",
    }


# ---------------------------------------------------------------- making the bank
# Where the task-space families' centres (m) and hand angles (rad) are drawn from: uniform in this
# box, redrawn until the centre itself obeys the rule's position bounds (a shape about it may not).
CENTER_X, CENTER_Z, ALPHA = (-0.9, 0.95), (-0.3, 1.0), (-0.6, 0.6)


def _draw_center(rng: np.random.Generator, robot: Puma) -> list[float]:
    """(x, z, alpha) uniform in the box, among the poses in reach with the rule's margins."""
    limits = robot.joint_limits
    (l1, _), (l2, _), _ = robot.params.dh_links
    while True:
        pose = [rng.uniform(*CENTER_X), rng.uniform(*CENTER_Z), rng.uniform(*ALPHA)]
        solution = formulas.inverse_kinematics(robot.params, pose, elbow_sign(ELBOW), formulas.MATH)
        bend = abs(formulas.jacobian_determinant(solution.kinematics)) / (l1 * l2)
        inside = all(lo + JOINT_MARGIN <= q <= hi - JOINT_MARGIN for q, (lo, hi) in zip(solution.q, limits.tolist()))
        if abs(solution.cos_elbow) <= 1.0 and bend >= math.sin(ELBOW_MARGIN) and inside:
            return pose


def draw_row(rng: np.random.Generator, space: str, family: str, robot: Puma) -> dict[str, Any]:
    """One candidate row of ``family`` drawn from ``rng`` (before the rule's say), numbers rounded."""
    if space == "task":
        x, z, alpha = _draw_center(rng, robot)
        center = [x, z]
        if family == "circle":
            row = {
                "center": center, "radius": rng.uniform(0.04, 0.2), "period": rng.uniform(1.2, 6.0),
                "direction": DIRECTIONS[int(rng.integers(2))], "start_angle": rng.uniform(-math.pi, math.pi),
                "alpha": alpha,
            }  # fmt: skip
        elif family == "figure_eight":
            row = {
                "center": center, "width": rng.uniform(0.06, 0.25), "height": rng.uniform(0.03, 0.15),
                "period": rng.uniform(2.0, 7.0), "orientation": rng.uniform(-0.5 * math.pi, 0.5 * math.pi),
                "start_phase": rng.uniform(-math.pi, math.pi), "alpha": alpha,
            }  # fmt: skip
        else:
            amplitudes = (rng.uniform(0.04, 0.2), rng.uniform(0.04, 0.2), rng.uniform(0.0, 0.15))
            row = {
                "center": [x, z, alpha],
                "harmonics": [
                    _random_harmonics(rng, 3, amplitudes[0], (0.1, 0.8)),
                    _random_harmonics(rng, 3, amplitudes[1], (0.1, 0.8)),
                    _random_harmonics(rng, 2, amplitudes[2], (0.1, 0.5)),
                ],
            }
    else:
        limits = robot.joint_limits
        holdable = TORQUE_FRACTION * robot.torque_limits
        room = JOINT_MARGIN + 0.2
        while True:  # the centre: a configuration the motors can hold with the rule's headroom
            center = rng.uniform(limits[:, 0] + room, limits[:, 1] - room)
            if np.all(np.abs(robot.gravity(center)) <= holdable):
                break
        row = {
            "center": center.tolist(),
            "harmonics": [
                _random_harmonics(rng, 3, rng.uniform(0.1, amplitude), (0.1, 0.7)) for amplitude in (0.5, 0.6, 0.8)
            ],
        }
    return _round({"family": family, **row})


def _random_harmonics(rng: np.random.Generator, count: int, amplitude: float, hertz: tuple[float, float]) -> list:
    """``count`` terms whose amplitudes share ``amplitude`` at random, frequencies uniform in ``hertz``."""
    weights = rng.dirichlet(np.ones(count))
    return [[amplitude * w, 2.0 * math.pi * rng.uniform(*hertz), rng.uniform(-math.pi, math.pi)] for w in weights]


def _round(value: Any) -> Any:
    if isinstance(value, dict):
        return {key: _round(v) for key, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_round(v) for v in value]
    if isinstance(value, (float, np.floating)):
        return round(float(value), DECIMALS)
    return value


def draw_split(
    rng: np.random.Generator, space: str, count: int, robot: Puma, seen: set[str]
) -> tuple[list[dict[str, Any]], int]:
    """``count`` rows obeying ``RULE``, the families in turn, and how many draws that took."""
    families = FAMILIES[space]
    rows, draws = [], 0
    while len(rows) < count:
        family = families[len(rows) % len(families)]
        row = draw_row(rng, space, family, robot)
        draws += 1
        key = json.dumps(row, sort_keys=True)
        if key in seen or first_violation(reference_from_row(row, space), robot) is not None:
            continue
        seen.add(key)
        rows.append(row)
    return rows, draws


def generate(path: Path = BANK_FILE, sizes: Mapping[str, int] = SPLIT_SIZES, log=print) -> str:
    """Draw every split of both spaces and write the bank file; returns its sha256."""
    robot = Puma()
    spaces: dict[str, dict[str, list]] = {}
    for space in SPACES:
        seen: set[str] = set()
        spaces[space] = {}
        for split in SPLITS:
            began = time.perf_counter()
            rows, draws = draw_split(np.random.default_rng(SPLIT_SEEDS[space][split]), space, sizes[split], robot, seen)
            spaces[space][split] = rows
            log(f"{space} {split}: {len(rows)} references from {draws} draws in {time.perf_counter() - began:.1f} s")
    data = {
        "version": BANK_VERSION,
        "rule": RULE,
        "constants": constants_record(),
        "families": {space: list(FAMILIES[space]) for space in SPACES},
        "seeds": SPLIT_SEEDS,
        "spaces": spaces,
    }
    data["sha256"] = content_sha256(data)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, sort_keys=True, separators=(",", ":")) + "\n")
    return data["sha256"]


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description="Generate the tracking reference banks (" + RULE + ").")
    parser.add_argument("--out", default=str(BANK_FILE), help="the bank file to write")
    for split in SPLITS:
        parser.add_argument(f"--{split}", type=int, default=SPLIT_SIZES[split], help=f"references in {split}")
    args = parser.parse_args(argv)
    sizes = {split: getattr(args, split) for split in SPLITS}
    if any(size < 1 for size in sizes.values()):
        raise SystemExit("every split needs at least 1 reference")
    digest = generate(Path(args.out), sizes)
    print(f"wrote {args.out}: sha256 {digest}")


if __name__ == "__main__":
    main()


__all__ = [
    "BANK_FILE",
    "BOUNDS",
    "FAMILIES",
    "RULE",
    "SPACES",
    "SPLITS",
    "BankReference",
    "ReferenceBank",
    "Violation",
    "first_violation",
    "load_references",
    "reference_from_row",
]
