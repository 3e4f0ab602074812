"""The tracking MPC's model: one control step of the arm's discrete dynamics and its Jacobians, as
CasADi Functions whose every dynamics number is an input (the controller's declared model).

One control step is ``SUBSTEPS`` physics steps of ``dt / SUBSTEPS`` integrated as MuJoCo's
``implicitfast`` integrator does (the velocity first, the viscous damping implicitly, then the
position with the new velocity), so that on the nominal model the prediction of a step is the
plant's to round-off. The joint torque is M(q) qdd + C(q, qd) qd + G(q) + viscous qd + coulomb
tanh(qd / ``FRICTION_SMOOTHING``), the formulas of ``puma_gym.formulas`` evaluated on CasADi
symbols; the rigid-body and friction numbers are the vector ``model_vector`` packs
(``MODEL_FIELDS``), so one Function serves every declared model: the nominal one, the plant's own
(an oracle), or any wrong one in between.
"""

from __future__ import annotations

import dataclasses
import functools

import casadi
import numpy as np

from puma_gym import formulas
from puma_gym.parameters import PumaParameters
from puma_gym.planning.point_to_point import FRICTION_SMOOTHING

SUBSTEPS = 2  # physics steps per control step (the envs' frame_skip)
# The declared model's numbers, in order: masses (kg), centres of mass ((x, z) m per link),
# inertias about the COM (kg m^2), rotor armature (kg m^2), viscous (N m s/rad) and Coulomb (N m)
# friction, each per joint or link.
MODEL_FIELDS = ("mass", "com", "inertia", "armature", "friction_viscous", "friction_coulomb")
MODEL_SIZE = 21


def model_vector(params: PumaParameters, friction_scale: float) -> np.ndarray:
    """The declared model's numbers (``MODEL_SIZE``,): ``params``' rigid body and the model file's
    documented friction times ``friction_scale``."""
    com = [c for xz in params.com for c in xz]
    viscous = [friction_scale * v for v in params.friction_viscous]
    coulomb = [friction_scale * c for c in params.friction_coulomb]
    return np.array([*params.mass, *com, *params.inertia, *params.armature, *viscous, *coulomb], dtype=np.float64)


def _symbolic(params: PumaParameters, vector: casadi.SX) -> PumaParameters:
    """``params`` with the dynamics numbers replaced by the entries of ``vector`` (the kinematics kept)."""
    v = [vector[i] for i in range(MODEL_SIZE)]
    return dataclasses.replace(
        params,
        mass=tuple(v[0:3]),
        com=((v[3], v[4]), (v[5], v[6]), (v[7], v[8])),
        inertia=tuple(v[9:12]),
        armature=tuple(v[12:15]),
        friction_viscous=tuple(v[15:18]),
        friction_coulomb=tuple(v[18:21]),
    )


def _column(values: list) -> casadi.SX:
    return casadi.vertcat(*values)


def _elements(vector: casadi.SX) -> list:
    return [vector[i] for i in range(vector.shape[0])]


@functools.lru_cache(maxsize=8)
def stage_function(params: PumaParameters, dt: float, horizon: int) -> casadi.Function:
    """``horizon`` control steps at once (CasADi's map): inputs x (6, horizon) = (q, qd) rad, rad/s,
    tau (3, horizon) N m (the total joint torque) and the declared model (``MODEL_SIZE``, 1);
    outputs the next states (6, horizon) and the Jacobians d next/dx (6, 6 horizon) and
    d next/dtau (6, 3 horizon), block k in columns [6k, 6k + 6) and [3k, 3k + 3)."""
    x, tau, vector = casadi.SX.sym("x", 6), casadi.SX.sym("tau", 3), casadi.SX.sym("model", MODEL_SIZE)
    p = _symbolic(params, vector)
    q, qd = x[0:3], x[3:6]
    h = dt / SUBSTEPS
    viscous, coulomb = _column(list(p.friction_viscous)), _column(list(p.friction_coulomb))
    for _ in range(SUBSTEPS):
        qs, qds = _elements(q), _elements(qd)
        mass = casadi.vertcat(*[casadi.horzcat(*row) for row in formulas.mass_matrix(p, qs, casadi)])
        bias = _column(formulas.inverse_dynamics(p, qs, qds, [0.0, 0.0, 0.0], casadi))
        friction = viscous * qd + coulomb * casadi.tanh(qd / FRICTION_SMOOTHING)
        # implicitfast: (M + h D) qdd = tau - bias - friction, D the viscous damping.
        qdd = casadi.solve(mass + h * casadi.diag(viscous), tau - bias - friction)
        qd = qd + h * qdd
        q = q + h * qd
    following = casadi.vertcat(q, qd)
    one = casadi.Function(
        "mpc_stage",
        [x, tau, vector],
        [following, casadi.jacobian(following, x), casadi.jacobian(following, tau)],
        ["x", "tau", "model"],
        ["next", "A", "B"],
    )
    return one.map(horizon)


@functools.lru_cache(maxsize=8)
def preview_function(params: PumaParameters, dt: float, horizon: int) -> casadi.Function:
    """The preview of one MPC step in one call: inputs the reference states (6, horizon) = (q, qd),
    the reference's joint acceleration (3,) and the declared model (``MODEL_SIZE``,); one output
    (``preview_size(horizon)``,), the model's torque along the preview (3, horizon) N m, the next
    states from the reference states under it (6, horizon) and the Jacobians (6, 6 horizon) and
    (6, 3 horizon), each flattened column by column (``unpack_preview``): one conversion, not four."""
    states, acceleration = casadi.SX.sym("states", 6, horizon), casadi.SX.sym("qdd", 3)
    vector = casadi.SX.sym("model", MODEL_SIZE)
    accelerations = casadi.repmat(acceleration, 1, horizon)
    torque = feedforward_function(params, horizon)(states[0:3, :], states[3:6, :], accelerations, vector)
    following, jacobian_x, jacobian_tau = stage_function(params, dt, horizon)(states, torque, vector)
    flat = casadi.vertcat(*(casadi.vec(m) for m in (torque, following, jacobian_x, jacobian_tau)))
    return casadi.Function("mpc_preview", [states, acceleration, vector], [flat], ["states", "qdd", "model"], ["flat"])


def preview_size(horizon: int) -> int:
    """Entries of ``preview_function``'s output."""
    return (3 + 6 + 36 + 18) * horizon


def unpack_preview(flat: np.ndarray, horizon: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``preview_function``'s output as (torque (3, n), next (6, n), A (6, 6n), B (6, 3n))."""
    n, parts, start = horizon, [], 0
    for rows, columns in ((3, horizon), (6, horizon), (6, 6 * n), (6, 3 * n)):
        parts.append(flat[start : start + rows * columns].reshape((rows, columns), order="F"))
        start += rows * columns
    return tuple(parts)


@functools.lru_cache(maxsize=8)
def feedforward_function(params: PumaParameters, horizon: int) -> casadi.Function:
    """The joint torque (3, horizon) N m of the declared model along reference states: inputs q, qd,
    qdd (3, horizon each) and the declared model (``MODEL_SIZE``, 1)."""
    q, qd, qdd = (casadi.SX.sym(name, 3) for name in ("q", "qd", "qdd"))
    vector = casadi.SX.sym("model", MODEL_SIZE)
    p = _symbolic(params, vector)
    rigid = _column(formulas.inverse_dynamics(p, _elements(q), _elements(qd), _elements(qdd), casadi))
    viscous, coulomb = _column(list(p.friction_viscous)), _column(list(p.friction_coulomb))
    torque = rigid + viscous * qd + coulomb * casadi.tanh(qd / FRICTION_SMOOTHING)
    one = casadi.Function("mpc_feedforward", [q, qd, qdd, vector], [torque], ["q", "qd", "qdd", "model"], ["tau"])
    return one.map(horizon)
