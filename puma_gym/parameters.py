"""The arm's parameters, read from a compiled MuJoCo model so they cannot drift from the MJCF.

Everything is expressed in the plane of motion: a 2-vector is (x, z) in metres, in world
coordinates or in a link's own frame (its local x and z axes). Each link frame rotates about the
world +y axis; a link's absolute angle is its rotation about +y, which is what MuJoCo's hinge
angle adds to.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import mujoco
import numpy as np

from puma_gym.models import JOINT_NAMES, LINK_NAMES, TOOL_SITE

Vec2 = tuple[float, float]
Vec3 = tuple[float, float, float]

# Geometric checks of the model file (planarity, axis directions) allow this much round-off.
_GEOMETRY_TOL = 1e-9


@dataclass(frozen=True)
class PumaParameters:
    """Kinematic, inertial and limit parameters of the planar 3-link arm.

    Attributes:
        base: world (x, z) of the shoulder axis, m.
        link_angle_at_zero: absolute angle about +y of each link frame at q = 0, rad.
        elbow_in_upper_arm: elbow axis position in the upper-arm frame (x, z), m.
        wrist_in_forearm: wrist axis position in the forearm frame (x, z), m.
        tool_in_hand: tool point in the hand frame (x, z), m.
        tool_angle: rotation of the tool site about +y relative to the hand frame, rad.
        mass: link masses (payloads welded to a link are included), kg.
        com: centre of mass of each link in its own frame (x, z), m.
        inertia: moment of inertia of each link about the hinge (y) axis through its COM, kg m^2.
        armature: rotor inertia reflected to each joint (MuJoCo ``armature``), kg m^2.
        gravity: world gravity (g_x, g_z), m/s^2.
        torque_limits: symmetric actuator torque limits, N m.
        joint_limits: (lower, upper) per joint, rad (+-inf where the joint is unlimited).
        velocity_limits: joint speed limits for trajectory generation, rad/s.
        acceleration_limits: joint acceleration limits for trajectory generation, rad/s^2.
        friction_viscous: the model file's documented viscous joint friction, N m s/rad, and
        friction_coulomb: its Coulomb joint friction, N m (the ``friction_viscous`` and
            ``friction_coulomb`` numerics, zeros for a file without them): what
            ``puma_gym.models.apply_friction`` gives the joints at scale 1, whether or not the
            compiled model applies it. The rigid-body formulas ignore them; planners of the
            friction plant read them from here.
    """

    base: Vec2
    link_angle_at_zero: Vec3
    elbow_in_upper_arm: Vec2
    wrist_in_forearm: Vec2
    tool_in_hand: Vec2
    tool_angle: float
    mass: Vec3
    com: tuple[Vec2, Vec2, Vec2]
    inertia: Vec3
    armature: Vec3
    gravity: Vec2
    torque_limits: Vec3
    joint_limits: tuple[Vec2, Vec2, Vec2]
    velocity_limits: Vec3
    acceleration_limits: Vec3
    friction_viscous: Vec3
    friction_coulomb: Vec3

    @property
    def joint_offsets(self) -> tuple[Vec2, Vec2]:
        """Next joint axis (elbow, then wrist) in the frame of the link before it, (x, z) m."""
        return (self.elbow_in_upper_arm, self.wrist_in_forearm)

    @cached_property
    def dh_links(self) -> tuple[Vec2, Vec2, Vec2]:
        """(length m, DH-plane angle rad) of the elbow offset, the wrist offset and the tool offset."""
        return tuple(dh_polar(v) for v in (*self.joint_offsets, self.tool_in_hand))

    @cached_property
    def wrap_ranges(self) -> tuple[Vec3, Vec3]:
        """Lower (or -pi for an unlimited joint) and upper joint limits: where IK wraps its angles to."""
        lows = tuple(low if low > -math.inf else -math.pi for low, _ in self.joint_limits)
        return lows, tuple(high for _, high in self.joint_limits)


def dh_polar(vector: Vec2) -> Vec2:
    """Length (m) and DH-plane angle (rad) of a link-frame vector (x, z); the DH plane is (x, -z)."""
    a, b = vector
    return math.hypot(a, b), math.atan2(-b, a)


def read_parameters(model: mujoco.MjModel) -> PumaParameters:
    """Extract ``PumaParameters`` from a compiled model, validating that it is the planar arm.

    Bodies welded to a link (no joint of their own, e.g. a payload) are folded into that link.

    Raises:
        ValueError: naming the missing element or the violated assumption (extra degrees of
            freedom, a non-planar offset, a hinge axis other than +y, a missing actuator or
            numeric).
    """
    joint_ids = [_require_id(model, mujoco.mjtObj.mjOBJ_JOINT, name, "joint") for name in JOINT_NAMES]
    link_ids = [_require_id(model, mujoco.mjtObj.mjOBJ_BODY, name, "body") for name in LINK_NAMES]
    site_id = _require_id(model, mujoco.mjtObj.mjOBJ_SITE, TOOL_SITE, "site")
    _check_dofs(model, joint_ids, link_ids)
    _check_chain(model, link_ids)
    for joint_id, name in zip(joint_ids, JOINT_NAMES):
        _check_hinge(model, joint_id, name)

    # Frame of the upper arm in the world, and of each next link in the previous one (q = 0).
    frames = [_relative_frame(model, 0, link_ids[0])]
    frames += [_relative_frame(model, link_ids[k], link_ids[k + 1]) for k in range(2)]
    relative_angles = [_y_angle(rotation, f"body {name!r}") for (rotation, _), name in zip(frames, LINK_NAMES)]
    base = frames[0][1]
    _require_planar(base[1], f"body {LINK_NAMES[0]!r}")

    masses, coms, inertias = [], [], []
    for link in link_ids:
        mass, com, inertia_yy = _link_inertia(model, link)
        masses.append(mass)
        coms.append(com)
        inertias.append(inertia_yy)

    if _moving_ancestor(model, model.site_bodyid[site_id]) != link_ids[2]:
        raise ValueError(f"site {TOOL_SITE!r} must be on body {LINK_NAMES[2]!r}")
    to_site_body = _relative_frame(model, link_ids[2], model.site_bodyid[site_id])
    site_rotation = to_site_body[0] @ _quat_to_mat(model.site_quat[site_id])
    site_pos = to_site_body[0] @ model.site_pos[site_id] + to_site_body[1]

    gravity = np.zeros(3) if model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_GRAVITY else model.opt.gravity
    return PumaParameters(
        base=(float(base[0]), float(base[2])),
        link_angle_at_zero=tuple(float(a) for a in np.cumsum(relative_angles)),
        elbow_in_upper_arm=_planar(frames[1][1], "the elbow offset"),
        wrist_in_forearm=_planar(frames[2][1], "the wrist offset"),
        tool_in_hand=_planar(site_pos, f"site {TOOL_SITE!r}"),
        tool_angle=_y_angle(site_rotation, f"site {TOOL_SITE!r}"),
        mass=tuple(masses),
        com=tuple(coms),
        inertia=tuple(inertias),
        armature=tuple(float(model.dof_armature[model.jnt_dofadr[j]]) for j in joint_ids),
        gravity=(float(gravity[0]), float(gravity[2])),
        torque_limits=tuple(_torque_limit(model, j, name) for j, name in zip(joint_ids, JOINT_NAMES)),
        joint_limits=tuple(_joint_range(model, j) for j in joint_ids),
        velocity_limits=_positive_numeric(model, "velocity_limits"),
        acceleration_limits=_positive_numeric(model, "acceleration_limits"),
        friction_viscous=_friction_numeric(model, "friction_viscous"),
        friction_coulomb=_friction_numeric(model, "friction_coulomb"),
    )


def _require_id(model: mujoco.MjModel, obj: mujoco.mjtObj, name: str, kind: str) -> int:
    index = mujoco.mj_name2id(model, obj, name)
    if index < 0:
        raise ValueError(f"the model has no {kind} named {name!r} (a Puma model needs it)")
    return index


def _check_dofs(model: mujoco.MjModel, joint_ids: list[int], link_ids: list[int]) -> None:
    extra = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(model.njnt) if j not in joint_ids]
    if extra or model.nv != len(JOINT_NAMES):
        raise ValueError(
            f"a Puma model's only degrees of freedom are the hinges {JOINT_NAMES}; "
            f"this one also has joints {extra} (nv = {model.nv})"
        )
    for joint_id, body, name in zip(joint_ids, link_ids, JOINT_NAMES):
        if model.jnt_type[joint_id] != mujoco.mjtJoint.mjJNT_HINGE:
            raise ValueError(f"joint {name!r} must be a hinge")
        if model.jnt_bodyid[joint_id] != body:
            raise ValueError(f"joint {name!r} must belong to body {LINK_NAMES[link_ids.index(body)]!r}")
    if not np.all(model.jnt_qposadr[joint_ids] == np.arange(3)):
        raise ValueError(f"the joints must appear in the order {JOINT_NAMES} in the model")
    if np.any(model.body_gravcomp != 0):
        raise ValueError("gravity compensation (body gravcomp) is not supported in a Puma model")


def _check_chain(model: mujoco.MjModel, link_ids: list[int]) -> None:
    moving_parents = [_moving_ancestor(model, model.body_parentid[body]) for body in link_ids]
    expected = [-1, link_ids[0], link_ids[1]]
    for name, parent, want in zip(LINK_NAMES, moving_parents, expected):
        if parent != want:
            want_name = "the world" if want < 0 else repr(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, want))
            raise ValueError(f"body {name!r} must be carried by {want_name}")


def _moving_ancestor(model: mujoco.MjModel, body: int) -> int:
    """The nearest body at or above ``body`` that has a joint; -1 if it is fixed to the world."""
    while body > 0:
        if model.body_jntnum[body] > 0:
            return body
        body = model.body_parentid[body]
    return -1


def _welded_bodies(model: mujoco.MjModel, link: int) -> list[int]:
    """``link`` and every body rigidly attached to it (descendants reached without a joint)."""
    return [b for b in range(model.nbody) if _moving_ancestor(model, b) == link]


def _quat_to_mat(quat: np.ndarray) -> np.ndarray:
    matrix = np.zeros(9)
    mujoco.mju_quat2Mat(matrix, quat)
    return matrix.reshape(3, 3)


def _relative_frame(model: mujoco.MjModel, ancestor: int, body: int) -> tuple[np.ndarray, np.ndarray]:
    """Rotation and position of ``body``'s frame in ``ancestor``'s frame, at q = 0.

    For a direct child this is exactly the MJCF's pos/quat, so the parameters carry the file's
    numbers without round-off.
    """
    if body == ancestor:
        return np.eye(3), np.zeros(3)
    rotation, position = _relative_frame(model, ancestor, model.body_parentid[body])
    return rotation @ _quat_to_mat(model.body_quat[body]), rotation @ model.body_pos[body] + position


def _require_planar(y: float, what: str) -> None:
    if abs(y) > _GEOMETRY_TOL:
        raise ValueError(f"the model is not planar: {what} is offset by {y:.3g} m along the hinge axis y (must be 0)")


def _planar(vector: np.ndarray, what: str) -> Vec2:
    _require_planar(vector[1], what)
    return (float(vector[0]), float(vector[2]))


def _y_angle(rotation: np.ndarray, what: str) -> float:
    """Angle of a rotation matrix that must be a pure rotation about +y."""
    if np.max(np.abs(rotation[:, 1] - (0.0, 1.0, 0.0))) > _GEOMETRY_TOL:
        raise ValueError(f"the frame of {what} must only be rotated about the y axis")
    return math.atan2(rotation[0, 2], rotation[0, 0])


def _check_hinge(model: mujoco.MjModel, joint_id: int, name: str) -> None:
    if np.max(np.abs(model.jnt_axis[joint_id] - (0.0, 1.0, 0.0))) > _GEOMETRY_TOL:
        raise ValueError(f"joint {name!r} must rotate about +y, its axis is {model.jnt_axis[joint_id]}")
    if np.max(np.abs(model.jnt_pos[joint_id])) > _GEOMETRY_TOL:
        raise ValueError(
            f"joint {name!r} must sit at the origin of its body (pos 0 0 0), not {model.jnt_pos[joint_id]}"
        )


def _link_inertia(model: mujoco.MjModel, link: int) -> tuple[float, Vec2, float]:
    """Mass (kg), COM in the link frame (x, z) m, and inertia about y through that COM (kg m^2).

    Sums the link body and every body welded to it.
    """
    parts = []  # (mass, COM in the link frame, inertia tensor in the link frame)
    for body in _welded_bodies(model, link):
        rotation, position = _relative_frame(model, link, body)
        inertial = rotation @ _quat_to_mat(model.body_iquat[body])
        com = rotation @ model.body_ipos[body] + position
        parts.append((float(model.body_mass[body]), com, inertial @ np.diag(model.body_inertia[body]) @ inertial.T))
    total = sum(mass for mass, _, _ in parts)
    if total <= 0.0:
        return 0.0, (0.0, 0.0), 0.0
    if len(parts) == 1:
        mass, com, inertia = parts[0]
        return mass, (float(com[0]), float(com[2])), float(inertia[1, 1])
    com = sum(mass * c for mass, c, _ in parts) / total
    inertia_yy = sum(inertia[1, 1] + mass * ((c[0] - com[0]) ** 2 + (c[2] - com[2]) ** 2) for mass, c, inertia in parts)
    return total, (float(com[0]), float(com[2])), float(inertia_yy)


def _torque_limit(model: mujoco.MjModel, joint_id: int, name: str) -> float:
    """Torque limit of the motor that drives ``joint_id``; actuator k must drive joint k."""
    index = JOINT_NAMES.index(name)
    if model.nu != len(JOINT_NAMES):
        raise ValueError(f"a Puma model needs exactly {len(JOINT_NAMES)} actuators, one per joint; got {model.nu}")
    drives_joint = (
        model.actuator_trntype[index] == mujoco.mjtTrn.mjTRN_JOINT and model.actuator_trnid[index, 0] == joint_id
    )
    if not drives_joint:
        raise ValueError(f"actuator {index} must drive joint {name!r} (actuators follow the joint order {JOINT_NAMES})")
    is_motor = (
        model.actuator_dyntype[index] == mujoco.mjtDyn.mjDYN_NONE
        and model.actuator_gaintype[index] == mujoco.mjtGain.mjGAIN_FIXED
        and model.actuator_biastype[index] == mujoco.mjtBias.mjBIAS_NONE
        and model.actuator_gainprm[index, 0] == 1.0
    )
    if not is_motor or not model.actuator_ctrllimited[index]:
        raise ValueError(f"the actuator of joint {name!r} must be a torque motor with a ctrlrange")
    low, high = model.actuator_ctrlrange[index] * model.actuator_gear[index, 0]
    if high <= 0 or not math.isclose(-low, high):
        raise ValueError(f"the actuator of joint {name!r} must have a symmetric torque range, got [{low}, {high}]")
    limit = float(high)
    if model.jnt_actfrclimited[joint_id]:
        limit = min(limit, float(np.max(np.abs(model.jnt_actfrcrange[joint_id]))))
    return limit


def _joint_range(model: mujoco.MjModel, joint_id: int) -> Vec2:
    if not model.jnt_limited[joint_id]:
        return (-math.inf, math.inf)
    low, high = model.jnt_range[joint_id]
    return (float(low), float(high))


def _positive_numeric(model: mujoco.MjModel, name: str) -> Vec3:
    index = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, name)
    if index < 0:
        raise ValueError(f"the model has no <numeric name={name!r}> in its <custom> section (a Puma model needs it)")
    start, size = model.numeric_adr[index], model.numeric_size[index]
    values = tuple(float(v) for v in model.numeric_data[start : start + size])
    if len(values) != 3 or not all(math.isfinite(v) and v > 0 for v in values):
        raise ValueError(f"numeric {name!r} must hold 3 finite positive values, got {values}")
    return values


def _friction_numeric(model: mujoco.MjModel, name: str) -> Vec3:
    """A friction numeric's 3 values (zeros if the file has none: such a model cannot load with friction)."""
    index = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, name)
    if index < 0:
        return (0.0, 0.0, 0.0)
    start, size = model.numeric_adr[index], model.numeric_size[index]
    values = tuple(float(v) for v in model.numeric_data[start : start + size])
    if len(values) != 3 or not all(math.isfinite(v) and v >= 0 for v in values):
        raise ValueError(f"numeric {name!r} must hold 3 finite values >= 0, got {values}")
    return values
