"""The MJCF files, the variant loader, the model README and what Puma accepts as a model."""

import itertools
import math

import mujoco
import numpy as np
import pytest
from conftest import MUJOCO_TOL

from puma_gym import Puma
from puma_gym.models import MODELS_DIR, ROBOT_XML, SCENE_XML, keyframes, load_model
from puma_gym.parameters import read_parameters

NAMED_TYPES = [
    (mujoco.mjtObj.mjOBJ_BODY, "nbody"),
    (mujoco.mjtObj.mjOBJ_JOINT, "njnt"),
    (mujoco.mjtObj.mjOBJ_GEOM, "ngeom"),
    (mujoco.mjtObj.mjOBJ_SITE, "nsite"),
    (mujoco.mjtObj.mjOBJ_ACTUATOR, "nu"),
    (mujoco.mjtObj.mjOBJ_CAMERA, "ncam"),
    (mujoco.mjtObj.mjOBJ_LIGHT, "nlight"),
    (mujoco.mjtObj.mjOBJ_KEY, "nkey"),
]


@pytest.mark.parametrize("scene", [False, True])
def test_every_element_is_named(scene):
    model = load_model(scene=scene)
    for obj, count in NAMED_TYPES:
        first = 1 if obj == mujoco.mjtObj.mjOBJ_BODY else 0  # body 0 is the world
        for index in range(first, getattr(model, count)):
            assert mujoco.mj_id2name(model, obj, index), f"unnamed {obj.name} #{index}"


def test_scene_includes_the_robot_and_frames_the_plane():
    robot, scene = load_model(scene=False), load_model(scene=True)
    assert robot.nq == scene.nq == 3
    camera = scene.camera("side")
    # The camera looks along +y: its optical axis (-z of the camera frame) is world +y.
    rotation = np.zeros(9)
    mujoco.mju_quat2Mat(rotation, camera.quat)
    np.testing.assert_allclose(-rotation.reshape(3, 3)[:, 2], [0, 1, 0], atol=1e-12)
    assert scene.geom("floor").pos[2] < -1.025  # below the arm's full reach
    np.testing.assert_array_equal(robot.body_mass, scene.body_mass[: robot.nbody])


def test_keyframes_and_torque_motors():
    model = load_model(scene=False)
    np.testing.assert_array_equal(model.key("home").qpos, [0, 0, 0])
    np.testing.assert_array_equal(model.key("ready").qpos, [0.096, 0.967, -1.061])
    np.testing.assert_array_equal(model.actuator_ctrlrange[:, 1], [156.4, 89.4, 20.1])
    np.testing.assert_array_equal(model.actuator_gear[:, 0], [1, 1, 1])
    assert np.all(model.jnt_limited)
    assert np.all(model.dof_damping == 0) and np.all(model.dof_frictionloss == 0)  # friction off by default
    assert keyframes() == {"home": (0.0, 0.0, 0.0), "ready": (0.096, 0.967, -1.061)}


@pytest.mark.parametrize(("keyframe", "friction_scale"), list(itertools.product(["home", "ready"], [0.0, 1.0])))
def test_one_second_of_random_torques_raises_no_warning(keyframe, friction_scale):
    model = load_model(friction_scale=friction_scale)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(keyframe).id)
    rng = np.random.default_rng(7)
    limits = model.actuator_ctrlrange[:, 1]
    for _ in range(round(1.0 / model.opt.timestep)):
        data.ctrl[:] = rng.uniform(-limits, limits)
        mujoco.mj_step(model, data)
    assert all(warning.number == 0 for warning in data.warning)
    assert np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))
    assert data.time == pytest.approx(1.0)


def test_friction_variant_has_the_design_values():
    model = load_model(friction_scale=1.0)
    np.testing.assert_array_equal(model.dof_damping, [10, 5, 0.5])
    np.testing.assert_array_equal(model.dof_frictionloss, [2.5, 1.2, 0.1])
    doubled = load_model(friction_scale=2.0)
    np.testing.assert_array_equal(doubled.dof_damping, [20, 10, 1.0])
    np.testing.assert_array_equal(doubled.dof_frictionloss, [5.0, 2.4, 0.2])


def test_friction_slows_a_free_swing():
    speeds = []
    for friction_scale in (0.0, 1.0):
        model = load_model(friction_scale=friction_scale)
        data = mujoco.MjData(model)
        for _ in range(300):
            mujoco.mj_step(model, data)
        speeds.append(np.abs(data.qvel).sum())
    assert speeds[1] < 0.8 * speeds[0]


# The friction shape's documented coefficients, typed from the model README's table (not read by the code).
QUADRATIC, CUBIC = np.array([10, 5, 0.5]), np.array([5, 2.5, 0.25])  # N m s^2/rad^2, N m s^3/rad^3
VISCOUS = np.array([10, 5, 0.5])  # N m s/rad


@pytest.mark.parametrize(("friction_scale", "friction_shape"), [(0.0, 1.0), (0.0, 2.5), (1.0, 1.0)])
def test_the_friction_shape_is_the_documented_polynomial_of_the_joint_speed(friction_scale, friction_shape):
    """MuJoCo's passive joint torque is -(s_v a v + s (b v |v| + c v^3)) at any state: computed
    here from the documented numbers, against MuJoCo's qfrc_passive (Coulomb friction is a
    constraint, not a passive force)."""
    model = load_model(friction_scale=friction_scale, friction_shape=friction_shape)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(7)
    for _ in range(20):
        data.qpos[:], data.qvel[:] = rng.uniform(-1, 1, 3), rng.uniform(-3, 3, 3)
        mujoco.mj_forward(model, data)
        v = data.qvel.copy()
        expected = -(friction_scale * VISCOUS * v + friction_shape * (QUADRATIC * v * np.abs(v) + CUBIC * v**3))
        np.testing.assert_allclose(data.qfrc_passive, expected, rtol=1e-12, atol=1e-12)


def test_the_friction_shape_is_refused_out_of_its_range_and_on_the_minimum_time_task():
    import gymnasium as gym

    for bad in (-0.5, math.nan, 11.0):
        with pytest.raises(ValueError, match="friction_shape must be"):
            load_model(friction_shape=bad)
    with pytest.raises(ValueError, match="friction_shape must be"):
        gym.make("PumaCircle-v0", friction_shape=-1.0)
    with pytest.raises(ValueError, match="friction_shape=1 is not available on the minimum-time task"):
        gym.make("PumaReachMinTime-v0", friction_shape=1.0)


def test_the_friction_shape_costs_osc_and_leaves_the_adaptive_estimate_a_residual():
    """On the course circle with the shape only: osc, which models no friction, tracks worse than
    nominally; osc_adaptive's viscous + Coulomb estimate cannot absorb the shape, so it stays worse
    than on the documented friction it can represent."""
    import gymnasium as gym

    from puma_gym.baselines import make_policy

    def rms(policy: str, **kwargs) -> float:
        env = gym.make("PumaCircle-v0", **kwargs)
        controller = make_policy(policy, env)
        observation, _ = env.reset(seed=0)
        errors, done, step = [], False, 0
        while not done and step < 1500:
            action, _ = controller.predict(observation, deterministic=True)
            observation, _, terminated, truncated, info = env.step(action)
            done, step = terminated or truncated, step + 1
            if info["time"] > 1.0:  # after the estimate has converged on the documented friction
                errors.append(info["position_error"])
        return float(np.sqrt(np.mean(np.square(errors))))

    assert rms("osc", friction_shape=1.0) > 5 * rms("osc")
    assert rms("osc_adaptive", friction_shape=1.0) > 2 * rms("osc_adaptive", friction_scale=1.0)


def test_payload_is_folded_into_the_hand(mj_data):
    model = load_model(scene=False, payload=1.5)
    robot = Puma.from_model(model)
    assert robot.params.mass[2] == pytest.approx(0.09 + 1.5)
    assert robot.params.com[2][1] == pytest.approx((0.09 * 0.032 + 1.5 * 0.16) / 1.59)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(3)
    full = np.zeros((3, 3))
    for _ in range(20):
        q, qd = rng.uniform(-1, 1, 3), rng.uniform(-2, 2, 3)
        data.qpos[:], data.qvel[:] = q, qd
        mujoco.mj_forward(model, data)
        mujoco.mj_fullM(model, data, full)
        np.testing.assert_allclose(robot.mass_matrix(q), full, rtol=0, atol=MUJOCO_TOL)
        np.testing.assert_allclose(robot.bias(q, qd), data.qfrc_bias, rtol=0, atol=MUJOCO_TOL)


@pytest.mark.parametrize("bad", [-1.0, math.nan, math.inf, "1"])
def test_bad_payload_is_refused(bad):
    with pytest.raises(ValueError, match=r"payload must be a (finite )?number"):
        load_model(payload=bad)


@pytest.mark.parametrize("bad", [-1.0, math.nan, "1"])
def test_bad_friction_scale_is_refused(bad):
    with pytest.raises(ValueError, match="friction_scale must be a"):
        load_model(friction_scale=bad)


def test_limits_make_every_computetf_cubic_torque_feasible(robot):
    """The documented justification of the chosen velocity/acceleration limits.

    Along a rest-to-rest cubic |qd| <= dq_max and |qdd| <= ddq_max, so |tau| is bounded by
    |M| ddq_max + max |C(q, qd) qd| + |G|. C(q, qd) qd = (qd^T Gamma_k qd)_k is a quadratic form
    in qd; its symmetric matrices Gamma_k are read off the bias by polarisation, and
    sum_ij |Gamma_k,ij| dq_max_i dq_max_j bounds it over the whole velocity box.
    """
    rng = np.random.default_rng(11)
    limits = robot.joint_limits
    speed = robot.velocity_limits
    worst = np.zeros(3)
    eye = np.eye(3)
    for q in rng.uniform(limits[:, 0], limits[:, 1], size=(2000, 3)):
        g = robot.gravity(q)

        def quadratic(v, q=q, g=g):
            return robot.bias(q, v) - g

        diagonal = [quadratic(eye[i]) for i in range(3)]
        gamma = np.zeros((3, 3, 3))  # [output k, i, j]
        for i in range(3):
            gamma[:, i, i] = diagonal[i]
            for j in range(i):
                gamma[:, i, j] = gamma[:, j, i] = 0.5 * (quadratic(eye[i] + eye[j]) - diagonal[i] - diagonal[j])
        coriolis = np.abs(gamma) @ speed @ speed
        worst = np.maximum(worst, np.abs(robot.mass_matrix(q)) @ robot.acceleration_limits + coriolis + np.abs(g))
    assert np.all(worst < 0.7 * robot.torque_limits)


def fmt(value: float) -> str:
    return f"{value:g}"


def test_model_readme_states_the_compiled_numbers(robot):
    readme = (MODELS_DIR / "README.md").read_text()
    p = robot.params
    for k, name in enumerate(["upper_arm", "forearm", "hand"]):
        com = f"{fmt(p.com[k][0])} 0 {fmt(p.com[k][1])}"
        row = f"| {name} | {fmt(p.mass[k])} | {com} | {fmt(p.inertia[k])} | {fmt(p.armature[k])} |"
        assert row in readme
    for k, name in enumerate(["shoulder", "elbow", "wrist"]):
        low, high = p.joint_limits[k]
        row = (
            f"| {name} | {fmt(p.torque_limits[k])} | {fmt(low)} .. {fmt(high)} | "
            f"{fmt(p.velocity_limits[k])} | {fmt(p.acceleration_limits[k])} |"
        )
        assert row in readme
    offsets = [p.elbow_in_upper_arm, p.wrist_in_forearm, p.tool_in_hand]
    for x, z in offsets:
        assert f"| {fmt(x)} 0 {fmt(z)} |" in readme
    friction = load_model(friction_scale=1.0)
    viscous = ", ".join(fmt(v) for v in friction.dof_damping)
    coulomb = ", ".join(fmt(v) for v in friction.dof_frictionloss)
    assert f"viscous {viscous} N m s/rad; Coulomb {coulomb} N m" in readme
    model = load_model(scene=False)
    assert f"| timestep | {fmt(model.opt.timestep)} s" in readme


# ---------------------------------------------------------------- what Puma accepts
def edited_robot(tmp_path, old, new, name="edited.xml"):
    """The bundled robot file with ``old`` replaced by ``new`` (each a string or a tuple of them)."""
    text = ROBOT_XML.read_text()
    olds, news = (old, new) if isinstance(old, tuple) else ((old,), (new,))
    for before, after in zip(olds, news):
        assert before in text
        text = text.replace(before, after)
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ('<site name="tool"', '<site name="tcp"', "no site named 'tool'"),
        (('<joint name="elbow"', 'joint="elbow"'), ('<joint name="knee"', 'joint="knee"'), "no joint named 'elbow'"),
        ('<body name="hand"', '<body name="paw"', "no body named 'hand'"),
        ('<numeric name="velocity_limits"', '<numeric name="speed"', "numeric name='velocity_limits'"),
        (
            '<joint name="wrist" class="wrist"/>',
            '<joint name="wrist" class="wrist" axis="1 0 0"/>',
            "must rotate about",
        ),
        ('<body name="hand" pos="-0.0203 0 0.4331">', '<body name="hand" pos="-0.0203 0.1 0.4331">', "not planar"),
        ('<motor name="wrist_motor" joint="wrist" class="wrist"/>', "", "exactly 3 actuators"),
        (
            "  </worldbody>",
            '    <body name="ball" pos="2 0 0"><freejoint name="ball"/><geom size="0.1"/></body>\n  </worldbody>',
            "only degrees of freedom",
        ),
    ],
)
def test_puma_names_what_a_model_file_lacks(tmp_path, old, new, message):
    with pytest.raises(ValueError, match=message):
        Puma(edited_robot(tmp_path, old, new))


def test_puma_refuses_missing_and_malformed_files(tmp_path):
    with pytest.raises(ValueError, match="xml_path must name an existing MJCF file"):
        Puma(tmp_path / "missing.xml")
    broken = tmp_path / "broken.xml"
    broken.write_text("<mujoco><worldbody>")
    with pytest.raises(ValueError, match="is not a valid MJCF file"):
        Puma(broken)
    inconsistent = edited_robot(tmp_path, '<joint name="elbow"', '<joint name="knee"')
    with pytest.raises(ValueError, match=r"does not compile: .*unknown transmission target 'elbow'"):
        Puma(inconsistent)


def test_puma_from_model_rejects_other_objects():
    with pytest.raises(ValueError, match=r"model must be a mujoco\.MjModel"):
        Puma.from_model(str(SCENE_XML))


def test_scene_and_robot_give_the_same_parameters():
    assert read_parameters(load_model(scene=True)) == read_parameters(load_model(scene=False))
