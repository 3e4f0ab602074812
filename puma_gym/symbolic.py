"""The arm's formulas as named CasADi Functions, built once from a ``Puma``'s parameters.

These are the formulas of ``puma_gym.formulas`` evaluated on CasADi SX symbols: the numeric
``Puma`` and this symbolic model are one implementation, so the planners optimise exactly the
dynamics that the tests prove equal to MuJoCo's.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi

from puma_gym import formulas
from puma_gym.robot import Puma


@dataclass(frozen=True)
class PumaCasadi:
    """CasADi Functions of the arm; every input and output is a 3-vector (or 3x3 matrix).

    Attributes:
        pose: q -> (x, z, alpha).
        jacobian: q -> d(x, z, alpha)/dq (3x3).
        jacobian_dot_qd: (q, qd) -> Jdot qd.
        mass_matrix: q -> M(q) (3x3).
        gravity: q -> G(q).
        bias: (q, qd) -> C(q, qd) qd + G(q).
        inverse_dynamics: (q, qd, qdd) -> tau.
        forward_dynamics: (q, qd, tau) -> qdd.
    """

    pose: casadi.Function
    jacobian: casadi.Function
    jacobian_dot_qd: casadi.Function
    mass_matrix: casadi.Function
    gravity: casadi.Function
    bias: casadi.Function
    inverse_dynamics: casadi.Function
    forward_dynamics: casadi.Function


def casadi_model(robot: Puma) -> PumaCasadi:
    """Build the CasADi Functions of ``robot`` (a few milliseconds; build once and reuse)."""
    p = robot.params
    q, qd, qdd, tau = (casadi.SX.sym(name, 3) for name in ("q", "qd", "qdd", "tau"))
    qs, qds, qdds = _elements(q), _elements(qd), _elements(qdd)

    mass = _matrix(formulas.mass_matrix(p, qs, casadi))
    bias = casadi.vertcat(*formulas.inverse_dynamics(p, qs, qds, [0.0, 0.0, 0.0], casadi))
    return PumaCasadi(
        pose=casadi.Function("pose", [q], [casadi.vertcat(*formulas.pose(p, qs, casadi))], ["q"], ["pose"]),
        jacobian=casadi.Function("jacobian", [q], [_matrix(formulas.jacobian(p, qs, casadi))], ["q"], ["J"]),
        jacobian_dot_qd=casadi.Function(
            "jacobian_dot_qd",
            [q, qd],
            [casadi.vertcat(*formulas.jacobian_dot_qd(p, qs, qds, casadi))],
            ["q", "qd"],
            ["Jdot_qd"],
        ),
        mass_matrix=casadi.Function("mass_matrix", [q], [mass], ["q"], ["M"]),
        gravity=casadi.Function("gravity", [q], [casadi.vertcat(*formulas.gravity(p, qs, casadi))], ["q"], ["G"]),
        bias=casadi.Function("bias", [q, qd], [bias], ["q", "qd"], ["bias"]),
        inverse_dynamics=casadi.Function(
            "inverse_dynamics",
            [q, qd, qdd],
            [casadi.vertcat(*formulas.inverse_dynamics(p, qs, qds, qdds, casadi))],
            ["q", "qd", "qdd"],
            ["tau"],
        ),
        forward_dynamics=casadi.Function(
            "forward_dynamics", [q, qd, tau], [casadi.solve(mass, tau - bias)], ["q", "qd", "tau"], ["qdd"]
        ),
    )


def friction_function(robot: Puma, scale: float, smoothing: float) -> casadi.Function:
    """qd -> the friction plant's smoothed joint friction (``formulas.joint_friction``), N m."""
    qd = casadi.SX.sym("qd", 3)
    friction = formulas.joint_friction(robot.params, _elements(qd), scale, smoothing, casadi)
    return casadi.Function("joint_friction", [qd], [casadi.vertcat(*friction)], ["qd"], ["tau_friction"])


def _elements(vector: casadi.SX) -> list[casadi.SX]:
    return [vector[i] for i in range(vector.shape[0])]


def _matrix(rows: list[list[casadi.SX]]) -> casadi.SX:
    return casadi.vertcat(*[casadi.horzcat(*row) for row in rows])
