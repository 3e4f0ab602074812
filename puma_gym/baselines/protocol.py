"""What a policy is here: stable-baselines3's ``predict``, on one observation or a batch.

``action, state = policy.predict(observation, state=None, episode_start=None, deterministic=True)``
serves analytic and learned policies alike: an SB3 model is a ``Policy`` as it is. A
``TorquePolicy`` also returns, from ``predict_torque``, the joint torques it asked for before the
motors clipped them, which the comparison's saturation figures need.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Policy(Protocol):
    """SB3's calling convention.

    ``observation`` is one observation (37,) or a batch (n, 37); the action has the matching
    shape, (3,) or (n, 3), float32 in [-1, 1] (torque over its limit). A stateful policy (one
    that holds something between control steps) takes back the ``state`` it returned and
    restarts the rows marked in ``episode_start`` (n,) bools, as SB3's recurrent policies do;
    ``state=None`` starts every row.
    """

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]: ...


@runtime_checkable
class TorquePolicy(Policy, Protocol):
    """A ``Policy`` that knows its demand: ``predict_torque`` is ``predict`` that also returns the
    joint torques it asked for before the motors clip them, (3,) or (n, 3) N m, as the action is
    one observation's or a batch's. ``predict`` is ``predict_torque`` without the torque."""

    def predict_torque(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any, np.ndarray]: ...


class PredictsTorque:
    """What a ``TorquePolicy`` class inherits: ``predict`` is its ``predict_torque`` with the torque
    dropped, SB3's signature and calling convention (one observation or a batch)."""

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """The action, float32 in [-1, 1] (torque over its limit), and the policy's state."""
        action, state, _ = self.predict_torque(observation, state, episode_start, deterministic)
        return action, state
