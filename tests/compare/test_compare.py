"""The comparison run: metrics against a hand computation, and `puma-gym compare` end to end."""

import csv
import re

import gymnasium as gym
import numpy as np
import pytest

from puma_gym.baselines import make_policy
from puma_gym.cli import main
from puma_gym.compare import CompareConfig, compare, summarize
from puma_gym.evaluation.protocols import CONDITIONS
from puma_gym.rollout import Episode, run_episode


def synthetic_episode(error, demanded, applied, success=True):
    n = len(error)
    return Episode(
        task="PumaCircle-v0", condition="nominal", policy="osc", seed=0, time=np.arange(1, n + 1) * 0.002,
        q=np.zeros((n, 3)), q_reference=np.zeros((n, 3)), x=np.zeros((n, 3)), x_reference=np.zeros((n, 3)),
        demanded_torque=np.array(demanded, dtype=float), applied_torque=np.array(applied, dtype=float),
        error=np.array(error, dtype=float), torque_limits=np.array([100.0, 50.0, 10.0]), success=success,
        diverged=False, wall_time=0.5,
    )  # fmt: skip


def test_summary_metrics_are_the_hand_computed_ones():
    first = synthetic_episode([0.001, 0.003], [[50, 0, 0], [150, 10, 5]], [[50, 0, 0], [100, 10, 5]])
    second = synthetic_episode([0.002, 0.004], [[0, 0, 12], [0, 0, 0]], [[0, 0, 10], [0, 0, 0]], success=False)
    summary = summarize([first, second])
    assert summary.unit == "mm" and summary.episodes == 2
    assert summary.rms_error == pytest.approx(np.sqrt((1 + 9 + 4 + 16) / 4))
    assert summary.max_error == pytest.approx(4.0)
    assert summary.final_error == pytest.approx((3 + 4) / 2)
    assert summary.success_rate == 0.5
    assert summary.peak_torque == pytest.approx((1.5, 0.2, 1.2))
    assert summary.saturated_fraction == pytest.approx(2 / 4)  # the 150 N m and the 12 N m steps
    applied = np.array([[0.5, 0, 0], [1, 0.2, 0.5], [0, 0, 1], [0, 0, 0]])
    assert summary.effort == pytest.approx(np.sqrt(np.mean(applied**2)))
    assert summary.wall_time == pytest.approx(1.0)


def test_run_episode_records_what_the_env_reports():
    episode = run_episode("PumaReach-v0", "joint_pd", seed=0, max_steps=40)
    assert len(episode.time) == 40 and episode.q.shape == (40, 3)
    assert episode.time[-1] == pytest.approx(0.08)
    assert np.all(np.abs(episode.applied_torque) <= episode.torque_limits + 1e-9)
    np.testing.assert_allclose(episode.error, np.linalg.norm(episode.q - episode.q_reference, axis=1), atol=1e-12)
    with pytest.raises(ValueError, match="condition must be one of"):
        run_episode("PumaReach-v0", "joint_pd", seed=0, condition="icy")


@pytest.mark.heavy
def test_compare_command_runs_end_to_end_on_a_tiny_budget(tmp_path, capsys):
    out = tmp_path / "compare"
    argv = ["compare", "--tasks", "PumaReach-v0", "PumaCircle-v0", "--policies", "joint_pd", "osc"]
    argv += ["--seeds", "0", "--max-steps", "60", "--out", str(out)]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    assert "PumaCircle-v0" in printed and "friction" in printed and "osc" in printed
    # Its wall time at the end, with the episodes it ran: 2 tasks x 2 conditions x 2 policies x 1 seed.
    assert re.search(r"\n8 episodes, their tables and figures in \d+\.\d s\n?$", printed)
    with (out / "comparison.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == 2 * 2 * 2  # tasks x conditions x policies
    assert {row["unit"] for row in rows} == {"mrad", "mm"}
    for row in rows:  # each figure is its episode's, rolled out here in a plain loop of 60 steps
        env = gym.make(row["task"], **CONDITIONS[row["condition"]])
        policy = make_policy(row["policy"], env)
        observation, _ = env.reset(seed=0)
        metric = "joint_error" if row["task"] == "PumaReach-v0" else "position_error"
        errors = []
        for _ in range(60):
            observation, _, _, _, info = env.step(policy.predict(observation)[0])
            errors.append(info[metric])
        assert float(row["rms_error"]) == pytest.approx(1e3 * np.sqrt(np.mean(np.square(errors))), rel=1e-9)
    assert (out / "comparison.md").read_text().startswith("| task | condition | policy |")
    for name in ("PumaReach-v0_nominal_joint_pd.png", "PumaCircle-v0_friction_overlay.png"):
        assert (out / name).stat().st_size > 10_000


def test_the_bare_compare_is_the_quick_overview_of_every_bundled_policy():
    from puma_gym.baselines import POLICIES
    from puma_gym.compare import default_policies
    from puma_gym.evaluation.protocols import OVERVIEW

    config = CompareConfig()
    assert config.overview and config.specs() == OVERVIEW.episodes("test")
    runs = config.runs
    # Every quick policy runs somewhere; those that solve a QP at every step come when named.
    slow = {name for name in default_policies() if not POLICIES[name].quick}
    assert slow == {"mpc", "mpc_offset_free", "mpc_oracle"}
    assert {policy for _, _, policy, _ in runs} == set(default_policies()) - slow
    named = CompareConfig(policies=["mpc"], conditions=["nominal"], max_steps=5).runs
    assert {task for task, *_ in named} == {"PumaReach-v0", "PumaCircle-v0", "PumaTrack-v0"}
    tasks = {task for task, _, _, _ in runs}
    assert tasks == {"PumaReach-v0", "PumaCircle-v0", "PumaReachMinTime-v0", "PumaTrack-v0"}
    track = [spec for task, condition, policy, spec in runs if task == "PumaTrack-v0" and policy == "osc"]
    assert [(s.condition, s.index) for s in track] == [(c, k) for c in ("nominal", "friction") for k in range(4)]
    assert all(s.env_kwargs["split"] == "test" for s in track)
    chosen = CompareConfig(conditions=["friction"], max_steps=10).specs()
    assert {s.condition for s in chosen} == {"friction"} and {s.max_steps for s in chosen} == {10}


def test_compare_writes_a_video_headless(tmp_path):
    argv = ["compare", "--tasks", "PumaCircle-v0", "--policies", "osc", "--conditions", "nominal"]
    argv += ["--seeds", "0", "--max-steps", "50", "--out", str(tmp_path), "--no-plots", "--video"]
    assert main(argv) == 0
    gif = tmp_path / "PumaCircle-v0_osc.gif"
    assert gif.read_bytes()[:6] in (b"GIF89a", b"GIF87a")


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--tasks", "Pong-v0"], "tasks must be a non-empty selection"),
        (["--policies", "magic"], "policies must be a non-empty selection"),
        (["--conditions", "icy"], "conditions must be a non-empty selection"),
        (["--episodes", "0"], "episodes must be an integer >= 1, got 0"),
        (["--max-steps", "0"], "max_steps must be an integer >= 1, got 0"),
        (["--jobs", "0"], "jobs must be an integer >= 1, got 0"),
    ],
)
def test_compare_reports_bad_options_without_a_traceback(tmp_path, capsys, extra, message):
    assert main(["compare", "--out", str(tmp_path), *extra]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_parallel_and_serial_runs_give_the_same_table(tmp_path):
    tables = []
    for jobs in ("1", "2"):
        out = tmp_path / jobs
        argv = ["compare", "--tasks", "PumaReach-v0", "--policies", "joint_pd", "computed_torque", "--seeds", "0", "1"]
        argv += ["--max-steps", "40", "--no-plots", "--jobs", jobs, "--out", str(out)]
        assert main(argv) == 0
        with (out / "comparison.csv").open() as handle:
            tables.append([{k: v for k, v in row.items() if k != "wall_time_s"} for row in csv.DictReader(handle)])
    assert tables[0] == tables[1]


def test_seed_independent_tasks_give_identical_episodes_for_every_seed():
    from puma_gym.compare import seed_independent

    assert seed_independent("PumaCircle-v0") and not seed_independent("PumaReach-v0")
    first, second = (run_episode("PumaCircle-v0", "task_pd", seed, max_steps=200) for seed in (0, 7))
    np.testing.assert_array_equal(first.q, second.q)
    np.testing.assert_array_equal(first.applied_torque, second.applied_torque)
    reach = [run_episode("PumaReach-v0", "joint_pd", seed, max_steps=20) for seed in (0, 7)]
    assert not np.array_equal(reach[0].q, reach[1].q)


def test_the_redesign_left_the_comparison_unchanged_to_round_off(tmp_path):
    # The fixture was written by the code before the redesign (tests/fixtures/README.md names the commit).
    # The analytic rows were equal to the last digit until the one-step redesign, which evaluates the
    # references on the control grid with numpy, every norm as sqrt(a*a + b*b + ...) and the tool
    # pose with the analytic kinematics instead of MuJoCo's site (equal to 1e-16): round-off, which
    # the closed loop carries to at most 5e-11 of a figure over the 400 steps, so they are held to 1e-9.
    import csv
    from pathlib import Path

    # Its tasks and policies, and its columns: the ones added since (the minimum-time task, its
    # policies and columns, the circle at the torque limits) are compared in their own tests. The
    # fixture's residual_sac rows were the model bundled then, since retrained on the reference bank
    # (tests/rl/test_bundled_models.py holds the new one to its study's records).
    fixture = Path(__file__).parents[1] / "fixtures" / "compare_before_redesign.csv"
    tasks = ["PumaReach-v0", "PumaCircle-v0", "PumaCircleBlend-v0"]
    policies = ["joint_pd", "task_pd", "osc", "computed_torque"]
    argv = ["compare", "--max-steps", "400", "--seeds", "0", "1", "--no-plots", "--out", str(tmp_path)]
    assert main([*argv, "--tasks", *tasks, "--policies", *policies]) == 0
    with fixture.open() as before, (tmp_path / "comparison.csv").open() as after:
        old = [row for row in csv.DictReader(before) if row["policy"] in policies]
        new = list(csv.DictReader(after))
    assert len(new) == len(old) == 24
    for row_before, row_after in zip(old, new):
        del row_before["wall_time_s"]
        assert all(row_after[key] == "" for key in ("optimal_time_s", "time_to_goal_s", "optimality_gap"))
        for key, value in row_before.items():
            try:
                assert float(row_after[key]) == pytest.approx(float(value), rel=1e-9, abs=1e-15), key
            except ValueError:
                assert row_after[key] == value, key


def test_many_seeds_run_as_one_batch_with_the_same_episodes():
    from puma_gym.evaluation.engine import Request, run
    from puma_gym.evaluation.policies import PolicySource
    from puma_gym.evaluation.protocols import condition_episode
    from puma_gym.evaluation.scheduler import plan

    seeds = list(range(16))
    specs = [condition_episode("PumaReach-v0", "friction", s, max_steps=300) for s in seeds]
    source = PolicySource("computed_torque", "registered")
    (unit,) = plan(source, specs)  # an analytic policy: one batch of the vector env
    assert unit.batched and len(unit.specs) == 16
    assert not any(u.batched for u in plan(source, specs[:15]))  # fewer: one by one is the faster way
    results = run([Request(source, specs, [True] * 16)])
    for seed, record in zip(seeds, results.records[0]):
        episode = results.kept[0][seed]
        alone = run_episode("PumaReach-v0", "computed_torque", seed, condition="friction", max_steps=300)
        assert episode.seed == record["seed"] == seed and len(episode.error) == len(alone.error) == 300
        for name in ("q", "q_reference", "x", "demanded_torque", "applied_torque", "error"):
            np.testing.assert_allclose(getattr(episode, name), getattr(alone, name), rtol=0, atol=1e-12)
        assert episode.success == alone.success and episode.diverged == alone.diverged


def test_a_learned_policy_runs_episode_by_episode():
    from puma_gym.evaluation.policies import PolicySource
    from puma_gym.evaluation.protocols import condition_episode
    from puma_gym.evaluation.scheduler import plan

    specs = [condition_episode("PumaCircle-v0", "nominal", s) for s in range(3)]
    assert [len(u.specs) for u in plan(PolicySource("residual_sac", "registered"), specs)] == [1, 1, 1]
    assert [len(u.specs) for u in plan(PolicySource("scorecard:factory", "factory"), specs)] == [1, 1, 1]


def test_min_time_rows_report_the_time_to_goal_and_the_gap_the_env_reports(tmp_path):
    import csv
    import math

    import gymnasium as gym

    from puma_gym.baselines import make_policy

    argv = ["compare", "--tasks", "PumaReachMinTime-v0", "PumaCircle-v0/min_time", "--policies", "time_optimal",
            "osc", "--seeds", "0", "--conditions", "nominal", "--no-plots", "--out", str(tmp_path)]  # fmt: skip
    assert main(argv) == 0
    with (tmp_path / "comparison.csv").open() as handle:
        rows = {(r["task"], r["policy"]): r for r in csv.DictReader(handle)}
    assert set(rows) == {("PumaReachMinTime-v0", "time_optimal"), ("PumaCircle-v0/min_time", "osc")}
    # The env's own figures, from an episode rolled out here by hand.
    env = gym.make("PumaReachMinTime-v0")
    policy = make_policy("time_optimal", env)
    observation, info = env.reset(seed=0)
    while True:
        observation, _, terminated, truncated, info = env.step(policy.predict(observation)[0])
        if terminated or truncated:
            break
    row = rows[("PumaReachMinTime-v0", "time_optimal")]
    assert float(row["time_to_goal_s"]) == info["time_to_goal"] and float(row["success_rate"]) == 1.0
    assert float(row["optimality_gap"]) == pytest.approx(info["optimality_gap"], rel=1e-12)
    assert float(row["optimal_time_s"]) == info["optimal_time"]
    circle = rows[("PumaCircle-v0/min_time", "osc")]
    assert circle["optimality_gap"] == "" and math.isfinite(float(circle["rms_error"]))
    markdown = (tmp_path / "comparison.md").read_text()
    assert "| PumaReachMinTime-v0 | nominal | time_optimal |" in markdown and "+1.7 % / +1.7 %" in markdown


def test_the_rms_after_the_start_transient_is_the_episodes_own_and_ranks_the_friction_answers(tmp_path):
    from puma_gym.tasks.transient import START_TRANSIENT

    policies = ["task_pd", "osc", "osc_adaptive"]
    config = CompareConfig(
        tasks=["PumaCircle-v0"], policies=policies, seeds=[0], out=str(tmp_path), plots=False, jobs=1
    )
    rows = {(s.condition, s.policy): s for s in compare(config).summaries}
    for (condition, policy), summary in rows.items():
        episode = run_episode("PumaCircle-v0", policy, 0, condition=condition)  # an independent rollout
        after = episode.error[episode.time > START_TRANSIENT + 1e-9]  # the step at 0.2 s is the transient's
        assert summary.rms_after_start == pytest.approx(1e3 * np.sqrt(np.mean(after**2)), rel=1e-12)
        if policy != "task_pd":  # osc's largest error is the start's (task_pd lags more as the circle runs)
            assert summary.rms_after_start < summary.rms_error
    for condition in ("nominal", "friction"):
        assert rows[(condition, "osc")].rms_after_start < rows[(condition, "task_pd")].rms_after_start
    # The friction: osc 1.6 mm after the start, osc_adaptive learns it online (0.03 mm); nominally equal.
    assert rows[("friction", "osc")].rms_after_start > 1.0
    assert rows[("friction", "osc_adaptive")].rms_after_start < 0.05
    assert rows[("nominal", "osc_adaptive")].rms_after_start == pytest.approx(
        rows[("nominal", "osc")].rms_after_start, abs=1e-3
    )
    header = (tmp_path / "comparison.csv").read_text().splitlines()[0].split(",")
    from puma_gym.compare.tables import STATISTICS_COLUMNS

    assert header[-9] == "rms_error_after_start" and header[-8:] == list(STATISTICS_COLUMNS)
    for summary in rows.values():  # one episode: its interval is its value, and it has no sample std
        stats = summary.statistics["rms_error"]
        assert stats.mean == stats.iqm == stats.mean_ci[0] == stats.iqm_ci[1]
        assert stats.mean == pytest.approx(summary.rms_error, rel=1e-12)
        assert stats.std is None and stats.count == 1


def test_without_stable_baselines3_compare_runs_the_rest_and_says_once_what_it_left_out(tmp_path, monkeypatch):
    import importlib.util

    from puma_gym.baselines import POLICIES, registry
    from puma_gym.compare import default_policies, report

    real = importlib.util.find_spec
    monkeypatch.setattr(registry, "find_spec", lambda name: None if name == "stable_baselines3" else real(name))
    learned = ["residual_sac", "residual_sac_osc", "residual_sac_plan"]
    assert [name for name in POLICIES if name not in default_policies()] == learned
    assert [name for name, spec in POLICIES.items() if spec.extra is None] == default_policies()
    with pytest.raises(ValueError, match=r"cannot run here: the rl extra is not installed \(pip install -e"):
        CompareConfig(policies=["osc", "residual_sac_osc"])
    config = CompareConfig(
        tasks=["PumaReach-v0", "PumaReachMinTime-v0"], conditions=["nominal"], seeds=[0], max_steps=20,
        out=str(tmp_path), plots=False, jobs=1,
    )  # fmt: skip
    printed = report(config)
    note = "left out residual_sac, residual_sac_osc, residual_sac_plan: the rl extra is not installed"
    assert printed.count("left out") == 1 and printed.endswith(f'{note} (pip install -e ".[rl]")')
    with (tmp_path / "comparison.csv").open() as handle:
        ran = {row["policy"] for row in csv.DictReader(handle)}
    assert ran == set(default_policies())  # every analytic and planning policy, on the tasks each is for
