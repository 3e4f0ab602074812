"""The hand-built corrections on ``time_optimal``'s torque, and the policy adding one to it (``Corrected``)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from puma_gym import formulas
from puma_gym.baselines import make_policy
from puma_gym.baselines.goal_policies import FEEDBACK_KP, FEEDBACK_KV
from puma_gym.tasks.observation import GOAL_OBSERVATION_SIZE, GOAL_OBSERVATION_SLICES
from puma_gym.validation import check_rows

SIGN_SMOOTHING = 0.01  # rad/s: tanh(qd / this) for Coulomb's sign
_Q, _QD, _GOAL = (GOAL_OBSERVATION_SLICES[k] for k in ("q", "qd", "goal"))


# Each correction: (nominal parameters, q, qd, q - goal; base = the base's torque, N m, and the design's
# own parameters) -> the torque to add, (3,) N m.
def friction_feedforward(params: Any, q: np.ndarray, qd: np.ndarray, error: np.ndarray, *, base=None) -> np.ndarray:
    return np.array(params.friction_viscous) * qd + np.array(params.friction_coulomb) * np.tanh(qd / SIGN_SMOOTHING)


def terminal_stiffness(params, q, qd, error, *, base=None, omega: float, radius: float) -> np.ndarray:
    if np.max(np.abs(error)) >= radius:
        return np.zeros(3)
    command = -(omega**2 - FEEDBACK_KP) * error - (2 * omega - FEEDBACK_KV) * qd
    return np.array(formulas.mass_matrix(params, q.tolist(), formulas.MATH)) @ command


def terminal_ptos(params, q, qd, error, *, alpha: float, rate: float, radius: float, base: np.ndarray) -> np.ndarray:
    if np.max(np.abs(error)) >= radius:
        return np.zeros(3)
    inertia = np.diag(np.array(formulas.mass_matrix(params, q.tolist(), formulas.MATH)))
    reachable = np.sqrt(2 * alpha * np.array(params.torque_limits) / inertia * np.abs(error))
    linear = (rate / 4) * np.abs(error)  # Kp / Kv with Kp = Kv^2 / 4
    speed = -np.sign(error) * np.minimum(reachable, linear)
    torque = formulas.inverse_dynamics(params, q.tolist(), qd.tolist(), (rate * (speed - qd)).tolist(), formulas.MATH)
    return np.array(torque) - base  # the servo's torque in place of the base's


CORRECTIONS = {"friction feedforward": friction_feedforward, "terminal stiffness": terminal_stiffness,
               "terminal PTOS": terminal_ptos}  # fmt: skip


class Corrected:
    """``time_optimal`` plus a hand-built correction bounded to +-``bound`` of the torque limits
    (SB3's ``predict``, one observation (16,) or a batch (n, 16))."""

    def __init__(self, env: gym.Env, design: str, bound: float, parameters: dict[str, float]) -> None:
        self.base = make_policy("time_optimal", env)
        self.params, self.bound, self.parameters = self.base.robot.params, bound, parameters
        self.correction = CORRECTIONS[design]
        self.limits = np.array(self.params.torque_limits)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        batch, single = check_rows(observation, "observation", GOAL_OBSERVATION_SIZE)
        _, _, torque = self.base.predict_torque(batch, state, episode_start)
        actions = []
        for row, base in zip(batch.astype(float), np.atleast_2d(torque)):
            q, qd = row[_Q], row[_QD]
            extra = self.correction(self.params, q, qd, q - row[_GOAL], base=base, **self.parameters)
            extra = np.clip(extra, -self.bound * self.limits, self.bound * self.limits)
            actions.append(np.clip((base + extra) / self.limits, -1.0, 1.0))
        actions = np.array(actions, dtype=np.float32)
        return (actions[0] if single else actions), state
