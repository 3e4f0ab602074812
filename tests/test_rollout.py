"""The recording loop that run_episode and run_batch share: one env, or a vector env's arms."""

import math

import gymnasium as gym
import numpy as np
import pytest

import puma_gym  # noqa: F401  (registers the ids)
from puma_gym import Puma
from puma_gym.baselines import make_policy
from puma_gym.rollout import _episodes, _record, episode_length, run_episode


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
