"""Shared fixtures: the bundled robot, its MuJoCo model, and seeded random states."""

import os

# Rendering tests run headless; library code never sets this.
os.environ.setdefault("MUJOCO_GL", "egl")
# pytest-xdist runs one worker per core: torch's and BLAS's default of a thread per core would then
# oversubscribe the cores, and their spinning threads double the CPU time of the RL tests. Set before
# anything imports torch; the scripts the tests start inherit it.
os.environ.setdefault("OMP_NUM_THREADS", "1")

import gymnasium as gym
import mujoco
import numpy as np
import pytest

from puma_gym import Puma
from puma_gym.models import load_model

# The one tolerance for "the analytic model equals MuJoCo": absolute, in SI units.
MUJOCO_TOL = 1e-12
N_STATES = 200


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """The tests marked heavy first, each group in its collected order.

    pytest-xdist hands tests out in this order as workers free up: a test of 10-20 s handed out
    last would keep one worker busy while the other idles (the suite's wall time is its CPU time
    halved only if the long tests start early).
    """
    items.sort(key=lambda item: item.get_closest_marker("heavy") is None)


@pytest.fixture(scope="session")
def robot() -> Puma:
    return Puma()


@pytest.fixture(scope="session")
def mj_model() -> mujoco.MjModel:
    return load_model(scene=False)


@pytest.fixture
def mj_data(mj_model) -> mujoco.MjData:
    return mujoco.MjData(mj_model)


@pytest.fixture(scope="session")
def random_states(robot):
    """N_STATES seeded (q, qd, qdd): q inside the joint limits, qd and qdd beyond the trajectory limits."""
    rng = np.random.default_rng(20231126)
    limits = robot.joint_limits
    q = rng.uniform(limits[:, 0], limits[:, 1], size=(N_STATES, 3))
    qd = rng.uniform(-2.0, 2.0, size=(N_STATES, 3)) * robot.velocity_limits
    qdd = rng.uniform(-2.0, 2.0, size=(N_STATES, 3)) * robot.acceleration_limits
    return list(zip(q, qd, qdd))


def plant_optimum(env, start, goal) -> float:
    """The optimal duration (s) of the move from ``start`` to ``goal`` on the plant ``env`` runs (its
    payload, friction and motors), solved here by ``plant_min_time_motion``, not read from the env."""
    from puma_gym.planning.references import plant_min_time_motion

    settings = env.unwrapped.settings
    optimum = plant_min_time_motion(
        env.unwrapped.robot,
        start,
        goal,
        friction_scale=settings.friction_scale,
        torque_limit_scale=settings.torque_limit_scale,
    )
    assert optimum.success, optimum.message
    return optimum.duration


def measured_motion(steps: int | None = None, **env_kwargs) -> tuple:
    """time_optimal's first ``steps`` control steps (time_optimal_adaptive's window) from PumaReachMinTime-v0's
    default start, on MuJoCo's plant, read from MuJoCo itself:
    (robot, q, qd, applied torque, dt, physics step)."""
    from puma_gym.baselines import make_policy
    from puma_gym.baselines.adaptive_planning import ESTIMATE_STEPS

    steps = ESTIMATE_STEPS if steps is None else steps
    env = gym.make("PumaReachMinTime-v0", **env_kwargs)
    policy = make_policy("time_optimal", env)
    observation, _ = env.reset(seed=0)
    data = env.unwrapped.data
    q, qd, torque = [data.qpos.copy()], [data.qvel.copy()], []
    for _ in range(steps):
        observation, *_, info = env.step(policy.predict(observation)[0])
        q.append(data.qpos.copy())
        qd.append(data.qvel.copy())
        torque.append(info["torque"])
    unwrapped = env.unwrapped
    return (
        unwrapped.nominal_robot,
        np.array(q),
        np.array(qd),
        np.array(torque),
        unwrapped.dt,
        unwrapped.model.opt.timestep,
    )
