"""The Gymnasium environments, every id in ENV_IDS: API contracts, determinism, documented layout."""

import copy
import math
import pickle
import re
import tracemalloc
import warnings

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.envs.mujoco.utils import check_mujoco_reset_state
from gymnasium.error import ResetNeeded
from gymnasium.utils.env_checker import check_env

import puma_gym
from puma_gym import Puma
from puma_gym.envs.docs import environment_page
from puma_gym.registration import REGISTRATIONS
from puma_gym.tasks.reference_bank import load_references, reference_from_row
from puma_gym.trajectories import circle, min_duration_cubic, to_joint_space, to_task_space

ENV_IDS = puma_gym.ENV_IDS
TRACKING_IDS = puma_gym.registration.TRACKING_IDS  # the minimum-time id's own contracts: test_min_time.py
JOINTS = ("shoulder", "elbow", "wrist")
TASK = ("x", "z", "alpha")
DOCUMENTED_WARNINGS = ("observation space minimum value is -infinity", "observation space maximum value is infinity")


def make(env_id, **kwargs):
    return gym.make(env_id, **kwargs)


def rollout(env, actions, seed):
    """Observations, rewards, terminations, truncations and infos of one seeded rollout."""
    observation, info = env.reset(seed=seed)
    trace = [(observation, 0.0, False, False, info)]
    for action in actions:
        trace.append(env.step(action))
    return trace


def random_actions(count, seed=0):
    return np.random.default_rng(seed).uniform(-1, 1, size=(count, 3)).astype(np.float32)


# ---------------------------------------------------------------- checkers
def undocumented_warnings(check) -> list[str]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check()
    return [str(w.message) for w in caught if not any(d in str(w.message) for d in DOCUMENTED_WARNINGS)]


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_gymnasium_checker_passes(env_id):
    env = make(env_id)
    # Rendering is checked headless below; the checker's render pass would open a window.
    assert undocumented_warnings(lambda: check_env(env.unwrapped, skip_render_check=True)) == []


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_sb3_checker_passes(env_id):
    sb3_check_env = pytest.importorskip("stable_baselines3.common.env_checker").check_env
    env = make(env_id)
    assert undocumented_warnings(lambda: sb3_check_env(env.unwrapped, warn=True)) == []


@pytest.mark.heavy
def test_sb3_subprocess_workers_find_the_ids_in_the_module_form():
    # SB3's workers start fresh (forkserver) and never ran `import puma_gym`: the bare id is
    # unknown there, "puma_gym:PumaCircle-v0" imports the package first (documented).
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    venv = make_vec_env("puma_gym:PumaCircle-v0", n_envs=2, seed=0, vec_env_cls=SubprocVecEnv)
    observations = venv.reset()
    assert observations.shape == (2, 37)
    _, rewards, dones, infos = venv.step(np.zeros((2, 3), dtype=np.float32))
    single = make("PumaCircle-v0")
    single.reset(seed=0)
    _, reward, *_ = single.step(np.zeros(3, dtype=np.float32))
    np.testing.assert_allclose(rewards, [reward, reward], rtol=1e-6)  # float32 rewards in SB3's buffers
    assert not dones.any() and "reward_tracking" in infos[0]
    venv.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_reset_restores_the_full_mujoco_state(env_id):
    env = make(env_id)
    check_mujoco_reset_state(env.unwrapped)
    check_mujoco_reset_state(env.unwrapped, state_type=mujoco.mjtState.mjSTATE_FULLPHYSICS)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_same_seed_and_actions_give_bit_identical_rollouts(env_id):
    actions = random_actions(200)
    first = rollout(make(env_id, reset_noise_scale=0.02), actions, seed=3)
    second = rollout(make(env_id, reset_noise_scale=0.02), actions, seed=3)
    for (o1, r1, te1, tr1, i1), (o2, r2, te2, tr2, i2) in zip(first, second):
        np.testing.assert_array_equal(o1, o2)
        assert r1 == r2 and te1 == te2 and tr1 == tr2
        assert i1.keys() == i2.keys()
        for key in i1:
            np.testing.assert_array_equal(i1[key], i2[key])
    other = rollout(make(env_id, reset_noise_scale=0.02), actions[:1], seed=4)
    assert not np.array_equal(first[0][0], other[0][0])  # the seed matters


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_pickling_round_trips(env_id):
    env = make(env_id).unwrapped
    clone = pickle.loads(pickle.dumps(env))
    assert type(clone) is type(env)
    actions = random_actions(20)
    for (o1, r1, *_), (o2, r2, *_) in zip(rollout(env, actions, 5), rollout(clone, actions, 5)):
        np.testing.assert_array_equal(o1, o2)
        assert r1 == r2


@pytest.mark.parametrize("mode", ["sync", "async"])
def test_vector_envs_run(mode):
    envs = gym.make_vec("PumaCircle-v0", 4, vectorization_mode=mode)
    try:
        observations, _ = envs.reset(seed=0)
        assert observations.shape == (4, puma_gym.envs.OBSERVATION_SIZE)
        for _ in range(5):
            observations, rewards, terminated, _, _ = envs.step(envs.action_space.sample())
        assert np.all(np.isfinite(observations)) and rewards.shape == (4,)
        assert not terminated.any()
    finally:
        envs.close()


# ---------------------------------------------------------------- rewards, observation, references
@pytest.mark.parametrize("env_id", TRACKING_IDS)
def test_reward_is_exactly_the_sum_of_its_terms_and_bounded(env_id):
    env = make(env_id)
    env.reset(seed=0)
    for action in random_actions(300):
        _, reward, _, _, info = env.step(action)
        terms = [value for key, value in info.items() if key.startswith("reward_")]
        assert sorted(k for k in info if k.startswith("reward_")) == [
            "reward_control",
            "reward_tracking",
            "reward_velocity",
        ]
        assert reward == sum(terms)
        assert -1.15 <= reward <= 0.0


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_info_carries_errors_reference_and_success(env_id):
    env = make(env_id)
    _, info = env.reset(seed=0)
    assert info["is_success"] is False
    _, _, _, _, info = env.step(np.zeros(3, dtype=np.float32))
    for key in ("position_error", "orientation_error", "joint_error", "time"):
        assert isinstance(info[key], float) and math.isfinite(info[key])
    assert info["reference"].shape == (3,) and info["torque"].shape == (3,)
    assert isinstance(info["is_success"], bool) and info["diverged"] is False


def tool_state(env):
    """Tool pose and velocity from MuJoCo itself (site frame and mj_jacSite), independent of Puma."""
    model, data = env.unwrapped.model, env.unwrapped.data
    site = model.site("tool").id
    x, _, z = data.site_xpos[site]
    rotation = data.site_xmat[site].reshape(3, 3)
    jacp, jacr = np.zeros((3, 3)), np.zeros((3, 3))
    scratch = mujoco.MjData(model)
    scratch.qpos[:] = data.qpos
    mujoco.mj_forward(model, scratch)
    mujoco.mj_jacSite(model, scratch, jacp, jacr, site)
    velocity = np.vstack([jacp[0], jacp[2], jacr[1]]) @ data.qvel
    return np.array([x, z, math.atan2(rotation[0, 2], rotation[0, 0])]), velocity


def test_tool_pose_in_the_observation_is_refreshed_after_every_step():
    robot = Puma()
    env = make("PumaCircle-v0")
    env.reset(seed=0)
    for action in random_actions(100):
        observation, *_ = env.step(action)
        np.testing.assert_allclose(observation[6:9], robot.pose(observation[:3]), rtol=0, atol=1e-12)
        site_pose, site_velocity = tool_state(env)
        np.testing.assert_allclose(observation[6:8], site_pose[:2], rtol=0, atol=1e-12)  # data was refreshed
        assert abs(math.remainder(observation[8] - site_pose[2], 2 * math.pi)) < 1e-12
        np.testing.assert_allclose(observation[9:12], site_velocity, rtol=0, atol=1e-12)


def independent_references(env_id, env, kwargs):
    """The references of an episode rebuilt from the trajectory library and the env's arguments."""
    robot = Puma()
    if env_id == "PumaReach-v0":
        start = env.unwrapped.data.qpos.copy()
        joint = min_duration_cubic(start, [0.096, 0.967, -1.061], robot.velocity_limits, robot.acceleration_limits)

        def task(t):
            q, qd, qdd = joint.at(t)
            jacobian = robot.jacobian(q)
            return robot.pose(q), jacobian @ qd, jacobian @ qdd + robot.jacobian_dot_qd(q, qd)

        return joint.at, task
    if REGISTRATIONS[env_id].task == "track":  # the episode's bank row, rebuilt from its numbers
        space = REGISTRATIONS[env_id].kwargs.get("space", "task")
        info = env.unwrapped.episode.info
        row = load_references(info["reference_split"], space)[info["reference_index"]].row
        primary = reference_from_row(row, space)
        if space == "task":
            return to_joint_space(primary, robot).at, primary.at
        return primary.at, to_task_space(primary, robot).at
    laps, blend = (3, 2 * math.pi / 25) if env_id == "PumaCircleBlend-v0" else (1, None)
    ring = circle((0.6, 0.35), 0.2, period=5.0, laps=kwargs.get("laps", laps), acceleration=blend)
    return to_joint_space(ring, robot).at, ring.at


def documented_layout(env_id):
    """(index, name, unit) rows of the observation table on the id's page."""
    section = environment_page(env_id).split("## Observation Space")[1].split("## Rewards")[0]
    rows = re.findall(
        r"^\s*\|\s*(\d+)\s*\|[^|]*\|\s*-Inf\s*\|\s*Inf\s*\|\s*(\w+)\s*\|\s*([^|]+?)\s*\|\s*$", section, re.M
    )
    return [(int(i), name, unit) for i, name, unit in rows]


def expected_entries(env_id, env, references):
    """Every documented observation entry, computed independently of the env's code."""
    joint_at, task_at = references
    data = env.unwrapped.data
    pose, velocity = tool_state(env)
    reference_q = joint_at(data.time)
    reference_x = task_at(data.time)
    values = {}
    for k, joint in enumerate(JOINTS):
        values[f"q_{joint}"], values[f"qd_{joint}"] = data.qpos[k], data.qvel[k]
        values[f"ref_q_{joint}"], values[f"ref_qd_{joint}"], values[f"ref_qdd_{joint}"] = (v[k] for v in reference_q)
    for k, (coordinate, suffix) in enumerate(zip(TASK, ("x", "z", "alpha"))):
        values[f"tool_{suffix}"], values[f"tool_v{suffix}"] = pose[k], velocity[k]
        values[f"ref_{coordinate}"], values[f"ref_v{suffix}"], values[f"ref_a{suffix}"] = (v[k] for v in reference_x)
    if env_id in ("PumaReach-v0", "PumaTrackJoint-v0"):  # the ids whose error is in joint space
        for k, joint in enumerate(JOINTS):
            values[f"err_{joint}"] = data.qpos[k] - reference_q[0][k]
            values[f"err_rate_{joint}"] = data.qvel[k] - reference_q[1][k]
    else:
        for k, coordinate in enumerate(TASK):
            values[f"err_{coordinate}"] = pose[k] - reference_x[0][k]
            values[f"err_rate_{coordinate}"] = velocity[k] - reference_x[1][k]
    values["time_remaining"] = env.unwrapped.episode_steps * env.unwrapped.dt - data.time
    return values


@pytest.mark.parametrize("env_id", TRACKING_IDS)
def test_the_documented_observation_table_is_the_observation(env_id):
    layout = documented_layout(env_id)
    env = make(env_id)
    assert [i for i, _, _ in layout] == list(range(env.observation_space.shape[0]))
    observation, _ = env.reset(seed=1)
    references = independent_references(env_id, env, {})
    rng = np.random.default_rng(2)
    for step in range(120):
        if step:
            observation, *_ = env.step(rng.uniform(-0.3, 0.3, 3).astype(np.float32))
        expected = expected_entries(env_id, env, references)
        for index, name, _unit in layout:
            tolerance = 1e-9 if name == "time_remaining" else 1e-10
            if name in ("tool_alpha", "err_alpha"):  # MuJoCo's site angle is wrapped into (-pi, pi]
                assert abs(math.remainder(observation[index] - expected[name], 2 * math.pi)) < tolerance
            else:
                assert observation[index] == pytest.approx(expected[name], abs=tolerance), (step, name)


def test_documented_units_match_the_quantities():
    units = {name: unit for env_id in TRACKING_IDS for _, name, unit in documented_layout(env_id)}
    assert units["q_elbow"] == "rad" and units["qd_elbow"] == "rad/s" and units["ref_qdd_wrist"] == "rad/s^2"
    assert units["tool_x"] == "m" and units["ref_az"] == "m/s^2" and units["err_x"] == "m"
    assert units["err_shoulder"] == "rad" and units["time_remaining"] == "s"


@pytest.mark.parametrize("env_id", TRACKING_IDS)
def test_reference_in_the_observation_is_the_library_value_at_data_time(env_id):
    env = make(env_id)
    env.reset(seed=7)
    joint_at, task_at = independent_references(env_id, env, {})
    for action in random_actions(50):
        observation, *_ = env.step(action)
        t = env.unwrapped.data.time
        np.testing.assert_allclose(observation[12:21], np.concatenate(joint_at(t)), rtol=0, atol=1e-12)
        np.testing.assert_allclose(observation[21:30], np.concatenate(task_at(t)), rtol=0, atol=1e-12)


# ---------------------------------------------------------------- actions
@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize(
    "bad",
    [
        np.array([np.nan, 0, 0], dtype=np.float32),
        np.array([0, np.inf, 0]),
        np.array([0, 0, -np.inf]),
        np.zeros(2),
        np.zeros((3, 1)),
        np.zeros(4),
        ["a", "b", "c"],
    ],
    ids=["nan", "inf", "-inf", "short", "column", "long", "strings"],
)
def test_bad_actions_raise_and_leave_the_env_usable(env_id, bad):
    env = make(env_id).unwrapped
    env.reset(seed=0)
    env.step(np.zeros(3))
    before = env.data.time, env.data.qpos.copy()
    with pytest.raises(ValueError, match="action must"):
        env.step(bad)
    assert env.data.time == before[0]
    np.testing.assert_array_equal(env.data.qpos, before[1])
    observation, *_ = env.step(np.zeros(3))
    assert np.all(np.isfinite(observation))


def test_out_of_range_actions_saturate_at_the_limits():
    saturated, clipped = make("PumaCircle-v0").unwrapped, make("PumaCircle-v0").unwrapped
    saturated.reset(seed=0)
    clipped.reset(seed=0)
    for _ in range(10):
        o1, *_, info = saturated.step(np.array([5.0, -3.0, 0.5]))
        o2, *_ = clipped.step(np.array([1.0, -1.0, 0.5]))
        np.testing.assert_array_equal(o1, o2)
    np.testing.assert_array_equal(info["torque"], [156.4, -89.4, 0.5 * 20.1])


# ---------------------------------------------------------------- episodes
@pytest.mark.parametrize(
    ("env_id", "steps"), [("PumaReach-v0", 929), ("PumaCircle-v0", 2500), ("PumaCircleBlend-v0", 10_000)]
)
def test_the_env_owns_its_episode_length(env_id, steps):
    # One owner: the env truncates itself; the ids carry no TimeLimit that could cut it short.
    assert gym.spec(env_id).max_episode_steps is None
    env = make(env_id)
    assert not isinstance(env, gym.wrappers.TimeLimit) and env.unwrapped.episode_steps == steps
    assert env.unwrapped.dt == pytest.approx(0.002) and env.metadata["render_fps"] == 500


def test_longer_configurations_run_to_their_end_without_extra_arguments():
    env = make("PumaCircle-v0", laps=3)  # 3 laps of 5 s: 7500 control steps
    env.reset(seed=0)
    steps, truncated = 0, False
    while not truncated:
        *_, truncated, info = env.step(np.zeros(3, dtype=np.float32))
        steps += 1
    assert steps == 7500 and info["time"] == pytest.approx(15.0)


@pytest.mark.parametrize("env_id", TRACKING_IDS)
def test_zero_action_rollout_under_gravity_does_not_diverge_and_truncates_on_time(env_id):
    env = make(env_id)
    observation, _ = env.reset(seed=0)
    steps = 0
    while True:
        observation, reward, terminated, truncated, info = env.step(np.zeros(3, dtype=np.float32))
        steps += 1
        assert not terminated and not info["diverged"]
        assert np.all(np.isfinite(observation)) and math.isfinite(reward)
        if truncated:
            break
    assert steps == env.unwrapped.episode_steps
    assert observation[-1] == pytest.approx(0.0, abs=1e-12)  # no time left
    assert info["time"] == pytest.approx(steps * 0.002)


def test_the_env_truncates_itself_when_the_task_is_longer_than_registered():
    env = make("PumaCircle-v0", laps=2)
    env.reset(seed=0)
    steps, truncated = 0, False
    while not truncated:
        *_, truncated, _ = env.step(np.zeros(3, dtype=np.float32))
        steps += 1
    assert steps == env.unwrapped.episode_steps == 5000


@pytest.mark.parametrize("env_id", TRACKING_IDS)
def test_divergence_terminates_with_a_finite_observation(env_id, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo writes its warning to MUJOCO_LOG.TXT in the working directory
    env = make(env_id).unwrapped
    env.reset(seed=0)
    last, *_ = env.step(np.zeros(3))
    env.data.qvel[:] = np.nan  # what an unstable integration leaves behind
    observation, reward, terminated, truncated, info = env.step(np.zeros(3))
    assert terminated and not truncated and info["diverged"]
    assert np.all(np.isfinite(observation)) and math.isfinite(reward)
    np.testing.assert_array_equal(observation, last)
    assert reward == pytest.approx(-(1.0 + 0.1 + 0.05))
    observation, _ = env.reset(seed=0)  # and the env recovers
    assert np.all(np.isfinite(observation))


def test_ten_thousand_random_steps_allocate_no_growing_memory():
    env = make("PumaCircle-v0")
    env.reset(seed=0)
    actions = random_actions(1000)
    for action in actions:
        env.step(action)
    tracemalloc.start()
    before = tracemalloc.take_snapshot()
    for k in range(10_000):
        env.step(actions[k % 1000])
    after = tracemalloc.take_snapshot()
    tracemalloc.stop()
    growth = sum(stat.size_diff for stat in after.compare_to(before, "filename"))
    assert growth < 64_000, growth


# ---------------------------------------------------------------- task specifics
def test_reach_reference_starts_from_the_actual_state_and_random_goals_vary():
    env = make("PumaReach-v0", goal="random")
    goals = []
    for seed in range(5):
        observation, _ = env.reset(seed=seed)
        np.testing.assert_array_equal(observation[12:15], observation[:3])  # reference starts at q
        np.testing.assert_array_equal(observation[15:18], 0.0)  # at rest (a cubic starts at full acceleration)
        goals.append(env.unwrapped.goal)
        limits = env.unwrapped.robot.joint_limits
        assert np.all(goals[-1] >= limits[:, 0] + 0.1) and np.all(goals[-1] <= limits[:, 1] - 0.1)
    assert len({tuple(g) for g in goals}) == 5
    assert env.unwrapped.episode_steps == 2038 > make("PumaReach-v0").unwrapped.episode_steps


def test_reach_success_is_reached_by_holding_the_goal():
    env = make("PumaReach-v0", reset_noise_scale=0.0).unwrapped
    env.reset(seed=0)
    goal = env.goal
    env.set_state(goal, np.zeros(3))  # put the arm on the goal at rest ...
    robot = Puma()
    for _ in range(5):  # ... and hold it with gravity compensation
        _, _, _, _, info = env.step(robot.gravity(env.data.qpos) / robot.torque_limits)
    assert info["is_success"]


def test_circle_success_requires_staying_close():
    env = make("PumaCircle-v0").unwrapped
    env.reset(seed=0)
    for _ in range(200):
        *_, info = env.step(np.zeros(3))
    assert not info["is_success"]  # the arm fell away from the circle


def test_model_mismatch_kwargs_change_the_dynamics():
    falls = {}
    for kwargs in ({}, {"friction_scale": 1.0}, {"payload": 2.0}):
        env = make("PumaCircle-v0", **kwargs).unwrapped
        env.reset(seed=0)
        for _ in range(100):
            observation, *_ = env.step(np.zeros(3))
        falls[str(kwargs)] = np.abs(observation[3:6]).sum()
    assert falls["{'friction_scale': 1.0}"] < 0.8 * falls["{}"]
    assert falls["{'payload': 2.0}"] != falls["{}"]
    env = make("PumaCircle-v0", friction_scale=1.0).unwrapped
    np.testing.assert_array_equal(env.model.dof_damping, [10, 5, 0.5])
    assert make("PumaCircle-v0", payload=2.0).unwrapped.model.body("payload").mass[0] == 2.0


def test_frame_skip_sets_the_control_period():
    env = make("PumaCircle-v0", frame_skip=4).unwrapped
    assert env.dt == pytest.approx(0.004) and env.episode_steps == 1250 and env.metadata["render_fps"] == 250


def test_circle_kwargs_shape_the_reference():
    env = make("PumaCircle-v0", radius=0.1, period=4.0, direction="clockwise")
    env.reset(seed=0)
    observation, *_ = env.step(np.zeros(3, dtype=np.float32))
    ring = circle((0.6, 0.35), 0.1, period=4.0, direction="clockwise")
    np.testing.assert_allclose(observation[21:24], ring.at(env.unwrapped.data.time).q, atol=1e-12)


# ---------------------------------------------------------------- invalid kwargs
@pytest.mark.parametrize(
    ("env_id", "kwargs", "message"),
    [
        ("PumaCircle-v0", {"frame_skip": 0}, r"frame_skip must be an integer in \[1, 20\] physics steps"),
        ("PumaCircle-v0", {"frame_skip": 2.0}, r"frame_skip must be an integer in \[1, 20\]"),
        ("PumaCircle-v0", {"friction_scale": "yes"}, r"friction_scale must be a number in \[0, 10\]"),
        ("PumaCircle-v0", {"payload": -1.0}, r"payload must be a number in \[0, 10\] kg, got -1.0"),
        ("PumaCircle-v0", {"payload": 11.0}, r"payload must be a number in \[0, 10\] kg, got 11.0"),
        ("PumaCircle-v0", {"reset_noise_scale": -0.1}, "reset_noise_scale must be a number >= 0 rad"),
        # The outside-clients issue: 1e8 used to build an episode of 3.75e10 steps and exhaust memory.
        ("PumaReach-v0", {"reset_noise_scale": 1e8}, r"reset_noise_scale must be in \[0, 0.6981\] rad for this task"),
        ("PumaCircle-v0", {"reset_noise_scale": 1.0}, r"reset_noise_scale must be in \[0, 0.6771\] rad for this task"),
        ("PumaCircle-v0", {"control_weight": math.nan}, r"control_weight must be a number in \[0, 100\]"),
        ("PumaCircle-v0", {"tracking_weight": 1e6}, r"tracking_weight must be a number in \[0, 100\]"),
        (
            "PumaCircle-v0",
            {"tracking_scale": (1.0, 0.0, 1.0)},
            r"tracking_scale must be 3 finite numbers in \(0, 100\]",
        ),
        ("PumaCircle-v0", {"render_mode": "ascii"}, "render_mode must be None or one of"),
        ("PumaCircle-v0", {"render_quality": "ultra"}, "render_quality must be one of"),
        ("PumaCircle-v0", {"width": 0}, r"width must be an integer in \[1, 4096\] px"),
        ("PumaCircle-v0", {"height": 100_000}, r"height must be an integer in \[1, 4096\] px"),
        (
            "PumaCircle-v0",
            {"camera_id": 99},
            r"camera_id must be an integer in \[-1, 0\] \(-1: the free camera; 0: 'side'\)",
        ),
        (
            "PumaCircle-v0",
            {"camera_name": "no_such_camera"},
            r"camera_name must be one of the model's cameras \['side'\]",
        ),
        ("PumaCircle-v0", {"radius": -0.2}, "radius must be > 0"),
        ("PumaCircle-v0", {"radius": 0.5}, r"leaves the workspace: the point \(x, z\) = \(1\.1000, 0\.3500\) m"),
        ("PumaCircle-v0", {"center": (0.6,)}, r"center must have shape \(2,\)"),
        ("PumaCircle-v0", {"profile": "fast"}, "profile must be one of"),
        ("PumaCircle-v0", {"acceleration": 0.1}, "acceleration applies to profile='blend' only"),
        ("PumaCircleBlend-v0", {"acceleration": -1.0}, r"acceleration must be a number in \(0, 1000\] rad/s\^2"),
        (
            "PumaCircleBlend-v0",
            {"acceleration": 1e-9},
            r"lasts 274587 s, longer than the longest episode, 600 s",
        ),
        ("PumaCircle-v0", {"laps": 0}, r"laps must be a number in \(0, 100\]"),
        ("PumaCircle-v0", {"laps": 1e9}, r"laps must be a number in \(0, 100\]"),
        ("PumaCircle-v0", {"period": 1e6}, r"period must be a number in \(0, 600\] s"),
        ("PumaCircle-v0", {"laps": 100, "period": 10.0}, r"lasts 1000 s, longer than the longest episode, 600 s"),
        ("PumaCircle-v0", {"direction": "up"}, "direction must be one of"),
        ("PumaCircle-v0", {"success_tolerance": 0.0}, r"success_tolerance must be a number in \(0, 1\] m"),
        ("PumaReach-v0", {"goal": [0.0, 5.0, 0.0]}, "must lie within the joint limits"),
        ("PumaReach-v0", {"goal": [0.0, 0.5]}, r"goal must have shape \(3,\)"),
        ("PumaReach-v0", {"goal": "dance"}, "goal must be 'random', a keyframe name"),
        ("PumaReach-v0", {"reference": "magic"}, "reference must be one of"),
        ("PumaReach-v0", {"hold_time": -1.0}, r"hold_time must be a number in \[0, 60\] s"),
        ("PumaReach-v0", {"hold_time": 1e9}, r"hold_time must be a number in \[0, 60\] s"),
        ("PumaReach-v0", {"xml_file": "/nonexistent.xml"}, "does not exist|xml_path must name"),
    ],
)
def test_invalid_kwargs_fail_at_make_with_a_clear_message(env_id, kwargs, message):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # gymnasium.make warns of an unknown render_mode before we raise
        with pytest.raises((ValueError, OSError), match=message):
            gym.make(env_id, **kwargs)


def documented_arguments(env_id):
    """{kwarg: (default, accepts)} from the Arguments tables of the id's page."""
    table = environment_page(env_id).split("## Arguments")[1]
    rows = [line.strip().strip("|").split(" | ") for line in table.splitlines() if line.strip().startswith("| `")]
    return {row[0].strip(" `"): (row[2].strip("`"), row[3]) for row in rows}


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_every_kwarg_is_documented_with_its_default(env_id):
    import inspect

    from puma_gym.registration import REGISTRATIONS
    from puma_gym.tasks import TASK_DOCS, TASKS

    documented = documented_arguments(env_id)
    registration = REGISTRATIONS[env_id]
    refused = TASK_DOCS[registration.task].refused  # stated as refused instead (the next test)
    for function in (TASKS[registration.task], puma_gym.envs.PumaEnv.__init__):
        for name, parameter in inspect.signature(function).parameters.items():
            if parameter.kind is parameter.KEYWORD_ONLY and name not in refused:
                assert name in documented, f"{name} is not in the Arguments tables of {env_id}"
                default = registration.kwargs.get(name, parameter.default)
                assert documented[name][0] == repr(default), name


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_documented_ranges_are_the_checked_ones(env_id):
    from puma_gym.envs.arguments import RANGES
    from puma_gym.registration import REGISTRATIONS
    from puma_gym.tasks.circle import RANGES as CIRCLE_RANGES
    from puma_gym.tasks.min_time import TIME_LIMIT_FACTOR_RANGE
    from puma_gym.tasks.track import RANGES as TRACK_RANGES

    documented = documented_arguments(env_id)
    task_ranges = {
        "reach": {},
        "circle": CIRCLE_RANGES,
        "min_time": {"time_limit_factor": TIME_LIMIT_FACTOR_RANGE},
        "track": TRACK_RANGES,
    }
    from puma_gym.tasks import TASK_DOCS

    refused = TASK_DOCS[REGISTRATIONS[env_id].task].refused
    ranges = {**RANGES, **task_ranges[REGISTRATIONS[env_id].task]}
    for name, interval in ranges.items():
        if name in refused:  # a common argument the task refuses: not in its table, refused with the reason
            assert name not in documented and f"`{name}` is refused on this task" in environment_page(env_id)
            with pytest.raises(ValueError, match=re.escape(refused[name])):
                gym.make(env_id, **{name: interval.high})
            continue
        assert documented[name][1] == str(interval)
        outside = interval.high + (1 if interval.integer else 0.001 * max(1.0, interval.high))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            with pytest.raises(ValueError, match=re.escape(f"{name} must be")):
                gym.make(env_id, **{name: outside})
            if name in RANGES:  # the ends of the shared ranges are accepted (the circle's combine into a duration)
                for end in (interval.high,) if interval.open_low else (interval.low, interval.high):
                    gym.make(env_id, **{name: end}).close()


# ---------------------------------------------------------------- rendering
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_rgb_array_renders_headless_with_the_reference_path(env_id):
    env = make(env_id, render_mode="rgb_array", width=320, height=240)
    env.reset(seed=0)
    env.step(np.zeros(3, dtype=np.float32))
    frame = env.render()
    assert frame.shape == (240, 320, 3) and frame.dtype == np.uint8
    blue = (frame[:, :, 2] > 200) & (frame[:, :, 0] < 120) & (frame[:, :, 1] > 80)
    green = (frame[:, :, 1] > 180) & (frame[:, :, 0] < 80) & (frame[:, :, 2] < 120)
    assert blue.sum() > 20 and green.sum() > 5  # the path dots and the target marker
    env.close()


def test_depth_array_renders_headless():
    env = make("PumaCircle-v0", render_mode="depth_array", width=160, height=120)
    env.reset(seed=0)
    depth = env.render()
    assert depth.shape == (120, 160) and depth.dtype == np.float32 and np.ptp(depth) > 0
    env.close()


@pytest.mark.parametrize("quality", ["fast", "pretty"])
def test_a_frame_is_a_function_of_the_state_first_frame_included(quality):
    # The infinite floor plane made the very first frame differ from later ones (47 of 12288 values).
    env = make("PumaCircle-v0", render_mode="rgb_array", width=64, height=64, render_quality=quality)
    env.reset(seed=0)
    first, second = env.render(), env.render()
    np.testing.assert_array_equal(first, second)
    for _ in range(5):
        env.step(np.full(3, 0.3, dtype=np.float32))
    moved = env.render()
    assert np.any(moved != first)
    env.reset(seed=0)
    np.testing.assert_array_equal(env.render(), first)
    env.close()


def test_check_environments_match_with_rendering():
    from gymnasium.utils.env_match import check_environments_match

    envs = [
        make("PumaCircle-v0", render_mode="rgb_array", width=64, height=64, render_quality="pretty") for _ in range(2)
    ]
    check_environments_match(*envs, num_steps=5, seed=3)
    for env in envs:
        env.close()


def test_closing_one_env_leaves_the_frames_of_another_intact():
    # Under EGL, Gymnasium's renderer makes its context current once; closing another env's
    # renderer released it and blanked every later frame.
    a, b = (make("PumaCircle-v0", render_mode="rgb_array", width=64, height=64) for _ in range(2))
    for env in (a, b):
        env.reset(seed=0)
    before = b.render()
    a.render()
    a.close()
    after = b.render()
    np.testing.assert_array_equal(after, before)
    assert after.std() > 10  # a scene, not a blank frame
    b.close()


def test_fast_and_pretty_quality_render_the_same_scene():
    frames = {}
    for quality in ("fast", "pretty"):
        env = make("PumaCircle-v0", render_mode="rgb_array", width=96, height=96, render_quality=quality)
        env.reset(seed=0)
        frames[quality] = env.render().astype(float)
        env.close()
    # Shadows, reflections and antialiasing change a minority of pixels, not the picture.
    changed = np.abs(frames["fast"] - frames["pretty"]).max(axis=2) > 40
    assert 0 < changed.mean() < 0.2


def test_cameras_by_id_and_name():
    by_name = make("PumaCircle-v0", render_mode="rgb_array", width=64, height=64, camera_name="side")
    by_id = make("PumaCircle-v0", render_mode="rgb_array", width=64, height=64, camera_id=0)
    free = make("PumaCircle-v0", render_mode="rgb_array", width=64, height=64, camera_id=-1)
    frames = []
    for env in (by_name, by_id, free):
        env.reset(seed=0)
        frames.append(env.render())
        env.close()
    np.testing.assert_array_equal(frames[0], frames[1])
    assert np.any(frames[2] != frames[0])


# ---------------------------------------------------------------- other model files
def test_a_relative_xml_file_is_found_from_the_working_directory(monkeypatch):
    from puma_gym.models import MODELS_DIR

    monkeypatch.chdir(MODELS_DIR.parent)
    env = gym.make("PumaCircle-v0", xml_file="models/scene.xml")
    assert env.unwrapped.xml_file == str(MODELS_DIR / "scene.xml")
    env.reset(seed=0)


def test_geared_motors_get_the_same_torques(tmp_path):
    from puma_gym.models import ROBOT_XML

    text = ROBOT_XML.read_text().replace('<motor gear="1"/>', '<motor gear="2"/>')
    for old, new in (("156.4", "78.2"), ("89.4", "44.7"), ("20.1", "10.05")):
        text = text.replace(f'ctrlrange="-{old} {old}"', f'ctrlrange="-{new} {new}"')
    path = tmp_path / "geared.xml"
    path.write_text(text)
    env = gym.make("PumaCircle-v0", xml_file=str(path)).unwrapped
    np.testing.assert_allclose(env.robot.torque_limits, [156.4, 89.4, 20.1])
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([0.5, -0.5, 1.0]))
    np.testing.assert_allclose(env.data.qfrc_actuator, [78.2, -44.7, 20.1])  # the joint torques (gear x force)
    np.testing.assert_allclose(info["torque"], env.data.qfrc_actuator)


def test_envs_work_without_docstrings():
    code = "import gymnasium as gym, puma_gym; env = gym.make('PumaCircle-v0'); env.reset(seed=0)"
    import subprocess
    import sys

    result = subprocess.run([sys.executable, "-OO", "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr


@pytest.mark.parametrize("env_id", puma_gym.ENV_IDS)
def test_stepping_before_reset_names_reset_on_every_face_of_the_env(env_id):
    wrapped = gym.make(env_id)
    raw = wrapped.unwrapped
    copies = {"raw": raw, "deepcopy": copy.deepcopy(raw), "pickled": pickle.loads(pickle.dumps(raw))}
    with pytest.raises(ResetNeeded, match=r"reset\(\)"):  # Gymnasium's OrderEnforcing
        wrapped.step(np.zeros(3))
    for name, env in copies.items():
        with pytest.raises(ResetNeeded, match=r"call reset\(\) before step\(\)"):
            env.step(np.zeros(3))
        env.reset(seed=0)  # and the env is usable afterwards
        observation, *_ = env.step(np.zeros(3))
        assert observation.shape == env.observation_space.shape, name
    # A copy (EzPickle rebuilds the env from its arguments) is a new env, even of one that was reset.
    raw.reset(seed=1)
    with pytest.raises(ResetNeeded, match=r"call reset\(\)"):
        copy.deepcopy(raw).step(np.zeros(3))


def test_random_goal_before_the_first_reset_is_explained():
    env = gym.make("PumaReach-v0", goal="random").unwrapped
    with pytest.raises(ResetNeeded, match=r"call reset\(\)"):
        _ = env.goal


# ---------------------------------------------------------------- model mismatch and sensing kwargs
def test_friction_scale_multiplies_mujocos_friction_parameters():
    viscous, coulomb = np.array([10.0, 5.0, 0.5]), np.array([2.5, 1.2, 0.1])  # docs/robot.md
    for kwargs, scale in (({}, 0.0), ({"friction_scale": 1.0}, 1.0), ({"friction_scale": 2.5}, 2.5)):
        model = make("PumaCircle-v0", **kwargs).unwrapped.model
        np.testing.assert_allclose(model.dof_damping, scale * viscous, rtol=0, atol=1e-12)
        np.testing.assert_allclose(model.dof_frictionloss, scale * coulomb, rtol=0, atol=1e-12)
    with pytest.raises(TypeError, match="friction"):  # one word for friction: the old flag is gone
        make("PumaCircle-v0", friction=True)


@pytest.mark.heavy
def test_observation_noise_is_seeded_gaussian_on_what_the_policy_sees_only():
    sigma = 1e-3
    noisy, clean = make("PumaCircle-v0", observation_noise=sigma), make("PumaCircle-v0")
    for env in (noisy, clean):
        env.reset(seed=5)
    actions = random_actions(3000, seed=1) * 0.2
    deviations, robot = [], Puma()
    for action in actions:
        observation, *_ = noisy.step(action)
        clean.step(action)
        true_q, true_qd = noisy.unwrapped.data.qpos, noisy.unwrapped.data.qvel
        np.testing.assert_array_equal(true_q, clean.unwrapped.data.qpos)  # the state is not touched
        deviations.append(np.concatenate([observation[:3] - true_q, observation[3:6] - true_qd]))
        # What follows from q is computed from the noisy q: the pose is the robot's pose of it.
        np.testing.assert_allclose(observation[6:9], robot.pose(observation[:3]), rtol=0, atol=1e-12)
    deviations = np.array(deviations)
    assert np.abs(deviations.mean(axis=0)).max() < 4 * sigma / np.sqrt(len(deviations))
    np.testing.assert_allclose(deviations.std(axis=0), sigma, rtol=0.06)
    first, second, other = (make("PumaCircle-v0", observation_noise=sigma) for _ in range(3))
    observations = [env.reset(seed=seed)[0] for env, seed in ((first, 5), (second, 5), (other, 6))]
    np.testing.assert_array_equal(observations[0], observations[1])  # the same seed, the same noise
    assert not np.array_equal(observations[0], observations[2])


def test_action_delay_shifts_the_applied_torque_by_exactly_k_steps():
    k = 3
    env = make("PumaReach-v0", action_delay=k).unwrapped
    env.reset(seed=0)
    actions = random_actions(20, seed=2)
    torques = [env.step(a)[4]["torque"] for a in actions]
    limits = np.array([156.4, 89.4, 20.1])
    for t, torque in enumerate(torques):
        expected = np.zeros(3) if t < k else actions[t - k].astype(np.float64) * limits
        np.testing.assert_allclose(torque, expected, rtol=0, atol=1e-12)
    np.testing.assert_allclose(env.data.qfrc_actuator, torques[-1], rtol=0, atol=1e-9)  # what MuJoCo applied
    env.reset(seed=0)
    assert np.array_equal(env.step(actions[0])[4]["torque"], np.zeros(3))  # a reset empties the queue


def test_weaker_motors_saturate_at_the_scaled_limits():
    env = make("PumaCircle-v0", torque_limit_scale=0.25)
    env.reset(seed=0)
    *_, info = env.step(np.array([1.0, -0.1, -0.9], dtype=np.float32))
    np.testing.assert_allclose(info["torque"], [0.25 * 156.4, -0.1 * 89.4, -0.25 * 20.1], rtol=1e-6)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"friction_scale": -1.0}, r"friction_scale must be a number in \[0, 10\]"),
        ({"observation_noise": math.nan}, r"observation_noise must be a number in \[0, 0.1\]"),
        ({"observation_noise": -1e-3}, r"observation_noise must be a number in \[0, 0.1\]"),
        ({"action_delay": 1.5}, r"action_delay must be an integer in \[0, 50\] control steps"),
        ({"action_delay": -1}, r"action_delay must be an integer in \[0, 50\]"),
        ({"torque_limit_scale": 0.0}, r"torque_limit_scale must be a number in \(0, 1\]"),
    ],
)
def test_bad_mismatch_kwargs_name_the_kwarg(kwargs, message):
    with pytest.raises(ValueError, match=message):
        make("PumaCircle-v0", **kwargs)
