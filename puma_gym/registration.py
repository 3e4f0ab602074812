"""The registered ids: ``PumaEnv`` with a task and its keyword arguments, and what each one is."""

from __future__ import annotations

from dataclasses import dataclass, field

import gymnasium

from puma_gym.tasks.objectives import OBJECTIVES, Objective
from puma_gym.trajectories.course import BLEND_LAPS

ENTRY_POINT = "puma_gym.envs.env:PumaEnv"
VECTOR_ENTRY_POINT = "puma_gym.envs.vector_env:PumaVectorEnv"


@dataclass(frozen=True)
class Registration:
    """One id: its task, the task's keyword arguments, what it is (for the course's ids, the course
    report's part), whether ``gymnasium.make_vec`` builds the native ``PumaVectorEnv`` for it (every
    built-in id does) or falls back to Gymnasium's ``SyncVectorEnv``, its bank, if it has one, and what
    the layers above ask of it: its objective, where and how its error is measured, and the error a
    policy must stay within to survive a sweep's mismatch.

    ``objective`` is the task's (``Task.objective``: a test builds every id and compares); ``task``
    is a name of ``puma_gym.tasks.TASKS`` or a builder ``task(context, **kwargs) -> Task``."""

    task: str
    kwargs: dict = field(default_factory=dict)
    summary: str = ""
    native_vector: bool = True
    # An id whose episodes come from a bank with train / validation / test splits: the env kwarg
    # that picks the split, and the reset option that picks an episode of it (None: no bank).
    split_argument: str | None = None
    episode_option: str | None = None
    # Where the id measures its tracking error ("task": the tool's pose, "joint": the joint angles):
    # what a policy trained on it observes as its error, so what it can be run on.
    error_space: str = "task"
    objective: Objective = OBJECTIVES["tracking"]
    # The largest median RMS error (in error_unit) of a policy that survives a sweep's mismatch;
    # None: the id is not for sweeps (its figure is not a tracking error).
    survival_tolerance: float | None = None

    @property
    def has_bank(self) -> bool:
        """Whether the id's episodes can be drawn from a split of a bank (``split_argument``)."""
        return self.split_argument is not None

    @property
    def error_key(self) -> str:
        """The info entry of its tracking error: the tool's position error (m) in task space, the joint
        error (rad) in joint space (the minimum-time id's is the distance to the goal)."""
        return ERROR_KEYS[self.error_space]

    @property
    def error_unit(self) -> str:
        """The unit a table shows its tracking error in: mm (task space) or mrad (joint space)."""
        return ERROR_UNITS[self.error_space]


# Per error space: the info entry of the error and the unit a table shows it in.
ERROR_KEYS = {"task": "position_error", "joint": "joint_error"}
ERROR_UNITS = {"task": "mm", "joint": "mrad"}
# The survival tolerances of a sweep (error_unit): the bank ids' are the course ids' of the same space.
TASK_TOLERANCE, JOINT_TOLERANCE = 5.0, 20.0


REGISTRATIONS = {
    "PumaReach-v0": Registration(
        "reach",
        {},
        "course part B (njtrack, proj1): home to `ready` along the computeTf cubic, then hold",
        error_space="joint",
        survival_tolerance=JOINT_TOLERANCE,
    ),
    "PumaCircle-v0": Registration(
        "circle",
        {},
        "course part C1 (proj2): one lap in 5 s at constant speed; the reference jumps from rest to "
        "0.25 m/s at t = 0, the transient the blend of PumaCircleBlend-v0 removes",
        survival_tolerance=TASK_TOLERANCE,
    ),
    "PumaCircleBlend-v0": Registration(
        "circle",
        {"laps": BLEND_LAPS, "profile": "blend"},
        "course part C3 (proj3): the same circle, 3 laps under a parabolic blend (2 pi / 25 rad/s^2 to "
        "2 pi / 5 rad/s, cruise, brake), 20 s with no velocity step at either end (deceleration "
        "corrected, errata item 3)",
        survival_tolerance=TASK_TOLERANCE,
    ),
    "PumaReachMinTime-v0": Registration(
        "min_time",
        {},
        "the course's question, how fast the arm can get there under its torque limits: home to `ready` "
        "and stop, scored against the CasADi minimum time",
        split_argument="bank",
        episode_option="pair",
        error_space="joint",
        objective=OBJECTIVES["min_time"],
    ),
    "PumaTrack-v0": Registration(
        "track",
        {},
        "held-out tool references: circles, figure-eights and smooth random curves of the task-space "
        "reference bank, 4 s each from rest, the error in task space",
        split_argument="split",
        episode_option="index",
        survival_tolerance=TASK_TOLERANCE,
    ),
    "PumaTrackJoint-v0": Registration(
        "track",
        {"space": "joint"},
        "held-out joint references: smooth random joint curves of the joint-space reference bank, 4 s "
        "each from rest, the error in joint space",
        split_argument="split",
        episode_option="index",
        error_space="joint",
        survival_tolerance=JOINT_TOLERANCE,
    ),
}
ENV_IDS = tuple(REGISTRATIONS)
# The ids that follow a reference (the tracking reward and observation), and the minimum-time ones.
MIN_TIME_IDS = tuple(env_id for env_id, registration in REGISTRATIONS.items() if registration.objective.arrives)
TRACKING_IDS = tuple(env_id for env_id in ENV_IDS if env_id not in MIN_TIME_IDS)


def task_changes() -> dict[str, Registration]:
    """The ids this process registered or replaced since importing the package (``register_task``):
    what a worker process, which knows only the built-in ids, must be given."""
    return {env_id: r for env_id, r in REGISTRATIONS.items() if _BUILT_IN.get(env_id) is not r}


def register_task(env_id: str, registration: Registration, *, overwrite: bool = False) -> Registration:
    """Add a task of your own: ``REGISTRATIONS[env_id]`` and its Gymnasium id, after which
    ``gymnasium.make(env_id)``, compare, evaluate and sweep run it like a built-in id, asking its
    registration (and its objective) what they report.

    Raises:
        ValueError: for an id that is taken (unless ``overwrite``) or not of Gymnasium's form
            ``Name-v<version>``, or a registration that is not a ``Registration``.
    """
    if not isinstance(registration, Registration):
        raise ValueError(f"registration must be a Registration, got {type(registration).__name__}")
    if not isinstance(env_id, str) or not env_id[:1].isalpha() or "-v" not in env_id:
        raise ValueError(f"env_id must be of the form Name-v<version>, got {env_id!r}")
    if env_id in REGISTRATIONS and not overwrite:
        raise ValueError(f"{env_id} is registered already: pass overwrite=True to replace it")
    REGISTRATIONS[env_id] = registration
    gymnasium.registry.pop(env_id, None)
    _register(env_id, registration)
    return registration


def _register(env_id: str, registration: Registration) -> None:
    # Gymnasium 1.4's PassiveEnvChecker leaves the env broken after a refused first reset (its
    # first step then raises a TypeError): the entry point wraps PumaEnv in puma_gym.envs.checker's
    # EnvChecker, the same checks without that flaw, and disable_env_checker keeps make from adding
    # Gymnasium's as well. gymnasium.make(id) still checks every env.
    gymnasium.register(
        env_id,
        entry_point="puma_gym.envs.checker:make_env",
        vector_entry_point=VECTOR_ENTRY_POINT if registration.native_vector else None,
        kwargs={"task": registration.task, **registration.kwargs},
        max_episode_steps=None,
        disable_env_checker=True,
    )


# The ids as the package defines them: ``task_changes`` is what a process added or replaced since.
_BUILT_IN: dict[str, Registration] = dict(REGISTRATIONS)


def register_all() -> None:
    """Register every id with Gymnasium (once): ``PumaEnv`` (``ENTRY_POINT``) inside this package's
    env checker for ``make``, ``PumaVectorEnv`` for ``make_vec``. The env owns its episode length:
    no TimeLimit."""
    for env_id, registration in REGISTRATIONS.items():
        if env_id not in gymnasium.registry:
            _register(env_id, registration)
