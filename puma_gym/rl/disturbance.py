"""What a residual agent may observe beyond the present state: the torque the nominal model does not explain.

One state does not say whether the joints have friction, so a residual that sees one state learns
one feedforward for every plant it was trained on: trained with the friction, it overcompensates a
friction the nominal plant does not have. With ``observe_disturbance`` the agent also sees,
at each of its decisions, the mean over its last agent step of the per-control-step disturbance

    d_k = tau_k - (M(q_k) qdd_k + C(q_k, v_k) v_k + G(q_k)),  qdd_k = (qd_{k+1} - qd_k) / dt,
    v_k = (qd_k + qd_{k+1}) / 2,

computed in N m and given over the torque limits (``DISTURBANCE_UNIT``), the unit of the actions. It is the
torque the arm did not respond to as the nominal model says it should: the unmodelled friction
b qd + c sign(qd) (and any other unmodelled load). It is the signal ``osc_adaptive`` fits its
friction model to (``adaptive.model_torque``), given raw to the learner: no fit, no friction model,
only the nominal robot the base already uses and the torque that was commanded. The first decision
of an episode sees zeros (no step yet).

Everything runs on batches of rows (one row per env); ``DisturbanceState`` is each row's memory.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from puma_gym.baselines.adaptive import model_torque
from puma_gym.robot import Puma
from puma_gym.tasks.observation import GOAL_OBSERVATION_SLICES, OBSERVATION_SLICES
from puma_gym.validation import check_positive

# The entries the agent's observation gains: one per joint.
DISTURBANCE_SIZE = 3
# The feature's unit, times the torque limits. The limits themselves: the agent's residual action in units
# of its own bound (scale 0.2, five times larger) learned slower on the same budget (docs/residual_rl.md).
DISTURBANCE_UNIT = 1.0
# In that unit: the feature is clipped here so that a diverging step's finite difference cannot feed the
# network an unbounded input (the documented friction is a few hundredths of the limits, 0.1 at 2x).
FEATURE_BOUND = 5.0

# Both observation layouts start with q then qd: one observer serves the tracking and minimum-time tasks.
assert all(OBSERVATION_SLICES[name] == GOAL_OBSERVATION_SLICES[name] for name in ("q", "qd"))
_Q, _QD = OBSERVATION_SLICES["q"], OBSERVATION_SLICES["qd"]


class DisturbanceState(NamedTuple):
    """Each row's memory between control steps, (n, ...) arrays.

    q, qd: (n, 3) the state the last torque was applied at, rad and rad/s; torque: (n, 3) that
    torque, N m; total: (n, 3) the sum of d_k since the agent's last decision, N m; count: (n,)
    how many steps that sum holds; started: (n,) whether a torque has been applied this episode.
    """

    q: np.ndarray
    qd: np.ndarray
    torque: np.ndarray
    total: np.ndarray
    count: np.ndarray
    started: np.ndarray


@dataclass
class DisturbanceObserver:
    """The disturbance feature of the module docstring for ``robot`` (the nominal model) at control step
    ``dt`` (s), in units of ``scale`` times the torque limits (the residual's bound; 1: the limits).

    A control step is ``act`` (the torque about to be applied at the current observation) then
    ``observe`` (the observation it led to); an agent's decision reads ``take`` first.
    """

    robot: Puma
    dt: float
    scale: float = 1.0
    size: int = DISTURBANCE_SIZE  # the entries it adds to an observation

    def __post_init__(self) -> None:
        self.dt = check_positive(self.dt, "dt")
        self.scale = check_positive(self.scale, "scale")
        self.torque_limits = np.asarray(self.robot.torque_limits, dtype=np.float64)
        self._unit = self.scale * self.torque_limits

    def initial_state(self, count: int) -> DisturbanceState:
        """``count`` rows at the start of their episodes: nothing applied, nothing summed."""
        zeros = np.zeros((count, 3))
        return DisturbanceState(zeros, zeros.copy(), zeros.copy(), zeros.copy(), np.zeros(count, dtype=np.int64),
                                np.zeros(count, dtype=bool))  # fmt: skip

    def act(self, state: DisturbanceState, observation: np.ndarray, torque: np.ndarray) -> DisturbanceState:
        """Remember that ``torque`` (n, 3) N m is applied at ``observation`` (n, obs)."""
        observation = np.asarray(observation, dtype=np.float64)
        torque = np.asarray(torque, dtype=np.float64).reshape(-1, 3)
        started = np.ones(len(torque), dtype=bool)
        q, qd = observation[:, _Q].copy(), observation[:, _QD].copy()
        return state._replace(q=q, qd=qd, torque=torque, started=started)

    def observe(self, state: DisturbanceState, observation: np.ndarray) -> DisturbanceState:
        """Add the step from the remembered state to ``observation`` (n, obs) to each started row's sum."""
        rows = state.started
        if not rows.any():
            return state
        qd = np.asarray(observation, dtype=np.float64)[rows][:, _QD]
        last_qd = state.qd[rows]
        qdd = (qd - last_qd) / self.dt
        disturbance = state.torque[rows] - model_torque(self.robot, state.q[rows], 0.5 * (qd + last_qd), qdd)
        total, count = state.total.copy(), state.count.copy()
        total[rows] += disturbance
        count[rows] += 1
        return state._replace(total=total, count=count)

    def take(self, state: DisturbanceState, rows: np.ndarray | None = None) -> tuple[np.ndarray, DisturbanceState]:
        """The agent's feature (n, 3): the mean d_k since the last decision over ``scale`` times the
        torque limits, clipped to +-``FEATURE_BOUND`` (zeros for a row with no step yet); and the state with
        the sums of ``rows`` (n,) bools (every row if None), the rows deciding now, emptied."""
        count = np.maximum(state.count, 1)[:, None]
        feature = np.clip(state.total / count / self._unit, -FEATURE_BOUND, FEATURE_BOUND)
        rows = np.ones(len(count), dtype=bool) if rows is None else np.asarray(rows, dtype=bool)
        total = np.where(rows[:, None], 0.0, state.total)
        emptied = state._replace(total=total, count=np.where(rows, 0, state.count))
        return feature, emptied

    def restart(self, state: DisturbanceState, rows: np.ndarray) -> DisturbanceState:
        """``state`` with ``rows`` (n,) bools back at the start of an episode."""
        fresh = self.initial_state(len(rows))
        mask = np.asarray(rows, dtype=bool)
        return DisturbanceState(*(np.where(mask.reshape((-1,) + (1,) * (old.ndim - 1)), new, old)
                                  for old, new in zip(state, fresh)))  # fmt: skip
