"""The reach task: a joint-space goal along a rest-to-rest reference, then hold it (course part B)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from puma_gym.robot import Puma
from puma_gym.tasks.base import (
    EpisodeReferences,
    ReachAndHold,
    Task,
    TaskContext,
    check_reset_noise,
    episode_steps,
    noisy_start,
)
from puma_gym.tasks.documentation import Argument, TaskDoc
from puma_gym.trajectories import JOINT, Trajectory, min_duration, min_duration_cubic
from puma_gym.trajectories.task_space import to_task_space
from puma_gym.validation import Interval

ReferenceBuilder = Callable[[Puma, np.ndarray, np.ndarray], Trajectory]

# Random goals keep this far from the joint limits, rad.
RANDOM_GOAL_MARGIN = 0.1
HOLD_TIME_RANGE = Interval(0, 60, "s")
POSITION_TOLERANCE = 0.01  # rad, success
VELOCITY_TOLERANCE = 0.05  # rad/s, success
TRACKING_SCALE = (0.1, 0.1, 0.1)  # rad
VELOCITY_SCALE = (1.0, 1.0, 1.0)  # rad/s
PATH_SAMPLE_PERIOD = 0.02  # s between the drawn points of the tool's path


def min_duration_reference(robot: Puma, start: np.ndarray, goal: np.ndarray) -> Trajectory:
    """The course's computeTf cubic from ``start`` to ``goal`` at the robot's velocity/acceleration limits."""
    return min_duration_cubic(start, goal, robot.velocity_limits, robot.acceleration_limits)


def planned_reference(robot: Puma, start: np.ndarray, goal: np.ndarray) -> Trajectory:
    """The minimum-time motion at 95 % of the torque limits (``planning.references.min_time_reference``)."""
    # Imported here: the planners pull in CasADi and SciPy, which the other references do not need.
    from puma_gym.planning.references import min_time_reference as plan

    return plan(robot, start, goal)


REFERENCES: dict[str, ReferenceBuilder] = {
    "min_duration_cubic": min_duration_reference,
    "min_time": planned_reference,
}


def reach_task(
    context: TaskContext,
    *,
    goal: str | np.ndarray = "ready",
    reference: str | ReferenceBuilder = "min_duration_cubic",
    hold_time: float = 1.0,
    reset_noise_scale: float = 0.01,
) -> Task:
    """The reach task in ``context``; the arguments are ``DOC``'s table.

    The episode lasts the longest computeTf reference any start within the noise can need to any
    possible goal, plus ``hold_time``.

    Raises:
        ValueError: for an argument outside its range, a goal outside the joint limits or an
            unknown keyframe or reference name.
    """
    robot, dt = context.robot, context.dt
    hold_time = HOLD_TIME_RANGE.check(hold_time, "hold_time")
    build = _reference_builder(reference)
    home = np.array(context.keyframes["home"])
    noise = check_reset_noise(reset_noise_scale, home, robot.joint_limits)
    random_goal = isinstance(goal, str) and goal == "random"
    goal_fixed = None if random_goal else fixed_goal(context, goal)
    limits = robot.joint_limits
    goal_low, goal_high = limits[:, 0] + RANDOM_GOAL_MARGIN, limits[:, 1] - RANDOM_GOAL_MARGIN
    if random_goal:
        farthest = np.maximum(np.abs(goal_low - home), np.abs(goal_high - home))
    else:
        farthest = np.abs(goal_fixed - home)
    longest = min_duration(np.zeros(3), farthest + noise, robot.velocity_limits, robot.acceleration_limits)
    steps = episode_steps(longest + hold_time, dt, "the reach episode")
    budget = steps * dt

    def reset(rng: np.random.Generator) -> EpisodeReferences:
        # The goal is drawn before the start noise (the order fixes what a seed gives).
        episode_goal = rng.uniform(goal_low, goal_high) if random_goal else goal_fixed.copy()
        start = noisy_start(rng, home, noise)
        joint = build(robot, start.copy(), episode_goal)
        _check_reference(joint, start, episode_goal, budget)
        tool_path = to_task_space(joint, robot)
        outline = tool_path.sample(PATH_SAMPLE_PERIOD)[1].q[:, :2]
        return EpisodeReferences(start, joint, tool_path, episode_goal, outline)

    return Task(
        name="reach",
        reset=reset,
        error_space=JOINT,
        success=ReachAndHold(POSITION_TOLERANCE, VELOCITY_TOLERANCE),
        steps=steps,
        tracking_scale=TRACKING_SCALE,
        velocity_scale=VELOCITY_SCALE,
        seed_independent=noise == 0.0 and not random_goal,
    )


def _reference_builder(reference: str | ReferenceBuilder) -> ReferenceBuilder:
    if isinstance(reference, str):
        if reference not in REFERENCES:
            raise ValueError(f"reference must be one of {sorted(REFERENCES)} or a callable, got {reference!r}")
        return REFERENCES[reference]
    if not callable(reference):
        raise ValueError(f"reference must be a name in {sorted(REFERENCES)} or a callable, got {reference!r}")
    return reference


def fixed_goal(context: TaskContext, goal: str | np.ndarray) -> np.ndarray:
    """``goal`` as joint angles (3,) rad: a keyframe of the model by name, or angles inside the joint limits."""
    if isinstance(goal, str):
        named = context.keyframes
        if goal not in named:
            raise ValueError(f"goal must be 'random', a keyframe name in {list(named)} or 3 joint angles, got {goal!r}")
        goal = np.array(named[goal])
    return context.robot.check_configuration(goal, "goal")


def _check_reference(reference: Trajectory, start: np.ndarray, goal: np.ndarray, budget: float) -> None:
    if not isinstance(reference, Trajectory) or reference.space.dim != 3:
        raise ValueError("reference must build a joint-space Trajectory of 3 coordinates")
    if reference.duration > budget:
        raise ValueError(f"the reference lasts {reference.duration:.3f} s, longer than the {budget:.3f} s episode")
    if not np.allclose(reference.start, start, atol=1e-9) or not np.allclose(reference.end, goal, atol=1e-6):
        raise ValueError("reference must start at the arm's start and end at the goal")


DOC = TaskDoc(
    summary="reach a joint-space goal along a rest-to-rest reference, then hold it",
    description=(
        "The arm starts at rest at `home` (q = 0, upper arm horizontal, forearm and hand up) and must "
        "reach a joint-space goal, by default `ready` = (0.096, 0.967, -1.061) rad, where the tool sits "
        "at (0.7987, 0.3469) m, the start of the circle tasks. The environment gives the policy a "
        "rest-to-rest reference from the arm's actual start to the goal (by default the course's "
        "computeTf cubic at the arm's velocity and acceleration limits), and the goal is held "
        "afterwards. The task-space reference is the tool pose along the joint reference (pose, "
        "J qd_ref, J qdd_ref + Jdot qd_ref). The tracking error is measured in joint space."
    ),
    starting_state=(
        "At rest at `home` plus U(-s, s) noise on each joint, s = `reset_noise_scale` (0.01 rad). The "
        'reference starts from that actual state (errata item 9). With `goal="random"` a new goal is '
        f"drawn each reset, uniform within the joint limits shrunk by {RANDOM_GOAL_MARGIN:g} rad."
    ),
    success=(
        f'`info["is_success"]` is True while every joint is within {POSITION_TOLERANCE:g} rad and '
        f"{VELOCITY_TOLERANCE:g} rad/s of the goal; its value at the last step is the episode's success."
    ),
    length=(
        "After the longest reference this configuration can produce (computeTf from any start within "
        'the noise to the goal, or to any goal with `goal="random"`) plus `hold_time`.'
    ),
    arguments=(
        Argument("goal", "str or 3 floats", '`"random"`, a keyframe name, joint angles inside the limits', "rad"),
        Argument(
            "reference",
            "str or callable",
            ", ".join(f'`"{name}"`' for name in REFERENCES) + ", `f(robot, start, goal)`",
            "the rest-to-rest reference from the start to the goal",
        ),
        Argument("hold_time", "float", str(HOLD_TIME_RANGE), "time to hold the goal after the longest reference"),
        Argument(
            "reset_noise_scale", "float", "[0, the start's distance to the nearest joint limit] rad", "start noise"
        ),
    ),
)
