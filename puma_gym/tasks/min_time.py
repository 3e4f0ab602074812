"""The minimum-time task: reach a joint goal and stop there as fast as the torque limits allow.

The policy sees no reference, only the goal; the reward is -dt per control step until the arm is
within tolerance at rest, when the episode ends. Each reset solves the fastest rest-to-rest motion
for its start and goal on the nominal model with the env's own torque limits (CasADi,
``puma_gym.planning.references.min_time_motion``), and the episode reports how much slower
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
from puma_gym.tasks.goal_bank import SPLITS, load_bank, plant_key
from puma_gym.tasks.reach import PATH_SAMPLE_PERIOD, RANDOM_GOAL_MARGIN, fixed_goal
from puma_gym.trajectories import JOINT, cubic, hold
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
# A drawn episode (a random goal, a noisy start, a bank pair) whose plan fails is drawn again, at
# most this many times in all: an episode is never scored against an optimum it does not have.
PLAN_DRAWS = 10
TIME_LIMIT_FACTOR_RANGE = Interval(1, 10, open_low=True)
TRACKING_SCALE = (0.1, 0.1, 0.1)  # rad: the goal error of info and the (unused) tracking reward
VELOCITY_SCALE = (1.0, 1.0, 1.0)  # rad/s


def min_time_task(
    context: TaskContext,
    *,
    goal: str | np.ndarray = "ready",
    bank: str | None = None,
    reset_noise_scale: float = 0.0,
    time_limit_factor: float = TIME_LIMIT_FACTOR,
    settle_window: float = SETTLE_WINDOW,
) -> Task:
    """The minimum-time task in ``context``; the arguments are ``DOC``'s table.

    ``reset(options={"start": q0, "goal": qf})`` runs that move (solved at reset and cached);
    with a ``bank``, ``reset(options={"pair": k})`` runs the split's pair k (else a pair is drawn).
    A drawn episode whose plan fails is drawn again (``PLAN_DRAWS`` in all); a move of one's own
    (reset options, or a fixed goal from a fixed start) whose plan fails is refused.

    Raises:
        ValueError: for an argument outside its range, a goal outside the joint limits, an unknown
            keyframe name or bank split, a bank with a goal or start noise, a goal equal to a start
            without noise; at reset, for bad options or a move the planner finds no motion for.
    """
    robot, dt = context.robot, context.dt
    factor = TIME_LIMIT_FACTOR_RANGE.check(time_limit_factor, "time_limit_factor")
    window = SETTLE_WINDOW_RANGE.check(settle_window, "settle_window")
    home = np.array(context.keyframes["home"])
    noise = check_reset_noise(reset_noise_scale, home, robot.joint_limits)
    pairs = _bank(bank, goal, noise)
    random_goal = isinstance(goal, str) and goal == "random"
    goal_fixed = None if random_goal or pairs is not None else fixed_goal(context, goal)
    if goal_fixed is not None and noise == 0.0 and np.array_equal(goal_fixed, home):
        raise ValueError(
            f"goal {goal!r} is the start, home {home.tolist()} rad: with reset_noise_scale 0 every episode "
            "is a move of length 0, whose minimum time is 0 s; give another goal or a reset_noise_scale > 0"
        )
    seed_independent = noise == 0.0 and not random_goal and pairs is None
    draw_goal = _goal_drawer(context)
    longest = episode_steps(LONGEST_EPISODE, dt, "the minimum-time episode")
    if context.friction_shape:
        raise ValueError(
            f"friction_shape={context.friction_shape:g} is not available on the minimum-time task: "
            + DOC.refused["friction_shape"]
        )
    plant = plant_key(context.friction_scale, context.payload, context.torque_limit_scale, context.action_delay)

    def episode(start: np.ndarray, episode_goal: np.ndarray, info: dict) -> EpisodeReferences:
        # Room for the settle window after an arrival at the time limit.
        limit = max(factor * info["optimal_time"], SHORTEST_TIME_LIMIT) + window
        steps = min(math.ceil(limit / dt - 1e-9), longest)
        joint = hold(episode_goal)
        # What the renderer draws: the tool along a cubic from start to goal (no plan is needed for it).
        path = cubic(start, episode_goal, max(info["optimal_time"], dt))
        outline = to_task_space(path, robot).sample(PATH_SAMPLE_PERIOD)[1].q[:, :2]
        return EpisodeReferences(start, joint, to_task_space(joint, robot), episode_goal, outline, steps, info)

    def draw(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, dict | None]:
        """(start, goal, stored optima) of one draw from the env's generator."""
        if pairs is not None:
            pair = pairs[int(rng.integers(len(pairs)))]
            return pair.start.copy(), pair.goal.copy(), {**pair.optimal_time, "pair": pair.index}
        # The goal is drawn before the start noise (the order fixes what a seed gives).
        episode_goal = draw_goal(rng) if random_goal else goal_fixed.copy()
        return noisy_start(rng, home, noise), episode_goal, None

    def reset(rng: np.random.Generator, options: dict | None = None) -> EpisodeReferences:
        if options:
            start, episode_goal, stored = _from_options(context, options, pairs)
            info, failure = _optima(context, start, episode_goal, stored, plant)
            if info is None:
                raise ValueError(f"reset options: {_no_motion(context, start, episode_goal, failure)}")
            return episode(start, episode_goal, info)
        # A seed-independent episode would be drawn the same again: its failure is final.
        draws = 1 if seed_independent else PLAN_DRAWS
        for _ in range(draws):
            start, episode_goal, stored = draw(rng)
            info, failure = _optima(context, start, episode_goal, stored, plant)
            if info is not None:
                return episode(start, episode_goal, info)
        what = f"goal={goal!r}" if pairs is None else f"bank={bank!r}"
        tried = "" if draws == 1 else f" {draws} draws from the env's generator found no plan; the last:"
        raise ValueError(f"{what}:{tried} {_no_motion(context, start, episode_goal, failure)}")

    return Task(
        name="min_time",
        reset=reset,
        error_space=JOINT,
        success=SettleAtGoal(POSITION_TOLERANCE, VELOCITY_TOLERANCE, window),
        steps=longest,
        tracking_scale=TRACKING_SCALE,
        velocity_scale=VELOCITY_SCALE,
        seed_independent=seed_independent,
        objective=MIN_TIME,
    )


def _bank(bank: str | None, goal: object, noise: float):
    """The bank split's pairs, or None without a bank."""
    if bank is None:
        return None
    if not (isinstance(goal, str) and goal == "ready"):
        raise ValueError(f"give a goal or a bank, not both: goal={goal!r}, bank={bank!r}")
    if noise:
        raise ValueError("a bank's pairs have their own starts: reset_noise_scale must be 0 with a bank")
    return load_bank(bank).pairs


def _goal_drawer(context: TaskContext):
    """Random goals within the joint limits by ``RANDOM_GOAL_MARGIN``, redrawn until holdable."""
    limits, nominal = context.robot.joint_limits, context.nominal
    goal_low, goal_high = limits[:, 0] + RANDOM_GOAL_MARGIN, limits[:, 1] - RANDOM_GOAL_MARGIN
    holdable = HOLDING_HEADROOM * context.torque_limit_scale * nominal.torque_limits

    def draw_goal(rng: np.random.Generator) -> np.ndarray:
        for _ in range(GOAL_DRAWS):
            candidate = rng.uniform(goal_low, goal_high)
            if np.all(np.abs(nominal.gravity(candidate)) <= holdable):
                return candidate
        return candidate  # none holdable in GOAL_DRAWS draws: its planner fails and the reset draws again

    return draw_goal


def _from_options(context: TaskContext, options: dict, pairs) -> tuple[np.ndarray, np.ndarray, dict | None]:
    """(start, goal, stored optima) of ``reset(options=...)``: a bank pair, or a start and a goal."""
    accepted = "'pair' (with a bank) or 'start' and 'goal' (3 joint angles each, rad, within the joint limits)"
    unknown = sorted(map(repr, set(options) - {"pair", "start", "goal"}))
    if unknown:
        raise ValueError(f"reset options must be {accepted}, got unknown {', '.join(unknown)}")
    if "pair" in options:
        if pairs is None:
            raise ValueError("reset option 'pair' needs a bank: make the env with bank='train', 'validation' or 'test'")
        if len(options) > 1:
            raise ValueError(
                f"reset option 'pair' runs the pair's own start and goal: give it alone, got {sorted(options)}"
            )
        index = options["pair"]
        # bool is an int to Python, but True is no pair index.
        if isinstance(index, bool) or not (isinstance(index, (int, np.integer)) and 0 <= index < len(pairs)):
            raise ValueError(f"reset option 'pair' must be an integer in [0, {len(pairs) - 1}], got {index!r}")
        pair = pairs[int(index)]
        return pair.start.copy(), pair.goal.copy(), {**pair.optimal_time, "pair": pair.index}
    if set(options) != {"start", "goal"}:
        raise ValueError(f"reset options 'start' and 'goal' go together, got {sorted(options)}")
    start = context.robot.check_configuration(options["start"], "reset option 'start'")
    goal = context.robot.check_configuration(options["goal"], "reset option 'goal'")
    if np.array_equal(start, goal):
        raise ValueError(
            f"reset options 'start' and 'goal' are the same configuration {start.tolist()} rad: a move of "
            "length 0 has a minimum time of 0 s, nothing to score a policy against"
        )
    return start, goal, None


def _optima(context: TaskContext, start, goal, stored: dict | None, plant: str | None) -> tuple[dict | None, str]:
    """(the episode's info, ""): the plant's optimum and the nominal one (s), from the bank when it
    holds them, else solved (and cached); or (None, why) when either is not a time > 0 s: a planner
    found no motion (its status and message), or the move has none to find."""
    info: dict = {} if stored is None or "pair" not in stored else {"pair": stored["pair"]}
    if stored is not None and plant is not None:
        info.update(optimal_time=stored[plant], plan_status="BANK", plan_message="the bank's stored optimum")
    else:
        plan = _plant_plan(context, start, goal)
        if not _has_time(plan.success, plan.duration):
            return None, f"the plant's planner reports {_status(plan)}"
        info.update(optimal_time=plan.duration, plan_status=plan.status.name, plan_message=plan.message)
    if stored is not None and context.torque_limit_scale == 1.0:
        info["nominal_optimal_time"] = stored["nominal"]
    else:
        nominal = _nominal_plan(context, start, goal)
        if not _has_time(nominal.success, nominal.duration):
            return None, f"the nominal model's planner reports {_status(nominal)}"
        info["nominal_optimal_time"] = nominal.duration
    for key in ("optimal_time", "nominal_optimal_time"):
        if not _has_time(True, info[key]):
            return None, f"the bank's stored {key} is {info[key]!r} s"
    return info, ""


def _has_time(success: bool, duration: float) -> bool:
    """Whether a plan gives an optimum to score against: solved, finite and longer than 0 s."""
    return bool(success) and math.isfinite(duration) and duration > 0.0


def _status(plan) -> str:
    if plan.success:  # solved, yet no time to score against (a move of length 0)
        return f"{plan.status.name} with a minimum time of {plan.duration!r} s ({plan.message})"
    return f"{plan.status.name} ({plan.message})"


def _no_motion(context: TaskContext, start: np.ndarray, goal: np.ndarray, failure: str) -> str:
    """Why a move has no optimum: the start, the goal, the plant and the planner's status."""
    plant = (
        f"torque_limit_scale={context.torque_limit_scale:g}, friction_scale={context.friction_scale:g}, "
        f"payload={context.payload:g} kg, action_delay={context.action_delay}"
    )
    return (
        f"no minimum-time motion from the start {np.round(start, 6).tolist()} rad to the goal "
        f"{np.round(goal, 6).tolist()} rad for this plant ({plant}): {failure}. Give a goal the motors can "
        "reach and hold against gravity (stronger motors: a larger torque_limit_scale)"
    )


def _plant_plan(context: TaskContext, start: np.ndarray, goal: np.ndarray):
    """The fastest motion of the env's own plant: its torque limits, payload, friction and delay."""
    # Imported here: the planner pulls in CasADi, which the other tasks do not need.
    from puma_gym.planning.references import plant_min_time_motion

    return plant_min_time_motion(
        context.robot,
        start,
        goal,
        torque_limit_scale=context.torque_limit_scale,
        friction_scale=context.friction_scale,
        action_delay=context.action_delay,
        dt=context.dt,
    )


def _nominal_plan(context: TaskContext, start: np.ndarray, goal: np.ndarray):
    """The fastest motion of the nominal model (no friction, no payload) with the env's torque limits."""
    from puma_gym.planning.references import min_time_motion

    return min_time_motion(context.nominal, start, goal, context.torque_limit_scale)


DOC = TaskDoc(
    refused={
        # An optimum without the shape would be no optimum of this plant.
        "friction_shape": "its optimality gap is measured against the plant's own minimum time, which the "
        "planner computes with the viscous and Coulomb friction only (use friction_shape on the tracking tasks)"
    },
    summary="reach a joint-space goal and stop there in minimum time",
    description=(
        "The arm starts at rest at `home` and must reach a joint-space goal, by default `ready` = "
        "(0.096, 0.967, -1.061) rad, and stop there, as fast as its torque limits allow. The policy "
        "gets no reference: it observes the state, the goal and the time elapsed, and decides the "
        "motion itself. The reward is -dt per control step, so an episode's return is minus the time "
        "it took, the window the arm waits in the band to prove its stop refunded. The episode's optimum, "
        '`info["optimal_time"]`, is the minimum-time rest-to-rest motion of the plant it runs, for its start '
        "and goal (CasADi and IPOPT, 100 intervals, `plant_min_time_motion`: the env's torque limits times "
        "`torque_limit_scale`, its payload, its joint friction (Coulomb's sign smoothed for the solver) and "
        "its action delay's whole steps, its joint limits; no velocity limit, the motors have none), from "
        "the goal bank when it holds it (`bank`), else solved at reset and cached; "
        '`info["nominal_optimal_time"]` is the nominal model\'s (no friction, no payload). When the episode '
        'ends, `info["time_to_goal"]` is when the arm arrived, the start of the stay in the goal band that '
        'proved it (inf if it did not), and `info["optimality_gap"]` = time_to_goal / max(optimal_time, dt) '
        "- 1, the number to report: what is left is the controller's, not the physics' "
        '(`info["nominal_optimality_gap"]` is against the nominal optimum). The gap can be slightly '
        "negative: the arm counts as arrived once it is within the tolerance band, which the optimum "
        "(computed to the exact goal at rest) enters a few ms before its end."
    ),
    starting_state=(
        "With `bank` (a split of the goal bank: train, validation, test), at rest at a pair's start, its "
        'goal the pair\'s, drawn from the split (or `reset(options={"pair": k})`), its optima stored. '
        'Else (or with `reset(options={"start": q0, "goal": qf})`, solved) '
        "at rest at `home` plus U(-s, s) noise on each joint, s = `reset_noise_scale` (0 by default: "
        'every reset is the same and its optimum is solved once and cached). With `goal="random"` a '
        f"goal is drawn each reset, uniform within the joint limits shrunk by {RANDOM_GOAL_MARGIN:g} rad, "
        f"redrawn (up to {GOAL_DRAWS} times) until the motors can hold it against gravity with "
        f"{100 * (1 - HOLDING_HEADROOM):.0f} % to spare. Each new start or goal solves a plan (its "
        "time, cold and cached, is in docs/benchmarks.md). An episode is never scored against an optimum "
        "it does not have: a drawn episode (a random goal, a noisy start, a bank pair) whose plan fails, or "
        f"whose minimum time is 0, is drawn again (up to {PLAN_DRAWS} draws); a move that cannot be drawn "
        "again (reset options, or a fixed goal from a fixed start) is refused with a ValueError naming the "
        "start, the goal and the planner's status, and the env stays usable for the next reset."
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
            "bank",
            "str",
            f"`None`, {', '.join(f'`{s!r}`' for s in SPLITS)}",
            "draw each episode's start and goal from that split of the goal bank (its optima stored: no solve)",
        ),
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
