"""The analytic controllers of the course report and the two a control engineer would add next.

Each controller is an immutable object holding its gains and the nominal ``Puma`` model; its
``torque(q, qd, reference)`` is a pure function of the joint state and a reference point
(position, velocity, acceleration) in the controller's ``space``, and ``torques`` evaluates a
batch of n states in one vectorised call (numpy over the batch axis, the same formulas). They
know nothing about Gymnasium: ``puma_gym.baselines.policies`` reads those inputs from an
observation. Torques are in N m and are NOT clipped here (the policy adapter clips them to the
motors' limits).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from puma_gym import formulas
from puma_gym.formulas import Triple
from puma_gym.robot import Puma
from puma_gym.trajectories import JOINT, TASK, Space
from puma_gym.validation import check_number, check_rows, check_vector

Ops = formulas.Backend


def _gains(values: Sequence[float], name: str) -> tuple[float, float, float]:
    return tuple(check_vector(values, name, 3, low=0.0).tolist())


def _task_state(robot: Puma, q: Triple, qd: Triple, ops: Ops):
    """Kinematics, pose Jacobian, tool pose x and tool velocity xd = J qd at (q, qd)."""
    kin = formulas.kinematics(robot.params, q, ops)
    jacobian = formulas.jacobian_at(kin)
    return kin, jacobian, (kin.tool[0], kin.tool[1], kin.alpha), formulas.matvec_3x3(jacobian, qd)


@dataclass(frozen=True)
class Controller:
    """Base: gains kp, kv (3 each) and the nominal robot model the controller believes in."""

    robot: Puma
    kp: tuple[float, float, float]
    kv: tuple[float, float, float]
    space: ClassVar[Space] = JOINT

    def __post_init__(self) -> None:
        if not isinstance(self.robot, Puma):
            raise ValueError(f"robot must be a Puma, got {type(self.robot).__name__}")
        object.__setattr__(self, "kp", _gains(self.kp, "kp"))
        object.__setattr__(self, "kv", _gains(self.kv, "kv"))

    def torque(self, q: np.ndarray, qd: np.ndarray, reference: Sequence[np.ndarray]) -> np.ndarray:
        """Joint torques (3,) N m for state (q rad, qd rad/s) and reference (pos, vel, acc) in ``space``."""
        if len(reference) != 3:
            raise ValueError("reference must be (position, velocity, acceleration)")
        names = ("reference position", "reference velocity", "reference acceleration")
        values = [check_vector(r, name, 3).tolist() for r, name in zip(reference, names)]
        return np.array(
            self.torque_values(check_vector(q, "q", 3).tolist(), check_vector(qd, "qd", 3).tolist(), *values)
        )

    def torques(self, q: np.ndarray, qd: np.ndarray, reference: Sequence[np.ndarray]) -> np.ndarray:
        """``torque`` for a batch: q, qd and each reference entry (n, 3); torques (n, 3) N m, one vectorised call."""
        if len(reference) != 3:
            raise ValueError("reference must be (position, velocity, acceleration)")
        names = ("q", "qd", "reference position", "reference velocity", "reference acceleration")
        arrays = [check_rows(value, name, 3)[0] for value, name in zip((q, qd, *reference), names)]
        if len({len(a) for a in arrays}) != 1:
            raise ValueError(
                f"q, qd and the reference must have the same number of rows, got {[len(a) for a in arrays]}"
            )
        return self.batch_values(*arrays)

    def batch_values(self, q, qd, position, velocity, acceleration) -> np.ndarray:
        """``torques`` on (n, 3) arrays, unchecked: the batch path of the policies."""
        columns = [list(a.T) for a in (q, qd, position, velocity, acceleration)]
        tau = self.torque_values(*columns, ops=formulas.NUMPY)
        return np.stack(np.broadcast_arrays(*tau), axis=1)

    def torque_values(
        self, q: Triple, qd: Triple, position: Triple, velocity: Triple, acceleration: Triple, ops: Ops = formulas.MATH
    ) -> Triple:
        """``torque`` on three scalars per argument, unchecked: floats with ``MATH`` (one state, the
        fast path), (n,) arrays with ``NUMPY`` (a batch)."""
        raise NotImplementedError


@dataclass(frozen=True)
class JointPD(Controller):
    """PD in joint space with gravity compensation (course njtrack / proj1).

    tau = G(q) - Kp (q - q_ref) - Kv (qd - qd_ref); gains in N m/rad and N m s/rad, the course's
    kp = (750, 450, 250), kv = (300, 150, 50) (errata item 6).
    """

    kp: tuple[float, float, float] = (750.0, 450.0, 250.0)
    kv: tuple[float, float, float] = (300.0, 150.0, 50.0)
    space: ClassVar[Space] = JOINT

    def torque_values(self, q, qd, position, velocity, acceleration, ops=formulas.MATH):
        g = formulas.gravity(self.robot.params, q, ops)
        kp, kv = self.kp, self.kv
        return [g[i] - kp[i] * (q[i] - position[i]) - kv[i] * (qd[i] - velocity[i]) for i in range(3)]


# The course report's proj2/proj3 gains (N/m, N s/m for x and z; N m/rad, N m s/rad for alpha).
SEED_TASK_KP = (4000.0, 2000.0, 500.0)
SEED_TASK_KV = (500.0, 250.0, 150.0)


@dataclass(frozen=True)
class TaskPD(Controller):
    """Jacobian-transpose PD in task space with gravity compensation (course proj2 / proj3).

    tau = G(q) + J^T F, F = -Kp (x - x_ref) - Kv (xd - xd_ref) on (x, z, alpha). The course's
    "inertia matrix K = 1" is exactly this law (errata item 7).

    Defaults: the course's gains ``SEED_TASK_KP``, ``SEED_TASK_KV`` except the hand-angle damping,
    100 instead of 150 N m s/rad. Under the envs' 500 Hz sampled control the fastest mode of the
    damping, max eig(M^-1 J^T Kv J), must stay below 2 / T = 1000 1/s; along the circle the
    course's gains put it at about 1120 1/s, and the wrist falls into a period-2 limit cycle
    between about +-20 N m (saturating over half the steps of PumaCircleBlend-v0). At 100 it is
    about 800 1/s and the tracking is unchanged (tests/test_controllers.py shows both).
    """

    kp: tuple[float, float, float] = SEED_TASK_KP
    kv: tuple[float, float, float] = (500.0, 250.0, 100.0)
    space: ClassVar[Space] = TASK

    def torque_values(self, q, qd, position, velocity, acceleration, ops=formulas.MATH):
        kin, jacobian, x, xd = _task_state(self.robot, q, qd, ops)
        kp, kv = self.kp, self.kv
        force = [-kp[i] * (x[i] - position[i]) - kv[i] * (xd[i] - velocity[i]) for i in range(3)]
        gravity = formulas.gravity_at(self.robot.params, kin)
        return [g + f for g, f in zip(gravity, formulas.transpose_matvec_3x3(jacobian, force))]


@dataclass(frozen=True)
class OperationalSpace(Controller):
    """Khatib's inertia-weighted operational-space control on (x, z, alpha).

    tau = J^T (Lambda (xdd_ref + F) + mu) + G with F = -Kp e - Kv edot (gains in 1/s^2 and 1/s:
    they set the task-space error dynamics directly), Lambda = (J M^-1 J^T)^-1 the task-space
    inertia and mu = Lambda (J M^-1 C qd - Jdot qd) the task-space Coriolis and centrifugal force.
    Unsaturated and with the true model, the tool accelerates exactly as xdd_ref + F.

    Near the stretched-arm singularity J M^-1 J^T loses rank; there Lambda is damped,
    (J M^-1 J^T + rho I)^-1 with rho rising smoothly from 0 when |det J| falls below
    ``singular_margin`` of its maximum, so the torque stays bounded. Elsewhere the same law is
    evaluated as M J^-1 (xdd_ref + F - Jdot qd) + C qd + G, its exact form for this
    non-redundant arm (one linear solve and one Newton-Euler pass instead of two inverses).

    Defaults: kp = 900 1/s^2, kv = 60 1/s, critically damped error dynamics at 30 rad/s.
    """

    kp: tuple[float, float, float] = (900.0, 900.0, 900.0)
    kv: tuple[float, float, float] = (60.0, 60.0, 60.0)
    # Damped where |det J| < 20 % of its maximum (the tasks stay above 55 %); at the singularity
    # rho equals the mean eigenvalue of J M^-1 J^T.
    singular_margin: float = 0.2
    damping: float = 1.0
    space: ClassVar[Space] = TASK
    _max_det: float = field(init=False, repr=False, default=1.0)

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("singular_margin", "damping"):
            check_number(getattr(self, name), name)
        (l1, _), (l2, _), _ = self.robot.params.dh_links
        object.__setattr__(self, "_max_det", l1 * l2)

    def torque_values(self, q, qd, position, velocity, acceleration, ops=formulas.MATH):
        p = self.robot.params
        kin, jacobian, x, xd = _task_state(self.robot, q, qd, ops)
        kp, kv = self.kp, self.kv
        command = [acceleration[i] - kp[i] * (x[i] - position[i]) - kv[i] * (xd[i] - velocity[i]) for i in range(3)]
        jdot_qd = formulas.jacobian_dot_qd_at(kin, qd)
        ratio = abs(formulas.jacobian_determinant(kin)) / self._max_det
        if ops is formulas.MATH:
            if ratio >= self.singular_margin:
                return self._regular(p, kin, jacobian, qd, command, jdot_qd)
            return self._damped(p, kin, jacobian, qd, command, jdot_qd, ratio)
        # A batch: the exact form where the arm is regular, the damped one where any row is near singular.
        regular = self._regular(p, kin, jacobian, qd, command, jdot_qd)
        near = ratio < self.singular_margin
        if not np.any(near):
            return regular
        damped = self._damped(p, kin, jacobian, qd, command, jdot_qd, ratio)
        return [np.where(near, d, r) for d, r in zip(damped, regular)]

    @staticmethod
    def _regular(p, kin, jacobian, qd, command, jdot_qd):
        # For this non-redundant arm Lambda = J^-T M J^-1, so J^T (Lambda xdd* + mu) + G is
        # exactly M J^-1 (xdd* - Jdot qd) + C qd + G: one 3x3 solve and one Newton-Euler pass.
        qdd = formulas.solve_3x3(jacobian, [c - b for c, b in zip(command, jdot_qd)])
        return formulas.inverse_dynamics_at(p, kin, qd, qdd)

    def _damped(self, p, kin, jacobian, qd, command, jdot_qd, ratio):
        coriolis, gravity = formulas.coriolis_and_gravity_at(p, kin, qd)
        # J M^-1 and the task-space mobility J M^-1 J^T (the inverse of Lambda), damped.
        jm = formulas.matmul_3x3(jacobian, formulas.inverse_3x3(formulas.mass_matrix_at(p, kin)))
        mobility = formulas.matmul_3x3(jm, [list(column) for column in zip(*jacobian)])
        rho = self.damping * (mobility[0][0] + mobility[1][1] + mobility[2][2]) / 3.0
        rho = rho * (1.0 - ratio / self.singular_margin) ** 2
        for i in range(3):
            mobility[i][i] = mobility[i][i] + rho
        drift = [a - b for a, b in zip(formulas.matvec_3x3(jm, coriolis), jdot_qd)]
        force = formulas.matvec_3x3(formulas.inverse_3x3(mobility), [c + d for c, d in zip(command, drift)])
        return [g + f for g, f in zip(gravity, formulas.transpose_matvec_3x3(jacobian, force))]


@dataclass(frozen=True)
class ComputedTorque(Controller):
    """Computed-torque (inverse-dynamics) control in joint space.

    tau = M(q) (qdd_ref - Kp e - Kv edot) + C(q, qd) qd + G(q), e = q - q_ref: with the true model
    the joint error obeys edd + Kv edot + Kp e = 0. Defaults kp = 900 1/s^2, kv = 60 1/s
    (critically damped at 30 rad/s).
    """

    kp: tuple[float, float, float] = (900.0, 900.0, 900.0)
    kv: tuple[float, float, float] = (60.0, 60.0, 60.0)
    space: ClassVar[Space] = JOINT

    def torque_values(self, q, qd, position, velocity, acceleration, ops=formulas.MATH):
        kp, kv = self.kp, self.kv
        command = [acceleration[i] - kp[i] * (q[i] - position[i]) - kv[i] * (qd[i] - velocity[i]) for i in range(3)]
        return formulas.inverse_dynamics(self.robot.params, q, qd, command, ops)
