"""The policy adapters: SB3's predict on one observation or a batch, the registry, SB3's own tools."""

import gymnasium as gym
import numpy as np
import pytest

import puma_gym  # noqa: F401  (registers the envs)
from puma_gym import Puma
from puma_gym.baselines import POLICIES, ControllerPolicy, TorquePolicy, make_policy

ANALYTIC = ("joint_pd", "task_pd", "osc", "computed_torque")


# ---------------------------------------------------------------- the policy adapters
@pytest.mark.parametrize("name", ANALYTIC)
def test_policy_action_is_the_controller_torque_over_the_limits(name):
    env = gym.make("PumaCircle-v0")
    policy = make_policy(name, env)
    observation, _ = env.reset(seed=0)
    robot = Puma()
    for _ in range(30):
        action, state = policy.predict(observation, deterministic=True)
        assert state is None and action.dtype == np.float32 and action.shape == (3,)
        space = policy.controller.space.name
        reference = observation[12:21] if space == "joint" else observation[21:30]
        tau = policy.controller.torque(
            observation[:3], observation[3:6], (reference[:3], reference[3:6], reference[6:])
        )
        np.testing.assert_allclose(action, np.clip(tau / robot.torque_limits, -1, 1), rtol=1e-6, atol=1e-7)
        np.testing.assert_allclose(policy.torque(observation), tau, atol=1e-12)
        observation, *_ = env.step(action)


def test_policies_read_the_observation_only():
    env = gym.make("PumaReach-v0")
    observation, _ = env.reset(seed=3)
    for name in ANALYTIC:
        policy = make_policy(name, env)
        first = policy.predict(observation.copy())[0]
        env.unwrapped.data.qpos[:] = 1.0  # changing the env behind the policy's back changes nothing
        np.testing.assert_array_equal(policy.predict(observation.copy())[0], first)
        env.reset(seed=3)


def random_observations(count, seed, near_singular=0):
    """(count, 37) observations of random states and references; the first ``near_singular`` rows
    have the elbow within 0.05 rad of the stretched arm (where OSC damps its task inertia)."""
    rng = np.random.default_rng(seed)
    robot = Puma()
    limits = robot.joint_limits
    observations = rng.uniform(-1, 1, (count, 37))
    q = rng.uniform(limits[:, 0] + 0.2, limits[:, 1] - 0.2, (count, 3))
    q[:near_singular, 1] = robot.stretched_elbow + rng.uniform(-0.05, 0.05, near_singular)
    observations[:, 0:3] = q
    observations[:, 3:6] = rng.uniform(-1, 1, (count, 3))
    for k in range(count):  # task references near the tool
        observations[k, 21:24] = robot.pose(q[k]) + rng.uniform(-0.05, 0.05, 3)
    observations[:, 12:15] = q + rng.uniform(-0.1, 0.1, (count, 3))
    return observations


@pytest.mark.parametrize("name", ANALYTIC)
def test_a_batch_is_one_vectorised_call_equal_to_row_by_row(name):
    policy = make_policy(name, gym.make("PumaCircle-v0"))
    assert isinstance(policy, TorquePolicy)
    batch = random_observations(64, seed=1, near_singular=16)
    actions, state, torques = policy.predict_torque(batch, state="kept", episode_start=np.zeros(64, bool))
    assert actions.shape == (64, 3) and actions.dtype == np.float32 and torques.shape == (64, 3)
    assert state == "kept"  # a stateless policy hands the state back unchanged
    np.testing.assert_array_equal(policy.predict(batch)[0], actions)  # predict is predict_torque without the torque
    for row, action, torque in zip(batch, actions, torques):
        single, _, single_torque = policy.predict_torque(row)
        # numpy's sin and cos may differ from math's in the last bit: the float and batch paths agree to round-off.
        np.testing.assert_allclose(torque, single_torque, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(action, single, rtol=0, atol=1e-6)
        np.testing.assert_array_equal(policy.predict(row)[0], single)
    np.testing.assert_allclose(policy.torque(batch), torques, rtol=0, atol=0)


def mujoco_joint_law(name, observation):
    """The joint-space law of ``name`` at the observed state, from MuJoCo's own M and qfrc_bias (no
    puma_gym formula): gravity + PD for joint_pd, M (qdd_ref - Kp e - Kv edot) + C qd + G for
    computed_torque; the gains are the documented defaults."""
    import mujoco

    from puma_gym.models import load_model

    model = load_model(scene=False)
    data = mujoco.MjData(model)
    q, qd = observation[0:3], observation[3:6]
    q_ref, qd_ref, qdd_ref = observation[12:15], observation[15:18], observation[18:21]
    data.qpos[:], data.qvel[:] = q, (0.0 if name == "joint_pd" else qd)
    mujoco.mj_forward(model, data)
    if name == "joint_pd":
        return data.qfrc_bias - np.array([750, 450, 250]) * (q - q_ref) - np.array([300, 150, 50]) * (qd - qd_ref)
    mass = np.zeros((3, 3))
    mujoco.mj_fullM(model, data, mass)
    return mass @ (qdd_ref - 900 * (q - q_ref) - 60 * (qd - qd_ref)) + data.qfrc_bias


@pytest.mark.parametrize("name", ["joint_pd", "computed_torque"])
def test_predict_torque_returns_the_unclipped_demand_behind_the_clipped_action(name):
    policy = make_policy(name, gym.make("PumaCircle-v0"))
    batch = random_observations(32, seed=5)
    batch[:, 12:15] += np.random.default_rng(5).uniform(-1, 1, (32, 3))  # large errors: demands past the limits
    expected = np.array([mujoco_joint_law(name, row) for row in batch])
    limits = Puma().torque_limits
    assert np.any(np.abs(expected) > limits) and np.any(np.abs(expected) < limits)  # both sides of the clip
    actions, _, demanded = policy.predict_torque(batch)
    np.testing.assert_allclose(demanded, expected, rtol=1e-9, atol=1e-8)
    np.testing.assert_allclose(actions, np.clip(expected / limits, -1, 1), rtol=0, atol=1e-6)
    for row, want in zip(batch, expected):  # the float path of one observation
        action, _, torque = policy.predict_torque(row)
        np.testing.assert_allclose(torque, want, rtol=1e-9, atol=1e-8)
        np.testing.assert_allclose(action, np.clip(want / limits, -1, 1), rtol=0, atol=1e-6)


def test_osc_batches_take_the_damped_law_exactly_on_the_near_singular_rows():
    policy = make_policy("osc", gym.make("PumaCircle-v0"))
    batch = random_observations(32, seed=2, near_singular=8)
    ratios = []
    robot = Puma()
    for row in batch:
        ratios.append(abs(robot.singularity_report(row[:3]).det_jacobian) / policy.controller._max_det)
    ratios = np.array(ratios)
    assert np.any(ratios < policy.controller.singular_margin) and np.any(ratios >= policy.controller.singular_margin)
    batched = policy.torque(batch)
    rows = np.array([policy.torque(row) for row in batch])
    np.testing.assert_allclose(batched, rows, rtol=1e-9, atol=1e-9)
    assert np.all(np.isfinite(batched))


def test_predict_refuses_bad_batches_naming_the_rows():
    policy = make_policy("joint_pd", gym.make("PumaCircle-v0"))
    batch = random_observations(4, seed=3)
    batch[2, 1] = np.nan
    with pytest.raises(ValueError, match=r"observation must be finite \(rows \[2\] are not\)"):
        policy.predict(batch)
    with pytest.raises(ValueError, match=r"observation must have shape \(37,\) or \(n, 37\)"):
        policy.predict(np.zeros((2, 36)))


def env_for(name):
    """The id a registered policy is evaluated on: the circle, or the minimum-time task for its policies."""
    return "PumaReachMinTime-v0" if POLICIES[name].objective == "min_time" else "PumaCircle-v0"


def manual_returns(name, seeds, episodes_per_seed, **env_kwargs):
    """Episode returns of policy ``name`` in a plain loop: one env per seed, state passed back."""
    returns = []
    for seed in seeds:
        env = gym.make(env_for(name), **env_kwargs)
        policy = make_policy(name, env)
        for episode in range(episodes_per_seed):
            observation, _ = env.reset(seed=seed if episode == 0 else None)
            state, total, done, start = None, 0.0, False, True
            while not done:
                action, state = policy.predict(observation, state, np.array([start]), deterministic=True)
                observation, reward, terminated, truncated, _ = env.step(action)
                total, start, done = total + reward, False, terminated or truncated
            returns.append(total)
    return sorted(returns)


@pytest.mark.heavy
@pytest.mark.parametrize("name", sorted(POLICIES))
def test_every_policy_runs_under_sb3_evaluate_policy_on_a_vector_env(name):
    # SB3 always passes a batch, (n_envs, 37) or (n_envs, 16), and threads a stateful policy's state
    # through state / episode_start; every registered policy must take it and give the same episodes.
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.vec_env import DummyVecEnv

    if not POLICIES[name].available():
        pytest.skip(f"{name} needs the rl extra and its model file")
    kwargs = {"reset_noise_scale": 0.01}  # so that the two envs' episodes differ
    circle = env_for(name) == "PumaCircle-v0"
    if circle:
        kwargs["laps"] = 0.2  # a fifth of the circle: 500 steps, enough for the batch and the state
    venv = make_vec_env(env_for(name), n_envs=2, seed=7, vec_env_cls=DummyVecEnv, env_kwargs=kwargs)
    policy = make_policy(name, venv.envs[0])
    rewards, lengths = evaluate_policy(policy, venv, n_eval_episodes=4, return_episode_rewards=True)
    if circle:
        assert lengths == [500] * 4
    # residual_sac_osc reacts to the error in mm: its closed loop grows the round-off between a batch of
    # two and one row (1e-7 in the first actions) to visible differences within a few hundred steps, so
    # its returns agree to a few tenths of a percent; a batch equals its rows step by step in
    # test_residual (with both of its views).
    rtol = 5e-3 if name == "residual_sac_osc" else 1e-6
    np.testing.assert_allclose(sorted(rewards), manual_returns(name, [7, 8], 2, **kwargs), rtol=rtol)
    venv.close()


def test_bad_observations_are_refused():
    policy = make_policy("joint_pd", gym.make("PumaCircle-v0"))
    with pytest.raises(ValueError, match=r"observation must have shape \(37,\)"):
        policy.predict(np.zeros(36))
    bad = np.zeros(37)
    bad[5] = np.nan
    with pytest.raises(ValueError, match="observation must be finite"):
        policy.predict(bad)


def test_registry_and_nominal_model():
    assert set(POLICIES) >= set(ANALYTIC)
    with pytest.raises(ValueError, match="policy must be one of"):
        make_policy("magic", gym.make("PumaCircle-v0"))
    heavy = gym.make("PumaCircle-v0", payload=3.0, friction_scale=1.0)
    policy = make_policy("computed_torque", heavy)
    assert policy.controller.robot.params.mass[2] == pytest.approx(0.09)  # the controller does not know
    assert heavy.unwrapped.robot.params.mass[2] == pytest.approx(3.09)
    with pytest.raises(ValueError, match="env must be a puma_gym env"):
        make_policy("osc", gym.make("Reacher-v5"))
    assert isinstance(policy, ControllerPolicy)
