"""PumaReach-v0: reach a joint-space goal along a rest-to-rest reference, then hold it (seed part B)."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Any, ClassVar

import numpy as np
from gymnasium.utils import EzPickle

from puma_gym import formulas
from puma_gym.envs.arguments import Argument
from puma_gym.envs.base import Measurement, PumaEnv, Reference, documented
from puma_gym.robot import Puma
from puma_gym.trajectories import JOINT, Trajectory, min_duration, min_duration_cubic
from puma_gym.validation import Interval

ReferenceBuilder = Callable[[Puma, np.ndarray, np.ndarray], Trajectory]


def min_duration_reference(robot: Puma, start: np.ndarray, goal: np.ndarray) -> Trajectory:
    """The seed's computeTf cubic from ``start`` to ``goal`` at the robot's velocity/acceleration limits."""
    return min_duration_cubic(start, goal, robot.velocity_limits, robot.acceleration_limits)


@functools.lru_cache(maxsize=256)
def _time_optimal_plan(params, start: tuple[float, ...], goal: tuple[float, ...]):
    # Imported here: the planners pull in CasADi and SciPy, which the other references do not need.
    from puma_gym.planning import min_time_point_to_point

    return min_time_point_to_point(Puma.from_parameters(params), np.array(start), np.array(goal))


def time_optimal_reference(robot: Puma, start: np.ndarray, goal: np.ndarray) -> Trajectory:
    """The minimum-time motion at 95 % of the torque limits (``puma_gym.planning``).

    The NLP is built once per robot; plans are cached per (robot, start, goal), so resets to the
    same start (``reset_noise_scale=0``) reuse them. With start noise every reset is a new start
    and solves anew (about 0.1 s).
    """
    plan = _time_optimal_plan(robot.params, tuple(start.tolist()), tuple(goal.tolist()))
    if not plan.success:
        raise ValueError(
            f"no time-optimal reference from {start.tolist()} to {goal.tolist()}: {plan.status.name} ({plan.message})"
        )
    return plan.trajectory()


REFERENCES: dict[str, ReferenceBuilder] = {
    "min_duration_cubic": min_duration_reference,
    "time_optimal": time_optimal_reference,
}
# Random goals keep this far from the joint limits, rad.
RANDOM_GOAL_MARGIN = 0.1
HOLD_TIME_RANGE = Interval(0, 60, "s")


@documented
class PumaReachEnv(PumaEnv):
    r"""
    ## Description
    The planar PUMA 560 starts at rest at `home` (q = 0, upper arm horizontal, forearm and hand
    up) and must reach a joint-space goal, by default `ready` = (0.096, 0.967, -1.061) rad, where
    the tool sits at (0.7987, 0.3469) m, the start of the circle tasks. The environment gives the
    policy a rest-to-rest reference from the arm's actual start to the goal (by default the
    seed's computeTf cubic at the arm's velocity and acceleration limits), and the goal is held
    afterwards. This is the seed report's part B (njtrack / proj1).

    ## Action Space
    `Box(-1, 1, (3,), float32)`: the joint torques divided by the torque limits
    (156.4, 89.4, 20.1) N m. Finite actions outside [-1, 1] are clipped (the motors saturate);
    NaN, inf or a wrong shape raise `ValueError` and leave the environment usable.

    ACTION_TABLE

    ## Observation Space
    `Box(-Inf, Inf, (37,), float64)`. Both references are given, so that joint-space and
    task-space controllers can run on the observation alone: the task-space reference is the tool
    pose along the joint reference (pose, J qd_ref, J qdd_ref + Jdot qd_ref). The tracking error
    of this task is measured in joint space.

    OBSERVATION_TABLE

    The bounds are infinite because the state of a torque-driven arm is not bounded a priori
    (the joint limits are soft constraints).

    ## Rewards
    reward = reward_tracking + reward_velocity + reward_control, each in `info`:
    - reward_tracking = -w_tracking tanh(|e / s_e|), e = q - q_ref (rad), s_e = `tracking_scale`
      (default 0.1 rad per joint);
    - reward_velocity = -w_velocity tanh(|edot / s_v|), s_v = `velocity_scale` (1 rad/s);
    - reward_control = -w_control mean(action^2).
    Each term lies in [-w, 0]: with the default weights (1, 0.1, 0.05) a good controller earns
    about -0.01 to 0 per step, a poor one about -1.

    ## Starting State
    At rest at `home` plus U(-s, s) noise on each joint, s = `reset_noise_scale` (0.01 rad). The
    reference starts from that actual state (errata item 9). With `goal="random"` a new goal is
    drawn each reset, uniform within the joint limits shrunk by 0.1 rad.

    ## Episode End
    ### Termination
    Only when the simulation diverges (a non-finite state or a MuJoCo warning): then
    `info["diverged"]` is True, the observation is the last finite one and the reward the worst
    possible, -(sum of the weights).
    ### Truncation
    After the longest reference this configuration can produce (computeTf from any start within
    the noise to the goal or goals) plus `hold_time` (1 s): 929 steps of 2 ms for the default
    goal. The registered `max_episode_steps` is that default; the env truncates itself at its own
    length, so for a longer configuration (e.g. `goal="random"`, 2080 steps) pass
    `max_episode_steps=-1` (or `env.unwrapped.episode_steps`) to `gymnasium.make`.
    `info["is_success"]` is True while every joint is within 0.01 rad and 0.05 rad/s of the goal;
    its value at the last step is the episode's success.

    ## Arguments
    ARGUMENTS_TABLE
    """

    primary_space: ClassVar = JOINT
    task_arguments: ClassVar = (
        Argument(
            "goal",
            "str or 3 floats",
            '`"random"`, a keyframe name, joint angles inside the limits',
            "the joint goal, rad",
        ),
        Argument(
            "reference",
            "str or callable",
            f"{', '.join(f'`{name!r}`' for name in REFERENCES)}, `f(robot, start, goal)`",
            "the rest-to-rest reference from the start to the goal",
        ),
        Argument("hold_time", "float", str(HOLD_TIME_RANGE), "time to hold the goal after the longest reference"),
    )
    default_tracking_scale: ClassVar = (0.1, 0.1, 0.1)
    default_velocity_scale: ClassVar = (1.0, 1.0, 1.0)
    success_position_tolerance: ClassVar[float] = 0.01  # rad
    success_velocity_tolerance: ClassVar[float] = 0.05  # rad/s

    def __init__(
        self,
        goal: str | np.ndarray = "ready",
        reference: str | ReferenceBuilder = "min_duration_cubic",
        hold_time: float = 1.0,
        reset_noise_scale: float = 0.01,
        **kwargs: Any,
    ) -> None:
        PumaEnv.__init__(self, reset_noise_scale=reset_noise_scale, **kwargs)
        EzPickle.__init__(
            self, goal=goal, reference=reference, hold_time=hold_time, reset_noise_scale=reset_noise_scale, **kwargs
        )
        self._hold_time = HOLD_TIME_RANGE.check(hold_time, "hold_time")
        if isinstance(reference, str):
            if reference not in REFERENCES:
                raise ValueError(f"reference must be one of {sorted(REFERENCES)} or a callable, got {reference!r}")
            reference = REFERENCES[reference]
        elif not callable(reference):
            raise ValueError(f"reference must be a name in {sorted(REFERENCES)} or a callable, got {reference!r}")
        self._build_reference = reference
        self._home = self.model.key("home").qpos.copy()
        self._check_reset_noise(self._home)
        self._random_goal = isinstance(goal, str) and goal == "random"
        self._episode_goal: np.ndarray | None = None
        self._goal = None if self._random_goal else self._fixed_goal(goal)
        self._episode_steps = math.ceil((self._longest_reference() + self._hold_time) / self.dt - 1e-9)
        self._reference: Trajectory | None = None

    def _fixed_goal(self, goal: str | np.ndarray) -> np.ndarray:
        if isinstance(goal, str):
            names = [self.model.key(k).name for k in range(self.model.nkey)]
            if goal not in names:
                raise ValueError(f"goal must be 'random', a keyframe name in {names} or 3 joint angles, got {goal!r}")
            goal = self.model.key(goal).qpos.copy()
        return self.robot.check_configuration(goal, "goal")

    def _longest_reference(self) -> float:
        """Longest computeTf duration from any start within the noise to any possible goal, s."""
        limits = self.robot.joint_limits
        if self._random_goal:
            far = np.maximum(
                np.abs(limits[:, 0] + RANDOM_GOAL_MARGIN - self._home),
                np.abs(limits[:, 1] - RANDOM_GOAL_MARGIN - self._home),
            )
        else:
            far = np.abs(self._goal - self._home)
        distance = far + self._reset_noise_scale
        return min_duration(np.zeros(3), distance, self.robot.velocity_limits, self.robot.acceleration_limits)

    @property
    def episode_steps(self) -> int:
        return self._episode_steps

    @property
    def seed_independent(self) -> bool:
        return super().seed_independent and not self._random_goal

    @property
    def goal(self) -> np.ndarray:
        """The current episode's goal, (3,) rad."""
        if self._goal is not None:
            return self._goal.copy()
        if self._episode_goal is None:
            raise RuntimeError("goal='random' draws the goal at reset(): call reset() first")
        return self._episode_goal.copy()

    @property
    def reference(self) -> Trajectory:
        """The current episode's joint-space reference."""
        if self._reference is None:
            raise RuntimeError("call reset() first: the reference starts from the state reset() draws")
        return self._reference

    def reset_model(self) -> np.ndarray:
        if self._random_goal:
            limits = self.robot.joint_limits
            self._episode_goal = self.np_random.uniform(
                limits[:, 0] + RANDOM_GOAL_MARGIN, limits[:, 1] - RANDOM_GOAL_MARGIN
            )
        start = self._noisy(self._home)
        reference = self._build_reference(self.robot, start.copy(), self.goal)
        self._check_reference(reference, start)
        self._reference = reference
        self._goal_list = self.goal.tolist()
        joint_path = list(reference.sample(0.02)[1].q.T)
        self._path_markers = np.array(formulas.pose(self.robot.params, joint_path, formulas.NUMPY)).T
        return self._start(start)

    def _check_reference(self, reference: Trajectory, start: np.ndarray) -> None:
        if not isinstance(reference, Trajectory) or reference.space.dim != 3:
            raise ValueError("reference must build a joint-space Trajectory of 3 coordinates")
        budget = self._episode_steps * self.dt
        if reference.duration > budget:
            raise ValueError(f"the reference lasts {reference.duration:.3f} s, longer than the {budget:.3f} s episode")
        if not np.allclose(reference.start, start, atol=1e-9) or not np.allclose(reference.end, self.goal, atol=1e-6):
            raise ValueError("reference must start at the arm's start and end at the goal")

    def _references(self, time: float) -> tuple[Reference, Reference]:
        q, qd, qdd = joint = self.reference.values_at(time)
        # The tool along the joint reference: x = pose(q), xd = J qd, xdd = J qdd + Jdot qd.
        kin = formulas.kinematics(self._params, q, formulas.MATH)
        (jx0, jx1, jx2), (jz0, jz1, jz2), _ = formulas.jacobian_at(kin)
        bx, bz, _ = formulas.jacobian_dot_qd_at(kin, qd)
        xd = [jx0 * qd[0] + jx1 * qd[1] + jx2 * qd[2], jz0 * qd[0] + jz1 * qd[1] + jz2 * qd[2], qd[0] + qd[1] + qd[2]]
        xdd = [
            jx0 * qdd[0] + jx1 * qdd[1] + jx2 * qdd[2] + bx,
            jz0 * qdd[0] + jz1 * qdd[1] + jz2 * qdd[2] + bz,
            qdd[0] + qdd[1] + qdd[2],
        ]
        return joint, ([kin.tool[0], kin.tool[1], kin.alpha], xd, xdd)

    def _is_success(self, state: Measurement) -> bool:
        (q0, q1, q2), (g0, g1, g2), (v0, v1, v2) = state.q, self._goal_list, state.qd
        close = max(abs(q0 - g0), abs(q1 - g1), abs(q2 - g2)) <= self.success_position_tolerance
        return close and max(abs(v0), abs(v1), abs(v2)) <= self.success_velocity_tolerance
