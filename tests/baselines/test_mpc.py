"""The tracking MPC: its model against MuJoCo and finite differences, its tracking on the course
circle, its torque bounds, and the declared model it is built on."""

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import puma_gym  # noqa: F401  (registers the envs)
from puma_gym import Puma
from puma_gym.baselines.declared_model import DeclaredModel
from puma_gym.baselines.mpc import TrackingMpc
from puma_gym.models import load_model
from puma_gym.planning.tracking_mpc import model_vector, stage_function

DT, HORIZON = 0.002, 10


def random_states(count, seed=0):
    """States well inside the joint limits (no limit constraint acts within a step) and torques
    within the motors' limits (MuJoCo clamps the controls to them)."""
    rng = np.random.default_rng(seed)
    q = rng.uniform([-1.0, -0.4, -1.0], [0.8, 1.5, 1.0], (count, 3)).T
    torque = rng.uniform(-0.9, 0.9, (count, 3)).T * Puma().torque_limits[:, None]
    return np.vstack([q, rng.uniform(-1, 1, (3, count))]), torque


@pytest.mark.parametrize(("friction_scale", "payload"), [(0.0, 0.0), (1.0, 0.0), (0.0, 2.0)])
def test_one_predicted_step_is_mujocos_step(friction_scale, payload):
    """The model's control step (two implicitfast substeps) from any state and torque lands where
    MuJoCo's two mj_steps of the same plant do: to round-off with the viscous friction and the
    payload; with the Coulomb friction (a soft constraint in MuJoCo, a tanh in the model) to a
    small fraction of a step's velocity change."""
    robot = Puma()
    plant = load_model(friction_scale=friction_scale, payload=payload)
    coulomb = plant.dof_frictionloss.copy()
    declared = Puma.from_model(plant).params
    step = stage_function(robot.params, DT, HORIZON)
    x, tau = random_states(HORIZON)
    data = mujoco.MjData(plant)
    for with_coulomb, tolerance in ((False, 1e-9), (True, 5e-3)):
        plant.dof_frictionloss[:] = coulomb if with_coulomb else 0.0
        model = model_vector(declared, friction_scale)
        if not with_coulomb:
            model[18:21] = 0.0  # the model's Coulomb entries (MODEL_FIELDS' last)
        following = np.array(step(x, tau, model)[0])
        for k in range(HORIZON):
            data.qpos[:], data.qvel[:], data.ctrl[:] = x[:3, k], x[3:, k], tau[:, k] / plant.actuator_gear[:, 0]
            mujoco.mj_step(plant, data, nstep=2)
            np.testing.assert_allclose(following[:, k], np.r_[data.qpos, data.qvel], rtol=0, atol=tolerance)


def test_the_step_jacobians_are_the_finite_differences():
    robot = Puma()
    step = stage_function(robot.params, DT, 1)
    model = model_vector(robot.params, 1.0)
    x, tau = random_states(1, seed=3)
    _, a, b = (np.array(v) for v in step(x, tau, model))
    eps = 1e-6
    for j in range(6):
        dx = np.zeros((6, 1))
        dx[j] = eps
        column = (np.array(step(x + dx, tau, model)[0]) - np.array(step(x - dx, tau, model)[0])) / (2 * eps)
        np.testing.assert_allclose(a[:, j], column[:, 0], rtol=1e-6, atol=1e-8)
    for j in range(3):
        dt = np.zeros((3, 1))
        dt[j] = eps
        column = (np.array(step(x, tau + dt, model)[0]) - np.array(step(x, tau - dt, model)[0])) / (2 * eps)
        np.testing.assert_allclose(b[:, j], column[:, 0], rtol=1e-6, atol=1e-10)


def circle_rms(policy_name=None, steps=800, declared=None, offset_free=False, **env_kwargs):
    """RMS tool error (mm) after the 0.2 s start transient on the course circle's first ``steps``, and the policy."""
    env = gym.make("PumaCircle-v0", **env_kwargs)
    unwrapped = env.unwrapped
    policy = TrackingMpc(unwrapped.nominal_robot, unwrapped.dt, declared, offset_free=offset_free)
    observation, _ = env.reset(seed=0)
    errors = []
    for _ in range(steps):
        action, _ = policy.predict(observation, deterministic=True)
        assert action.dtype == np.float32 and np.all(np.abs(action) <= 1.0)
        observation, _, _, _, info = env.step(action)
        if info["time"] > 0.2:
            errors.append(info["position_error"])
    env.close()
    return 1000 * float(np.sqrt(np.mean(np.square(errors)))), policy


def test_mpc_tracks_the_circle_to_microns_and_the_friction_it_is_not_told_to_a_fraction_of_osc():
    nominal, policy = circle_rms()
    assert nominal < 0.002 and policy.fallbacks == 0
    untold, _ = circle_rms(friction_scale=1.0)
    assert untold < 0.1  # osc: about 1.6 mm
    told, _ = circle_rms(declared=DeclaredModel(friction_scale=1.0), friction_scale=1.0)
    offset_free, _ = circle_rms(offset_free=True, friction_scale=1.0)
    assert told < 0.028 and offset_free < 0.028  # osc_adaptive: 0.028 mm
    assert told < untold and offset_free < untold


def test_weak_motors_bind_the_bounds_and_the_qp_keeps_them():
    """With motors at 30 % the circle's torque exceeds them: the QP's bounds bind, every command is
    within the declared limits, and no QP fails."""
    env = gym.make("PumaCircle-v0", torque_limit_scale=0.3)
    unwrapped = env.unwrapped
    declared = DeclaredModel(torque_limit_scale=0.3)
    policy = TrackingMpc(unwrapped.nominal_robot, unwrapped.dt, declared)
    observation, _ = env.reset(seed=0)
    saturated = 0
    for _ in range(300):
        action, _, torque = policy.predict_torque(observation)
        assert np.all(np.abs(torque) <= policy.torque_limits * (1 + 1e-9))
        saturated += bool(np.any(np.abs(torque) >= policy.torque_limits * (1 - 1e-6)))
        observation, *_ = env.step(action)
    assert saturated > 0 and policy.fallbacks == 0


def test_a_batch_is_each_row_planned_alone():
    env = gym.make("PumaCircle-v0", reset_noise_scale=0.01)
    unwrapped = env.unwrapped
    observations = np.stack([env.reset(seed=s)[0] for s in range(3)])
    batched = TrackingMpc(unwrapped.nominal_robot, unwrapped.dt).predict(observations)[0]
    for i in range(3):
        alone = TrackingMpc(unwrapped.nominal_robot, unwrapped.dt).predict(observations[i])[0]
        np.testing.assert_array_equal(batched[i], alone)


@pytest.mark.parametrize(
    ("model", "message"),
    [
        ({"mass": 2.0}, r"unknown keys \['mass'\]: a declared model sets \['friction_scale', 'payload'"),
        ({"friction_scale": -1.0}, r"model\['friction_scale'\] must be"),
        ({"payload": 11.0}, r"model\['payload'\] must be"),
        ({"torque_limit_scale": 0.0}, r"model\['torque_limit_scale'\] must be"),
        ("nominal", "model must be None, 'plant' or a dict"),
    ],
)
def test_a_bad_declared_model_is_refused_naming_it(model, message):
    env = gym.make("PumaCircle-v0")
    with pytest.raises(ValueError, match=message):
        DeclaredModel.checked(model, env.unwrapped.settings)


def test_the_plant_as_declared_model_is_the_plants_settings():
    env = gym.make("PumaCircle-v0", friction_scale=0.7, payload=1.5, torque_limit_scale=0.9)
    declared = DeclaredModel.checked("plant", env.unwrapped.settings)
    assert declared == DeclaredModel(friction_scale=0.7, payload=1.5, torque_limit_scale=0.9)
    # Its rigid body is the plant's (the payload folded into the hand), as MuJoCo compiled it.
    assert declared.robot(None).params == env.unwrapped.robot.params


def test_a_declared_model_equal_to_the_plant_is_the_oracle_action_for_action():
    from puma_gym.baselines import make_policy

    plant = {"friction_scale": 0.8, "payload": 1.0}
    env = gym.make("PumaCircle-v0", **plant)
    policies = [
        make_policy("mpc_oracle", env),
        make_policy("mpc", env, model="plant"),
        make_policy("mpc", env, model=plant),
    ]
    nominal = make_policy("mpc", env)
    observation, _ = env.reset(seed=0)
    differs = False
    for _ in range(200):
        actions = [policy.predict(observation)[0] for policy in policies]
        for action in actions[1:]:
            np.testing.assert_array_equal(action, actions[0])
        differs |= not np.array_equal(nominal.predict(observation)[0], actions[0])
        observation, *_ = env.step(actions[0])
    assert differs  # the nominal model's MPC acts otherwise on this plant


def test_make_policy_refuses_a_model_for_a_policy_not_built_on_one():
    from puma_gym.baselines import make_policy

    env = gym.make("PumaCircle-v0")
    with pytest.raises(ValueError, match=r"policy 'joint_pd' is not built on a declared model: model= is for \['mpc'"):
        make_policy("joint_pd", env, model={"friction_scale": 1.0})
    with pytest.raises(ValueError, match=r"model\['payload'\] must be"):
        make_policy("mpc", env, model={"payload": -1.0})


class _FailingSolver:
    """A QP solver that answers and says it failed: the MPC must fall back and count it."""

    def __init__(self, solver):
        self.solver = solver

    def __call__(self, **arguments):
        return self.solver(**arguments)

    def stats(self):
        return {"success": False}


def test_a_failed_qp_falls_back_and_the_episode_record_counts_it():
    from puma_gym.evaluation.summaries import episode_record
    from puma_gym.rollout import run_episode

    env_kwargs = {"torque_limit_scale": 0.3}  # the bounds bind: the QP is asked, and here it fails
    policy = TrackingMpc(Puma(), 0.002, DeclaredModel(torque_limit_scale=0.3))
    policy._qp = _FailingSolver(policy._qp)
    episode = run_episode("PumaCircle-v0", "mpc", 0, max_steps=300, policy=policy, env_kwargs=env_kwargs)
    assert episode.fallbacks == policy.fallbacks > 0
    assert np.all(np.abs(episode.demanded_torque) <= policy.torque_limits * (1 + 1e-9))  # the clipped fallback
    assert episode_record(episode)["fallbacks"] == episode.fallbacks
    solved = run_episode("PumaCircle-v0", "mpc", 0, max_steps=300, env_kwargs=env_kwargs,
                         policy=TrackingMpc(Puma(), 0.002, DeclaredModel(torque_limit_scale=0.3)))  # fmt: skip
    assert solved.fallbacks == 0
    assert run_episode("PumaCircle-v0", "osc", 0, max_steps=10).fallbacks is None  # solves nothing
