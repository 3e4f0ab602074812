"""Policies given to `puma-gym evaluate` as package.module:factory (this folder is on sys.path in the tests)."""

import numpy as np

from puma_gym import Puma


class GravityHold:
    """Holds the arm against gravity and damps it: tau = G(q) - damping qd, as a normalised action."""

    def __init__(self, env, damping=20.0):
        self.robot = Puma()
        self.limits = env.unwrapped.robot.torque_limits
        self.damping = damping

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        q, qd = observation[:3], observation[3:6]
        action = (self.robot.gravity(q) - self.damping * qd) / self.limits
        return np.clip(action, -1, 1).astype(np.float32), state


def gravity_hold(env):
    return GravityHold(env)


def gravity_hold_soft(env):
    """Another "training seed" of the same policy: less damping."""
    return GravityHold(env, damping=5.0)


class Failing(GravityHold):
    """Acts like GravityHold until its 50th step, then raises (a policy that breaks mid-run)."""

    steps = 0

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        Failing.steps += 1
        if Failing.steps > 50:
            raise RuntimeError("the policy broke")
        return super().predict(observation, state, episode_start, deterministic)


def failing(env):
    return Failing(env)


def no_predict(env):
    return object()


NOT_CALLABLE = 3
