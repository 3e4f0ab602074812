"""Residual policy learning (Silver et al. 2018; Johannink et al. 2019) as a Gymnasium wrapper.

The agent outputs a bounded correction in [-1, 1]^3; the env receives
``clip(base + scale * residual, -1, 1)``, where ``base`` is an analytic policy's action computed
from the true observation at EVERY control step, also when the agent acts only every
``action_repeat`` steps. With ``base_policy=None`` the same wrapper runs an agent from scratch
(the applied action is ``clip(scale * a)``), so both are trained on the same observation, reward
and budget. Needs no RL library.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.spaces import Box

from puma_gym.rl.disturbance import DISTURBANCE_SIZE, DISTURBANCE_UNIT, DisturbanceObserver
from puma_gym.rl.error_view import ERROR_VIEW_SIZE, check_error_gain, magnified_error
from puma_gym.validation import check_count, check_vector, is_real

# Per-step info entries the wrapper aggregates over a repeat: averaged, and as RMS.
_AVERAGED = ("reward_tracking", "reward_velocity", "reward_control")
_RMS = ("position_error", "orientation_error", "joint_error")


def check_scale(scale: object) -> float:
    if not (is_real(scale) and 0.0 < float(scale) <= 2.0):
        raise ValueError(f"scale must be a number in (0, 2] (a fraction of the torque limits), got {scale!r}")
    return float(scale)


def check_stateless(base_policy: Any | None) -> None:
    """A ValueError for a base that carries a state between control steps (``initial_state``, e.g.
    ``osc_adaptive``): the residual's base is called without one, here and in ``ResidualPolicy``, so
    such a base would run as its stateless part (``osc``) without a word."""
    if base_policy is not None and callable(getattr(base_policy, "initial_state", None)):
        raise ValueError(
            f"base_policy {type(base_policy).__name__} carries a state between control steps; a residual on a "
            "stateful base (e.g. osc_adaptive) is not supported: use a stateless one (osc, computed_torque, ...)"
        )


def base_action(base_policy: Any | None, observation: np.ndarray) -> np.ndarray:
    """``base_policy``'s deterministic action for ``observation`` (37,) or (n, 37): (3,) or (n, 3)
    float64, zeros without a base."""
    if base_policy is None:
        return np.zeros((*np.shape(observation)[:-1], 3))
    return np.asarray(base_policy.predict(observation, deterministic=True)[0], dtype=np.float64)


def combine(base: np.ndarray, residual: np.ndarray, scale: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The applied action clip(base + scale * residual, -1, 1) (float32), the unclipped sum
    (float64, what was asked for) and whether it clipped (a bool per row), for (3,) or (n, 3)."""
    total = np.asarray(base, dtype=np.float64) + scale * np.asarray(residual, dtype=np.float64)
    applied = np.clip(total, -1.0, 1.0)
    return applied.astype(np.float32), total, np.any(np.abs(total) > 1.0, axis=-1)


def view_size(observe_disturbance: bool, error_gain: float | None) -> int:
    """How many entries the agent sees beyond the env's: the disturbance's and the error view's."""
    return (DISTURBANCE_SIZE if observe_disturbance else 0) + (ERROR_VIEW_SIZE if error_gain is not None else 0)


def agent_view(observation: np.ndarray, feature: np.ndarray | None, error_gain: float | None) -> np.ndarray:
    """What the agent sees, (..., n + view_size): the env's ``observation`` (..., n), then the
    disturbance ``feature`` (..., 3) unless None, then with ``error_gain`` the magnified error."""
    parts = [observation]
    if feature is not None:
        parts.append(feature)
    if error_gain is not None:
        parts.append(magnified_error(observation, error_gain))
    return np.concatenate(parts, axis=-1)


def disturbance_observer(env: gym.Env, scale: float) -> DisturbanceObserver:
    """The disturbance observer of a puma_gym ``env`` (its nominal robot, the bases' model, and its control
    step), its feature over ``scale`` times the torque limits."""
    puma_env = env.unwrapped
    if not hasattr(puma_env, "nominal_robot"):
        raise ValueError("observe_disturbance needs a puma_gym env (its nominal robot and control step)")
    return DisturbanceObserver(puma_env.nominal_robot, puma_env.dt, scale)


class ResidualWrapper(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """An agent's residual on top of a base policy, acting every ``action_repeat`` control steps.

    One agent step runs up to ``action_repeat`` env steps with the agent's residual held and the
    base recomputed from each new observation; it returns the last observation, the MEAN of the
    env rewards (so the reward keeps the env's per-step scale), and the last info with, over the
    control steps of the repeat, the ``reward_*`` terms averaged (so they still sum to the
    reward) and ``position_error``, ``orientation_error``, ``joint_error`` as RMS values, plus
    ``base_action`` (the last control step's), ``residual`` (scale * a, the agent's contribution),
    ``saturated`` (whether base + residual was clipped at any of the control steps) and
    ``control_steps`` (how many ran).

    With ``observe_disturbance`` the agent's observation is the env's followed by the mean torque
    the nominal model did not explain over the last agent step (``disturbance``: 3 more entries,
    over the torque limits, ``disturbance.DISTURBANCE_UNIT``; zeros after a reset). With ``error_gain``
    g it is then followed by the error and its rate times g, clipped (``error_view.magnified_error``:
    the tracking error, or on the minimum-time task q - goal and qd; 6 more entries, from the same
    observation).
    """

    def __init__(
        self,
        env: gym.Env,
        base_policy: Any | None,
        scale: float = 0.2,
        action_repeat: int = 1,
        observe_disturbance: bool = False,
        error_gain: float | None = None,
    ) -> None:
        gym.utils.RecordConstructorArgs.__init__(
            self,
            base_policy=base_policy,
            scale=scale,
            action_repeat=action_repeat,
            observe_disturbance=observe_disturbance,
            error_gain=error_gain,
        )
        gym.Wrapper.__init__(self, env)
        if base_policy is not None and not callable(getattr(base_policy, "predict", None)):
            raise ValueError("base_policy must have predict(observation, deterministic=True), or be None")
        check_stateless(base_policy)
        if not isinstance(env.action_space, Box) or env.action_space.shape != (3,):
            raise ValueError("env must have a Box(-1, 1, (3,)) action space (a puma_gym env)")
        self.base_policy = base_policy
        self.scale = check_scale(scale)
        self.action_repeat = check_count(action_repeat, "action_repeat")
        self.action_space = Box(-1.0, 1.0, (3,), np.float32)
        self.observer = disturbance_observer(env, DISTURBANCE_UNIT) if observe_disturbance else None
        self.error_gain = check_error_gain(error_gain, env.observation_space.shape[0])
        extra = view_size(self.observer is not None, self.error_gain)
        if extra:
            size = env.observation_space.shape[0] + extra
            self.observation_space = Box(-np.inf, np.inf, (size,), env.observation_space.dtype)
        self._observation: np.ndarray | None = None
        self._observed = None  # the observer's DisturbanceState

    def _agent_observation(self, feature: np.ndarray | None = None) -> np.ndarray:
        """What the agent sees: the env's observation, with the observer its feature, with an error
        gain the magnified error."""
        if self.observer is None and self.error_gain is None:
            return self._observation
        if self.observer is not None and feature is None:
            feature = np.zeros(DISTURBANCE_SIZE)  # after a reset: nothing observed yet
        return agent_view(self._observation, feature, self.error_gain).astype(self.observation_space.dtype)

    def base_action(self, observation: np.ndarray) -> np.ndarray:
        """The base policy's action for ``observation`` (zeros without a base), float64."""
        return base_action(self.base_policy, observation)

    def reset(self, **kwargs: Any) -> tuple[np.ndarray, dict[str, Any]]:
        observation, info = self.env.reset(**kwargs)
        self._observation = observation
        if self.observer is not None:
            self._observed = self.observer.initial_state(1)
        return self._agent_observation(), info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._observation is None:
            raise RuntimeError("call reset() before step()")
        residual = np.clip(check_vector(action, "action", 3), -1.0, 1.0)
        total, saturated, steps = 0.0, False, 0
        terminated = truncated = False
        info: dict[str, Any] = {}
        sums: dict[str, float] = {}
        base = np.zeros(3)
        while steps < self.action_repeat and not (terminated or truncated):
            base = self.base_action(self._observation)
            applied, _, clipped = combine(base, residual, self.scale)
            saturated |= bool(clipped)
            if self.observer is not None:
                torque = applied.astype(np.float64) * self.observer.torque_limits
                self._observed = self.observer.act(self._observed, self._observation[None], torque)
            self._observation, reward, terminated, truncated, info = self.env.step(applied)
            if self.observer is not None:
                self._observed = self.observer.observe(self._observed, self._observation[None])
            total += float(reward)
            steps += 1
            for key in _AVERAGED:
                if key in info:
                    sums[key] = sums.get(key, 0.0) + float(info[key])
            for key in _RMS:
                if key in info:
                    sums[key] = sums.get(key, 0.0) + float(info[key]) ** 2
        averaged = {key: value / steps for key, value in sums.items() if key in _AVERAGED}
        rms = {key: (value / steps) ** 0.5 for key, value in sums.items() if key in _RMS}
        info = {
            **info,
            **averaged,
            **rms,
            "base_action": base,
            "residual": self.scale * residual,
            "saturated": saturated,
            "control_steps": steps,
        }
        feature = None
        if self.observer is not None:
            feature, self._observed = self.observer.take(self._observed)
            feature = feature[0]
            info["disturbance"] = feature
        return self._agent_observation(feature), total / steps, terminated, truncated, info
