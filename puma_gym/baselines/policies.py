"""The analytic controllers as policies: an adapter from the observation to the controller's inputs.

An adapter reads q, qd and the reference of its controller's space from the observation only
(the documented layout of every puma_gym env), never from the env's internals. It is a
``TorquePolicy``: one observation goes through the controller's float path, a batch through its
vectorised numpy path in one call.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from puma_gym.baselines.protocol import PredictsTorque
from puma_gym.controllers import Controller
from puma_gym.tasks.observation import OBSERVATION_SIZE, OBSERVATION_SLICES
from puma_gym.validation import check_rows, check_vector

_Q, _QD = OBSERVATION_SLICES["q"], OBSERVATION_SLICES["qd"]
_REFERENCE = {"joint": OBSERVATION_SLICES["joint_reference"], "task": OBSERVATION_SLICES["task_reference"]}


class ControllerPolicy(PredictsTorque):
    """An analytic controller acting through the observation; actions are normalised torques.

    ``predict`` accepts one observation (37,) or a batch (n, 37), like an SB3 model, and returns
    float32 actions clipped to [-1, 1] (the torque limits) and the unchanged ``state``;
    ``predict_torque`` also returns the controller's torque behind them, before clipping, N m (how
    far past the limits it asked). ``torque(observation)`` is that torque alone.
    """

    def __init__(self, controller: Controller, torque_limits: np.ndarray | None = None) -> None:
        if not isinstance(controller, Controller):
            raise ValueError(f"controller must be a puma_gym Controller, got {type(controller).__name__}")
        self.controller = controller
        limits = controller.robot.torque_limits if torque_limits is None else torque_limits
        self.torque_limits = check_vector(limits, "torque_limits", 3, low=0.0, strict_low=True, unit="N m")
        self._inverse_limit_array = 1.0 / self.torque_limits
        self._inverse_limits = self._inverse_limit_array.tolist()
        self._reference = _REFERENCE[controller.space.name]

    def __repr__(self) -> str:
        return f"ControllerPolicy({type(self.controller).__name__})"

    def _one(self, values: list[float]) -> list[float]:
        """Torques from one observation given as a list of floats (checked to be finite)."""
        if not math.isfinite(sum(values)):  # one sum is non-finite iff an entry is (or overflow)
            raise ValueError("observation must be finite")
        reference = values[self._reference]
        return self.controller.torque_values(values[_Q], values[_QD], reference[0:3], reference[3:6], reference[6:9])

    def _many(self, batch: np.ndarray) -> np.ndarray:
        """Torques (n, 3) from a batch (n, 37), in one vectorised evaluation."""
        reference = batch[:, self._reference]
        return self.controller.batch_values(
            batch[:, _Q], batch[:, _QD], reference[:, 0:3], reference[:, 3:6], reference[:, 6:9]
        )

    def torque(self, observation: np.ndarray) -> np.ndarray:
        """The controller's joint torques before clipping, (3,) or (n, 3) N m."""
        array = np.asarray(observation)
        if array.ndim == 1:
            check_rows(array, "observation", OBSERVATION_SIZE)
            return np.array(self._one(array.tolist()))
        return self._many(check_rows(array, "observation", OBSERVATION_SIZE)[0])

    def predict_torque(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any, np.ndarray]:
        """``predict``'s action and state, and the controller's torque before clipping, (3,) or (n, 3) N m."""
        array = np.asarray(observation)
        if array.ndim == 1 and array.shape == (OBSERVATION_SIZE,) and array.dtype.kind in "iuf":
            tau = self._one(array.tolist())
            action = [min(1.0, max(-1.0, t * s)) for t, s in zip(tau, self._inverse_limits)]
            return np.array(action, dtype=np.float32), state, np.array(tau)
        batch, _ = check_rows(array, "observation", OBSERVATION_SIZE)  # raises: not one valid observation
        tau = self._many(batch)
        return np.clip(tau * self._inverse_limit_array, -1.0, 1.0).astype(np.float32), state, tau


class FrictionCompensated(PredictsTorque):
    """A controller's policy plus a known joint friction as feedforward: what a controller told the
    friction does (``osc`` on a declared model). The friction torque is viscous qd + coulomb
    tanh(qd / width) per joint, N m; the sum is clipped to the torque limits times ``limit_scale``
    (the declared motors'). Stateless."""

    def __init__(
        self, base: ControllerPolicy, viscous: np.ndarray, coulomb: np.ndarray, width: float, limit_scale: float = 1.0
    ) -> None:
        self.base = base
        self.viscous = check_vector(viscous, "viscous", 3, low=0.0, unit="N m s/rad")
        self.coulomb = check_vector(coulomb, "coulomb", 3, low=0.0, unit="N m")
        self.width, self.limit_scale = float(width), float(limit_scale)

    def __repr__(self) -> str:
        return f"FrictionCompensated({self.base!r}, viscous {self.viscous.tolist()}, coulomb {self.coulomb.tolist()})"

    def predict_torque(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any, np.ndarray]:
        """``predict``'s action and state, and the torque asked for before clipping, (3,) or (n, 3) N m."""
        _, _, tau = self.base.predict_torque(observation)
        qd = np.asarray(observation, dtype=np.float64)[..., _QD]
        requested = tau + self.viscous * qd + self.coulomb * np.tanh(qd / self.width)
        limits = self.base.torque_limits
        action = np.clip(requested / limits, -self.limit_scale, self.limit_scale).astype(np.float32)
        return action, state, requested
