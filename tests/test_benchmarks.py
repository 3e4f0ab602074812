"""Every benchmark and experiment script runs end to end on a tiny budget (the figures are not tested).

Each writes its results page into a temporary folder here; only a full run writes docs/results/.
"""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from benchmarks import pages

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.heavy  # scripts in subprocesses, seconds each


def run(script, *args, folder="benchmarks"):
    # A benchmark runs from the repository's root as a module of the benchmarks package, an experiment as
    # a file (so does a benchmark that still imports _common as a file's neighbour).
    path = ROOT / folder / script
    module = folder == "benchmarks" and "from _common import" not in path.read_text()
    command = ["-m", f"benchmarks.{path.stem}"] if module else [str(path)]
    result = subprocess.run([sys.executable, *command, *args], capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert result.returncode == 0, result.stderr[-2000:]
    return result.stdout


def run_module(module, *args):
    # A study runs from the repository's root as a module of the studies package.
    command = [sys.executable, "-m", module, *args]
    result = subprocess.run(command, capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert result.returncode == 0, result.stderr[-2000:]
    return result.stdout


def page(tmp_path, name):
    path = tmp_path / f"{name}.md"
    text = path.read_text()
    assert text.startswith("## ") and "\nMeasured " in text and "\nHeadline: " in text
    if path.with_suffix(".json").is_file():  # a page written from its records is their render
        assert pages.page_problems(path) == []
    return text


def test_bench_robot(tmp_path):
    run("bench_robot.py", "--number", "200", "--repeat", "1", "--out", str(tmp_path))
    assert "| mass_matrix |" in page(tmp_path, "robot")


def test_bench_trajectories(tmp_path):
    run("bench_trajectories.py", "--number", "50", "--repeat", "1", "--out", str(tmp_path))
    assert "joint-space circle" in page(tmp_path, "trajectories")


def test_bench_envs(tmp_path):
    run("bench_envs.py", "--steps", "300", "--repeat", "1", "--out", str(tmp_path))
    assert "Reacher-v5 (anchor)" in page(tmp_path, "envs") and "ratio of medians" in page(tmp_path, "envs")


def test_bench_policies(tmp_path):
    pytest.importorskip("stable_baselines3")
    run("bench_policies.py", "--number", "100", "--repeat", "1", "--out", str(tmp_path))
    assert "| osc |" in page(tmp_path, "policies") and "batch of 256" in page(tmp_path, "policies")


def test_bench_planners(tmp_path):
    pytest.importorskip("toppra")
    run("bench_planners.py", "--repeat", "1", "--out", str(tmp_path))
    assert "circle, 3 laps" in page(tmp_path, "planners")


def test_bench_render(tmp_path):
    run("bench_render.py", "--frames", "2", "--repeat", "1", "--size", "64", "--out", str(tmp_path))
    assert "| fast |" in page(tmp_path, "rendering")


def test_compare_table(tmp_path):
    run("compare_table.py", "--max-steps", "50", "--jobs", "1", "--out", str(tmp_path))
    assert "| PumaCircle-v0 | friction | osc |" in page(tmp_path, "compare")


def test_bench_min_time(tmp_path):
    run("bench_min_time.py", "--pairs", "1", "--policies", "time_optimal", "time_optimal_oracle", "--goals", "1",
        "--vector-steps", "2048", "--repeat", "1", "--out", str(tmp_path))  # fmt: skip
    text = page(tmp_path, "min_time")
    assert "| time_optimal | nominal | +1.7 % | 100.0 % |" in text and "| anchor: toppra, home -> ready" in text
    assert "| native `PumaVectorEnv` | 256 |" in text and "from the bank" in text


def test_bench_min_time_headroom(tmp_path):
    # --jobs 2: the script's corrections, registered in its __main__, are sent to spawned workers.
    run("bench_min_time_headroom.py", "--pairs", "1", "--test-pairs", "1", "--grid-values", "1", "--jobs", "2",
        "--out", str(tmp_path))  # fmt: skip
    text = page(tmp_path, "min_time_headroom")
    for row in ("| + friction feedforward | 0.2 |", "| + terminal stiffness | 1 |", "| + terminal PTOS | 0.2 |"):
        assert row in text
    assert "| time_optimal_oracle |" in text and "What a design is compared with, with friction: half of" in text


def test_bench_min_time_adaptive(tmp_path):
    run("bench_min_time_adaptive.py", "--pairs", "1", "--test-pairs", "1", "--axis-pairs", "1", "--axis", "2",
        "--jobs", "2", "--out", str(tmp_path))  # fmt: skip
    text = page(tmp_path, "min_time_adaptive")
    assert "| 20 | 40 |" in text and "| time_optimal_adaptive |" in text and "| 2 | +" in text
    assert "With friction, time_optimal_adaptive's mean gap" in text and "| a 2 kg payload |" in text
    assert "| a 1-step action delay |" in text


def test_bench_vector(tmp_path):
    pytest.importorskip("stable_baselines3")
    run(
        "bench_vector.py",
        "--steps",
        "500",
        "--repeat",
        "1",
        "--sizes",
        "1",
        "4",
        "--ppo-steps",
        "2048",
        "--out",
        str(tmp_path),
    )
    assert "| native `PumaVectorEnv` | 4 |" in page(tmp_path, "vector")
    assert "| bare `mujoco.batch.Batch`, nthread=2 |" in page(tmp_path, "vector")
    assert (tmp_path / "vector_throughput.png").stat().st_size > 10_000


@pytest.mark.xdist_group("sweep")  # beside tests/sweep's Ray test, never at the same time: one Ray instance
def test_bench_sweep(tmp_path):
    run("bench_sweep.py", "--scaling-cells", "12", "--ray-cells", "6", "--out", str(tmp_path))
    assert "| local, 2 workers |" in page(tmp_path, "sweep_engines")


def test_robustness_sweep_study(tmp_path):
    config = tmp_path / "small.json"
    config.write_text(
        '{"tasks": ["PumaReach-v0"], "policies": ["joint_pd"], "seeds": [0], "grid": {"payload": [0, 1]}}'
    )
    args = [
        "--config",
        str(config),
        "--store",
        str(tmp_path / "store" / "s.sqlite"),
        "--workers",
        "1",
        "--out",
        str(tmp_path),
    ]
    run_module("studies.robustness_sweep", *args)
    text = page(tmp_path, "sweep")
    assert "| PumaReach-v0 | 20 mrad | joint_pd |" in text and "| joint_pd | " in text
    assert (tmp_path / "sweep_PumaReach-v0.png").is_file()
    # The page is its records' render (page() checked it): 2 cells, payload 0 and 1 kg, each with its error.
    cells = pages.read_document(tmp_path / "sweep.md")["records"]["cells"]
    assert sorted(json.dumps(c["condition"]) for c in cells) == ['{"payload": 1}', "{}"]
    assert all(c["status"] == "done" and c["rms_error"] > 0 for c in cells)


def test_plan_residual_study(tmp_path):
    pytest.importorskip("stable_baselines3")
    # Two seeds of 2 episodes on both of the bank's plants, chosen on one validation pair of each, scored
    # on one test pair, in this process (--jobs 1: seconds, not minutes of spawning); then the page from the runs.
    args = ["--timesteps", "2", "--eval-every", "1", "--eval-pairs", "1", "--test-pairs", "1", "--seeds", "0", "1",
            "--jobs", "1", "--out", str(tmp_path / "runs"), "--docs", str(tmp_path)]  # fmt: skip
    run_module("studies.min_time_plan_residual", "train", *args)
    sidecar = json.loads((tmp_path / "runs" / "plan_residual_seed1" / "best_model.json").read_text())
    assert sidecar["friction_scales"] == [0.0, 1.0] and sidecar["acts_on"] == "plan"
    run_module("studies.min_time_plan_residual", "report", *args)
    text = page(tmp_path, "min_time_plan_residual")  # the render of its records
    for row in ("| friction | time_optimal_adaptive |", "| nominal | plan residual SAC on time_optimal |"):
        assert row in text
    assert "drawn from 0x, 1x of the documented" in text and "seed 0: " in text and "seed 1: " in text
    records = pages.read_document(tmp_path / "min_time_plan_residual.md")["records"]
    # Every seed's gap on the one test pair under each condition, and the references'.
    assert [len(run["test"]["friction"]) for run in records["runs"]] == [1, 1]
    assert set(records["references"]) == {"time_optimal", "time_optimal_adaptive", "time_optimal_oracle"}
    assert (tmp_path / "min_time_plan_residual_curves.png").stat().st_size > 10_000


def test_bench_adaptive(tmp_path):
    run("bench_adaptive.py", "--scales", "0", "1", "--laps", "0.2", "--out", str(tmp_path))
    text = page(tmp_path, "adaptive")
    assert "| 1 | elbow |" in text and "| 0 | " in text
    assert (tmp_path / "adaptive_convergence.png").stat().st_size > 10_000


def test_bench_training(tmp_path):
    pytest.importorskip("stable_baselines3")
    run("bench_training.py", "--timesteps", "40", "--eval-every", "40", "--n-envs", "2", "--out", str(tmp_path))
    text = page(tmp_path, "training")
    assert "| one env (anchor) |" in text and "| native vector env, 2 arms, 2 gradient steps per batch step |" in text


def test_bench_planner(tmp_path):
    run("bench_planner.py", "--goals", "2", "--repeat", "1", "--out", str(tmp_path))
    text = page(tmp_path, "planner_speed")
    assert "| friction | CasADi VM |" in text and "| compiled, first ever (empty cache: generate and compile) |" in text


@pytest.fixture(scope="module")
def headroom():
    from benchmarks import bench_min_time_headroom

    return bench_min_time_headroom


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
