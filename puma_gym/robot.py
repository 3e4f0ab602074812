"""``Puma``: the analytic kinematics and dynamics of the planar PUMA 560, read from its MJCF.

All methods are pure: they validate their inputs, evaluate the formulas of
``puma_gym.formulas`` and return fresh float64 arrays. Angles in rad, lengths in m, torques in N m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from puma_gym import formulas
from puma_gym.models import JOINT_NAMES, ROBOT_XML, load_model
from puma_gym.parameters import PumaParameters, read_parameters
from puma_gym.validation import check_triple, check_vector

ELBOW_BRANCHES = ("up", "down")


def elbow_sign(elbow: str) -> float:
    """+1 for the elbow-up branch, -1 for elbow-down; ValueError for anything else."""
    if elbow not in ELBOW_BRANCHES:
        raise ValueError(f"elbow must be one of {ELBOW_BRANCHES}, got {elbow!r}")
    return 1.0 if elbow == "up" else -1.0


@dataclass(frozen=True)
class DHRow:
    """One row of Craig's modified DH table: T = RotX(alpha) TransX(a) RotZ(theta) TransZ(d).

    ``theta = joint angle + theta_offset`` for a joint row; the last row (the tool) is fixed.
    """

    alpha: float
    a: float
    d: float
    theta_offset: float
    joint: str | None


@dataclass(frozen=True)
class DHTable:
    """The modified-DH description of the arm: ``base @ T_1 ... T_E @ tool`` equals ``Puma.fk``.

    The DH frames live in the plane with z along the hinge axis (world +y) and y pointing DOWN
    (world -z), as in the course report; ``base`` maps them into the world and places them at the
    shoulder, ``tool`` rotates the DH end frame onto the MJCF tool site frame.
    """

    rows: tuple[DHRow, ...]
    base: np.ndarray
    tool: np.ndarray

    def transform(self, q: np.ndarray) -> np.ndarray:
        """World <- tool homogeneous transform (4, 4) from the product of the link transforms."""
        q = check_vector(q, "q", 3)
        result = self.base.copy()
        for row in self.rows:
            theta = row.theta_offset + (q[JOINT_NAMES.index(row.joint)] if row.joint else 0.0)
            result = result @ dh_link_transform(row.alpha, row.a, row.d, theta)
        return result @ self.tool


@dataclass(frozen=True)
class SingularityReport:
    """How close a configuration is to a singularity, by two measures.

    Attributes:
        det_jacobian: det of the 3x3 pose Jacobian d(x, z, alpha)/dq, m^2/rad^2.
        sigma_min_position: smallest singular value of the 2x3 position Jacobian d(x, z)/dq, m/rad.
        condition_position: sigma_max / sigma_min of that 2x3 Jacobian (inf at a singularity).
    """

    det_jacobian: float
    sigma_min_position: float
    condition_position: float


def dh_link_transform(alpha: float, a: float, d: float, theta: float) -> np.ndarray:
    """Craig's modified-DH link transform RotX(alpha) TransX(a) RotZ(theta) TransZ(d), (4, 4)."""
    ca, sa, ct, st = math.cos(alpha), math.sin(alpha), math.cos(theta), math.sin(theta)
    return np.array(
        [
            [ct, -st, 0.0, a],
            [st * ca, ct * ca, -sa, -sa * d],
            [st * sa, ct * sa, ca, ca * d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


class Puma:
    """Analytic model of the planar PUMA 560 whose parameters come from a MuJoCo model.

    ``Puma()`` loads the bundled robot; ``Puma(xml_path)`` any MJCF file with the joints
    ``shoulder``, ``elbow``, ``wrist`` (hinges about +y), the bodies ``upper_arm``, ``forearm``,
    ``hand``, the site ``tool``, one torque motor per joint and the ``velocity_limits`` and
    ``acceleration_limits`` numerics. ``Puma.from_model(model)`` takes a compiled ``MjModel``
    (e.g. one with a payload from ``puma_gym.models.load_model``).

    Joint friction is not modelled: these are the rigid-body dynamics MuJoCo computes with
    friction off.
    """

    def __init__(self, xml_path: str | Path | None = None) -> None:
        path = ROBOT_XML if xml_path is None else xml_path
        self._init(read_parameters(load_model(path)))

    @classmethod
    def from_model(cls, model: mujoco.MjModel) -> Puma:
        """A ``Puma`` whose parameters are read from an already compiled model."""
        if not isinstance(model, mujoco.MjModel):
            raise ValueError(f"model must be a mujoco.MjModel, got {type(model).__name__}")
        robot = cls.__new__(cls)
        robot._init(read_parameters(model))
        return robot

    @classmethod
    def from_parameters(cls, params: PumaParameters) -> Puma:
        """A ``Puma`` with the given parameters (as read from a model by ``read_parameters``)."""
        if not isinstance(params, PumaParameters):
            raise ValueError(f"params must be PumaParameters, got {type(params).__name__}")
        robot = cls.__new__(cls)
        robot._init(params)
        return robot

    def _init(self, params: PumaParameters) -> None:
        object.__setattr__(self, "_params", params)

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError("Puma is immutable")

    def __reduce__(self):  # pickle by parameters: the MJCF path may not exist where it is loaded
        return (Puma.from_parameters, (self._params,))

    def __repr__(self) -> str:
        return f"Puma(mass={self._params.mass}, torque_limits={self._params.torque_limits})"

    # ------------------------------------------------------------------ parameters and limits
    @property
    def params(self) -> PumaParameters:
        """All parameters as read from the model (immutable)."""
        return self._params

    @property
    def torque_limits(self) -> np.ndarray:
        """Symmetric actuator torque limits, (3,) N m."""
        return np.array(self._params.torque_limits)

    @property
    def joint_limits(self) -> np.ndarray:
        """Joint position limits, (3, 2) rad: column 0 lower, column 1 upper."""
        return np.array(self._params.joint_limits)

    @property
    def velocity_limits(self) -> np.ndarray:
        """Joint speed limits used for trajectory generation, (3,) rad/s."""
        return np.array(self._params.velocity_limits)

    @property
    def acceleration_limits(self) -> np.ndarray:
        """Joint acceleration limits used for trajectory generation, (3,) rad/s^2."""
        return np.array(self._params.acceleration_limits)

    def check_configuration(self, q: object, name: str) -> np.ndarray:
        """``q`` as 3 finite joint angles (rad) within the joint limits, (3,), or a ValueError naming ``name``."""
        array = check_vector(q, name, 3)
        limits = self.joint_limits
        if np.any(array < limits[:, 0]) or np.any(array > limits[:, 1]):
            raise ValueError(f"{name} {array.tolist()} must lie within the joint limits {limits.tolist()} rad")
        return array

    # ------------------------------------------------------------------ kinematics
    def pose(self, q: np.ndarray) -> np.ndarray:
        """Tool pose (x, z, alpha), (3,): m, m, rad; alpha = q1 + q2 + q3 is 0 with the hand upright."""
        return np.array(formulas.pose(self._params, _joint_list(q, "q"), formulas.MATH))

    def fk(self, q: np.ndarray) -> np.ndarray:
        """World <- tool homogeneous transform, (4, 4); translation in m."""
        x, z, alpha = formulas.pose(self._params, _joint_list(q, "q"), formulas.MATH)
        c, s = math.cos(alpha), math.sin(alpha)
        return np.array([[c, 0.0, s, x], [0.0, 1.0, 0.0, 0.0], [-s, 0.0, c, z], [0.0, 0.0, 0.0, 1.0]])

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """Pose Jacobian d(x, z, alpha)/dq, (3, 3): rows in m/rad, m/rad, rad/rad."""
        return np.array(formulas.jacobian(self._params, _joint_list(q, "q"), formulas.MATH))

    def jacobian_dot(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """d/dt jacobian(q) along joint velocity qd (rad/s), (3, 3), per second."""
        return np.array(formulas.jacobian_dot(self._params, _joint_list(q, "q"), _joint_list(qd, "qd"), formulas.MATH))

    def jacobian_dot_qd(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Jdot(q, qd) @ qd, (3,): the pose acceleration at zero joint acceleration, m/s^2 and rad/s^2."""
        return np.array(
            formulas.jacobian_dot_qd(self._params, _joint_list(q, "q"), _joint_list(qd, "qd"), formulas.MATH)
        )

    def ik(self, pose: np.ndarray, elbow: str = "down") -> np.ndarray:
        """Closed-form inverse kinematics: the joint angles (3,) rad that put the tool at ``pose``.

        Args:
            pose: (x, z, alpha) in m, m, rad.
            elbow: "up" puts the elbow above the shoulder-to-wrist line (with the wrist in front,
                x > 0), "down" below it. ``home``, ``ready`` and the circle tasks are elbow-down;
                the branches meet at the stretched arm, elbow = ``stretched_elbow``.

        Each angle is returned as the representative (mod 2 pi) inside its joint limits: the
        limits pick the turn. So ``pose(ik(p))`` equals ``p`` in x and z, and in alpha modulo
        2 pi only: ``pose(ik(p))[2]`` can differ from ``p[2]`` by a multiple of 2 pi (for example
        alpha = 2 pi asks for the hand upright, which ``ik`` returns with alpha = 0).

        Raises:
            ValueError: when the wrist point is out of reach (the message gives its distance from
                the shoulder and the reachable range), or the solution violates a joint limit.
        """
        target = _joint_list(pose, "pose")
        solution = formulas.inverse_kinematics(self._params, target, elbow_sign(elbow), formulas.MATH)
        self._check_ik(target, solution, elbow)
        return np.array(solution.q)

    def _check_ik(self, pose: list[float], solution: formulas.InverseKinematics, elbow: str) -> None:
        if abs(solution.cos_elbow) > 1.0 + 1e-12:
            (l1, _), (l2, _), _ = self._params.dh_links
            raise ValueError(
                f"pose {pose} is unreachable: its wrist point is {solution.reach:.6f} m from the "
                f"shoulder, the arm reaches {abs(l1 - l2):.6f} to {l1 + l2:.6f} m"
            )
        for joint, (angle, within) in enumerate(zip(solution.q, solution.within_limits)):
            if not within:
                low, high = self._params.joint_limits[joint]
                raise ValueError(
                    f"pose {pose} needs {JOINT_NAMES[joint]} = {angle:.4f} rad (mod 2 pi) on the "
                    f"elbow-{elbow} branch, outside its limits [{low}, {high}]"
                )

    @property
    def dh(self) -> DHTable:
        """The modified-DH table of this geometry, including the forearm-offset angle."""
        p = self._params
        (l1, psi1), (l2, psi2), (l3, psi3) = p.dh_links
        angle0 = p.link_angle_at_zero
        rows = (
            DHRow(0.0, 0.0, 0.0, angle0[0] + psi1, JOINT_NAMES[0]),
            DHRow(0.0, l1, 0.0, angle0[1] - angle0[0] + psi2 - psi1, JOINT_NAMES[1]),
            DHRow(0.0, l2, 0.0, angle0[2] - angle0[1] + psi3 - psi2, JOINT_NAMES[2]),
            DHRow(0.0, l3, 0.0, 0.0, None),
        )
        # DH x = world x, DH y = world -z, DH z = world y (the hinge axis).
        base = np.array([[1.0, 0.0, 0.0, p.base[0]], [0.0, 0.0, 1.0, 0.0], [0.0, -1.0, 0.0, p.base[1]], [0, 0, 0, 1.0]])
        # Rotating about world y by phi is rotating about DH z by phi, so the DH end frame differs
        # from the tool site frame by a constant rotation about DH z.
        tool = np.eye(4)
        tool[:3, :3] = base[:3, :3].T @ _rot_y(p.tool_angle - psi3)
        return DHTable(rows=rows, base=base, tool=tool)

    # ------------------------------------------------------------------ singularities
    @property
    def stretched_elbow(self) -> float:
        """Elbow angle (rad) at which the arm is stretched and det J = 0: pi/2 + atan(0.0203/0.4331)."""
        return -self.dh.rows[1].theta_offset

    def manipulability(self, q: np.ndarray) -> float:
        """Yoshikawa's manipulability sqrt(det(J J^T)) of the 3x3 pose Jacobian, = |det J|."""
        return abs(float(np.linalg.det(self.jacobian(q))))

    def singularity_report(self, q: np.ndarray) -> SingularityReport:
        """Both singularity measures at ``q``: det of the 3x3 J and the 2x3 position Jacobian's SVD."""
        jac = self.jacobian(q)
        sigma = np.linalg.svd(jac[:2], compute_uv=False)
        condition = float(sigma[0] / sigma[1]) if sigma[1] > 0.0 else math.inf
        return SingularityReport(float(np.linalg.det(jac)), float(sigma[1]), condition)

    # ------------------------------------------------------------------ dynamics
    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """Joint-space inertia M(q), (3, 3) kg m^2, including the rotor armature."""
        return np.array(formulas.mass_matrix(self._params, _joint_list(q, "q"), formulas.MATH))

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """G(q), (3,) N m: the torques that hold the arm at rest at q."""
        return np.array(formulas.gravity(self._params, _joint_list(q, "q"), formulas.MATH))

    def bias(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """C(q, qd) qd + G(q), (3,) N m (MuJoCo's ``qfrc_bias``)."""
        return np.array(
            formulas.inverse_dynamics(
                self._params, _joint_list(q, "q"), _joint_list(qd, "qd"), (0.0, 0.0, 0.0), formulas.MATH
            )
        )

    def inverse_dynamics(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """tau = M(q) qdd + C(q, qd) qd + G(q), (3,) N m, for qd in rad/s and qdd in rad/s^2."""
        return np.array(
            formulas.inverse_dynamics(
                self._params, _joint_list(q, "q"), _joint_list(qd, "qd"), _joint_list(qdd, "qdd"), formulas.MATH
            )
        )

    def forward_dynamics(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Joint accelerations qdd = M(q)^-1 (tau - C qd - G), (3,) rad/s^2, for tau in N m."""
        q_list, qd_list = _joint_list(q, "q"), _joint_list(qd, "qd")
        torque = _joint_list(tau, "tau")
        kin = formulas.kinematics(self._params, q_list, formulas.MATH)
        bias = formulas.inverse_dynamics_at(self._params, kin, qd_list, (0.0, 0.0, 0.0))
        rhs = [t - b for t, b in zip(torque, bias)]
        return np.array(formulas.solve_3x3(formulas.mass_matrix_at(self._params, kin), rhs))


def _rot_y(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _joint_list(value: object, name: str) -> list[float]:
    """``value`` as 3 finite floats (the fast path of the formulas), or a ValueError naming ``name``."""
    return check_triple(value, name)
