"""Kinematics and dynamics of the planar arm: one set of formulas over a scalar backend.

Each function takes the ``PumaParameters``, joint quantities as sequences of three scalars and a
backend ``ops`` that provides ``sin`` and ``cos``. With ``MATH`` the scalars are Python floats (the
fast numeric path behind ``Puma``); with ``NUMPY`` they are equally long arrays, so one call
evaluates a whole trajectory; with the ``casadi`` module they are SX symbols (the symbolic model
the planners use, see ``puma_gym.symbolic``). Results are nested lists of scalars; the callers turn
them into arrays or CasADi matrices.

Geometry in the plane: a 2-vector is (x, z). Link k's absolute angle is its rotation about +y,
theta_k = theta_k(0) + q_1 + ... + q_k, and it maps a local vector (a, b) to
(a cos theta + b sin theta, -a sin theta + b cos theta). A point P on link k moves with joint i
(i <= k) as d P / d q_i = perp(P - o_i), perp(x, z) = (z, -x), where o_i is joint i's axis.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, NamedTuple, Protocol

import numpy as np

from puma_gym.parameters import PumaParameters

# One number of a formula: a float (the float backend), an (n,) array (numpy: a batch of arms) or casadi.SX
# (the symbolic backend).
Scalar = Any
Triple = list[Scalar]  # three numbers, one per joint or per axis
Point = tuple[Scalar, Scalar]


class Backend(Protocol):
    """The two functions the dynamics formulas need: ``MATH``, ``NUMPY`` and ``casadi`` qualify."""

    def sin(self, x: Scalar) -> Scalar: ...

    def cos(self, x: Scalar) -> Scalar: ...


class _MathBackend:
    """Python floats; also what inverse kinematics and the envs' step rules need beyond sin and cos."""

    sin, cos, atan2, acos, hypot = math.sin, math.cos, math.atan2, math.acos, math.hypot
    tanh, sqrt = math.tanh, math.sqrt
    maximum, minimum = max, min

    @staticmethod
    def clip(value: float, low: float, high: float) -> float:
        return min(high, max(low, value))

    @staticmethod
    def where(condition: bool, when_true: Any, when_false: Any) -> Any:
        return when_true if condition else when_false

    @staticmethod
    def both(a: bool, b: bool) -> bool:
        return a and b

    @staticmethod
    def neither(a: bool) -> bool:
        return not a

    @staticmethod
    def pack(values: Sequence[float]) -> np.ndarray:
        """Scalars as one vector (k,)."""
        return np.array(values)

    @staticmethod
    def full(value: Any, like: Any) -> Any:
        """``value`` for each element of ``like`` (for floats: ``value``)."""
        return value


class _NumpyBackend:
    """Arrays of equal shape, evaluated element by element."""

    sin, cos, atan2, acos, hypot = np.sin, np.cos, np.arctan2, np.arccos, np.hypot
    tanh, sqrt, maximum, minimum = np.tanh, np.sqrt, np.maximum, np.minimum
    both, neither = np.logical_and, np.logical_not
    # Python functions: without staticmethod they would bind to self.
    clip, where = staticmethod(np.clip), staticmethod(np.where)

    @staticmethod
    def pack(values: Sequence[np.ndarray]) -> np.ndarray:
        """k arrays of shape (n,) as the rows' vectors, (n, k) (a transposed view: a third of
        ``np.column_stack``'s time)."""
        return np.array(values).T

    @staticmethod
    def full(value: Any, like: np.ndarray) -> np.ndarray:
        return np.full(np.shape(like), value)


MATH = _MathBackend()
_TWO_PI = 2.0 * math.pi
NUMPY = _NumpyBackend()


class Kinematics(NamedTuple):
    """World positions at one configuration, (x, z) in m.

    ``joints[i]`` is joint i's axis, ``coms[k]`` link k's centre of mass, ``tool`` the tool point;
    ``alpha`` is the tool's absolute angle about +y, rad.
    """

    joints: list[Point]
    coms: list[Point]
    tool: Point
    alpha: Scalar


def kinematics(p: PumaParameters, q: Sequence[Scalar], ops: Backend) -> Kinematics:
    """Positions of the joint axes, the link COMs and the tool point at configuration ``q``."""
    joints = [p.base]
    coms = []
    theta = 0.0
    for k in range(3):
        theta = theta + q[k]
        angle = p.link_angle_at_zero[k] + theta
        c, s = ops.cos(angle), ops.sin(angle)
        ox, oz = joints[k]
        a, b = p.com[k]
        coms.append((ox + a * c + b * s, oz - a * s + b * c))
        a, b = p.joint_offsets[k] if k < 2 else p.tool_in_hand
        point = (ox + a * c + b * s, oz - a * s + b * c)
        if k < 2:
            joints.append(point)
    return Kinematics(joints, coms, point, angle + p.tool_angle)


def tool_pose_and_rate(p: PumaParameters, q: Sequence[Scalar], qd: Sequence[Scalar], ops: Backend):
    """The tool pose (x, z, alpha) at ``q`` and its rate J(q) qd: ``kinematics`` and ``jacobian_at``
    without the centres of mass, the same arithmetic (so the same numbers) in fewer operations, for
    the envs' every step. Returns two lists of three: m m rad, and m/s m/s rad/s."""
    (bx, bz), (a0, b0), (a1, b1), (at, bt) = p.base, p.joint_offsets[0], p.joint_offsets[1], p.tool_in_hand
    z0, z1, z2 = p.link_angle_at_zero
    theta = 0.0 + q[0]
    angle = z0 + theta
    c, s = ops.cos(angle), ops.sin(angle)
    x1, y1 = bx + a0 * c + b0 * s, bz - a0 * s + b0 * c
    theta = theta + q[1]
    angle = z1 + theta
    c, s = ops.cos(angle), ops.sin(angle)
    x2, y2 = x1 + a1 * c + b1 * s, y1 - a1 * s + b1 * c
    theta = theta + q[2]
    angle = z2 + theta
    c, s = ops.cos(angle), ops.sin(angle)
    tx, tz = x2 + at * c + bt * s, y2 - at * s + bt * c
    v0, v1, v2 = qd[0], qd[1], qd[2]
    rate = [
        (tz - bz) * v0 + (tz - y1) * v1 + (tz - y2) * v2,
        (bx - tx) * v0 + (x1 - tx) * v1 + (x2 - tx) * v2,
        1.0 * v0 + 1.0 * v1 + 1.0 * v2,
    ]
    return [tx, tz, angle + p.tool_angle], rate


def pose(p: PumaParameters, q: Sequence[Scalar], ops: Backend) -> list[Scalar]:
    """Tool pose (x, z, alpha): m, m, rad."""
    kin = kinematics(p, q, ops)
    return [kin.tool[0], kin.tool[1], kin.alpha]


def jacobian(p: PumaParameters, q: Sequence[Scalar], ops: Backend) -> list[list[Scalar]]:
    """d(x, z, alpha)/dq as 3 rows of 3; rows m/rad, m/rad, 1."""
    return jacobian_at(kinematics(p, q, ops))


def jacobian_at(kin: Kinematics) -> list[list[Scalar]]:
    """``jacobian`` from already computed kinematics."""
    tx, tz = kin.tool
    return [
        [tz - oz for _, oz in kin.joints],
        [ox - tx for ox, _ in kin.joints],
        [1.0, 1.0, 1.0],
    ]


def _link_rates(rates: Sequence[Scalar]) -> list[Scalar]:
    """Absolute angular rates (or accelerations) of the links from the joint ones."""
    return [rates[0], rates[0] + rates[1], rates[0] + rates[1] + rates[2]]


def jacobian_dot(p: PumaParameters, q: Sequence[Scalar], qd: Sequence[Scalar], ops: Backend) -> list[list[Scalar]]:
    """Time derivative of ``jacobian`` along joint velocity ``qd`` (rad/s); 3 rows of 3, 1/s."""
    kin = kinematics(p, q, ops)
    omega = _link_rates(qd)
    # Velocities of the joint axes and the tool: v_next = v_k + omega_k perp(next - o_k).
    velocities = [(0.0, 0.0)]
    points = [*kin.joints[1:], kin.tool]
    for k in range(3):
        (vx, vz), (ox, oz), (px, pz) = velocities[k], kin.joints[k], points[k]
        velocities.append((vx + omega[k] * (pz - oz), vz - omega[k] * (px - ox)))
    tool_vx, tool_vz = velocities[3]
    return [
        [tool_vz - vz for _, vz in velocities[:3]],
        [vx - tool_vx for vx, _ in velocities[:3]],
        [0.0, 0.0, 0.0],
    ]


def jacobian_dot_qd(p: PumaParameters, q: Sequence[Scalar], qd: Sequence[Scalar], ops: Backend) -> list[Scalar]:
    """Jdot(q, qd) qd: the tool's pose acceleration at zero joint acceleration (m/s^2, m/s^2, rad/s^2)."""
    return jacobian_dot_qd_at(kinematics(p, q, ops), qd)


def jacobian_dot_qd_at(kin: Kinematics, qd: Sequence[Scalar]) -> list[Scalar]:
    """``jacobian_dot_qd`` from already computed kinematics."""
    omega = _link_rates(qd)
    ax, az = 0.0, 0.0
    points = [*kin.joints[1:], kin.tool]
    for k in range(3):
        (ox, oz), (px, pz) = kin.joints[k], points[k]
        w2 = omega[k] * omega[k]
        ax, az = ax - w2 * (px - ox), az - w2 * (pz - oz)  # centripetal toward each axis
    return [ax, az, 0.0]


def mass_matrix(p: PumaParameters, q: Sequence[Scalar], ops: Backend) -> list[list[Scalar]]:
    """Joint-space inertia matrix M(q) including the rotor armature; 3 rows of 3, kg m^2."""
    return mass_matrix_at(p, kinematics(p, q, ops))


def mass_matrix_at(p: PumaParameters, kin: Kinematics) -> list[list[Scalar]]:
    """``mass_matrix`` from already computed kinematics.

    M_ij = sum over links k >= max(i, j) of m_k (dc_k/dq_i . dc_k/dq_j) + I_k, plus the armature
    on the diagonal; written out for the three links.
    """
    (c0x, c0z), (c1x, c1z), (c2x, c2z) = kin.coms
    (o0x, o0z), (o1x, o1z), (o2x, o2z) = kin.joints
    m0, m1, m2 = p.mass
    i0, i1, i2 = p.inertia
    # dc_k/dq_i = perp(c_k - o_i) = (c_kz - o_iz, o_ix - c_kx)
    u0x, u0z = c0z - o0z, o0x - c0x
    v0x, v0z, v1x, v1z = c1z - o0z, o0x - c1x, c1z - o1z, o1x - c1x
    w0x, w0z, w1x, w1z, w2x, w2z = c2z - o0z, o0x - c2x, c2z - o1z, o1x - c2x, c2z - o2z, o2x - c2x
    m22 = m2 * (w2x * w2x + w2z * w2z) + i2
    m12 = m2 * (w1x * w2x + w1z * w2z) + i2
    m02 = m2 * (w0x * w2x + w0z * w2z) + i2
    m11 = m1 * (v1x * v1x + v1z * v1z) + i1 + m2 * (w1x * w1x + w1z * w1z) + i2
    m01 = m1 * (v0x * v1x + v0z * v1z) + i1 + m2 * (w0x * w1x + w0z * w1z) + i2
    m00 = m0 * (u0x * u0x + u0z * u0z) + i0 + m1 * (v0x * v0x + v0z * v0z) + i1 + m2 * (w0x * w0x + w0z * w0z) + i2
    a0, a1, a2 = p.armature
    return [[m00 + a0, m01, m02], [m01, m11 + a1, m12], [m02, m12, m22 + a2]]


def _joint_torques(kin: Kinematics, forces: Sequence[Point], moments: Sequence[Scalar]) -> list[Scalar]:
    """Generalised forces of a force on each link COM and a moment (about +y) on each link.

    tau_i = sum over links k >= i of (dc_k/dq_i) . F_k + M_k (virtual work), written out.
    """
    (c0x, c0z), (c1x, c1z), (c2x, c2z) = kin.coms
    (o0x, o0z), (o1x, o1z), (o2x, o2z) = kin.joints
    (f0x, f0z), (f1x, f1z), (f2x, f2z) = forces
    n0, n1, n2 = moments
    tau2 = (c2z - o2z) * f2x + (o2x - c2x) * f2z + n2
    tau1 = (c1z - o1z) * f1x + (o1x - c1x) * f1z + n1 + (c2z - o1z) * f2x + (o1x - c2x) * f2z + n2
    tau0 = (
        (c0z - o0z) * f0x + (o0x - c0x) * f0z + n0
        + (c1z - o0z) * f1x + (o0x - c1x) * f1z + n1
        + (c2z - o0z) * f2x + (o0x - c2x) * f2z + n2
    )  # fmt: skip
    return [tau0, tau1, tau2]


def gravity(p: PumaParameters, q: Sequence[Scalar], ops: Backend) -> list[Scalar]:
    """G(q): the joint torques that hold the arm still against gravity, N m."""
    return gravity_at(p, kinematics(p, q, ops))


def gravity_at(p: PumaParameters, kin: Kinematics) -> list[Scalar]:
    """``gravity`` from already computed kinematics."""
    gx, gz = p.gravity
    return _joint_torques(kin, [(-m * gx, -m * gz) for m in p.mass], [0.0, 0.0, 0.0])


def inverse_dynamics(
    p: PumaParameters,
    q: Sequence[Scalar],
    qd: Sequence[Scalar],
    qdd: Sequence[Scalar],
    ops: Backend,
) -> list[Scalar]:
    """tau = M(q) qdd + C(q, qd) qd + G(q), N m, by a planar recursive Newton-Euler pass.

    Joint friction is not part of this model (the envs add it only as a deliberate mismatch).
    """
    return inverse_dynamics_at(p, kinematics(p, q, ops), qd, qdd)


def inverse_dynamics_at(
    p: PumaParameters, kin: Kinematics, qd: Sequence[Scalar], qdd: Sequence[Scalar]
) -> list[Scalar]:
    """``inverse_dynamics`` from already computed kinematics."""
    tau = _newton_euler(p, kin, qd, qdd, p.gravity)
    return [tau[i] + p.armature[i] * qdd[i] for i in range(3)]


def joint_friction(
    p: PumaParameters, qd: Sequence[Scalar], scale: float, smoothing: float, ops: Backend
) -> list[Scalar]:
    """The joint friction torque of the friction plant, smoothed for a solver, N m:
    ``scale * (viscous * qd + coulomb * tanh(qd / smoothing))``, the coefficients the model file's
    (``p.friction_viscous``, ``p.friction_coulomb``), ``smoothing`` in rad/s.

    It opposes the motion, so a motion needs ``inverse_dynamics + joint_friction`` of its motors.
    tanh(qd / eps) is within 2 exp(-2 |qd| / eps) of sign(qd), and equals it at rest (0): MuJoCo's
    ``frictionloss`` is no function of qd but a constraint force anywhere in [-coulomb, coulomb]
    that keeps a slow joint still, which only its bound ties to this one. ``ops`` needs ``tanh``.
    """
    return [
        scale * (p.friction_viscous[i] * qd[i] + p.friction_coulomb[i] * ops.tanh(qd[i] / smoothing)) for i in range(3)
    ]


def coriolis_and_gravity_at(p: PumaParameters, kin: Kinematics, qd: Sequence[Scalar]) -> tuple[list, list]:
    """C(q, qd) qd and G(q) separately (N m), from already computed kinematics.

    C qd is the Newton-Euler pass of ``inverse_dynamics`` at zero joint acceleration and without
    gravity; G is projected on its own.
    """
    return _newton_euler(p, kin, qd, (0.0, 0.0, 0.0), (0.0, 0.0)), gravity_at(p, kin)


def _newton_euler(
    p: PumaParameters,
    kin: Kinematics,
    qd: Sequence[Scalar],
    qdd: Sequence[Scalar],
    gravity: tuple[float, float],
) -> list[Scalar]:
    """The planar recursive Newton-Euler pass: joint torques of the links alone (no armature), N m."""
    omega, alpha = _link_rates(qd), _link_rates(qdd)
    gx, gz = gravity
    forces, moments = [], []
    ax, az = 0.0, 0.0  # acceleration of the current joint axis; the shoulder axis is fixed
    points = [*kin.joints[1:], kin.tool]
    for k in range(3):
        ox, oz = kin.joints[k]
        w2 = omega[k] * omega[k]
        # a_P = a_o + alpha_k perp(P - o) - omega_k^2 (P - o) for a point P on link k.
        rx, rz = kin.coms[k][0] - ox, kin.coms[k][1] - oz
        com_ax = ax + alpha[k] * rz - w2 * rx
        com_az = az - alpha[k] * rx - w2 * rz
        forces.append((p.mass[k] * (com_ax - gx), p.mass[k] * (com_az - gz)))
        moments.append(p.inertia[k] * alpha[k])
        rx, rz = points[k][0] - ox, points[k][1] - oz
        ax, az = ax + alpha[k] * rz - w2 * rx, az - alpha[k] * rx - w2 * rz
    return _joint_torques(kin, forces, moments)


def inverse_3x3(a: Sequence[Sequence[Scalar]]) -> list[list[Scalar]]:
    """a^-1 by the adjugate (rows of 3), for the small well-conditioned matrices of the controllers."""
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = a
    c00, c01, c02 = a11 * a22 - a12 * a21, a12 * a20 - a10 * a22, a10 * a21 - a11 * a20
    inv_det = 1.0 / (a00 * c00 + a01 * c01 + a02 * c02)
    return [
        [c00 * inv_det, (a02 * a21 - a01 * a22) * inv_det, (a01 * a12 - a02 * a11) * inv_det],
        [c01 * inv_det, (a00 * a22 - a02 * a20) * inv_det, (a02 * a10 - a00 * a12) * inv_det],
        [c02 * inv_det, (a01 * a20 - a00 * a21) * inv_det, (a00 * a11 - a01 * a10) * inv_det],
    ]


def matmul_3x3(a: Sequence[Sequence[Scalar]], b: Sequence[Sequence[Scalar]]) -> list[list[Scalar]]:
    """a b for 3x3 matrices given as rows, written out (faster than loops on floats)."""
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = a
    (b00, b01, b02), (b10, b11, b12), (b20, b21, b22) = b
    return [
        [a00 * b00 + a01 * b10 + a02 * b20, a00 * b01 + a01 * b11 + a02 * b21, a00 * b02 + a01 * b12 + a02 * b22],
        [a10 * b00 + a11 * b10 + a12 * b20, a10 * b01 + a11 * b11 + a12 * b21, a10 * b02 + a11 * b12 + a12 * b22],
        [a20 * b00 + a21 * b10 + a22 * b20, a20 * b01 + a21 * b11 + a22 * b21, a20 * b02 + a21 * b12 + a22 * b22],
    ]


def matvec_3x3(a: Sequence[Sequence[Scalar]], v: Sequence[Scalar]) -> list[Scalar]:
    """a v for a 3x3 matrix given as rows."""
    v0, v1, v2 = v
    return [row[0] * v0 + row[1] * v1 + row[2] * v2 for row in a]


def transpose_matvec_3x3(a: Sequence[Sequence[Scalar]], v: Sequence[Scalar]) -> list[Scalar]:
    """a^T v for a 3x3 matrix given as rows (e.g. J^T F)."""
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = a
    v0, v1, v2 = v
    return [a00 * v0 + a10 * v1 + a20 * v2, a01 * v0 + a11 * v1 + a21 * v2, a02 * v0 + a12 * v1 + a22 * v2]


def solve_3x3(a: Sequence[Sequence[Scalar]], b: Sequence[Scalar]) -> list[Scalar]:
    """x with a x = b by Cramer's rule: element-wise on arrays, and fast on floats.

    Meant for the well-conditioned systems here (the mass matrix; the Jacobian away from the
    stretched arm); the callers check the conditioning where it can fail.
    """
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = a
    c00 = a11 * a22 - a12 * a21
    c01 = a12 * a20 - a10 * a22
    c02 = a10 * a21 - a11 * a20
    det = a00 * c00 + a01 * c01 + a02 * c02
    b0, b1, b2 = b
    x0 = b0 * c00 + b1 * (a02 * a21 - a01 * a22) + b2 * (a01 * a12 - a02 * a11)
    x1 = b0 * c01 + b1 * (a00 * a22 - a02 * a20) + b2 * (a02 * a10 - a00 * a12)
    x2 = b0 * c02 + b1 * (a01 * a20 - a00 * a21) + b2 * (a00 * a11 - a01 * a10)
    return [x0 / det, x1 / det, x2 / det]


class InverseKinematics(NamedTuple):
    """A closed-form IK solution before any check.

    ``q`` are the joint angles wrapped into each joint's range where possible; ``cos_elbow`` is the
    cosine of the elbow's DH angle, outside [-1, 1] when the wrist point is out of reach;
    ``within_limits`` per joint (bools or boolean arrays); ``reach`` is the wrist point's distance
    from the shoulder, m. ``kinematics`` holds the joint axes and tool point of the solution (its
    ``coms`` are left empty), enough for ``jacobian_at`` and ``jacobian_dot_qd_at``.
    """

    q: list[Scalar]
    cos_elbow: Scalar
    within_limits: list[Scalar]
    reach: Scalar
    kinematics: Kinematics


def inverse_kinematics(p: PumaParameters, pose: Sequence[Scalar], elbow_sign: float, ops) -> InverseKinematics:
    """Joint angles that put the tool at ``pose`` = (x, z, alpha); ``elbow_sign`` +1 = elbow up.

    ``ops`` is ``MATH`` (floats) or ``NUMPY`` (arrays, one solution per element). The wrist point
    follows from the tool pose; the shoulder and elbow then solve the two-link problem in the DH
    plane, where the elbow's DH angle gamma has cos gamma from the law of cosines and
    sin gamma > 0 for the elbow above the shoulder-to-wrist line.
    """
    x, z, alpha = pose
    hand = alpha - p.tool_angle
    c, s = ops.cos(hand), ops.sin(hand)
    a, b = p.tool_in_hand
    wx = x - (a * c + b * s) - p.base[0]
    wy = -(z - (-a * s + b * c) - p.base[1])
    (l1, psi1), (l2, psi2), _ = p.dh_links
    reach = ops.hypot(wx, wy)
    cos_elbow = (reach * reach - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    gamma = elbow_sign * ops.acos(ops.clip(cos_elbow, -1.0, 1.0))
    upper = ops.atan2(wy, wx) - ops.atan2(l2 * ops.sin(gamma), l1 + l2 * ops.cos(gamma))
    bx, bz = p.base
    joints = [p.base, (bx + l1 * ops.cos(upper), bz - l1 * ops.sin(upper)), (bx + wx, bz - wy)]
    q1 = upper - psi1 - p.link_angle_at_zero[0]
    q2 = upper + gamma - psi2 - p.link_angle_at_zero[1] - q1
    q3 = hand - p.link_angle_at_zero[2] - q1 - q2
    # Each angle's representative mod 2 pi at or above its lower limit; within limits if <= upper.
    (s1, s2, s3), (h1, h2, h3) = p.wrap_ranges
    q1 = s1 + (q1 - s1) % _TWO_PI
    q2 = s2 + (q2 - s2) % _TWO_PI
    q3 = s3 + (q3 - s3) % _TWO_PI
    within = [q1 <= h1, q2 <= h2, q3 <= h3]
    return InverseKinematics([q1, q2, q3], cos_elbow, within, reach, Kinematics(joints, [], (x, z), alpha))


def jacobian_determinant(kin: Kinematics) -> Scalar:
    """det of the pose Jacobian, m^2/rad^2: the cross product of upper arm and forearm.

    Subtracting the wrist column from the others leaves det J = det[u, f] with u = elbow - shoulder
    and f = wrist - elbow, zero exactly when the arm is stretched (or folded).
    """
    (ox, oz), (ex, ez), (wx, wz) = kin.joints
    return (ex - ox) * (wz - ez) - (ez - oz) * (wx - ex)


def joint_rates(kin: Kinematics, pose_rate: Sequence[Scalar], pose_acceleration: Sequence[Scalar]):
    """Joint velocity and acceleration that produce the tool's pose velocity and acceleration.

    qd = J^-1 xd and qdd = J^-1 (xdd - Jdot qd), solved in closed form rather than with 3x3 systems:
    the hand turns at alpha_dot about the wrist, which leaves the wrist's velocity
    v_w = v_t - alpha_dot perp(t - w); the shoulder and elbow then solve the two-link problem
    u w1 + f w2 = perp^-1(v_w) for the absolute link rates (u = elbow - shoulder,
    f = wrist - elbow), and likewise for accelerations with the centripetal terms added back.
    Element-wise on arrays; singular (division by zero) only at the stretched arm.

    Args:
        kin: joint axes and tool point of the configuration (e.g. ``InverseKinematics.kinematics``).
        pose_rate: (xd, zd, alpha_d) in m/s, m/s, rad/s.
        pose_acceleration: (xdd, zdd, alpha_dd) in m/s^2, m/s^2, rad/s^2.

    Returns:
        (qd, qdd) as lists of 3: rad/s and rad/s^2.
    """
    (ox, oz), (ex, ez), (wx, wz) = kin.joints
    tx, tz = kin.tool
    ux, uz, fx, fz, hx, hz = ex - ox, ez - oz, wx - ex, wz - ez, tx - wx, tz - wz
    det = ux * fz - uz * fx
    xd, zd, hand_rate = pose_rate
    # perp^-1(a, b) = (-b, a) of the wrist velocity, then Cramer on [u f].
    rx, rz = -(zd + hand_rate * hx), xd - hand_rate * hz
    w1 = (rx * fz - rz * fx) / det
    w2 = (ux * rz - uz * rx) / det
    xdd, zdd, hand_acceleration = pose_acceleration
    ax = xdd - hand_acceleration * hz + hand_rate * hand_rate * hx + w1 * w1 * ux + w2 * w2 * fx
    az = zdd + hand_acceleration * hx + hand_rate * hand_rate * hz + w1 * w1 * uz + w2 * w2 * fz
    rx, rz = -az, ax
    a1 = (rx * fz - rz * fx) / det
    a2 = (ux * rz - uz * rx) / det
    return [w1, w2 - w1, hand_rate - w2], [a1, a2 - a1, hand_acceleration - a2]
