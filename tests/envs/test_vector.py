"""The batched vector env against single PumaEnvs: the same episodes, Gymnasium's vector API, SB3's.

Physics of the batch is bit-identical to a single env's; references and everything computed from
them use numpy over the batch axis, whose sin/cos may differ from libm's in the last bit: so the
comparison tolerance is 1e-12.
"""

import math
import resource

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

import puma_gym
from puma_gym.envs.vector_env import PumaVectorEnv
from puma_gym.vector import as_sb3_vec_env, make_vector_env

TOL = 1e-12
# Short episodes, so that a rollout crosses an autoreset.
VARIANTS = [
    ("PumaReach-v0", {"hold_time": 0.0, "reset_noise_scale": 0.05}),
    ("PumaReach-v0", {"goal": "random", "hold_time": 0.0, "friction_scale": 1.0}),
    ("PumaCircle-v0", {"laps": 0.1, "reset_noise_scale": 0.01}),
    ("PumaCircle-v0", {"laps": 0.1, "payload": 2.0, "friction_scale": 1.0}),
    ("PumaCircleBlend-v0", {"laps": 0.05, "acceleration": 2.0}),
    ("PumaCircle-v0", {"laps": 0.1, "observation_noise": 1e-3, "action_delay": 3, "torque_limit_scale": 0.5}),
    ("PumaReach-v0", {"hold_time": 0.0, "friction_scale": 2.5, "observation_noise": 1e-4, "action_delay": 1}),
    ("PumaReachMinTime-v0", {"friction_scale": 1.0}),
    ("PumaReachMinTime-v0", {"goal": "random", "time_limit_factor": 1.2, "payload": 1.0}),
    ("PumaReachMinTime-v0", {"bank": "train", "friction_scale": 1.0}),
    ("PumaTrack-v0", {"split": "test"}),
    ("PumaTrackJoint-v0", {"split": "validation", "friction_scale": 1.0, "reset_noise_scale": 0.02}),
]
# Every step rule is the single env's own code over the batch axis: equal to the last bit but for
# numpy's transcendental functions (tanh, sin, cos), which may differ from libm's in the last bit.
# The minimum-time task uses none after its reset: its arms equal single envs bit for bit.
EXACT = {"PumaReachMinTime-v0"}


def single_trace(env_id, kwargs, seed, actions, mode):
    """One env's (obs, reward, terminated, truncated, info) per vector step, autoreset as ``mode`` does."""
    env = gym.make(env_id, **kwargs)
    observation, info = env.reset(seed=seed)
    trace, pending = [], False
    for action in actions:
        if pending and mode is AutoresetMode.NEXT_STEP:
            observation, info = env.reset()
            trace.append((observation, 0.0, False, False, info, None))
            pending = False
            continue
        observation, reward, terminated, truncated, info = env.step(action)
        final = None
        if (terminated or truncated) and mode is AutoresetMode.SAME_STEP:
            final = (observation, info)
            observation, info = env.reset()
        trace.append((observation, reward, terminated, truncated, info, final))
        pending = terminated or truncated
    return trace


def assert_info_equal(vector_info, index, info, tol=TOL):
    for key, value in info.items():
        assert vector_info[f"_{key}"][index], key
        if isinstance(value, str):
            assert vector_info[key][index] == value, key
            continue
        got, want = np.asarray(vector_info[key][index], float), np.asarray(value, float)
        if not (np.array_equal(got, want) or np.all(np.abs(got - want) <= tol)):  # the fast path, then the report
            np.testing.assert_allclose(got, want, rtol=0, atol=tol, err_msg=key)
    assert {k for k in vector_info if not k.startswith("_") and vector_info[f"_{k}"][index]} - {
        "final_obs",
        "final_info",
    } == set(info)


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
@pytest.mark.parametrize(("env_id", "kwargs"), VARIANTS)
def test_each_arm_is_a_single_env_across_autoresets(env_id, kwargs, mode):
    count, seed = 3, 11
    lengths = []
    for i in range(count):  # each arm's first episode (a minimum-time episode has its own length)
        env = gym.make(env_id, **kwargs)
        env.reset(seed=seed + i)
        lengths.append(env.unwrapped.episode_steps)
    steps = max(lengths) + 40
    actions = np.random.default_rng(4).uniform(-1.2, 1.2, (steps, count, 3))  # some saturate
    venv = make_vector_env(env_id, count, autoreset_mode=mode, **kwargs)
    observations, info = venv.reset(seed=seed)
    traces = [single_trace(env_id, kwargs, seed + i, actions[:, i], mode) for i in range(count)]
    tol = 0.0 if env_id in EXACT else TOL
    for k in range(steps):
        observations, rewards, terminated, truncated, info = venv.step(actions[k])
        for i in range(count):
            observation, reward, term, trunc, single_info, final = traces[i][k]
            np.testing.assert_allclose(observations[i], observation, rtol=0, atol=tol)
            assert rewards[i] == pytest.approx(reward, abs=tol)
            assert terminated[i] == term and truncated[i] == trunc
            assert_info_equal(info, i, single_info, tol)
            if final is not None:
                np.testing.assert_allclose(info["final_obs"][i], final[0], rtol=0, atol=tol)
                assert_info_equal(info["final_info"], i, final[1], tol)
    # every arm crossed an autoreset
    assert all(any(step[2] or step[3] for step in trace[:-2]) for trace in traces)
    venv.close()


@pytest.mark.parametrize("env_id", ["PumaTrack-v0", "PumaTrackJoint-v0"])
def test_arms_on_their_own_bank_references_are_their_single_envs(env_id):
    """Each arm told its own reference of the test split tracks it as its single env does: the
    references in the observation bit for bit (each arm's table is the single env's), the rest to
    the last bits of numpy's transcendental functions."""
    indices, steps = [3, 250, 0, 3], 300
    venv = gym.make_vec(env_id, num_envs=len(indices), vectorization_mode="vector_entry_point", split="test")
    observations, info = venv.reset(seed=2, options=[{"index": k} for k in indices])
    assert info["reference_index"].tolist() == indices and set(info["reference_split"]) == {"test"}
    singles = [gym.make(env_id, split="test") for _ in indices]
    first = [env.reset(seed=2 + i, options={"index": k}) for i, (env, k) in enumerate(zip(singles, indices))]
    for i, (observation, single_info) in enumerate(first):
        np.testing.assert_array_equal(observations[i], observation)
        assert info["reference_family"][i] == single_info["reference_family"]
    actions = np.random.default_rng(0).uniform(-0.3, 0.3, (steps, len(indices), 3))
    for k in range(steps):
        observations, rewards, *_ = venv.step(actions[k])
        for i, env in enumerate(singles):
            observation, reward, *_ = env.step(actions[k, i])
            np.testing.assert_array_equal(observations[i, 12:30], observation[12:30])  # the references
            np.testing.assert_allclose(observations[i], observation, rtol=0, atol=TOL)
            assert rewards[i] == pytest.approx(reward, abs=TOL)
    venv.close()


def test_vector_api_conventions():
    venv = make_vector_env("PumaCircle-v0", 5)
    assert isinstance(venv.unwrapped, PumaVectorEnv) and venv.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    assert venv.observation_space == batch_space(venv.single_observation_space, 5)
    assert venv.action_space == batch_space(venv.single_action_space, 5)
    observations, info = venv.reset(seed=0)
    assert observations.shape == (5, 37) and info["time"].shape == (5,) and info["_time"].all()
    observations, rewards, terminated, truncated, info = venv.step(venv.action_space.sample())
    assert observations.shape == (5, 37) and observations.dtype == np.float64
    assert rewards.shape == terminated.shape == truncated.shape == (5,)
    assert terminated.dtype == truncated.dtype == bool and info["torque"].shape == (5, 3)
    assert observations in venv.observation_space
    # gym.make_vec chooses the native env by default: the ids register it as their vector entry point.
    assert isinstance(gym.make_vec("PumaReach-v0", 2).unwrapped, PumaVectorEnv)
    venv.close()


def test_thread_count_changes_nothing():
    runs = []
    for threads in (1, 2):
        venv = make_vector_env("PumaCircle-v0", 16, num_threads=threads, reset_noise_scale=0.01)
        venv.reset(seed=3)
        actions = np.random.default_rng(0).uniform(-1, 1, (50, 16, 3))
        runs.append([venv.step(a)[0] for a in actions])
        venv.close()
    np.testing.assert_array_equal(np.array(runs[0]), np.array(runs[1]))  # bit for bit


def test_a_diverged_arm_is_reported_alone_and_autoreset():
    venv = make_vector_env("PumaCircle-v0", 3).unwrapped
    venv.reset(seed=0)
    zeros = np.zeros((3, 3))
    before, *_ = venv.step(zeros)
    venv._batch.bind("qvel")[1] = 1e12  # arm 1's state is blown up behind the env's back
    observations, rewards, terminated, _truncated, info = venv.step(zeros)
    assert terminated.tolist() == [False, True, False] and info["diverged"].tolist() == [False, True, False]
    assert rewards[1] == pytest.approx(-1.15) and math.isinf(info["position_error"][1])
    np.testing.assert_array_equal(observations[1], before[1])  # its last finite observation
    assert np.all(np.isfinite(observations)) and np.isfinite(info["torque"]).all()
    observations, rewards, terminated, *_ = venv.step(zeros)  # next step: arm 1 starts again
    assert rewards[1] == 0.0 and not terminated.any() and observations[1, 36] == pytest.approx(5.0)
    venv.close()


@pytest.mark.parametrize(
    ("actions", "message"),
    [
        (np.zeros((4, 3)), r"actions must be a real array of shape \(3, 3\), got \(4, 3\)"),
        (np.zeros(3), r"actions must be a real array of shape \(3, 3\)"),
        (np.full((3, 3), "a"), r"actions must be a real array of shape \(3, 3\), got \(3, 3\) <U1"),
        (np.array([[0, 0, 0], [np.nan, 0, 0], [0, np.inf, 0]]), r"actions must be finite: envs \[1, 2\] are not"),
    ],
)
def test_bad_actions_name_the_envs_and_leave_the_batch_usable(actions, message):
    venv = make_vector_env("PumaCircle-v0", 3)
    venv.reset(seed=0)
    first, *_ = venv.step(np.zeros((3, 3)))
    with pytest.raises(ValueError, match=message):
        venv.step(actions)
    second, *_ = venv.step(np.zeros((3, 3)))
    assert second[0, 36] == pytest.approx(first[0, 36] - 0.002)  # exactly one more step was taken
    venv.close()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"num_envs": 0}, r"num_envs must be an integer in \[1, 65536\]"),
        ({"num_envs": 2, "autoreset_mode": "never"}, "autoreset_mode must be one of"),
        ({"num_envs": 2, "num_threads": 0}, r"num_threads must be an integer in \[1, 1024\]"),
        ({"num_envs": 2, "payload": -1.0}, r"payload must be a number in \[0, 10\] kg"),
    ],
)
def test_bad_vector_kwargs(kwargs, message):
    with pytest.raises(ValueError, match=message):
        PumaVectorEnv(**kwargs)


def test_render_is_the_first_arm():
    venv = make_vector_env("PumaCircle-v0", 2, render_mode="rgb_array", width=64, height=64)
    single = gym.make("PumaCircle-v0", render_mode="rgb_array", width=64, height=64)
    venv.reset(seed=0)
    single.reset(seed=0)
    actions = np.random.default_rng(1).uniform(-1, 1, (20, 2, 3))
    for action in actions:
        venv.step(action)
        single.step(action[0])
    np.testing.assert_array_equal(venv.render(), single.render())
    venv.close()


@pytest.mark.heavy
def test_memory_stays_flat_over_a_quarter_million_steps():
    count = 256
    venv = make_vector_env("PumaCircle-v0", count, laps=0.2)  # 500-step episodes: many autoresets
    venv.reset(seed=0)
    actions = np.random.default_rng(0).uniform(-1, 1, (64, count, 3))

    def rss_mb():
        with open("/proc/self/statm") as statm:
            return int(statm.read().split()[1]) * resource.getpagesize() / 2**20

    for k in range(500):  # warm-up
        venv.step(actions[k % 64])
    before = rss_mb()
    for k in range(1000):  # 256,000 env steps: every arm through two autoresets
        venv.step(actions[k % 64])
    # A leak of one observation batch (256 x 37 floats, 76 kB) per step would be 76 MB.
    assert rss_mb() - before < 10.0
    venv.close()


def test_sb3_trains_on_the_batched_env():
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO, SAC

    ppo_env = as_sb3_vec_env(make_vector_env("PumaCircle-v0", 64, autoreset_mode="same_step", laps=0.1))
    PPO("MlpPolicy", ppo_env, n_steps=32, batch_size=256, n_epochs=1, seed=0, device="cpu").learn(64 * 32 * 2)
    sac_env = as_sb3_vec_env(make_vector_env("PumaCircle-v0", 8, autoreset_mode="same_step", laps=0.05))
    model = SAC("MlpPolicy", sac_env, seed=0, device="cpu", learning_starts=64, batch_size=64)
    model.learn(400)
    # Episodes of 125 steps ended within the run: SB3 saw their last observations.
    observations = sac_env.reset()
    for _ in range(125):
        observations, _rewards, dones, infos = sac_env.step(np.zeros((8, 3), dtype=np.float32))
    assert dones.all() and all("terminal_observation" in i and i["TimeLimit.truncated"] for i in infos)
    assert observations[0, 36] == pytest.approx(0.25)  # already the new episodes' first observations
    with pytest.raises(ValueError, match='needs autoreset_mode="same_step"'):
        as_sb3_vec_env(make_vector_env("PumaCircle-v0", 2))


def test_every_id_has_the_native_vector_env():
    for env_id in puma_gym.ENV_IDS:
        assert gym.spec(env_id).vector_entry_point == "puma_gym.envs.vector_env:PumaVectorEnv"
        venv = gym.make_vec(env_id, 2, vectorization_mode="vector_entry_point")
        assert isinstance(venv.unwrapped, PumaVectorEnv)
        assert venv.observation_space.shape == (2, gym.make(env_id).observation_space.shape[0])
        venv.close()


def test_min_time_arms_arrive_when_their_single_envs_do_bit_for_bit():
    """The planned baseline on 3 arms at once: each arrives, terminates and is scored at the very step
    its single env does, with the same numbers; the arms start apart (reset noise), so each solves its own plan."""
    from puma_gym.baselines import make_policy

    kwargs, count, seed = {"reset_noise_scale": 0.02, "friction_scale": 1.0}, 3, 5
    venv = make_vector_env("PumaReachMinTime-v0", count, autoreset_mode="same_step", **kwargs)
    policy = make_policy("time_optimal", venv)
    observations, _ = venv.reset(seed=seed)
    ended, finals = np.zeros(count, dtype=bool), [None] * count
    for k in range(venv.unwrapped.task.steps):
        actions, _ = policy.predict(observations, episode_start=np.full(count, k == 0))
        observations, _, terminated, truncated, info = venv.step(actions)
        for i in np.flatnonzero((terminated | truncated) & ~ended):
            finals[i] = (k + 1, bool(terminated[i]), info["final_info"]["time_to_goal"][i], info["final_obs"][i])
        ended |= terminated | truncated
        if ended.all():
            break
    venv.close()
    for i in range(count):
        env = gym.make("PumaReachMinTime-v0", **kwargs)
        single_policy = make_policy("time_optimal", env)
        observation, info = env.reset(seed=seed + i)
        for k in range(env.unwrapped.episode_steps):
            action, _ = single_policy.predict(observation, episode_start=np.array([k == 0]))
            observation, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                break
        assert terminated and info["is_success"]  # the baseline arrives
        assert finals[i][:3] == (k + 1, True, info["time_to_goal"])
        np.testing.assert_array_equal(finals[i][3], observation)
