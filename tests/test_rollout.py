"""The recording loop that run_spec and run_specs share: one env, or a vector env's arms, each with its own reset."""

import dataclasses
import math

import gymnasium as gym
import numpy as np
import pytest

import puma_gym  # noqa: F401  (registers the ids)
from puma_gym import Puma
from puma_gym.baselines import make_policy
from puma_gym.evaluation.protocols import bank_episode
from puma_gym.rollout import _episodes, _record, episode_length, run_episode, run_spec, run_specs


def test_the_loop_over_arms_that_end_at_different_steps_gives_each_arms_own_episode():
    # No native vector env runs the minimum-time task yet: Gymnasium's sync vector env of two arms
    # with random goals, whose episodes end (on arrival) at different steps and whose infos carry
    # optimal_time and time_to_goal only for some arms (masked), through the same loop.
    seeds, kwargs = [0, 1], {"goal": "random"}
    venv = gym.make_vec("PumaReachMinTime-v0", num_envs=2, vectorization_mode="sync", **kwargs)
    env = gym.make("PumaReachMinTime-v0", **kwargs)
    policy = make_policy("computed_torque_fastest_cubic", env)
    limits, dt, steps = env.unwrapped.robot.torque_limits, env.unwrapped.dt, episode_length(env, None)
    observations, reset_info = venv.reset(seed=seeds)
    recording = _record(venv.step, observations, policy, steps, limits, "joint_error")
    optimal = np.where(reset_info["_optimal_time"], reset_info["optimal_time"], np.nan)
    nominal = np.where(reset_info["_nominal_optimal_time"], reset_info["nominal_optimal_time"], np.nan)
    batched = _episodes(recording, "PumaReachMinTime-v0", "nominal", "computed_torque_fastest_cubic", seeds, dt,
                        limits, optimal, nominal, observations)  # fmt: skip
    alone = [run_episode("PumaReachMinTime-v0", "computed_torque_fastest_cubic", s, env_kwargs=kwargs) for s in seeds]
    assert len(alone[0].time) != len(alone[1].time)  # the arms' episodes end at different steps
    for episode, reference in zip(batched, alone):
        assert episode.success and math.isfinite(episode.time_to_goal)
        assert episode.time_to_goal == reference.time_to_goal and episode.optimal_time == reference.optimal_time
        assert episode.nominal_optimal_time == reference.nominal_optimal_time is not None
        names = ("time", "q", "q_reference", "x", "x_reference", "demanded_torque", "applied_torque", "error", "start")
        for name in names:
            np.testing.assert_array_equal(getattr(episode, name), getattr(reference, name), err_msg=name)


def test_an_episode_cut_before_it_arrives_has_not_arrived():
    episode = run_episode("PumaReachMinTime-v0", "time_optimal", 0, max_steps=20)
    assert len(episode.time) == 20 and not episode.success
    assert episode.time_to_goal == math.inf and episode.optimality_gap == math.inf and episode.optimal_time > 0
    tracking = run_episode("PumaReach-v0", "joint_pd", 0, max_steps=20)
    assert tracking.time_to_goal is None and tracking.optimal_time is None and tracking.optimality_gap is None


@pytest.mark.parametrize(("task", "policy"), [("PumaReachMinTime-v0", "time_optimal"), ("PumaCircle-v0", "osc")])
def test_an_episode_records_the_tool_pose_of_its_joint_angles_and_the_start_of_the_reset(task, policy):
    # Each task's observation has its own layout (the minimum-time one observes the goal where a
    # tracking task has the tool pose): the recorded x must be the pose of the recorded q.
    episode = run_episode(task, policy, 0, max_steps=30)
    robot = Puma()
    np.testing.assert_allclose(episode.x, [robot.pose(q) for q in episode.q], atol=1e-9)
    env = gym.make(task)
    observation, _ = env.reset(seed=0)
    np.testing.assert_array_equal(episode.start, env.unwrapped.data.qpos[:3])
    np.testing.assert_array_equal(episode.start, observation[:3])
    env.close()


@pytest.mark.parametrize(
    ("task", "policy", "split", "indices"),
    [("PumaTrack-v0", "osc", "test", [5, 0, 200]), ("PumaReachMinTime-v0", "time_optimal", "validation", [3, 1])],
)
def test_a_batch_gives_each_arm_its_own_bank_episode(task, policy, split, indices):
    # Each arm reset with its own options (a reference index, a goal pair): the episodes one by one.
    specs = [bank_episode(task, "friction", split, k) for k in indices]
    if task == "PumaTrack-v0":
        specs = [dataclasses.replace(s, max_steps=150) for s in specs]
    batched = run_specs(specs, policy)
    for spec, episode in zip(specs, batched):
        alone = run_spec(spec, policy)
        assert episode.index == alone.index == spec.index and len(episode.time) == len(alone.time)
        for name in ("q", "q_reference", "x_reference", "demanded_torque", "error", "start"):
            np.testing.assert_allclose(getattr(episode, name), getattr(alone, name), rtol=0, atol=1e-9, err_msg=name)
        assert episode.time_to_goal == alone.time_to_goal and episode.optimal_time == alone.optimal_time
        assert episode.saturated_steps == alone.saturated_steps
        assert episode.joint_limit_steps == alone.joint_limit_steps
    assert not np.allclose(batched[0].q_reference[0], batched[1].q_reference[0])  # different episodes


def test_an_episode_counts_its_saturated_and_joint_limit_steps():
    episode = run_episode("PumaReachMinTime-v0", "time_optimal", 0)
    demanded = np.abs(episode.demanded_torque) > episode.torque_limits * (1 + 1e-9)
    assert episode.saturated_steps == int(demanded.any(axis=1).sum())
    low, high = episode.joint_limits[:, 0], episode.joint_limits[:, 1]
    near = (episode.q <= low + 1e-3) | (episode.q >= high - 1e-3)
    assert episode.joint_limit_steps == int(near.any(axis=1).sum())
    # A made-up path that sits on the elbow's upper limit for 3 steps.
    q = np.zeros((5, 3))
    q[1:4, 1] = episode.joint_limits[1, 1] - 5e-4
    assert dataclasses.replace(episode, q=q, time=episode.time[:5]).joint_limit_steps == 3
