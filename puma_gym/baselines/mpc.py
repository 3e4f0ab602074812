"""``mpc``: linear-time-varying model-predictive tracking on the arm's nonlinear dynamics.

At every control step, from the observation only:

1. the joint reference's position, velocity and acceleration are extended over the horizon
   (``HORIZON`` steps of dt, at constant acceleration: a reference that ends is continued past
   its end, so the preview never brakes for it);
2. the declared model's joint torque along that preview is the feedforward (``tracking_mpc``'s
   inverse dynamics plus friction), and the model's discrete dynamics are linearised along it
   (one Gauss-Newton step of the nonlinear problem, its Jacobians compiled C);
3. the quadratic program in the torque corrections (the states condensed out) weighs the joint
   error by ``MpcWeights``, the torques by their limits, the last state by the Riccati solution
   of the first linearisation, within the declared motors' torque limits as bounds. Its
   unconstrained optimum is taken where it is within the bounds (it is then the QP's optimum);
   otherwise the QP is solved with DAQP (CasADi's conic interface) from the last plan, its status
   checked. A QP that fails falls back to the unconstrained optimum clipped to the bounds (the
   LQ feedback on the current state), counted per row in ``fallbacks``.

``mpc_offset_free`` adds a disturbance observer: the one-step prediction error of the joint
velocities is read as a constant joint torque the model missed, integrated with gain
``OBSERVER_GAIN`` and added to the model. Its stiffness makes it sensitive to observation noise
and action delay, which the sweeps show.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import casadi
import numpy as np
import scipy.linalg

from puma_gym.baselines.declared_model import DeclaredModel
from puma_gym.baselines.protocol import PredictsTorque, RowMemory, clock_readings, observation_clock
from puma_gym.planning.compiled import compiled_function
from puma_gym.planning.tracking_mpc import model_vector, preview_function, unpack_preview
from puma_gym.robot import Puma
from puma_gym.tasks.objectives import Clock
from puma_gym.tasks.observation import OBSERVATION_SIZE, OBSERVATION_SLICES
from puma_gym.validation import check_positive, check_rows

HORIZON = 10  # control steps of the preview: 20 ms at 500 Hz
OBSERVER_GAIN = 0.3  # per control step: the disturbance estimate's share of each new prediction error
_Q, _QD, _REFERENCE = OBSERVATION_SLICES["q"], OBSERVATION_SLICES["qd"], OBSERVATION_SLICES["joint_reference"]


@dataclass(frozen=True)
class MpcWeights:
    """The QP's weights as the errors that cost as much as a full-range torque correction; the
    defaults are the design ``python -m studies.mpc_tracking`` chose on validation references (the
    stiffest of its grid: stiffer weights track better on the nominal and the friction plant, and
    amplify observation noise and suffer more under an unknown action delay).

    Attributes:
        position: joint error, rad (1e-6: 1 um at a metre's reach).
        velocity: joint velocity error, rad/s.
    """

    position: float = 1e-6
    velocity: float = 1e-2

    def diagonal(self) -> np.ndarray:
        """The state weight's diagonal (6,): 1 / error^2."""
        return np.array([self.position**-2] * 3 + [self.velocity**-2] * 3)


class MpcState(NamedTuple):
    """Each row's memory: the disturbance estimate (n, 3) N m, the state its last plan predicted
    for this step (n, 6), the velocity's response to torque over a step (n, 3, 3), whether a plan
    was made (n,), the fallbacks taken (n,) and the clock reading at the last call (n,)."""

    disturbance: np.ndarray
    predicted: np.ndarray
    velocity_gain: np.ndarray
    planned: np.ndarray
    fallbacks: np.ndarray
    clock: np.ndarray


class TrackingMpc(RowMemory, PredictsTorque):
    """The tracking MPC on a declared model (the module's scheme), SB3's ``predict``.

    Args:
        robot: the model file's nominal analytic model (its kinematics and the friction it documents).
        dt: the control step, s.
        declared: the controller's model of the plant (``DeclaredModel``; the nominal one by default).
        xml_file: the model file the declared payload is added to (None: the bundled one).
        offset_free: with the disturbance observer.
        weights: the QP's weights.
        clock: the objective's clock (None: the tracking observation's).
    """

    memory_type = MpcState

    def __init__(
        self,
        robot: Puma,
        dt: float,
        declared: DeclaredModel | None = None,
        *,
        xml_file: str | None = None,
        offset_free: bool = False,
        weights: MpcWeights | None = None,
        horizon: int = HORIZON,
        clock: Clock | None = None,
    ) -> None:
        self.dt = check_positive(dt, "dt")
        self.declared = DeclaredModel() if declared is None else declared
        self.offset_free, self.horizon = bool(offset_free), int(horizon)
        self.weights = MpcWeights() if weights is None else weights
        self.clock = observation_clock(OBSERVATION_SIZE) if clock is None else clock
        believed = self.declared.robot(xml_file)
        self.torque_limits = robot.torque_limits * self.declared.torque_limit_scale  # the declared motors'
        self._model = model_vector(believed.params, self.declared.friction_scale)
        key = {"controller": "tracking_mpc", "horizon": self.horizon, "dt": self.dt}
        self._preview = compiled_function(preview_function(robot.params, self.dt, self.horizon), key)
        self._times = self.dt * np.arange(self.horizon + 1)
        n = self.horizon
        self._state_weight = np.tile(self.weights.diagonal(), n)  # (6n,), the last block replaced by P
        self._terminal: np.ndarray | None = None
        self._qp = casadi.conic("mpc_qp", "daqp", {"h": casadi.Sparsity.dense(3 * n, 3 * n)}, {"print_time": False})
        self._memory = None

    def __repr__(self) -> str:
        kind = "offset-free " if self.offset_free else ""
        return f"TrackingMpc({kind}horizon {self.horizon}, declared {self.declared.as_dict()})"

    def initial_state(self, count: int) -> MpcState:
        zeros = np.zeros((count, 3))
        return MpcState(zeros, np.zeros((count, 6)), np.zeros((count, 3, 3)), np.zeros(count, dtype=bool),
                        np.zeros(count, dtype=np.int64), np.full(count, np.nan))  # fmt: skip

    @property
    def fallbacks(self) -> int:
        """QPs that failed since the rows' episodes began (summed over the rows)."""
        return 0 if self._memory is None else int(self._memory.fallbacks.sum())

    def fallback_counts(self) -> np.ndarray:
        """Per row of the last batch, the QPs that failed since its episode began, (n,) (empty before a call)."""
        return np.zeros(0, dtype=np.int64) if self._memory is None else self._memory.fallbacks.copy()

    # ---------------------------------------------------------------- one row's plan
    def _linearised(self, q_ref: np.ndarray, qd_ref: np.ndarray, qdd_ref: np.ndarray, disturbance: np.ndarray):
        """The preview: reference states (n + 1, 6), the commands the model needs along it (3, n)
        N m (its torque less the disturbance estimate), and the Jacobians and defects of the model's
        steps from reference state to reference state."""
        t = self._times[:, None]
        positions = q_ref + qd_ref * t + 0.5 * qdd_ref * t**2
        velocities = qd_ref + qdd_ref * t
        states = np.hstack([positions, velocities])
        n = self.horizon
        flat = self._preview(states[:n].T, qdd_ref, self._model).full().ravel()
        torque, following, jacobian_x, jacobian_tau = unpack_preview(flat, n)
        defects = following - states[1:].T  # (6, n): the model's step from the reference, off the reference
        return states, torque - disturbance[:, None], jacobian_x, jacobian_tau, defects

    def _plan(self, x: np.ndarray, reference: np.ndarray, disturbance: np.ndarray):
        """(command (3,) N m, its predicted next state (6,), dqd/dtau over the step (3, 3), failed)."""
        states, commands, a, b, defects = self._linearised(reference[0:3], reference[3:6], reference[6:9], disturbance)
        n, limits = self.horizon, self.torque_limits
        # Condensed: the deviations from the preview after each step, e = free + G z, z the torque
        # corrections over their limits.
        free = np.empty((6 * n,))
        gains = np.zeros((6 * n, 3 * n))
        deviation = x - states[0]
        row = np.zeros((6, 3 * n))
        for k in range(n):
            a_k, b_k = a[:, 6 * k : 6 * k + 6], b[:, 3 * k : 3 * k + 3] * limits
            deviation = a_k @ deviation + defects[:, k]
            row = a_k @ row
            row[:, 3 * k : 3 * k + 3] = b_k
            free[6 * k : 6 * k + 6], gains[6 * k : 6 * k + 6] = deviation, row
        if self._terminal is None:
            self._terminal = _riccati(a[:, 0:6], b[:, 0:3] * limits, self.weights.diagonal())
        weighted = gains * self._state_weight[:, None]
        weighted[-6:] = self._terminal @ gains[-6:]
        hessian = gains.T @ weighted + np.eye(3 * n)
        gradient = weighted.T @ free  # the state weight is symmetric
        scale = np.tile(limits, n)  # the corrections are torques over their limits
        low, high = (-limits[None] - commands.T).ravel() / scale, (limits[None] - commands.T).ravel() / scale
        corrections = -scipy.linalg.cho_solve(scipy.linalg.cho_factor(hessian), gradient)
        failed = False
        if np.any(corrections < low) or np.any(corrections > high):
            solution = self._qp(h=hessian, g=gradient, lbx=low, ubx=high, x0=np.clip(corrections, low, high))
            if self._qp.stats()["success"]:
                corrections = np.array(solution["x"]).ravel()
            else:
                corrections, failed = np.clip(corrections, low, high), True
        command = np.clip(commands[:, 0] + corrections[0:3] * limits, -limits, limits)
        predicted = states[1] + free[0:6] + gains[0:6, 0:3] @ (corrections[0:3])
        return command, predicted, b[3:6, 0:3], failed

    # ---------------------------------------------------------------- predict
    def predict_torque(self, observation, state=None, episode_start=None, deterministic=True):
        """``predict``'s action and state, and the torque asked for, (3,) or (n, 3) N m."""
        batch, single = check_rows(observation, "observation", OBSERVATION_SIZE)
        memory = self._recall(batch, state, episode_start)
        disturbance, fallbacks = memory.disturbance.copy(), memory.fallbacks.copy()
        predicted, gain = memory.predicted.copy(), memory.velocity_gain.copy()
        commands = np.empty((len(batch), 3))
        for i, row in enumerate(np.asarray(batch, dtype=np.float64)):
            if not math.isfinite(row.sum()):
                raise ValueError("observation must be finite")
            x = np.concatenate([row[_Q], row[_QD]])
            if self.offset_free and memory.planned[i]:
                # The velocity the last plan predicted against the measured one: a torque it missed.
                missed = np.linalg.solve(gain[i], x[3:6] - predicted[i, 3:6])
                disturbance[i] += OBSERVER_GAIN * missed
            commands[i], predicted[i], gain[i], failed = self._plan(x, row[_REFERENCE], disturbance[i])
            fallbacks[i] += failed
        count = len(batch)
        new = MpcState(disturbance, predicted, gain, np.ones(count, dtype=bool), fallbacks,
                       clock_readings(self.clock, batch))  # fmt: skip
        self._remember(new)
        action = (commands / self.torque_limits).astype(np.float32)
        if single:
            return action[0], new, commands[0]
        return action, new, commands


def _riccati(a: np.ndarray, b: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """The stationary LQ cost-to-go (6, 6) of the step (a, b), state weight diag(weight), unit torque weight."""
    try:
        return scipy.linalg.solve_discrete_are(a, b, np.diag(weight), np.eye(b.shape[1]))
    except (np.linalg.LinAlgError, ValueError):  # no stabilising solution: the stage weight instead
        return np.diag(weight)
