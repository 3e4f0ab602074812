"""PumaCircle-v0: track a task-space circle with the tool, hand held upright (seed part C1, proj2)."""

from __future__ import annotations

import math
from typing import Any, ClassVar

import numpy as np
from gymnasium.utils import EzPickle

from puma_gym import tasks
from puma_gym.envs.arguments import MAX_EPISODE_TIME, Argument
from puma_gym.envs.base import Measurement, PumaEnv, Reference, documented
from puma_gym.trajectories import TASK, CircleTrajectory, circle, to_joint_space
from puma_gym.validation import Interval

PROFILES = ("constant", "blend", "time_optimal")
RANGES = {
    "period": Interval(0, 600, "s", open_low=True),
    "laps": Interval(0, 100, open_low=True),
    "acceleration": Interval(0, 1000, "rad/s^2", open_low=True),
    "success_tolerance": Interval(0, 1, "m", open_low=True),
}


@documented
class PumaCircleEnv(PumaEnv):
    r"""
    ## Description
    The planar PUMA 560 starts at rest with its tool on the start of a circle in the x-z plane
    (by default centre (0.6, 0.35) m, radius 0.2 m, start (0.8, 0.35) m) and must make the tool
    follow the circle counter-clockwise (z up) at the reference's speed, one lap in 5 s, with the
    hand angle alpha held at 0 (upright). The reference moves at constant speed from t = 0, so it
    jumps from rest to 0.25 m/s at the start: the transient the blend of `PumaCircleBlend-v0`
    removes. This is the seed report's part C1 (proj2).

    ## Action Space
    `Box(-1, 1, (3,), float32)`: the joint torques divided by the torque limits
    (156.4, 89.4, 20.1) N m. Finite actions outside [-1, 1] are clipped (the motors saturate);
    NaN, inf or a wrong shape raise `ValueError` and leave the environment usable.

    ACTION_TABLE

    ## Observation Space
    `Box(-Inf, Inf, (37,), float64)`. Both references are given, so that task-space and
    joint-space controllers can run on the observation alone: the joint reference is the circle
    mapped through the closed-form IK on the elbow-down branch (q = ik(x), qd = J^-1 xd,
    qdd = J^-1 (xdd - Jdot qd)). The tracking error of this task is measured in task space.

    OBSERVATION_TABLE

    The bounds are infinite because the state of a torque-driven arm is not bounded a priori
    (the joint limits are soft constraints).

    ## Rewards
    reward = reward_tracking + reward_velocity + reward_control, each in `info`:
    - reward_tracking = -w_tracking tanh(|e / s_e|), e = x - x_ref (m, m, rad),
      s_e = `tracking_scale` (default (0.05 m, 0.05 m, 0.5 rad));
    - reward_velocity = -w_velocity tanh(|edot / s_v|), s_v = `velocity_scale` (0.25 m/s, 0.25 m/s,
      2.5 rad/s);
    - reward_control = -w_control mean(action^2).
    Each term lies in [-w, 0]: with the default weights (1, 0.1, 0.05) a controller that tracks
    within a millimetre earns about -0.03 to 0 per step, a poor one about -1.

    ## Starting State
    At rest at the IK solution (elbow down) of the circle's start, plus U(-s, s) noise on each
    joint, s = `reset_noise_scale` (default 0: the arm starts exactly on the circle).

    ## Episode End
    ### Termination
    Only when the simulation diverges (a non-finite state or a MuJoCo warning): then
    `info["diverged"]` is True, the observation is the last finite one and the reward the worst
    possible, -(sum of the weights).
    ### Truncation
    When the reference ends: laps x period = 2500 steps of 2 ms by default (the registered
    `max_episode_steps`). The env truncates itself at its own length, so for a longer
    configuration (more laps, a longer period) pass `max_episode_steps=-1` (or
    `env.unwrapped.episode_steps`) to `gymnasium.make`. `info["is_success"]` is True while the
    tool's position error has stayed within `success_tolerance` (5 mm) since 0.2 s into the
    episode; its value at the last step is the episode's success.

    ## Arguments
    ARGUMENTS_TABLE

    Circles that leave the workspace (out of reach, or outside the joint limits on the elbow-down
    branch) are refused at construction with a `ValueError` naming the first such point.
    """

    primary_space: ClassVar = TASK
    task_arguments: ClassVar = (
        Argument("center", "2 floats", "inside the workspace (see below)", "m, (x, z)"),
        Argument("radius", "float", "> 0, inside the workspace", "m"),
        Argument("period", "float", str(RANGES["period"]), "s per lap at cruise speed (`time_optimal` ignores it)"),
        Argument("laps", "float", str(RANGES["laps"]), f"laps in an episode (at most {MAX_EPISODE_TIME:g} s in all)"),
        Argument("direction", "str", '`"counterclockwise"`, `"clockwise"`', "z up, seen from the `side` camera"),
        Argument("profile", "str", ", ".join(f"`{p!r}`" for p in PROFILES), "the time law of the path angle"),
        Argument(
            "acceleration", "float", str(RANGES["acceleration"]), "`blend` only: bound on beta_ddot (`None`: 2 pi / 25)"
        ),
        Argument("success_tolerance", "float", str(RANGES["success_tolerance"]), "position error bound for success"),
    )
    settle_time: ClassVar[float] = 0.2  # s excluded from the success test (the start transient)

    def __init__(
        self,
        center: tuple[float, float] = tasks.CIRCLE_CENTER,
        radius: float = tasks.CIRCLE_RADIUS,
        period: float = tasks.CIRCLE_PERIOD,
        laps: float = 1,
        direction: str = "counterclockwise",
        profile: str = "constant",
        acceleration: float | None = None,
        success_tolerance: float = 0.005,
        reset_noise_scale: float = 0.0,
        **kwargs: Any,
    ) -> None:
        PumaEnv.__init__(self, reset_noise_scale=reset_noise_scale, **kwargs)
        EzPickle.__init__(
            self,
            center=center,
            radius=radius,
            period=period,
            laps=laps,
            direction=direction,
            profile=profile,
            acceleration=acceleration,
            success_tolerance=success_tolerance,
            reset_noise_scale=reset_noise_scale,
            **kwargs,
        )
        self._success_tolerance = RANGES["success_tolerance"].check(success_tolerance, "success_tolerance")
        period, laps = RANGES["period"].check(period, "period"), RANGES["laps"].check(laps, "laps")
        if acceleration is not None:
            acceleration = RANGES["acceleration"].check(acceleration, "acceleration")
        self.circle = self._build_circle(center, radius, period, laps, direction, profile, acceleration)
        self._check_episode_time(self.circle.duration, f"the circle ({laps:g} laps, profile {profile!r})")
        self.joint_reference = to_joint_space(self.circle, self.robot, elbow="down")
        self._check_reset_noise(self.joint_reference.start)
        self._episode_steps = math.ceil(self.circle.duration / self.dt - 1e-9)
        self._path_markers = self.circle.outline()
        self._worst_error = 0.0

    def _build_circle(self, center, radius, period, laps, direction, profile, acceleration) -> CircleTrajectory:
        if profile not in PROFILES:
            raise ValueError(f"profile must be one of {PROFILES}, got {profile!r}")
        if profile != "blend" and acceleration is not None:
            raise ValueError("acceleration applies to profile='blend' only")
        if profile == "blend" and acceleration is None:
            acceleration = tasks.BLEND_ACCELERATION
        if profile == "time_optimal":
            # Checks the arguments and the workspace before planning.
            geometry = circle(center, radius, period=period, laps=laps, direction=direction, robot=self.robot)
            # Imported here: the planners pull in CasADi and SciPy, which the other profiles do not need.
            from puma_gym.planning.circle import time_optimal_circle_law

            law = time_optimal_circle_law(self._params, geometry.center, geometry.radius, float(laps), direction)
            return circle(geometry.center, geometry.radius, laps=laps, direction=direction, path=law)
        return circle(
            center, radius, period=period, laps=laps, direction=direction, acceleration=acceleration, robot=self.robot
        )

    @property
    def episode_steps(self) -> int:
        return self._episode_steps

    def reset_model(self) -> np.ndarray:
        self._worst_error = 0.0
        return self._start(self._noisy(self.joint_reference.start))

    def _references(self, time: float) -> tuple[Reference, Reference]:
        task = self.circle.values_at(time)
        return self.joint_reference.map_values(*task), task

    def _is_success(self, state: Measurement) -> bool:
        if state.time >= self.settle_time - 1e-12:
            error = math.hypot(state.error[0], state.error[1])
            self._worst_error = max(self._worst_error, error)
        return self._worst_error <= self._success_tolerance
