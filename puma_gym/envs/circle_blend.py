"""PumaCircleBlend-v0: the circle, 3 laps with a parabolic-blend time law (seed part C3, proj3)."""

from __future__ import annotations

from typing import Any

from puma_gym import tasks
from puma_gym.envs.base import documented
from puma_gym.envs.circle import PumaCircleEnv


@documented
class PumaCircleBlendEnv(PumaCircleEnv):
    r"""
    ## Description
    The circle of `PumaCircle-v0` (centre (0.6, 0.35) m, radius 0.2 m, counter-clockwise with z up,
    hand upright), run three times with a parabolic-blend time law on the path angle beta:
    accelerate at |beta_ddot| = 2 pi / 25 rad/s^2 for 5 s to the cruise speed 2 pi / 5 rad/s,
    cruise for 10 s, decelerate for 5 s to rest at beta = 6 pi, then hold: 3 laps in 20 s with no
    velocity step at either end. This is the seed report's part C3 (proj3), with its deceleration
    law corrected (errata item 3).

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
    When the reference ends: 20 s = 10 000 steps of 2 ms by default (the registered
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

    def __init__(
        self,
        laps: float = tasks.BLEND_LAPS,
        profile: str = "blend",
        acceleration: float | None = None,  # the blend's default bound, tasks.BLEND_ACCELERATION
        **kwargs: Any,
    ) -> None:
        PumaCircleEnv.__init__(self, laps=laps, profile=profile, acceleration=acceleration, **kwargs)
