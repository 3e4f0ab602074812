"""The circle task: the tool tracks a task-space circle with the hand upright (course parts C1, C3)."""

from __future__ import annotations

import numpy as np

from puma_gym.tasks.base import (
    MAX_EPISODE_TIME,
    EpisodeReferences,
    StayWithin,
    Task,
    TaskContext,
    check_reset_noise,
    episode_steps,
    noisy_start,
)
from puma_gym.tasks.documentation import Argument, TaskDoc
from puma_gym.trajectories import TASK, CircleTrajectory, circle, to_joint_space
from puma_gym.trajectories.course import BLEND_ACCELERATION, CIRCLE_CENTER, CIRCLE_PERIOD, CIRCLE_RADIUS
from puma_gym.validation import Interval

PROFILES = ("constant", "blend", "min_time")
RANGES = {
    "period": Interval(0, 600, "s", open_low=True),
    "laps": Interval(0, 100, open_low=True),
    "acceleration": Interval(0, 1000, "rad/s^2", open_low=True),
    "success_tolerance": Interval(0, 1, "m", open_low=True),
}
SETTLE_TIME = 0.2  # s excluded from the success test (the start transient)
TRACKING_SCALE = (0.05, 0.05, 0.5)  # m, m, rad
VELOCITY_SCALE = (0.25, 0.25, 2.5)  # m/s, m/s, rad/s


def circle_task(
    context: TaskContext,
    *,
    center: tuple[float, float] = CIRCLE_CENTER,
    radius: float = CIRCLE_RADIUS,
    period: float = CIRCLE_PERIOD,
    laps: float = 1,
    direction: str = "counterclockwise",
    profile: str = "constant",
    acceleration: float | None = None,
    success_tolerance: float = 0.005,
    reset_noise_scale: float = 0.0,
) -> Task:
    """The circle task in ``context``; the arguments are ``DOC``'s table.

    Raises:
        ValueError: for an argument outside its range, a circle that leaves the workspace (the
            first point out of reach named), or an episode longer than ``MAX_EPISODE_TIME``.
    """
    robot, dt = context.robot, context.dt
    tolerance = RANGES["success_tolerance"].check(success_tolerance, "success_tolerance")
    period, laps = RANGES["period"].check(period, "period"), RANGES["laps"].check(laps, "laps")
    if acceleration is not None:
        acceleration = RANGES["acceleration"].check(acceleration, "acceleration")
    ring = _circle(robot, center, radius, period, laps, direction, profile, acceleration)
    steps = episode_steps(ring.duration, dt, f"the circle ({laps:g} laps, profile {profile!r})")
    joint = to_joint_space(ring, robot, elbow="down")
    start = joint.start
    noise = check_reset_noise(reset_noise_scale, start, robot.joint_limits)
    outline = ring.outline()[:, :2]

    def reset(rng: np.random.Generator) -> EpisodeReferences:
        return EpisodeReferences(noisy_start(rng, start, noise), joint, ring, None, outline)

    return Task(
        name="circle",
        reset=reset,
        error_space=TASK,
        success=StayWithin(tolerance, SETTLE_TIME),
        steps=steps,
        tracking_scale=TRACKING_SCALE,
        velocity_scale=VELOCITY_SCALE,
        seed_independent=noise == 0.0,
    )


def _circle(robot, center, radius, period, laps, direction, profile, acceleration) -> CircleTrajectory:
    if profile not in PROFILES:
        raise ValueError(f"profile must be one of {PROFILES}, got {profile!r}")
    if profile != "blend" and acceleration is not None:
        raise ValueError("acceleration applies to profile='blend' only")
    if profile == "blend" and acceleration is None:
        acceleration = BLEND_ACCELERATION
    if profile == "min_time":
        # Checks the arguments and the workspace before planning.
        geometry = circle(center, radius, period=period, laps=laps, direction=direction, robot=robot)
        # Imported here: the planners pull in CasADi and SciPy, which the other profiles do not need.
        from puma_gym.planning.circle import min_time_circle_law

        law = min_time_circle_law(robot.params, geometry.center, geometry.radius, float(laps), direction)
        return circle(geometry.center, geometry.radius, laps=laps, direction=direction, path=law)
    return circle(center, radius, period=period, laps=laps, direction=direction, acceleration=acceleration, robot=robot)


DOC = TaskDoc(
    summary="track a task-space circle with the tool, hand held upright",
    description=(
        "The arm starts at rest with its tool on the start of a circle in the x-z plane (by default "
        "centre (0.6, 0.35) m, radius 0.2 m, start (0.8, 0.35) m) and must make the tool follow the "
        "circle counter-clockwise (z up) at the reference's speed, with the hand angle alpha held at 0 "
        "(upright). The joint reference is the circle mapped through the closed-form IK on the "
        "elbow-down branch (q = ik(x), qd = J^-1 xd, qdd = J^-1 (xdd - Jdot qd)). The tracking error is "
        "measured in task space."
    ),
    starting_state=(
        "At rest at the IK solution (elbow down) of the circle's start, plus U(-s, s) noise on each "
        "joint, s = `reset_noise_scale` (default 0: the arm starts exactly on the circle)."
    ),
    success=(
        f'`info["is_success"]` is True while the tool\'s position error has stayed within '
        f"`success_tolerance` since {SETTLE_TIME:g} s into the episode; its value at the last step is the "
        "episode's success."
    ),
    length="When the reference ends: laps x period at cruise speed, or the blend's or the minimum-time law's duration.",
    arguments=(
        Argument("center", "2 floats", "inside the workspace", "m, (x, z)"),
        Argument("radius", "float", "> 0, inside the workspace", "m"),
        Argument("period", "float", str(RANGES["period"]), "s per lap at cruise speed (`min_time` ignores it)"),
        Argument("laps", "float", str(RANGES["laps"]), "laps in an episode"),
        Argument("direction", "str", '`"counterclockwise"`, `"clockwise"`', "z up, seen from the `side` camera"),
        Argument("profile", "str", ", ".join(f'`"{p}"`' for p in PROFILES), "the time law of the path angle"),
        Argument(
            "acceleration", "float", str(RANGES["acceleration"]), "`blend` only: bound on beta_ddot (`None`: 2 pi / 25)"
        ),
        Argument("success_tolerance", "float", str(RANGES["success_tolerance"]), "m, position error bound for success"),
        Argument(
            "reset_noise_scale", "float", "[0, the start's distance to the nearest joint limit] rad", "start noise"
        ),
    ),
    notes=(
        "Circles that leave the workspace (out of reach, or outside the joint limits on the elbow-down "
        "branch) are refused at construction with a `ValueError` naming the first such point. "
        f"An episode lasts at most {MAX_EPISODE_TIME:g} s."
    ),
)
