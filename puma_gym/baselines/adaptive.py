"""``osc_adaptive``: operational-space control with an online estimate of each joint's friction.

The control engineer's answer to an unmodelled friction, beside the learned residual: ``osc`` on
the nominal model plus a feedforward ``b_i qd_i + c_i tanh(qd_i / COULOMB_WIDTH)`` per joint, whose
viscous ``b_i`` (N m s/rad) and Coulomb ``c_i`` (N m) are estimated while it runs by recursive
least squares with a forgetting factor, from what the controller itself sees: the measured q and
qd of two consecutive control steps and the torque it applied in between. The torque the nominal
model explains, ``M(q) qdd + C(q, qd) qd + G(q)`` with ``qdd`` the finite difference of qd over
the step, leaves the residual ``tau_applied - tau_model``, which is minus the joint's friction;
``b`` and ``c`` are its least-squares fit on ``(qd, tanh(qd / COULOMB_WIDTH))``. It is never told
the friction: it starts from zero and reads only the observation. (The plant's friction is
MuJoCo's joint ``damping`` and ``frictionloss``; see ``puma_gym.models.apply_friction``.)

Everything runs on batches: one observation is a batch of one, a vector env's observations one
row per arm, and the estimate of each row is its own (``AdaptiveState``), kept in the policy and
started afresh with each row's episode (``puma_gym.baselines.protocol``'s convention).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from puma_gym import formulas
from puma_gym.baselines.policies import ControllerPolicy
from puma_gym.baselines.protocol import PredictsTorque, RowMemory, clock_readings, observation_clock
from puma_gym.robot import Puma
from puma_gym.tasks.objectives import Clock
from puma_gym.tasks.observation import OBSERVATION_SIZE, OBSERVATION_SLICES
from puma_gym.validation import check_positive, check_rows

# Per control step: the estimate's memory is about 1 / (1 - FORGETTING) = 500 steps (1 s at 500 Hz),
# long enough to average the finite-difference noise, short enough to follow a change of load.
FORGETTING = 0.998
# The initial covariance, times the identity: no prior on b ((N m s/rad)^2) or c ((N m)^2).
INITIAL_COVARIANCE = 1e3
# rad/s: the Coulomb term's smooth sign, tanh(qd / width); MuJoCo's frictionloss saturates as fast.
COULOMB_WIDTH = 0.01
# rad/s: below this speed a joint's row is not updated (no information on b or c, only windup).
MIN_SPEED = 1e-3

_Q, _QD = OBSERVATION_SLICES["q"], OBSERVATION_SLICES["qd"]


class AdaptiveState(NamedTuple):
    """What ``osc_adaptive`` carries from one control step to the next, one row per env.

    estimate: (n, 3, 2) each joint's (b, c), N m s/rad and N m; covariance: (n, 3, 2, 2) its RLS
    covariance; q, qd: (n, 3) the last measured state, rad and rad/s; torque: (n, 3) the torque
    applied since, N m; started: (n,) whether a last step exists (False at an episode's start);
    clock: (n,) the last observation's time (the objective's ``Clock``), s, NaN before it.
    """

    estimate: np.ndarray
    covariance: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    torque: np.ndarray
    started: np.ndarray
    clock: np.ndarray


def friction_regressor(qd: np.ndarray) -> np.ndarray:
    """(..., 3, 2): per joint (qd, tanh(qd / COULOMB_WIDTH)), the friction b qd + c sign(qd) is linear in."""
    return np.stack([qd, np.tanh(qd / COULOMB_WIDTH)], axis=-1)


def model_torque(robot: Puma, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
    """(n, 3) N m: the nominal model's M(q) qdd + C(q, qd) qd + G(q) for (n, 3) rows (no friction)."""
    kin = formulas.kinematics(robot.params, list(q.T), formulas.NUMPY)
    tau = formulas.inverse_dynamics_at(robot.params, kin, list(qd.T), list(qdd.T))
    return np.stack(np.broadcast_arrays(*tau), axis=1)


def rls_update(
    estimate: np.ndarray, covariance: np.ndarray, regressor: np.ndarray, target: np.ndarray, forgetting: float
) -> tuple[np.ndarray, np.ndarray]:
    """One recursive-least-squares step with forgetting, per row: estimate (..., 2), covariance
    (..., 2, 2), regressor (..., 2), target (...): the new (estimate, covariance)."""
    p_phi = np.einsum("...ij,...j->...i", covariance, regressor)
    gain = p_phi / (forgetting + np.einsum("...i,...i->...", regressor, p_phi))[..., None]
    error = target - np.einsum("...i,...i->...", regressor, estimate)
    estimate = estimate + gain * error[..., None]
    covariance = (covariance - gain[..., :, None] * p_phi[..., None, :]) / forgetting
    return estimate, covariance


def _rls_row(
    estimate: list[float],
    covariance: list[list[float]],
    regressor: tuple[float, float],
    target: float,
    forgetting: float,
) -> tuple[list[float], list[list[float]]]:
    """``rls_update`` for one joint on plain floats (the one-observation path: no numpy per call)."""
    (p00, p01), (p10, p11) = covariance
    phi0, phi1 = regressor
    pp0, pp1 = p00 * phi0 + p01 * phi1, p10 * phi0 + p11 * phi1
    denominator = forgetting + phi0 * pp0 + phi1 * pp1
    g0, g1 = pp0 / denominator, pp1 / denominator
    error = target - (phi0 * estimate[0] + phi1 * estimate[1])
    new_estimate = [estimate[0] + g0 * error, estimate[1] + g1 * error]
    new_covariance = [
        [(p00 - g0 * pp0) / forgetting, (p01 - g0 * pp1) / forgetting],
        [(p10 - g1 * pp0) / forgetting, (p11 - g1 * pp1) / forgetting],
    ]
    return new_estimate, new_covariance


@dataclass
class AdaptiveFriction(RowMemory, PredictsTorque):
    """A tracking controller's policy plus an online friction feedforward (see the module).

    Its estimate is its memory (``puma_gym.baselines.protocol``'s convention): kept in the policy,
    one ``AdaptiveState`` row per observation, started afresh from no estimate where a row begins
    an episode (``episode_start``, or ``clock``: the tracking observation's time left jumps up at a
    reset) and for a batch of another size; ``predict`` returns it as ``state``, and a state given
    back is the memory it continues. ``dt`` is the control step, s; ``clock`` None: the tracking
    objective's.
    """

    base: ControllerPolicy
    robot: Puma
    dt: float
    forgetting: float = FORGETTING
    clock: Clock | None = None

    memory_type = AdaptiveState

    def __post_init__(self) -> None:
        self.dt = check_positive(self.dt, "dt")
        if not 0.0 < self.forgetting <= 1.0:
            raise ValueError(f"forgetting must be in (0, 1], got {self.forgetting!r}")
        self._limits = self.base.torque_limits.tolist()
        if self.clock is None:
            self.clock = observation_clock(OBSERVATION_SIZE)

    def initial_state(self, count: int) -> AdaptiveState:
        """The state of ``count`` envs at the start of their episodes: no estimate, no last step."""
        covariance = np.broadcast_to(INITIAL_COVARIANCE * np.eye(2), (count, 3, 2, 2)).copy()
        zeros = np.zeros((count, 3))
        return AdaptiveState(np.zeros((count, 3, 2)), covariance, zeros, zeros.copy(), zeros.copy(),
                             np.zeros(count, dtype=bool), np.full(count, np.nan))  # fmt: skip

    def _estimated(self, state: AdaptiveState, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The estimate and covariance after learning from the step from ``state``'s (q, qd) to these."""
        estimate, covariance = state.estimate.copy(), state.covariance.copy()
        rows = state.started
        if not rows.any():
            return estimate, covariance
        qdd = (qd[rows] - state.qd[rows]) / self.dt
        middle = 0.5 * (qd[rows] + state.qd[rows])  # the speed the friction acted at over the step
        friction = state.torque[rows] - model_torque(self.robot, state.q[rows], middle, qdd)  # = b qd + c sign
        regressor = friction_regressor(middle)
        new_estimate, new_covariance = rls_update(
            estimate[rows], covariance[rows], regressor, friction, self.forgetting
        )
        moving = np.abs(middle) > MIN_SPEED  # a joint at rest tells nothing: its row is kept
        estimate[rows] = np.where(moving[..., None], new_estimate, estimate[rows])
        covariance[rows] = np.where(moving[..., None, None], new_covariance, covariance[rows])
        return estimate, covariance

    def _one(
        self, state: AdaptiveState, observation: np.ndarray, clock: np.ndarray
    ) -> tuple[np.ndarray, AdaptiveState, np.ndarray]:
        """The batch path's arithmetic for one observation on plain floats: an env's step is a few
        microseconds, and numpy's cost per call on one row would be twenty times osc's."""
        values = observation.tolist()
        q, qd = values[_Q], values[_QD]
        estimate, covariance = state.estimate[0].tolist(), state.covariance[0].tolist()
        if state.started[0]:
            last_q, last_qd, torque = state.q[0].tolist(), state.qd[0].tolist(), state.torque[0].tolist()
            middle = [0.5 * (a + b) for a, b in zip(qd, last_qd)]
            qdd = [(a - b) / self.dt for a, b in zip(qd, last_qd)]
            kin = formulas.kinematics(self.robot.params, last_q, formulas.MATH)
            model = formulas.inverse_dynamics_at(self.robot.params, kin, middle, qdd)
            for j in range(3):
                if abs(middle[j]) > MIN_SPEED:
                    regressor = (middle[j], math.tanh(middle[j] / COULOMB_WIDTH))
                    estimate[j], covariance[j] = _rls_row(
                        estimate[j], covariance[j], regressor, torque[j] - model[j], self.forgetting
                    )
        compensation = [max(b, 0.0) * v + max(c, 0.0) * math.tanh(v / COULOMB_WIDTH) for (b, c), v in zip(estimate, qd)]
        base = self.base.predict_torque(observation)[2].tolist()
        requested = [t + f for t, f in zip(base, compensation)]
        applied = [min(limit, max(-limit, r)) for r, limit in zip(requested, self._limits)]
        action = np.array([a / limit for a, limit in zip(applied, self._limits)], dtype=np.float32)
        new_state = AdaptiveState(np.array([estimate]), np.array([covariance]), np.array([q]), np.array([qd]),
                                  np.array([applied]), np.ones(1, dtype=bool), clock)  # fmt: skip
        return action, self._remember(new_state), np.array(requested)

    def predict_torque(
        self,
        observation: np.ndarray,
        state: AdaptiveState | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, AdaptiveState, np.ndarray]:
        """``predict``'s action and state, and the torque asked for before clipping, (3,) or (n, 3) N m."""
        batch, single = check_rows(observation, "observation", OBSERVATION_SIZE)
        count = len(batch)
        state = self._recall(batch, state, episode_start)
        clock = clock_readings(self.clock, batch)
        if single:
            return self._one(state, batch[0], clock)
        q, qd = batch[:, _Q].astype(np.float64), batch[:, _QD].astype(np.float64)
        estimate, covariance = self._estimated(state, q, qd)
        # The feedforward with the estimate made dissipative (b, c >= 0): a transient negative fit
        # would push the joint along its motion.
        compensation = np.einsum("nij,nij->ni", friction_regressor(qd), np.maximum(estimate, 0.0))
        _, _, base = self.base.predict_torque(batch)
        requested = base + compensation
        limits = self.base.torque_limits
        applied = np.clip(requested, -limits, limits)
        action = (applied / limits).astype(np.float32)
        memory = AdaptiveState(estimate, covariance, q, qd, applied, np.ones(count, dtype=bool), clock)
        return action, self._remember(memory), requested


def estimates(state: AdaptiveState) -> dict[str, np.ndarray]:
    """The estimate of ``state`` in words: ``viscous`` (n, 3) N m s/rad and ``coulomb`` (n, 3) N m."""
    return {"viscous": state.estimate[..., 0].copy(), "coulomb": state.estimate[..., 1].copy()}
