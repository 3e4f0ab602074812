"""The minimum-time task: reach a joint goal and stop there as fast as the torque limits allow.

The policy sees no reference, only the goal; the reward is -dt per control step until the arm is
within tolerance at rest, when the episode ends. Each reset solves the fastest rest-to-rest motion
for its start and goal on the nominal model with the env's own torque limits (CasADi,
``puma_gym.planning.references.minimum_time_motion``), and the episode reports how much slower
the policy was: ``optimality_gap = time_to_goal / optimal_time - 1``.
"""

from __future__ import annotations

import math

import numpy as np

from puma_gym.tasks.base import (
    MIN_TIME,
    EpisodeReferences,
    SettleAtGoal,
    Task,
    TaskContext,
    check_reset_noise,
    episode_steps,
    noisy_start,
)
from puma_gym.tasks.documentation import Argument, TaskDoc
from puma_gym.tasks.reach import PATH_SAMPLE_PERIOD, RANDOM_GOAL_MARGIN, fixed_goal
from puma_gym.trajectories import JOINT, hold
from puma_gym.trajectories.task_space import to_task_space
from puma_gym.validation import Interval

POSITION_TOLERANCE = 0.005  # rad on every joint, success
VELOCITY_TOLERANCE = 0.05  # rad/s on every joint, success
SETTLE_WINDOW = 0.1  # s the arm must stay in the band for its arrival to count
SETTLE_WINDOW_RANGE = Interval(0, 1, "s")
TIME_LIMIT_FACTOR = 3.0  # an episode is truncated after this many times its optimum (plus the window)
SHORTEST_TIME_LIMIT = 0.1  # s: even a tiny move gets this long
LONGEST_EPISODE = 10.0  # s: no episode is longer (the farthest goal's optimum is about 1.1 s)
# A random goal is redrawn until the motors can hold it against gravity with this headroom.
HOLDING_HEADROOM = 0.9
GOAL_DRAWS = 100
TIME_LIMIT_FACTOR_RANGE = Interval(1, 10, open_low=True)
# How the episode's info reports the plan: the solver's status, or why the goal was replaced.
FALLBACK = "FALLBACK_HOLD"
TRACKING_SCALE = (0.1, 0.1, 0.1)  # rad: the goal error of info and the (unused) tracking reward
VELOCITY_SCALE = (1.0, 1.0, 1.0)  # rad/s


def min_time_task(
    context: TaskContext,
    *,
    goal: str | np.ndarray = "ready",
    reset_noise_scale: float = 0.0,
    time_limit_factor: float = TIME_LIMIT_FACTOR,
    settle_window: float = SETTLE_WINDOW,
) -> Task:
    """The minimum-time task in ``context``; the arguments are ``DOC``'s table.

    Raises:
        ValueError: for an argument outside its range, a goal outside the joint limits or an
            unknown keyframe name.
    """
    robot, nominal, dt = context.robot, context.nominal, context.dt
    factor = TIME_LIMIT_FACTOR_RANGE.check(time_limit_factor, "time_limit_factor")
    window = SETTLE_WINDOW_RANGE.check(settle_window, "settle_window")
    home = np.array(context.keyframes["home"])
    noise = check_reset_noise(reset_noise_scale, home, robot.joint_limits)
    random_goal = isinstance(goal, str) and goal == "random"
    goal_fixed = None if random_goal else fixed_goal(context, goal)
    limits = robot.joint_limits
    goal_low, goal_high = limits[:, 0] + RANDOM_GOAL_MARGIN, limits[:, 1] - RANDOM_GOAL_MARGIN
    holdable = HOLDING_HEADROOM * context.torque_limit_scale * nominal.torque_limits
    longest = episode_steps(LONGEST_EPISODE, dt, "the minimum-time episode")

    def draw_goal(rng: np.random.Generator) -> np.ndarray:
        for _ in range(GOAL_DRAWS):
            candidate = rng.uniform(goal_low, goal_high)
            if np.all(np.abs(nominal.gravity(candidate)) <= holdable):
                return candidate
        return candidate  # none holdable in GOAL_DRAWS draws: the planner reports it and the reset falls back

    def reset(rng: np.random.Generator) -> EpisodeReferences:
        # The goal is drawn before the start noise (the order fixes what a seed gives).
        episode_goal = draw_goal(rng) if random_goal else goal_fixed.copy()
        start = noisy_start(rng, home, noise)
        plan, status, message = _optimum(context, start, episode_goal)
        if plan is None:  # no motion to this goal under these limits: hold the start instead
            episode_goal, optimal_time, path = start.copy(), 0.0, hold(start)
        else:
            optimal_time, path = plan.duration, plan.trajectory()
        # Room for the settle window after an arrival at the time limit.
        limit = max(factor * optimal_time, SHORTEST_TIME_LIMIT) + window
        steps = min(math.ceil(limit / dt - 1e-9), longest)
        joint = hold(episode_goal)
        outline = to_task_space(path, robot).sample(PATH_SAMPLE_PERIOD)[1].q[:, :2]
        info = {"optimal_time": optimal_time, "plan_status": status, "plan_message": message}
        return EpisodeReferences(start, joint, to_task_space(joint, robot), episode_goal, outline, steps, info)

    return Task(
        name="min_time",
        reset=reset,
        error_space=JOINT,
        success=SettleAtGoal(POSITION_TOLERANCE, VELOCITY_TOLERANCE, window),
        steps=longest,
        tracking_scale=TRACKING_SCALE,
        velocity_scale=VELOCITY_SCALE,
        seed_independent=noise == 0.0 and not random_goal,
        objective=MIN_TIME,
    )


def _optimum(context: TaskContext, start: np.ndarray, goal: np.ndarray):
    """(plan or None, status, message) of the fastest motion from ``start`` to ``goal`` on the nominal
    model with the env's torque limits; None when the planner found none (the reset falls back)."""
    # Imported here: the planner pulls in CasADi, which the other tasks do not need.
    from puma_gym.planning.references import minimum_time_motion

    plan = minimum_time_motion(context.nominal, start, goal, context.torque_limit_scale)
    if plan.success:
        return plan, plan.status.name, plan.message
    message = f"{plan.status.name}: {plan.message}; the episode holds the start instead"
    return None, FALLBACK, message


DOC = TaskDoc(
    summary="reach a joint-space goal and stop there in minimum time",
    description=(
        "The arm starts at rest at `home` and must reach a joint-space goal, by default `ready` = "
        "(0.096, 0.967, -1.061) rad, and stop there, as fast as its torque limits allow. The policy "
        "gets no reference: it observes the state, the goal and the time elapsed, and decides the "
        "motion itself. The reward is -dt per control step, so an episode's return is minus the time "
        "it took. At each reset the environment solves the minimum-time rest-to-rest motion for the "
        "episode's start and goal (CasADi and IPOPT on the rigid-body dynamics, 100 intervals, the "
        "nominal model: the model file without friction or payload, with the env's own torque limits "
        "times `torque_limit_scale` and its joint limits; no velocity limit, the motors have none): "
        '`info["optimal_time"]`. When the episode ends, `info["time_to_goal"]` is when the arm arrived, '
        "the start of the stay in the goal band that proved it (inf if it did not), and "
        '`info["optimality_gap"]` = time_to_goal / max(optimal_time, dt) - 1, the number to report. The '
        "gap can be slightly negative: the arm counts as arrived once it is within the tolerance band, "
        "which the optimum (computed to the exact goal at rest) enters a few ms before its end. With "
        "friction or a payload the optimum stays the nominal one: the gap "
        "then includes what the mismatch costs."
    ),
    starting_state=(
        "At rest at `home` plus U(-s, s) noise on each joint, s = `reset_noise_scale` (0 by default: "
        'every reset is the same and its optimum is solved once and cached). With `goal="random"` a '
        f"goal is drawn each reset, uniform within the joint limits shrunk by {RANDOM_GOAL_MARGIN:g} rad, "
        f"redrawn (up to {GOAL_DRAWS} times) until the motors can hold it against gravity with "
        f"{100 * (1 - HOLDING_HEADROOM):.0f} % to spare. Each new start or goal solves a plan (its "
        'time, cold and cached, is in docs/benchmarks.md). If the planner fails, `info["plan_status"]` is '
        f'`"{FALLBACK}"` with the reason in `info["plan_message"]`, and the episode asks the arm '
        "to hold its start (optimal_time 0)."
    ),
    success=(
        f'`info["is_success"]` is True once every joint has stayed within {POSITION_TOLERANCE:g} rad of the goal '
        f"and slower than {VELOCITY_TOLERANCE:g} rad/s for `settle_window` (default {SETTLE_WINDOW:g} s); the "
        "episode then terminates. Passing through the band, or entering it and drifting out, does not count. "
        '`info["time_to_goal"]` is when that final stay began (the settling time), and the steps of the window '
        'are refunded at termination (`info["reward_settle"]`), so a successful episode\'s return is '
        "-time_to_goal (to round-off) and a truncated one's -(time limit)."
    ),
    length=(
        f"At `time_limit_factor` (default {TIME_LIMIT_FACTOR:g}) times the episode's optimum (at least "
        f"{SHORTEST_TIME_LIMIT:g} s) plus `settle_window`, so that a late arrival can still settle, and at most "
        f"{LONGEST_EPISODE:g} s; each episode's own length is "
        "`env.unwrapped.episode_steps` after its reset."
    ),
    arguments=(
        Argument("goal", "str or 3 floats", '`"random"`, a keyframe name, joint angles inside the limits', "rad"),
        Argument(
            "reset_noise_scale", "float", "[0, the start's distance to the nearest joint limit] rad", "start noise"
        ),
        Argument(
            "time_limit_factor", "float", str(TIME_LIMIT_FACTOR_RANGE), "the time limit in multiples of the optimum"
        ),
        Argument(
            "settle_window", "float", str(SETTLE_WINDOW_RANGE), "how long the arm must stay in the band to arrive"
        ),
    ),
)
