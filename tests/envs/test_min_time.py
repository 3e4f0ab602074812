"""PumaReachMinTime-v0's own contracts: the optimum, the goal observation, the reward, the end of an episode.

The API contracts it shares with the other ids (checkers, determinism, pickling, bad actions,
rendering, documented kwargs) are in test_env.py, parametrised over every id.
"""

import math
import re
import warnings

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import puma_gym  # noqa: F401  (registers the ids)
from puma_gym import Puma
from puma_gym.envs.docs import environment_page
from puma_gym.planning import min_time_point_to_point

ENV_ID = "PumaReachMinTime-v0"
HOME, READY = np.zeros(3), np.array([0.096, 0.967, -1.061])
DT = 0.002
WINDOW = 0.1  # s, the default settle window
WINDOW_STEPS = round(WINDOW / DT)


def optimum(start, goal, margin=1.0):
    """The planner called directly, as a user would: rest to rest, torque limits times margin, no velocity limits."""
    plan = min_time_point_to_point(Puma(), start, goal, torque_margin=margin, velocity_limits=False)
    assert plan.success
    return plan.duration


def holding_action(env, q):
    """The normalised torque that holds the nominal arm at rest at q (gravity), from MuJoCo's inverse dynamics."""
    model = env.unwrapped.model
    data = mujoco.MjData(model)
    data.qpos[:] = q
    mujoco.mj_inverse(model, data)
    return (data.qfrc_inverse / env.unwrapped.robot.torque_limits).astype(np.float32)


def test_optimal_time_is_the_planners_minimum_time_for_the_episodes_start_and_goal():
    env = gym.make(ENV_ID)
    _, info = env.reset(seed=0)
    assert info["plan_status"] == "SOLVED"
    assert info["optimal_time"] == optimum(HOME, READY)
    assert 0.24 < info["optimal_time"] < 0.26  # without the generators' velocity limits: 0.25 s against 0.51 s
    assert info["nominal_optimal_time"] == info["optimal_time"]  # the nominal plant is the nominal model
    # The plant's own optimum: weaker motors, a payload, friction each change it; the nominal one stays.
    weak = gym.make(ENV_ID, torque_limit_scale=0.8)
    assert weak.reset(seed=0)[1]["optimal_time"] == optimum(HOME, READY, 0.8) > info["optimal_time"]
    loaded = gym.make(ENV_ID, payload=2.0)
    _, loaded_info = loaded.reset(seed=0)
    heavy = min_time_point_to_point(loaded.unwrapped.robot, HOME, READY, torque_margin=1.0, velocity_limits=False)
    assert loaded_info["optimal_time"] == heavy.duration > info["optimal_time"]  # the payload's arm, slower
    _, rough = gym.make(ENV_ID, friction_scale=1.0).reset(seed=0)
    rubbing = min_time_point_to_point(Puma(), HOME, READY, torque_margin=1.0, velocity_limits=False, friction_scale=1.0)
    assert rough["optimal_time"] == rubbing.duration != info["optimal_time"]
    for other in (loaded_info, rough):
        assert other["nominal_optimal_time"] == info["optimal_time"]


def test_random_goals_and_noisy_starts_get_their_own_optimum():
    env = gym.make(ENV_ID, goal="random", reset_noise_scale=0.01)
    robot = Puma()
    limits = robot.joint_limits
    goals = []
    for seed in range(3):
        _, info = env.reset(seed=seed)
        start, goal = env.unwrapped.episode.start, env.unwrapped.goal
        assert np.all(goal >= limits[:, 0] + 0.1) and np.all(goal <= limits[:, 1] - 0.1)
        assert np.all(np.abs(robot.gravity(goal)) <= 0.9 * robot.torque_limits)
        assert info["optimal_time"] == optimum(start, goal)
        assert env.unwrapped.episode_steps == math.ceil((3 * info["optimal_time"] + WINDOW) / DT - 1e-9)
        goals.append(goal)
    assert len({tuple(g) for g in goals}) == 3
    env.reset(seed=1)
    np.testing.assert_array_equal(env.unwrapped.goal, goals[1])  # the seed fixes the goal


def test_deterministic_resets_solve_once():
    from puma_gym.planning.references import _min_time_motion

    env = gym.make(ENV_ID, goal=[0.3, 0.5, -0.4])
    env.reset(seed=0)
    before = _min_time_motion.cache_info()
    for seed in range(1, 5):
        env.reset(seed=seed)
    after = _min_time_motion.cache_info()
    assert after.misses == before.misses and after.hits == before.hits + 4


def documented_layout():
    section = environment_page(ENV_ID).split("### Observation Space")[1].split("### Rewards")[0]
    rows = re.findall(r"^\|\s*(\d+)\s*\|[^|]*\|\s*-Inf\s*\|\s*Inf\s*\|\s*(\w+)\s*\|\s*([^|]+?)\s*\|$", section, re.M)
    return [(int(i), name) for i, name, _ in rows]


def test_the_documented_observation_table_is_the_observation():
    layout = documented_layout()
    env = gym.make(ENV_ID, goal="random", reset_noise_scale=0.01)
    assert [i for i, _ in layout] == list(range(16)) and env.observation_space.shape == (16,)
    observation, _ = env.reset(seed=3)
    model, data = env.unwrapped.model, env.unwrapped.data
    goal, robot, site = env.unwrapped.goal, Puma(), model.site("tool").id
    rng = np.random.default_rng(0)
    for step in range(60):
        if step:
            observation, *_ = env.step(rng.uniform(-0.3, 0.3, 3).astype(np.float32))
        x, _, z = data.site_xpos[site]
        rotation = data.site_xmat[site].reshape(3, 3)
        goal_pose = robot.pose(goal)
        expected = {"time_elapsed": data.time, "tool_x": x, "tool_z": z}
        expected["tool_alpha"] = math.atan2(rotation[0, 2], rotation[0, 0])
        for k, joint in enumerate(("shoulder", "elbow", "wrist")):
            expected[f"q_{joint}"], expected[f"qd_{joint}"], expected[f"goal_q_{joint}"] = (
                data.qpos[k],
                data.qvel[k],
                goal[k],
            )
        for k, name in enumerate(("goal_x", "goal_z", "goal_alpha")):
            expected[name] = goal_pose[k]
        for index, name in layout:
            if name == "tool_alpha":  # MuJoCo's site angle is wrapped into (-pi, pi]
                assert abs(math.remainder(observation[index] - expected[name], 2 * math.pi)) < 1e-10
            else:
                assert observation[index] == pytest.approx(expected[name], abs=1e-10), (step, name)


def hold_at_the_goal(env, steps):
    """Put the arm at the goal at rest and hold it there for ``steps`` steps; the step results."""
    env.unwrapped.set_state(READY, np.zeros(3))
    hold = holding_action(env, READY)
    return [env.step(hold) for _ in range(steps)]


def test_arrival_counts_once_the_arm_stayed_in_the_band_for_the_window():
    env = gym.make(ENV_ID)
    _, info = env.reset(seed=0)
    results = hold_at_the_goal(env, WINDOW_STEPS + 1)
    # In the band from the first step on (at 2 ms): it must stay there 0.1 s more, 50 steps.
    assert not any(r[2] or r[3] or r[4]["is_success"] for r in results[:-1])
    *_, terminated, truncated, info = results[-1]
    assert terminated and not truncated and info["is_success"]
    assert info["time_to_goal"] == pytest.approx(DT, abs=1e-15)  # when the stay began, not when it was proven
    assert info["optimality_gap"] == pytest.approx(DT / info["optimal_time"] - 1.0, abs=1e-12)
    # -dt a step, and the window's steps refunded at the end: the return is -time_to_goal.
    assert [r[4]["reward_time"] for r in results] == [-DT] * len(results)
    assert info["reward_settle"] == pytest.approx(WINDOW_STEPS * DT, abs=1e-12)
    assert sum(r[1] for r in results) == pytest.approx(-info["time_to_goal"], abs=1e-12)


def test_a_pass_through_the_band_is_no_arrival():
    """A scripted policy that sweeps through the goal band and out again, and one that enters it and
    drifts out within the window: neither succeeds; their episodes run to the time limit."""
    for leave_after in (1, WINDOW_STEPS - 5):  # a sweep through, and a stay cut short
        env = gym.make(ENV_ID)
        env.reset(seed=0)
        results = hold_at_the_goal(env, leave_after)
        push = np.array([1.0, 1.0, 1.0], dtype=np.float32)  # full torque: out of the band at once
        while not (results[-1][2] or results[-1][3]):
            results.append(env.step(push))
        _, _, terminated, truncated, info = results[-1]
        assert truncated and not terminated and not info["is_success"], leave_after
        assert not any(r[4]["is_success"] for r in results)
        assert info["time_to_goal"] == math.inf
        assert sum(r[1] for r in results) == pytest.approx(-env.unwrapped.episode_steps * DT, abs=1e-12)


def test_a_policy_that_stays_is_scored_at_its_entry_time():
    """time_optimal arrives and stays: its time to the goal is the first step of its final stay in the
    band, read off its own trajectory, and its return is minus that time."""
    from puma_gym.baselines import make_policy

    env = gym.make(ENV_ID)
    policy = make_policy("time_optimal", env)
    observation, info = env.reset(seed=0)
    inside, total, k = [], 0.0, 0
    while True:
        action, _ = policy.predict(observation, episode_start=np.array([k == 0]))
        observation, reward, terminated, truncated, info = env.step(action)
        q, qd, goal = observation[0:3], observation[3:6], observation[6:9]
        inside.append(np.max(np.abs(q - goal)) <= 0.005 and np.max(np.abs(qd)) <= 0.05)
        total, k = total + reward, k + 1
        if terminated or truncated:
            break
    assert terminated and info["is_success"] and all(inside[-WINDOW_STEPS - 1 :])
    entry = len(inside) - next(i for i, flag in enumerate(reversed(inside)) if not flag)  # first step of the stay
    assert info["time_to_goal"] == pytest.approx((entry + 1) * DT, abs=1e-12)
    assert total == pytest.approx(-info["time_to_goal"], abs=1e-12)


def test_a_zero_window_arrives_on_the_first_step_in_the_band():
    env = gym.make(ENV_ID, settle_window=0.0)
    env.reset(seed=0)
    (_, reward, terminated, _, info), *_ = hold_at_the_goal(env, 1)
    assert terminated and info["is_success"] and info["time_to_goal"] == pytest.approx(DT, abs=1e-15)
    assert reward == pytest.approx(-DT, abs=1e-15) and info["reward_settle"] == pytest.approx(0.0, abs=1e-15)


def test_an_arm_that_never_arrives_is_truncated_at_three_times_the_optimum_and_the_window():
    env = gym.make(ENV_ID)
    _, info = env.reset(seed=0)
    limit = math.ceil((3 * info["optimal_time"] + WINDOW) / DT - 1e-9)
    assert env.unwrapped.episode_steps == limit
    total, steps = 0.0, 0
    while True:
        _, reward, terminated, truncated, info = env.step(np.zeros(3, dtype=np.float32))
        total, steps = total + reward, steps + 1
        assert "time_to_goal" in info or not (terminated or truncated)
        if terminated or truncated:
            break
    assert truncated and not terminated and steps == limit and not info["is_success"]
    assert total == pytest.approx(-limit * DT, abs=1e-12)
    assert info["time_to_goal"] == math.inf and info["optimality_gap"] == math.inf


def test_divergence_costs_the_rest_of_the_clock(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo writes its warning to MUJOCO_LOG.TXT in the working directory
    env = gym.make(ENV_ID).unwrapped
    env.reset(seed=0)
    last, *_ = env.step(np.zeros(3))
    env.data.qvel[:] = np.nan
    observation, reward, terminated, truncated, info = env.step(np.zeros(3))
    assert terminated and not truncated and info["diverged"] and not info["is_success"]
    np.testing.assert_array_equal(observation, last)
    assert reward == pytest.approx(-DT * (env.episode_steps - 1))
    assert info["time_to_goal"] == math.inf


def test_a_goal_the_motors_cannot_reach_is_refused_not_scored_against_an_optimum_of_0():
    # At 20 % of the torque limits (31.3 N m) the shoulder cannot even hold the arm at home (41.0 N m):
    # no plan, and no episode: holding still would score a perfect gap against an optimum of 0.
    # (tests/tasks/test_min_time_plans.py has the redraws of random episodes.)
    env = gym.make(ENV_ID, torque_limit_scale=0.2)
    refusal = r"from the start \[0.0, 0.0, 0.0\] rad to the goal \[0.096, 0.967, -1.061\] rad.*INFEASIBLE"
    with pytest.raises(ValueError, match=refusal):
        env.reset(seed=0)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"goal": [0.0, 0.0, 9.0]}, "goal"),
        ({"goal": "stretched"}, "goal must be 'random', a keyframe name"),
        ({"time_limit_factor": 1.0}, re.escape("time_limit_factor must be a number in (1, 10]")),
        ({"time_limit_factor": 11}, re.escape("time_limit_factor must be a number in (1, 10]")),
        ({"reset_noise_scale": 5.0}, "reset_noise_scale must be in"),
        ({"laps": 3}, "laps"),
        ({"settle_window": -0.1}, re.escape("settle_window must be a number in [0, 1] s")),
        ({"settle_window": 2.0}, re.escape("settle_window must be a number in [0, 1] s")),
    ],
)
def test_bad_arguments_name_the_argument(kwargs, message):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises((ValueError, TypeError), match=message):
            gym.make(ENV_ID, **kwargs)


def test_random_goal_episodes_are_deterministic_per_seed():
    actions = np.random.default_rng(0).uniform(-1, 1, size=(80, 3)).astype(np.float32)
    traces = []
    for _ in range(2):
        env = gym.make(ENV_ID, goal="random", reset_noise_scale=0.01)
        observation, info = env.reset(seed=11)
        trace = [observation, info["optimal_time"]]
        for action in actions:
            observation, reward, terminated, truncated, info = env.step(action)
            trace += [observation, reward, terminated, truncated]
            if terminated or truncated:
                break
        traces.append(trace)
    for first, second in zip(*traces):
        np.testing.assert_array_equal(first, second)
