"""The track task: follow a reference drawn from a held-out bank, in task space or in joint space.

Each reset draws one reference of a split of the bank (``puma_gym.tasks.reference_bank``): a
circle, a figure-eight or a smooth random curve of the tool (``space="task"``), or a smooth random
joint curve (``space="joint"``), so that what a learned model is chosen on (validation) and scored
on (test) are references it never trained on.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from puma_gym.tasks.base import EpisodeReferences, StayWithin, Task, TaskContext, episode_steps, noisy_start
from puma_gym.tasks.documentation import Argument, TaskDoc
from puma_gym.tasks.reference_bank import (
    DURATION,
    ELBOW,
    FAMILIES,
    RULE,
    SPACES,
    SPLIT_SIZES,
    SPLITS,
    first_violation,
    load_references,
    reference_from_row,
)
from puma_gym.trajectories import JOINT, TASK, Trajectory, to_joint_space, to_task_space
from puma_gym.validation import Interval, is_integer

SETTLE_TIME = 0.2  # s excluded from the success test (the start transient)
# Per space: the default success tolerance (m of the tool's position, or rad on every joint) and
# the reward's normalisers of the error and its rate.
SUCCESS_TOLERANCE = {"task": 0.005, "joint": 0.01}
TRACKING_SCALE = {"task": (0.05, 0.05, 0.5), "joint": (0.1, 0.1, 0.1)}  # m, m, rad / rad
VELOCITY_SCALE = {"task": (0.25, 0.25, 2.5), "joint": (1.0, 1.0, 1.0)}  # per s
RANGES = {
    "success_tolerance": Interval(0, 1, "m or rad", open_low=True),
    # Every reference keeps JOINT_MARGIN inside the joint limits, so a start this noisy stays inside them.
    "reset_noise_scale": Interval(0, 0.1, "rad"),
}
PATH_SAMPLE_PERIOD = 0.02  # s between the drawn points of the tool's path
OWN = "user"  # the split (and the family of a Trajectory) of a user's own reference


@dataclass(frozen=True)
class StayWithinJoints:
    """Success while every joint's error has stayed within ``tolerance`` (rad) since ``settle_time`` (s).

    The memory is the worst joint error seen after the settling time.
    """

    tolerance: float
    settle_time: float
    needs_goal: ClassVar[bool] = False

    def initial(self) -> float:
        return 0.0

    def update(self, memory, time, error, q, qd, goal, ops):
        e0, e1, e2 = error
        worst = ops.maximum(ops.maximum(abs(e0), abs(e1)), abs(e2))
        memory = ops.where(time >= self.settle_time - 1e-12, ops.maximum(memory, worst), memory)
        return memory <= self.tolerance, memory


def track_task(
    context: TaskContext,
    *,
    space: str = "task",
    split: str = "train",
    index: int | None = None,
    success_tolerance: float | None = None,
    reset_noise_scale: float = 0.0,
) -> Task:
    """The track task in ``context``; the arguments are ``DOC``'s table.

    ``reset(options={"index": k})`` tracks reference k of the split; ``reset(options={"reference": r})``
    tracks ``r``, a ``Trajectory`` of the task's space or a dict in the bank's row format, once it
    passes the bank's rule.

    Raises:
        ValueError: for an argument outside its range or an unknown space or split.
    """
    if space not in SPACES:
        raise ValueError(f"space must be one of {list(SPACES)}, got {space!r}")
    bank = load_references(split, space)  # refuses an unknown split, naming the choices
    fixed = None if index is None else _checked_index(index, bank, "index")
    tolerance = SUCCESS_TOLERANCE[space] if success_tolerance is None else success_tolerance
    tolerance = RANGES["success_tolerance"].check(tolerance, "success_tolerance")
    noise = RANGES["reset_noise_scale"].check(reset_noise_scale, "reset_noise_scale")
    robot, nominal = context.robot, context.nominal
    steps = episode_steps(DURATION, context.dt, "the track episode")
    built: dict[int, tuple] = {}  # a bank reference's trajectories, built once per task

    def references(primary: Trajectory) -> tuple[Trajectory, Trajectory, np.ndarray]:
        if space == "task":
            joint, task = to_joint_space(primary, robot, elbow=ELBOW), primary
        else:
            joint, task = primary, to_task_space(primary, robot)
        outline = task.sample(PATH_SAMPLE_PERIOD)[1].q[:, :2]
        return joint, task, outline

    def from_bank(k: int) -> tuple:
        if k not in built:
            entry = bank[k]
            info = {"reference_index": k, "reference_family": entry.family, "reference_split": split}
            built[k] = (*references(entry.trajectory()), info)
        return built[k]

    def reset(rng: np.random.Generator, options: Mapping[str, Any] | None = None) -> EpisodeReferences:
        if options:
            joint, task, outline, info = _from_options(options)
        else:
            k = fixed if fixed is not None else int(rng.integers(len(bank)))
            joint, task, outline, info = from_bank(k)
        # The start noise is drawn even when zero, after the reference (the order fixes what a seed gives).
        start = noisy_start(rng, joint.start, noise)
        return EpisodeReferences(start, joint, task, None, outline, None, info)

    def _from_options(options: Mapping[str, Any]) -> tuple:
        unknown = sorted(set(options) - {"index", "reference"})
        if unknown or len(options) != 1:
            raise ValueError(f"reset options must be one of 'index' or 'reference', got {sorted(options)}")
        if "index" in options:
            return from_bank(_checked_index(options["index"], bank, "reset option 'index'"))
        primary, family = _own_reference(options["reference"], space)
        violation = first_violation(primary, nominal)
        if violation is not None:
            raise ValueError(f"reset option 'reference' {violation.message}")
        return (*references(primary), {"reference_index": -1, "reference_family": family, "reference_split": OWN})

    return Task(
        name="track",
        reset=reset,
        error_space=TASK if space == "task" else JOINT,
        success=StayWithin(tolerance, SETTLE_TIME) if space == "task" else StayWithinJoints(tolerance, SETTLE_TIME),
        steps=steps,
        tracking_scale=TRACKING_SCALE[space],
        velocity_scale=VELOCITY_SCALE[space],
        seed_independent=fixed is not None and noise == 0.0,
    )


def _checked_index(index: object, bank, name: str) -> int:
    if not (is_integer(index) and 0 <= index < len(bank)):
        raise ValueError(
            f"{name} must be an integer in [0, {len(bank) - 1}] (the {bank.split} split's {bank.space}-space "
            f"references), got {index!r}"
        )
    return int(index)


def _own_reference(reference: object, space: str) -> tuple[Trajectory, str]:
    """A user's reference as a trajectory of ``space``, and its family."""
    wanted = TASK if space == "task" else JOINT
    if isinstance(reference, Trajectory):
        if reference.space is not wanted:
            raise ValueError(
                f"reset option 'reference' must be a {wanted.name}-space Trajectory for this task, got a "
                f"{reference.space.name}-space one"
            )
        if reference.duration > DURATION + 1e-12:
            raise ValueError(
                f"reset option 'reference' lasts {reference.duration:.6g} s, longer than the episode, {DURATION:g} s"
            )
        return reference, OWN
    if isinstance(reference, Mapping):
        return reference_from_row(reference, space), str(reference["family"])
    raise ValueError(
        f"reset option 'reference' must be a {wanted.name}-space Trajectory or a dict in the bank's row format, "
        f"got {type(reference).__name__}"
    )


DOC = TaskDoc(
    summary="track a reference drawn from a held-out bank",
    description=(
        "Each reset draws one reference, uniformly from the `split` of the tracking reference bank "
        "(`puma_gym.tasks.reference_bank`, a versioned file checked against its sha256 at load): "
        f"{SPLIT_SIZES['train']} train, {SPLIT_SIZES['validation']} validation and {SPLIT_SIZES['test']} "
        "test references for each space, each split drawn from its own seeded stream and none in two "
        "splits, so that a model is trained on `train`, chosen on `validation` and scored on `test`. "
        f'In task space (`space="task"`) the families are {", ".join(FAMILIES["task"])}: circles of varied '
        "centre, radius, period, direction and hand angle; 1:2 Lissajous figure-eights of varied size, "
        "orientation and period; smooth random curves (random harmonics on x and z, a small variation of "
        "the hand angle); a third of each. The joint reference is the tool's mapped through the "
        f"closed-form IK, elbow {ELBOW}, and the tracking error is measured in task space. In joint space "
        '(`space="joint"`) they are smooth random joint curves (random harmonics about a holdable '
        "configuration); the task reference is the tool along them, and the error is measured in joint "
        "space. Every reference is a harmonic path x(t) = c + sum_k a_k sin(w_k phi(t) + p_k) whose "
        "phase phi ramps from rest and back to rest (a quintic smoothstep of its rate over 0.5 s at each "
        f"end), lasts {DURATION:g} s with exact derivatives, and obeys the bank's rule: {RULE}."
    ),
    starting_state=(
        "At rest on the start of the episode's reference (its velocity and acceleration are zero "
        "there), plus U(-s, s) noise on each joint, s = `reset_noise_scale` (default 0). "
        '`reset(options={"index": k})` tracks reference k of the split, and `index=k` fixes it for every '
        'reset; `reset(options={"reference": r})` tracks a reference of one\'s own, `r` a `Trajectory` of '
        "the task's space (at most the episode's length; a shorter one holds its end) or a dict in the "
        "bank's row format, once it passes the bank's rule (else a `ValueError` names the bound it breaks "
        "and the first time and value that break it). The reset info holds `reference_index` (-1 for "
        f"one's own), `reference_family` and `reference_split` (\"{OWN}\" for one's own)."
    ),
    success=(
        f'`info["is_success"]` is True while the error has stayed within `success_tolerance` since '
        f"{SETTLE_TIME:g} s into the episode: the tool's position error in task space (default "
        f"{SUCCESS_TOLERANCE['task'] * 1e3:g} mm), every joint's error in joint space (default "
        f"{SUCCESS_TOLERANCE['joint']:g} rad). Its value at the last step is the episode's success."
    ),
    length=f"The references' length, {DURATION:g} s, for every reference (a vector env's arms end together).",
    arguments=(
        Argument("space", "str", ", ".join(f'`"{s}"`' for s in SPACES), "the bank, and the space of the error"),
        Argument("split", "str", ", ".join(f'`"{s}"`' for s in SPLITS), "the bank's split the references come from"),
        Argument("index", "int or None", "`None`, or an integer in [0, the split's size - 1]", "one fixed reference"),
        Argument(
            "success_tolerance",
            "float or None",
            str(RANGES["success_tolerance"]),
            f"the error bound for success (`None`: {SUCCESS_TOLERANCE['task'] * 1e3:g} mm or "
            f"{SUCCESS_TOLERANCE['joint']:g} rad)",
        ),
        Argument("reset_noise_scale", "float", str(RANGES["reset_noise_scale"]), "start noise"),
    ),
)
