"""The bundled MJCF files and the one loader that turns on the optional model variants.

The robot file is the single source of truth for the arm's numbers (see README.md in this
folder). Variants that the benchmark needs (joint friction, a tool payload) are applied here with
``mujoco.MjSpec`` so that they never exist as a second copy of the robot file.
"""

from __future__ import annotations

from pathlib import Path

import mujoco

from puma_gym.validation import Interval

MODELS_DIR = Path(__file__).resolve().parent
ROBOT_XML = MODELS_DIR / "puma560_planar.xml"
SCENE_XML = MODELS_DIR / "scene.xml"

# Names every compatible model file must use (Puma and the envs look them up).
JOINT_NAMES = ("shoulder", "elbow", "wrist")
LINK_NAMES = ("upper_arm", "forearm", "hand")
ACTUATOR_NAMES = ("shoulder_motor", "elbow_motor", "wrist_motor")  # actuator k drives joint k
TOOL_SITE = "tool"
PAYLOAD_BODY = "payload"

# The variants' ranges. Beyond 10 kg the shoulder cannot hold the stretched arm (about 157 N m of its 156.4).
FRICTION_SCALE_RANGE = Interval(0, 10)
FRICTION_SHAPE_RANGE = Interval(0, 10)
PAYLOAD_RANGE = Interval(0, 10, "kg")

# Radius of the sphere whose inertia the payload gets: a compact tool-mounted mass.
_PAYLOAD_RADIUS = 0.03


def load_spec(xml_path: str | Path | None = None, *, scene: bool = True) -> mujoco.MjSpec:
    """Parse a model file into an editable ``MjSpec``.

    Args:
        xml_path: an MJCF file; None selects the bundled scene (``scene=True``) or robot file.
        scene: with ``xml_path=None``, whether to load the scene (floor, light, camera) or the
            bare robot.
    """
    if xml_path is None:
        xml_path = SCENE_XML if scene else ROBOT_XML
    path = Path(xml_path)
    if not path.is_file():
        raise ValueError(f"xml_path must name an existing MJCF file, got {str(path)!r}")
    try:
        return mujoco.MjSpec.from_file(str(path))
    except ValueError as error:  # MuJoCo's parser reports malformed XML as ValueError
        raise ValueError(f"xml_path {str(path)!r} is not a valid MJCF file: {error}") from None


def apply_friction(spec: mujoco.MjSpec, scale: float = 1.0) -> None:
    """Turn on the documented joint friction, times ``scale``: viscous damping and Coulomb friction loss.

    The values are the model file's ``friction_viscous`` (N m s/rad) and ``friction_coulomb``
    (N m) numerics, one entry per joint in ``JOINT_NAMES`` order.
    """
    viscous = _numeric(spec, "friction_viscous")
    coulomb = _numeric(spec, "friction_coulomb")
    for name, damping, frictionloss in zip(JOINT_NAMES, viscous, coulomb):
        joint = _joint(spec, name)
        joint.damping[0] = scale * damping  # index 0 is the linear coefficient of MuJoCo's polynomial
        joint.frictionloss = scale * frictionloss


def apply_friction_shape(spec: mujoco.MjSpec, shape: float = 1.0) -> None:
    """Turn on the joint friction outside the viscous + Coulomb model, times ``shape``: a
    velocity-squared and a cubic term, as MuJoCo's polynomial joint damping.

    The joint's passive torque gains -shape (b v |v| + c v^3), v its velocity in rad/s, b the
    model file's ``friction_quadratic`` (N m s^2/rad^2) and c its ``friction_cubic`` (N m s^3/rad^3)
    numerics: MuJoCo's ``damping="a b c"`` (entries 1 and 2; entry 0, the viscous one, is
    ``apply_friction``'s). No linear-in-parameters estimator of viscous and Coulomb friction can
    represent it; at 1 rad/s the documented values add 1.5 times the viscous torque.
    """
    quadratic = _numeric(spec, "friction_quadratic")
    cubic = _numeric(spec, "friction_cubic")
    for name, b, c in zip(JOINT_NAMES, quadratic, cubic):
        joint = _joint(spec, name)
        joint.damping[1], joint.damping[2] = shape * b, shape * c


def add_payload(spec: mujoco.MjSpec, mass: float) -> None:
    """Attach a point-like payload of ``mass`` kg at the tool site (a sphere of 3 cm radius)."""
    mass = PAYLOAD_RANGE.check(mass, "payload")  # kg
    if mass == 0.0:
        return
    tool = spec.site(TOOL_SITE)
    hand = spec.body(LINK_NAMES[2])
    if tool is None or hand is None:
        raise ValueError(f"a payload needs the body {LINK_NAMES[2]!r} and site {TOOL_SITE!r}")
    inertia = 0.4 * mass * _PAYLOAD_RADIUS**2
    payload = hand.add_body(name=PAYLOAD_BODY, pos=list(tool.pos))
    payload.explicitinertial = True
    payload.ipos = [0.0, 0.0, 0.0]
    payload.iquat = [1.0, 0.0, 0.0, 0.0]
    payload.mass = float(mass)
    payload.inertia = [inertia, inertia, inertia]
    payload.add_geom(
        name="payload_visual",
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[_PAYLOAD_RADIUS, 0, 0],
        rgba=[0.2, 0.2, 0.8, 1],
        contype=0,
        conaffinity=0,
        group=2,
        density=0,
    )


def load_model(
    xml_path: str | Path | None = None,
    *,
    scene: bool = True,
    friction_scale: float = 0.0,
    payload: float = 0.0,
    friction_shape: float = 0.0,
) -> mujoco.MjModel:
    """Compile the arm, optionally with joint friction and a tool payload.

    Args:
        xml_path: an MJCF file; None selects the bundled scene or robot file (see ``scene``).
        scene: with ``xml_path=None``, load the scene (True) or the bare robot (False).
        friction_scale: the documented viscous and Coulomb joint friction times this factor, in
            ``FRICTION_SCALE_RANGE`` (0: none, 1: the documented friction).
        payload: extra mass in kg rigidly attached at the tool point, in ``PAYLOAD_RANGE``.
        friction_shape: the documented velocity-squared and cubic joint friction times this
            factor, in ``FRICTION_SHAPE_RANGE`` (``apply_friction_shape``; 0: none).

    Raises:
        ValueError: for a variant outside its range (naming it and the range), or a model that does not compile.
    """
    scale = FRICTION_SCALE_RANGE.check(friction_scale, "friction_scale")
    shape = FRICTION_SHAPE_RANGE.check(friction_shape, "friction_shape")
    spec = load_spec(xml_path, scene=scene)
    if scale:
        apply_friction(spec, scale)
    if shape:
        apply_friction_shape(spec, shape)
    add_payload(spec, payload)
    try:
        return spec.compile()
    except ValueError as error:  # MuJoCo's compiler reports an inconsistent model as ValueError
        raise ValueError(f"the model {str(xml_path or 'bundled')!r} does not compile: {error}") from None


def keyframes() -> dict[str, tuple[float, ...]]:
    """The bundled robot file's keyframes by name (home, ready): joint angles in rad, shape (3,).

    Read from the MJCF, the one place these configurations live.
    """
    model = load_model(scene=False)
    return {model.key(k).name: tuple(model.key(k).qpos.tolist()) for k in range(model.nkey)}


def _numeric(spec: mujoco.MjSpec, name: str) -> list[float]:
    numeric = spec.numeric(name)
    if numeric is None:
        raise ValueError(f"the model has no <numeric name={name!r}> in its <custom> section")
    values = [float(v) for v in numeric.data]
    if len(values) != len(JOINT_NAMES):
        raise ValueError(f"numeric {name!r} must have {len(JOINT_NAMES)} entries, got {values}")
    return values


def _joint(spec: mujoco.MjSpec, name: str) -> mujoco.MjsJoint:
    joint = spec.joint(name)
    if joint is None:
        raise ValueError(f"the model has no joint named {name!r}")
    return joint
