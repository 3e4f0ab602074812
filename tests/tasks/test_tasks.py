"""Tasks as data: the built-in tasks, their references, rules and lengths, and a task of one's own in PumaEnv."""

import dataclasses
import math

import gymnasium as gym
import numpy as np
import pytest

import puma_gym  # noqa: F401  (registers the envs)
from puma_gym import Puma
from puma_gym.envs import PumaEnv
from puma_gym.formulas import MATH, NUMPY
from puma_gym.models import keyframes
from puma_gym.tasks import TASKS, EpisodeReferences, ReachAndHold, StayWithin, Task, TaskContext
from puma_gym.trajectories import JOINT, TASK, circle, cubic, min_duration_cubic, to_joint_space
from puma_gym.trajectories.task_space import to_task_space

DT = 0.002


@pytest.fixture(scope="module")
def context():
    return TaskContext(Puma(), DT, keyframes())


def test_circle_task_is_the_seed_circle_through_ik(context):
    task = TASKS["circle"](context)
    assert task.name == "circle" and task.error_space is TASK and task.steps == 2500
    episode = task.reset(np.random.default_rng(0))
    ring = circle((0.6, 0.35), 0.2, period=5.0)
    joint = to_joint_space(ring, Puma())
    for t in np.linspace(0.0, 5.2, 27):
        joint_values, task_values = episode.values_at(float(t))
        for ours, theirs in zip(task_values, ring.at(float(t))):
            np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-12)
        for ours, theirs in zip(joint_values, joint.at(float(t))):
            np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(episode.start, joint.start)  # no noise by default
    assert episode.goal is None and task.seed_independent


def test_the_blend_id_is_the_circle_task_with_three_laps():
    blend = gym.make("PumaCircleBlend-v0").unwrapped
    same = PumaEnv("circle", laps=3, profile="blend")
    assert type(blend) is PumaEnv and blend.task.steps == same.task.steps == 10_000
    for env in (blend, same):
        env.reset(seed=0)
    for t in (0.0, 2.5, 10.0, 19.9):
        assert blend.episode.values_at(t) == same.episode.values_at(t)


def test_reach_task_draws_the_goal_then_the_start_noise(context):
    task = TASKS["reach"](context, goal="random", reset_noise_scale=0.02)
    assert task.name == "reach" and task.error_space is JOINT and not task.seed_independent
    episode = task.reset(np.random.default_rng(5))
    rng = np.random.default_rng(5)
    limits = Puma().joint_limits
    goal = rng.uniform(limits[:, 0] + 0.1, limits[:, 1] - 0.1)
    start = np.zeros(3) + rng.uniform(-0.02, 0.02, 3)
    np.testing.assert_array_equal(episode.goal, goal)
    np.testing.assert_array_equal(episode.start, start)
    reference = min_duration_cubic(start, goal, Puma().velocity_limits, Puma().acceleration_limits)
    assert episode.joint_reference.duration == pytest.approx(reference.duration, abs=1e-12)
    assert task.steps * DT >= reference.duration + 1.0  # the longest reference plus the hold


def test_to_task_space_is_the_tool_along_the_joint_reference():
    robot = Puma()
    joint = cubic(np.zeros(3), np.array([0.096, 0.967, -1.061]), 0.9)
    tool = to_task_space(joint, robot)
    assert tool.space is TASK and tool.duration == joint.duration
    h = 1e-6
    for t in np.linspace(0.05, 0.85, 9):
        point = tool.at(float(t))
        np.testing.assert_allclose(point.q, robot.pose(joint.at(float(t)).q), rtol=0, atol=1e-12)
        # velocity and acceleration against central differences of the pose
        ahead, behind = tool.at(float(t) + h), tool.at(float(t) - h)
        np.testing.assert_allclose(point.qd, (ahead.q - behind.q) / (2 * h), rtol=0, atol=1e-7)
        np.testing.assert_allclose(point.qdd, (ahead.qd - behind.qd) / (2 * h), rtol=0, atol=1e-6)
    many = tool.at(np.linspace(0.0, 1.2, 13))
    for k, t in enumerate(np.linspace(0.0, 1.2, 13)):
        np.testing.assert_allclose(many.q[k], tool.at(float(t)).q, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(tool.at(2.0).qd, 0.0)  # holds at rest after the end


def test_success_rules():
    stay = StayWithin(tolerance=0.005, settle_time=0.2)
    memory = stay.initial()
    success, memory = stay.update(memory, 0.1, [0.05, 0.0, 0.0], None, None, None, MATH)
    assert success and memory == 0.0  # before the settling time errors do not count
    success, memory = stay.update(memory, 0.3, [0.003, 0.004, 1.0], None, None, None, MATH)
    assert success and memory == pytest.approx(0.005)
    success, memory = stay.update(memory, 0.4, [0.0, 0.0, 0.0], None, None, None, MATH)
    assert success  # the worst error so far, 5 mm, is within
    success, _ = stay.update(memory, 0.5, [0.006, 0.0, 0.0], None, None, None, MATH)
    assert not success
    hold = ReachAndHold(position_tolerance=0.01, velocity_tolerance=0.05)
    assert hold.update(0.0, 1.0, None, [0.0, 0.0, 0.009], [0.0, 0.04, 0.0], [0.0, 0.0, 0.0], MATH)[0]
    assert not hold.update(0.0, 1.0, None, [0.0, 0.0, 0.011], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], MATH)[0]
    assert not hold.update(0.0, 1.0, None, [0.0, 0.0, 0.0], [0.0, 0.06, 0.0], [0.0, 0.0, 0.0], MATH)[0]


@pytest.mark.parametrize("rule", [StayWithin(0.005, 0.2), ReachAndHold(0.01, 0.05)])
def test_success_rules_give_a_batch_what_they_give_each_arm(rule):
    """One implementation over two backends: n arms at once equal n single updates, step after step."""
    rng = np.random.default_rng(3)
    n, goal = 16, rng.uniform(-0.01, 0.01, (16, 3))
    memory_batch, memories = np.full(n, rule.initial()), [rule.initial()] * n
    for time in (0.1, 0.25, 0.3, 0.5):
        error, q, qd = rng.uniform(-0.008, 0.008, (3, n, 3))
        qd = qd * 10.0
        success_batch, memory_batch = rule.update(
            memory_batch, np.full(n, time), list(error.T), list(q.T), list(qd.T), list(goal.T), NUMPY
        )
        for i in range(n):
            success, memories[i] = rule.update(
                memories[i], time, error[i].tolist(), q[i].tolist(), qd[i].tolist(), goal[i].tolist(), MATH
            )
            assert bool(success_batch[i]) == success and memory_batch[i] == memories[i]


def a_line_task(context: TaskContext) -> Task:
    """A task of one's own: hold the arm on a straight joint line from home to ready in 1 s."""
    joint = cubic(np.zeros(3), np.array(context.keyframes["ready"]), 1.0)
    tool = to_task_space(joint, context.robot)
    outline = tool.sample(0.05)[1].q[:, :2]
    return Task(
        name="line",
        reset=lambda rng: EpisodeReferences(np.zeros(3), joint, tool, joint.end, outline),
        error_space=JOINT,
        success=ReachAndHold(0.01, 0.05),
        steps=math.ceil(1.5 / context.dt),
        tracking_scale=(0.1, 0.1, 0.1),
        velocity_scale=(1.0, 1.0, 1.0),
        seed_independent=True,
    )


def test_a_task_builder_of_ones_own_runs_in_puma_env():
    env = PumaEnv(a_line_task)
    observation, _ = env.reset(seed=0)
    assert env.episode_steps == 750 and env.task.name == "line"
    np.testing.assert_array_equal(observation[12:15], 0.0)
    for _ in range(750):
        observation, _, terminated, truncated, info = env.step(np.zeros(3, dtype=np.float32))
    assert truncated and not terminated
    np.testing.assert_allclose(info["reference"], keyframes()["ready"], atol=1e-12)  # joint error space


def test_bad_tasks_are_refused():
    names = r"\['circle', 'min_time', 'reach', 'track'\]"
    with pytest.raises(ValueError, match=rf"task must be one of {names}, a task builder"):
        PumaEnv("juggle")
    with pytest.raises(ValueError, match="a task builder must return a Task"):
        PumaEnv(lambda context: "not a task")
    ready = a_line_task(TaskContext(Puma(), DT, keyframes()))
    with pytest.raises(ValueError, match="a ready Task takes no task arguments"):
        PumaEnv(ready, laps=3)
    with pytest.raises(ValueError, match="steps must be a positive number of control steps"):
        Task("x", ready.reset, JOINT, ready.success, 0, (1, 1, 1), (1, 1, 1), True)
    with pytest.raises(ValueError, match=r"objective must be one of \['min_time', 'tracking'\] or an Objective"):
        dataclasses.replace(ready, objective="fastest")
    with pytest.raises(
        ValueError, match=r"a minimum-time task needs a success rule that records the arrival time \(SettleAtGoal\)"
    ):
        dataclasses.replace(ready, success=StayWithin(0.01, 0.0), objective="min_time")
    no_goal = dataclasses.replace(ready, reset=lambda rng: dataclasses.replace(ready.reset(rng), goal=None))
    with pytest.raises(ValueError, match="the success rule ReachAndHold needs the episode's goal"):
        PumaEnv(no_goal).reset(seed=0)
    with pytest.raises(TypeError, match="laps"):
        PumaEnv("reach", laps=3)  # a kwarg of another task
