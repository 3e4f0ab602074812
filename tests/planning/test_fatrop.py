"""The point-to-point planner on FATROP: the durations IPOPT finds, its failures reported as statuses."""

import gymnasium as gym
import numpy as np
import pytest

import puma_gym  # noqa: F401  (registers the envs)
from puma_gym.models import keyframes
from puma_gym.planning import PlanStatus, PointToPointOptions, PointToPointPlanner, min_time_point_to_point
from puma_gym.planning.results import solve_nlp
from puma_gym.robot import Puma

pytestmark = pytest.mark.heavy  # compiles the FATROP NLP the first time on a machine (seconds)

HOME, READY = (np.array(keyframes()[name]) for name in ("home", "ready"))
# The bound on FATROP's duration against IPOPT's. Each solver stops within its tolerance (1e-6)
# of a local optimum; IPOPT's stops within 8e-4 of the tolerance-1e-8 optimum (docs/results/planner_speed.md).
AGREEMENT = 1e-3
# The minimum-time task's goal="random" draws from home: seeds 0-3 here; seed 19, on which the solvers
# find different local optima, has its own test.
SEEDS = (0, 1, 2, 3)
TWO_OPTIMA_SEED = 19
# The minimum-time task's problem: the full torque limits, no velocity limits.
TASK = {"torque_margin": 1.0, "velocity_limits": False}


def task_goals(seeds):
    env = gym.make("PumaReachMinTime-v0", goal="random")
    goals = []
    for seed in seeds:
        env.reset(seed=seed)
        goals.append(np.array(env.unwrapped.goal))
    env.close()
    return goals


def planners(**options):
    """(FATROP's planner, IPOPT's) of the same options, each built here: independent solves."""
    return tuple(PointToPointPlanner(Puma(), PointToPointOptions(solver=s, **options)) for s in ("fatrop", "ipopt"))


@pytest.mark.parametrize("friction", [0.0, 1.0], ids=["nominal", "friction"])
def test_fatrop_plans_the_durations_ipopt_does(friction):
    fatrop, ipopt = planners(friction_scale=friction, **TASK)
    limits = Puma().torque_limits
    for goal in [READY, *task_goals(SEEDS)]:
        fast, reference = fatrop.solve(HOME, goal), ipopt.solve(HOME, goal)
        assert fast.success and reference.success, (fast.message, reference.message)
        assert fast.duration == pytest.approx(reference.duration, rel=AGREEMENT)
        # FATROP's end torques were constrained at the integrated state; the plan's are at the nodes.
        assert np.all(np.abs(fast.tau) <= limits * (1 + 1e-6))
        np.testing.assert_array_equal(fast.q[[0, -1]], [HOME, goal])
        np.testing.assert_array_equal(fast.qd[[0, -1]], 0.0)
        assert fast.times[-1] == pytest.approx(fast.duration)


def test_fatrop_plans_the_default_problem_and_a_moving_start_as_ipopt_does():
    # The defaults: 95 % of the torque limits and the velocity limits, bounds on every stage's speeds.
    fatrop, ipopt = planners(friction_scale=1.0)
    velocity = np.array([0.3, -0.2, 0.1])
    for qd0 in (None, velocity):
        fast, reference = fatrop.solve(HOME, READY, qd0=qd0), ipopt.solve(HOME, READY, qd0=qd0)
        assert fast.success and reference.success
        assert fast.duration == pytest.approx(reference.duration, rel=AGREEMENT)
        assert np.all(np.abs(fast.qd) <= Puma().velocity_limits * (1 + 1e-6))
        np.testing.assert_array_equal(fast.qd[0], np.zeros(3) if qd0 is None else qd0)


def test_where_the_solvers_find_different_optima_fatrops_is_the_shorter():
    # The problem is not convex: from the same first guess IPOPT stops at a local optimum 0.19 % longer
    # than FATROP's (IPOPT started from FATROP's plan stays there, by hand). Never longer than IPOPT's.
    (goal,) = task_goals([TWO_OPTIMA_SEED])
    fatrop, ipopt = planners(**TASK)
    fast, reference = fatrop.solve(HOME, goal), ipopt.solve(HOME, goal)
    assert fast.success and reference.success
    assert fast.duration <= reference.duration * (1 + AGREEMENT)
    assert np.all(np.abs(fast.tau) <= Puma().torque_limits * (1 + 1e-6))


def test_a_fatrop_solve_stopped_early_is_reported_not_raised():
    fatrop = PointToPointPlanner(Puma(), PointToPointOptions(solver="fatrop", max_iterations=3, **TASK))
    result = fatrop.solve(HOME, READY)
    assert result.status is PlanStatus.MAX_ITERATIONS and "iteration limit (3)" in result.message
    assert result.duration == 0.0 and result.q.shape == (0, 3)


def test_a_solver_that_raises_is_a_failed_plan():
    # FATROP raises from inside CasADi (error_on_fail or not) when a function returns NaN.
    class Raising:
        def __call__(self, **arguments):
            raise RuntimeError("Error in Function::call for 'solver'\n.../nlpsol.cpp:891: An exception was raised")

        def stats(self):
            return {}

    outcome = solve_nlp(Raising(), x0=np.zeros(1), lbx=np.zeros(1), ubx=np.zeros(1), lbg=np.zeros(0), ubg=np.zeros(0))
    failure = outcome.failure()
    assert failure.status is PlanStatus.FAILED and "An exception was raised" in failure.message
    assert failure.duration == 0.0


def test_a_bad_solver_name_is_refused():
    with pytest.raises(ValueError, match="solver must be one of 'ipopt', 'fatrop', got 'knitro'"):
        PointToPointOptions(solver="knitro")
    with pytest.raises(ValueError, match="solver must be one of"):
        min_time_point_to_point(Puma(), HOME, READY, solver="FATROP")


def test_fatrop_refuses_the_torque_rate_penalty():
    with pytest.raises(ValueError, match="torque_rate_weight > 0 needs solver='ipopt'"):
        PointToPointOptions(solver="fatrop", torque_rate_weight=0.1)
