"""The registered ids: ``PumaEnv`` with a task and its keyword arguments, and what each one is."""

from __future__ import annotations

from dataclasses import dataclass, field

import gymnasium

from puma_gym.trajectories.course import BLEND_LAPS

ENTRY_POINT = "puma_gym.envs.env:PumaEnv"
VECTOR_ENTRY_POINT = "puma_gym.envs.vector_env:PumaVectorEnv"


@dataclass(frozen=True)
class Registration:
    """One id: its task, the task's keyword arguments, what it is (for the course's ids, the course
    report's part), whether ``gymnasium.make_vec`` builds the native ``PumaVectorEnv`` for it (every
    built-in id does) or falls back to Gymnasium's ``SyncVectorEnv``, and its bank, if it has one."""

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

    @property
    def has_bank(self) -> bool:
        """Whether the id's episodes can be drawn from a split of a bank (``split_argument``)."""
        return self.split_argument is not None


REGISTRATIONS = {
    "PumaReach-v0": Registration(
        "reach",
        {},
        "course part B (njtrack, proj1): home to `ready` along the computeTf cubic, then hold",
        error_space="joint",
    ),
    "PumaCircle-v0": Registration(
        "circle",
        {},
        "course part C1 (proj2): one lap in 5 s at constant speed; the reference jumps from rest to "
        "0.25 m/s at t = 0, the transient the blend of PumaCircleBlend-v0 removes",
    ),
    "PumaCircleBlend-v0": Registration(
        "circle",
        {"laps": BLEND_LAPS, "profile": "blend"},
        "course part C3 (proj3): the same circle, 3 laps under a parabolic blend (2 pi / 25 rad/s^2 to "
        "2 pi / 5 rad/s, cruise, brake), 20 s with no velocity step at either end (deceleration "
        "corrected, errata item 3)",
    ),
    "PumaReachMinTime-v0": Registration(
        "min_time",
        {},
        "the course's question, how fast the arm can get there under its torque limits: home to `ready` "
        "and stop, scored against the CasADi minimum time",
        split_argument="bank",
        episode_option="pair",
        error_space="joint",
    ),
    "PumaTrack-v0": Registration(
        "track",
        {},
        "held-out tool references: circles, figure-eights and smooth random curves of the task-space "
        "reference bank, 4 s each from rest, the error in task space",
        split_argument="split",
        episode_option="index",
    ),
    "PumaTrackJoint-v0": Registration(
        "track",
        {"space": "joint"},
        "held-out joint references: smooth random joint curves of the joint-space reference bank, 4 s "
        "each from rest, the error in joint space",
        split_argument="split",
        episode_option="index",
        error_space="joint",
    ),
}
ENV_IDS = tuple(REGISTRATIONS)
# The ids that follow a reference (the tracking reward and observation), and the minimum-time ones.
MIN_TIME_IDS = tuple(env_id for env_id, registration in REGISTRATIONS.items() if registration.task == "min_time")
TRACKING_IDS = tuple(env_id for env_id in ENV_IDS if env_id not in MIN_TIME_IDS)


def register_all() -> None:
    """Register every id with Gymnasium (once): ``PumaEnv`` (``ENTRY_POINT``) inside this package's
    env checker for ``make``, ``PumaVectorEnv`` for ``make_vec``. The env owns its episode length:
    no TimeLimit."""
    # Gymnasium 1.4's PassiveEnvChecker leaves the env broken after a refused first reset (its
    # first step then raises a TypeError): the entry point wraps PumaEnv in puma_gym.envs.checker's
    # EnvChecker, the same checks without that flaw, and disable_env_checker keeps make from adding
    # Gymnasium's as well. gymnasium.make(id) still checks every env.
    checked_entry_point = "puma_gym.envs.checker:make_env"
    for env_id, registration in REGISTRATIONS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(
                env_id,
                entry_point=checked_entry_point,
                vector_entry_point=VECTOR_ENTRY_POINT if registration.native_vector else None,
                kwargs={"task": registration.task, **registration.kwargs},
                max_episode_steps=None,
                disable_env_checker=True,
            )
