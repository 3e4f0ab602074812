"""studies/min_time_headroom runs end to end on a tiny budget (its figures are not tested), and its
corrections act as they are built to."""

import pytest
from script_runs import page, run_main

pytestmark = pytest.mark.heavy  # scripts run end to end, seconds each


def test_min_time_headroom(tmp_path):
    # One process: registered policies reaching spawned workers is the engine's, tested in test_registry.
    run_main("studies.min_time_headroom", "--pairs", "1", "--test-pairs", "1", "--grid-values", "1", "--jobs", "1",
        "--out", str(tmp_path))  # fmt: skip
    text = page(tmp_path, "min_time_headroom")
    for row in ("| + friction feedforward | 0.2 |", "| + terminal stiffness | 1 |", "| + terminal PTOS | 0.2 |"):
        assert row in text
    assert "| time_optimal_oracle |" in text and "What a design is compared with, with friction: half of" in text


@pytest.fixture(scope="module")
def headroom():
    from studies.min_time_headroom import corrections

    return corrections


@pytest.mark.parametrize(
    ("design", "parameters"),
    [
        ("friction feedforward", {}),
        ("terminal stiffness", {"omega": 120.0, "radius": 0.5}),
        ("terminal PTOS", {"alpha": 0.8, "rate": 200.0, "radius": 0.5}),
    ],
)
def test_a_headroom_correction_bounded_to_zero_acts_as_time_optimal_and_otherwise_not(headroom, design, parameters):
    import gymnasium as gym
    import numpy as np

    from puma_gym.baselines import make_policy

    env = gym.make("PumaReachMinTime-v0", friction_scale=1.0, bank="validation")
    base, silent = make_policy("time_optimal", env), headroom.Corrected(env, design, 0.0, parameters)
    acting = headroom.Corrected(env, design, 1.0, parameters)
    observation, _ = env.reset(seed=0, options={"pair": 0})
    differed = False
    while True:
        action, _ = base.predict(observation)
        np.testing.assert_array_equal(silent.predict(observation)[0], action)
        differed |= bool(np.any(acting.predict(observation)[0] != action))
        observation, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            break
    assert differed


def test_the_terminal_stiffness_is_the_mass_matrix_times_the_stiffer_law(headroom):
    import mujoco
    import numpy as np

    from puma_gym import Puma
    from puma_gym.models import load_model

    model = load_model(scene=False)
    data = mujoco.MjData(model)
    q, qd, error = np.array([0.1, 0.9, -1.0]), np.array([0.3, -0.2, 0.5]), np.array([0.01, -0.02, 0.03])
    data.qpos[:] = q
    mujoco.mj_forward(model, data)
    mass = np.zeros((3, 3))
    mujoco.mj_fullM(model, data, mass)
    expected = mass @ (-(90.0**2 - 900.0) * error - (180.0 - 60.0) * qd)
    found = headroom.terminal_stiffness(Puma().params, q, qd, error, omega=90.0, radius=0.05)
    np.testing.assert_allclose(found, expected, rtol=1e-9)
    outside = headroom.terminal_stiffness(Puma().params, q, qd, error, omega=90.0, radius=0.02)
    np.testing.assert_array_equal(outside, np.zeros(3))  # |error| reaches 0.03 >= the radius
