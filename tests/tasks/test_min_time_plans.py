"""The minimum-time task never scores an episode against an optimum it does not have.

A reset whose plan fails (forced here by a planner that reports failure) is drawn again when it
was drawn from the env's generator, and refused with a ValueError naming the start, the goal and
the planner's status when it cannot be (reset options, a fixed move); a move of length 0, whose
minimum time is 0 s, is refused too. Every episode that runs reports a finite optimum > 0.
"""

import math

import gymnasium as gym
import numpy as np
import pytest

import puma_gym
from puma_gym.envs import PumaEnv
from puma_gym.planning import references
from puma_gym.planning.results import PlanResult, PlanStatus
from puma_gym.tasks import EpisodeReferences, Task, min_time
from puma_gym.tasks.base import SettleAtGoal
from puma_gym.tasks.goal_bank import load_bank
from puma_gym.trajectories import JOINT, hold
from puma_gym.trajectories.task_space import to_task_space

ENV_ID = "PumaReachMinTime-v0"
FAILURE = PlanResult.failure(PlanStatus.INFEASIBLE, "forced by the test")


class FailingPlanner:
    """The plant's planner that reports failure for its first ``failures`` calls (all of them: None),
    then solves as the real one; it records every (start, goal) it was asked for."""

    def __init__(self, failures: int | None):
        self.failures, self.asked = failures, []
        self.real = references.plant_min_time_motion

    def __call__(self, robot, start, goal, **kwargs):
        self.asked.append((np.array(start), np.array(goal)))
        if self.failures is None or len(self.asked) <= self.failures:
            return FAILURE
        return self.real(robot, start, goal, **kwargs)


def assert_has_an_optimum(info):
    for key in ("optimal_time", "nominal_optimal_time"):
        assert math.isfinite(info[key]) and info[key] > 0.0, (key, info[key])


@pytest.mark.parametrize("kwargs", [{"goal": "random"}, {"reset_noise_scale": 0.05}])
def test_a_drawn_episode_whose_plan_fails_is_drawn_again_from_the_envs_generator(kwargs, monkeypatch):
    unforced = gym.make(ENV_ID, **kwargs)
    first_observation, first_info = unforced.reset(seed=3)
    planner = FailingPlanner(failures=2)
    monkeypatch.setattr(references, "plant_min_time_motion", planner)
    env = gym.make(ENV_ID, **kwargs)
    observation, info = env.reset(seed=3)
    # Three draws, each new: the first is what the seed gives without a failure, the episode the third.
    assert len(planner.asked) == 3
    np.testing.assert_array_equal(planner.asked[0][0], first_observation[0:3])
    np.testing.assert_array_equal(planner.asked[0][1], first_observation[6:9])
    assert len({(tuple(start), tuple(goal)) for start, goal in planner.asked}) == 3
    start, goal = planner.asked[2]
    np.testing.assert_array_equal(observation[0:3], start)
    np.testing.assert_array_equal(env.unwrapped.goal, goal)
    assert info["optimal_time"] == planner.real(env.unwrapped.robot, start, goal).duration
    assert_has_an_optimum(info)
    assert first_info["plan_status"] == info["plan_status"] == "SOLVED"
    # Deterministic: the same seed redraws the same way.
    planner.asked.clear()
    planner.failures = 2
    again, _ = gym.make(ENV_ID, **kwargs).reset(seed=3)
    np.testing.assert_array_equal(again, observation)


def test_a_drawn_episode_that_never_gets_a_plan_is_refused_after_a_bounded_number_of_draws(monkeypatch):
    planner = FailingPlanner(failures=None)
    monkeypatch.setattr(references, "plant_min_time_motion", planner)
    env = gym.make(ENV_ID, goal="random")
    with pytest.raises(ValueError, match=r"goal='random': 10 draws .* found no plan; the last: .*INFEASIBLE") as error:
        env.reset(seed=0)
    assert len(planner.asked) == min_time.PLAN_DRAWS
    start, goal = planner.asked[-1]
    assert str(np.round(start, 6).tolist()) in str(error.value) and str(np.round(goal, 6).tolist()) in str(error.value)
    monkeypatch.undo()  # the planner back: the same env resets and steps
    _, info = env.reset(seed=0)
    assert_has_an_optimum(info)
    env.step(np.zeros(3, dtype=np.float32))


def test_a_bank_pair_whose_plan_fails_is_drawn_again(monkeypatch):
    planner = FailingPlanner(failures=1)
    monkeypatch.setattr(references, "plant_min_time_motion", planner)
    env = gym.make(ENV_ID, bank="train", torque_limit_scale=0.9)  # a plant the bank does not hold: solved
    _, info = env.reset(seed=0)
    pairs = load_bank("train").pairs
    assert len(planner.asked) == 2 and "pair" in info
    np.testing.assert_array_equal(planner.asked[1][1], pairs[info["pair"]].goal)
    assert_has_an_optimum(info)


def test_a_move_of_ones_own_whose_plan_fails_is_refused_naming_start_goal_and_status(monkeypatch):
    monkeypatch.setattr(references, "plant_min_time_motion", FailingPlanner(failures=None))
    env = gym.make(ENV_ID)
    start, goal = [0.1, 0.2, 0.0], [0.3, 0.5, -0.2]
    message = r"reset options: .*start \[0.1, 0.2, 0.0\] rad to the goal \[0.3, 0.5, -0.2\] rad.*INFEASIBLE \(forced"
    with pytest.raises(ValueError, match=message):
        env.reset(seed=0, options={"start": start, "goal": goal})
    with pytest.raises(ValueError, match=r"goal='ready': no minimum-time motion .*INFEASIBLE"):
        env.reset(seed=0)  # the fixed move: drawing again would give the same one
    monkeypatch.undo()
    _, info = env.reset(seed=0, options={"start": start, "goal": goal})
    assert_has_an_optimum(info)


def test_a_nominal_plan_that_fails_is_no_optimum_either(monkeypatch):
    def nominal_fails(*args, **kwargs):
        return FAILURE

    monkeypatch.setattr(references, "min_time_motion", nominal_fails)
    env = gym.make(ENV_ID, torque_limit_scale=0.9, friction_scale=1.0)  # the nominal optimum is solved apart
    with pytest.raises(ValueError, match="the nominal model's planner reports INFEASIBLE"):
        env.reset(seed=0)


def test_a_move_of_length_0_is_refused():
    with pytest.raises(ValueError, match=r"goal 'home' is the start.*minimum time is 0 s"):
        gym.make(ENV_ID, goal="home")
    env = gym.make(ENV_ID)
    with pytest.raises(ValueError, match=r"reset options 'start' and 'goal' are the same configuration"):
        env.reset(options={"start": [0.1, 0.2, 0.3], "goal": [0.1, 0.2, 0.3]})
    # With start noise the move from a noisy home to home has a time of its own.
    _, info = gym.make(ENV_ID, goal="home", reset_noise_scale=0.01).reset(seed=0)
    assert_has_an_optimum(info)


@pytest.mark.parametrize(
    "kwargs",
    [
        {},
        {"goal": "random", "reset_noise_scale": 0.02},
        {"bank": "validation", "friction_scale": 1.0},
        {"goal": "random", "payload": 2.0, "torque_limit_scale": 0.8},
    ],
)
def test_no_episode_reports_an_optimum_of_0(kwargs):
    env = gym.make(ENV_ID, **kwargs)
    for seed in range(3):
        _, info = env.reset(seed=seed)
        assert_has_an_optimum(info)
        for _ in range(3):
            *_, terminated, truncated, step_info = env.step(np.zeros(3, dtype=np.float32))
        assert step_info["optimal_time"] == info["optimal_time"] and not (terminated or truncated)


def test_an_objective_refuses_an_episode_without_an_optimum():
    # A task of one's own whose reset reports an optimum of 0: PumaEnv refuses the reset.
    def reset(rng):
        goal = np.array([0.1, 0.2, 0.3])
        joint = hold(goal)
        info = {"optimal_time": 0.0, "plan_status": "MINE"}
        return EpisodeReferences(np.zeros(3), joint, to_task_space(joint, env_robot), goal, np.zeros((1, 2)), 100, info)

    env_robot = puma_gym.Puma()
    task = Task("mine", reset, JOINT, SettleAtGoal(0.01, 0.05, 0.1), 500, (0.1,) * 3, (1.0,) * 3, True, "min_time")
    env = PumaEnv(task)
    with pytest.raises(ValueError, match=r'info\["optimal_time"\] must be a finite time > 0 s, got 0.0'):
        env.reset(seed=0)
