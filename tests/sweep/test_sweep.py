"""Robustness sweeps: specs checked before any cell runs, a store that survives SIGKILL, engines that agree."""

import csv
import json
import os
import signal
import sqlite3
import subprocess
import sys
import time

import numpy as np
import pytest

from puma_gym.baselines import POLICIES, PolicySpec
from puma_gym.evaluation.summaries import summarize
from puma_gym.rollout import run_episode
from puma_gym.sweep import SweepConfig, run
from puma_gym.sweep.spec import DEFAULT_GRID, build_spec, default_spec

# One worker runs this module (its tests share one sweep of SMALL) and benchmarks/bench_sweep.py's test:
# one local Ray instance at a time.
pytestmark = pytest.mark.xdist_group("sweep")

SMALL = {
    "tasks": ["PumaCircle-v0", "PumaReach-v0"],
    "policies": ["computed_torque", "joint_pd"],
    "seeds": [0, 1],
    "conditions": [{}, {"payload": 2.0}, {"observation_noise": 5e-4, "action_delay": 2}],
}
COMPARED = ("key", "status", "condition", "task", "policy", "seed", "rms_error", "max_error", "final_error",
            "success", "peak_torque_shoulder", "peak_torque_elbow", "peak_torque_wrist", "saturated_fraction",
            "effort", "diverged", "unit")  # fmt: skip


def write(tmp_path, spec, name="sweep.json"):
    path = tmp_path / name
    path.write_text(json.dumps(spec))
    return str(path)


def table(store):
    with sqlite3.connect(store) as connection:
        return connection.execute(f"SELECT {', '.join(COMPARED)} FROM episodes ORDER BY key").fetchall()


def _count(store):
    try:
        with sqlite3.connect(store) as connection:
            return connection.execute("SELECT COUNT(*) FROM episodes").fetchone()[0]
    except sqlite3.OperationalError:  # the table is not made yet
        return 0


def sweep(tmp_path, spec, store="results.sqlite", **options):
    config = SweepConfig(config=write(tmp_path, spec), store=str(tmp_path / store), quiet=True, **options)
    return run(config)


def test_default_spec_is_each_axis_around_nominal_on_two_tasks_with_three_seeds():
    spec = default_spec()
    assert spec.tasks == ("PumaCircle-v0", "PumaReach-v0") and spec.seeds == (0, 1, 2)
    assert spec.conditions[0] == ()  # the nominal model, once
    axes = {axis for condition in spec.conditions for axis, _ in condition}
    assert axes == set(DEFAULT_GRID) and all(len(c) <= 1 for c in spec.conditions)
    assert len(spec.conditions) == 1 + sum(len(v) - 1 for v in DEFAULT_GRID.values())
    assert DEFAULT_GRID["payload"][-1] == 5.0 and DEFAULT_GRID["friction_scale"][-1] == 3.0
    assert DEFAULT_GRID["observation_noise"][-1] == 1e-3 and DEFAULT_GRID["action_delay"][-1] == 5
    residual = [c for c in spec.cells() if c.policy == "residual_sac"]
    assert all(c.task == "PumaCircle-v0" for c in residual)  # only on the task it was trained for


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"grid": {"gravity": [1.0]}, "conditions": None}, r"unknown axis 'gravity'"),
        ({"policies": ["magic"]}, r"policies must be a non-empty list of"),
        ({"tasks": []}, r"tasks must be a non-empty list"),
        ({"conditions": []}, r"conditions must be a non-empty list"),
        ({"grid": {}, "conditions": None}, r"grid must be a non-empty table"),
        ({"grid": {"payload": [1.0]}}, r"give exactly one of conditions .* and grid"),
        ({"conditions": [{"payload": -1.0}]}, r"condition payload must be a number in \[0, 10\] kg"),
        ({"conditions": [{"action_delay": 1.5}]}, r"condition action_delay must be an integer"),
        ({"seeds": [0, "one"]}, r"seeds must be a non-empty list of integers"),
        ({"colour": "red"}, r"unknown sweep config keys \['colour'\]"),
    ],
)
def test_bad_specs_are_refused_before_any_cell_runs(tmp_path, change, message):
    spec = {**SMALL, **change}
    spec = {k: v for k, v in spec.items() if v is not None}
    store = tmp_path / "results.sqlite"
    with pytest.raises(ValueError, match=message):
        run(SweepConfig(config=write(tmp_path, spec), store=str(store), quiet=True))
    with sqlite3.connect(store) as connection:  # no cell ran, none was written
        assert connection.execute("SELECT name FROM sqlite_master WHERE name = 'episodes'").fetchall() == []


def test_an_unwritable_store_is_refused(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    with pytest.raises(ValueError, match="store must be a writable SQLite file"):
        SweepConfig(store=str(blocker / "results.sqlite"))


def test_a_cell_is_its_episode_scored_with_the_comparisons_metrics(tmp_path):
    sweep(tmp_path, {**SMALL, "conditions": [{"payload": 2.0}], "tasks": ["PumaReach-v0"], "policies": ["joint_pd"]})
    with sqlite3.connect(tmp_path / "results.sqlite") as connection:
        connection.row_factory = sqlite3.Row
        rows = connection.execute("SELECT * FROM episodes ORDER BY seed").fetchall()
    assert [r["seed"] for r in rows] == [0, 1] and all(r["status"] == "done" for r in rows)
    for row in rows:
        expected = summarize([run_episode("PumaReach-v0", "joint_pd", row["seed"], env_kwargs={"payload": 2.0})])
        assert row["rms_error"] == expected.rms_error and row["unit"] == "mrad"
        assert row["peak_torque_elbow"] == expected.peak_torque[1] and row["effort"] == expected.effort
        assert json.loads(row["condition"]) == {"payload": 2.0} and len(row["key"]) == 64


@pytest.fixture(scope="module")
def small_table(tmp_path_factory):
    """SMALL swept once, on one worker in this process: the table every other engine and run must give."""
    folder = tmp_path_factory.mktemp("small")
    result = sweep(folder, SMALL, "one.sqlite", workers=1, plots=False)
    assert result.cells == result.done == 2 * 2 * 2 * 3
    return table(folder / "one.sqlite")


def test_results_are_identical_across_worker_counts_and_a_rerun_runs_nothing(tmp_path, small_table):
    two = sweep(tmp_path, SMALL, "two.sqlite", workers=2, plots=False)
    assert two.cells == two.done == len(small_table)
    assert table(tmp_path / "two.sqlite") == small_table
    again = sweep(tmp_path, SMALL, "two.sqlite", workers=2, plots=False)
    assert again.ran == 0 and table(tmp_path / "two.sqlite") == small_table


def seed_zero(rows):
    return [row for row in rows if row[COMPARED.index("seed")] == 0]


@pytest.mark.heavy
def test_a_sweep_killed_midway_resumes_to_the_same_table(tmp_path, small_table):
    config = write(tmp_path, {**SMALL, "seeds": [0]})  # 12 cells of about 0.2 s
    store = tmp_path / "killed.sqlite"
    command = [sys.executable, "-m", "puma_gym.cli", "sweep", "--config", config, "--store", str(store),
               "--workers", "1", "--quiet", "--no-plots"]  # fmt: skip
    with subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL) as process:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and process.poll() is None:
            if store.exists() and _count(store) >= 5:
                break
            time.sleep(0.02)
        os.kill(process.pid, signal.SIGKILL)
        process.wait()
    partial = len(table(store))
    assert 5 <= partial < 12, partial  # killed midway
    assert subprocess.run(command, capture_output=True, text=True).returncode == 0
    assert table(store) == seed_zero(small_table)  # no duplicate, no missing cell


def test_a_failing_cell_is_recorded_with_its_traceback_and_the_sweep_goes_on(tmp_path, monkeypatch):
    def broken(env):
        raise RuntimeError("this policy cannot be built")

    monkeypatch.setitem(POLICIES, "broken", PolicySpec(broken, "always fails"))
    result = sweep(
        tmp_path, {**SMALL, "policies": ["joint_pd", "broken"], "tasks": ["PumaReach-v0"]}, workers=1, plots=False
    )
    assert result.failed == 6 and result.done == 6
    with sqlite3.connect(tmp_path / "results.sqlite") as connection:
        failed = connection.execute("SELECT policy, error, rms_error FROM episodes WHERE status = 'failed'").fetchall()
    assert {row[0] for row in failed} == {"broken"} and all(row[2] is None for row in failed)
    assert all("RuntimeError: this policy cannot be built" in row[1] and "Traceback" in row[1] for row in failed)


def test_export_and_figures(tmp_path):
    spec = {**{k: v for k, v in SMALL.items() if k != "conditions"}, "grid": {"payload": [0, 1, 2]}}
    result = sweep(tmp_path, spec, export=["csv", str(tmp_path / "cells.csv")])
    with open(tmp_path / "cells.csv") as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == result.cells == 3 * 2 * 2 * 2 and {r["status"] for r in rows} == {"done"}
    assert [p.name for p in result.figures] == ["sweep_PumaCircle-v0.png", "sweep_PumaReach-v0.png"]
    assert all(p.stat().st_size > 10_000 for p in result.figures)
    # The survival table, recomputed from the rows: the largest payload up to which the median stays within 5 mm.
    circle = [r for r in rows if r["task"] == "PumaCircle-v0" and r["policy"] == "computed_torque"]
    medians = {float(json.loads(r["condition"]).get("payload", 0.0)): [] for r in circle}
    for r in circle:
        medians[float(json.loads(r["condition"]).get("payload", 0.0))].append(float(r["rms_error"]))
    survived = "-"
    for payload in sorted(medians):
        if np.median(medians[payload]) > 5.0:
            break
        survived = f"{payload:g}"
    assert f"| PumaCircle-v0 | 5 mm | computed_torque | {survived} |" in result.survival


@pytest.mark.heavy
def test_the_ray_engine_matches_the_local_engine(tmp_path, small_table):
    pytest.importorskip("ray", reason="the ray extra is not installed (pip install -e '.[ray]')")
    remote = sweep(tmp_path, {**SMALL, "seeds": [0]}, "ray.sqlite", workers=2, engine="ray", plots=False)
    local = seed_zero(small_table)
    assert remote.done == remote.cells == len(local) == 12
    assert table(tmp_path / "ray.sqlite") == local


def test_the_core_package_does_not_import_ray():
    code = "import sys, puma_gym, puma_gym.sweep, puma_gym.cli; print('ray' in sys.modules)"
    assert (
        subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
        == "False"
    )


def test_build_spec_expands_a_crossed_grid():
    spec = build_spec({"tasks": ["PumaReach-v0"], "policies": ["joint_pd"], "seeds": [0],
                       "grid": {"payload": [0.0, 1.0], "action_delay": [0, 2]}, "product": True})  # fmt: skip
    assert set(spec.conditions) == {
        (),
        (("payload", 1.0),),
        (("action_delay", 2),),
        (("action_delay", 2), ("payload", 1.0)),
    }


def test_a_protocol_swept_over_a_grid_runs_its_nominal_episodes_under_each_condition(tmp_path):
    spec = {"protocol": "tracking", "split": "validation", "episodes": 2, "policies": ["osc"],
            "grid": {"friction_scale": [0.0, 2.0]}}  # fmt: skip
    cells = build_spec(spec).cells()
    assert [(c.task, c.kwargs, c.episode.index, c.episode.env_kwargs) for c in cells] == [
        (task, kwargs, k, {"split": "validation", **kwargs})
        for kwargs in ({}, {"friction_scale": 2.0})
        for task in ("PumaTrack-v0", "PumaTrackJoint-v0")
        for k in (0, 1)
    ]
    result = sweep(tmp_path, {**spec, "episodes": 1}, plots=False, workers=1)
    assert result.cells == result.done == 4
    with sqlite3.connect(tmp_path / "results.sqlite") as connection:
        query = 'SELECT task, condition, "index", rms_error, unit FROM episodes ORDER BY key'
        rows = connection.execute(query).fetchall()
    hand = {}
    for task, condition, index, rms, unit in rows:
        expected = summarize([run_episode(task, "osc", 0, env_kwargs={"split": "validation", **json.loads(condition)},
                                          options={"index": index})])  # fmt: skip
        assert index == 0 and rms == expected.rms_error and unit == expected.unit
        hand[(task, condition)] = rms
    assert hand[("PumaTrack-v0", '{"friction_scale": 2.0}')] > hand[("PumaTrack-v0", "{}")]
    with pytest.raises(ValueError, match="give tasks and seeds, or a protocol"):
        build_spec({**spec, "tasks": ["PumaTrack-v0"]})
    with pytest.raises(ValueError, match="protocol must be a tracking protocol for a sweep"):
        build_spec({**spec, "protocol": "min_time"})


@pytest.mark.heavy
def test_the_mpc_runs_in_a_sweep_along_the_friction_shape_axis(tmp_path):
    """The model-predictive tracker is a sweep's policy like any other, and the friction shape an axis:
    the cell's figure is the episode the env and the policy give one by one."""
    import gymnasium as gym

    from puma_gym.baselines import make_policy

    spec = {"tasks": ["PumaReach-v0"], "policies": ["mpc"], "seeds": [0], "conditions": [{"friction_shape": 1.0}]}
    result = sweep(tmp_path, spec, workers=1, plots=False)
    assert result.cells == result.done == 1
    with sqlite3.connect(tmp_path / "results.sqlite") as connection:
        (rms,) = connection.execute("SELECT rms_error FROM episodes").fetchone()
    env = gym.make("PumaReach-v0", friction_shape=1.0)
    policy = make_policy("mpc", env)
    observation, _ = env.reset(seed=0)
    errors, done = [], False
    while not done:
        observation, _, terminated, truncated, info = env.step(policy.predict(observation)[0])
        errors.append(info["joint_error"])
        done = terminated or truncated
    assert rms == pytest.approx(1e3 * np.sqrt(np.mean(np.square(errors))), rel=1e-9)
