"""`puma-gym evaluate`: a registered policy, an SB3 zip and a module:factory policy scored on
their protocols, against hand rollouts and against `puma-gym compare`; bad input and nothing half-written."""

import hashlib
import json
import math

import gymnasium as gym
import numpy as np
import pytest

import puma_gym
from puma_gym.baselines import make_policy
from puma_gym.cli import main
from puma_gym.evaluate import PROTOCOLS, EvaluateConfig, evaluate, selected_episodes, validate
from puma_gym.evaluate.scorecard import read_number
from puma_gym.evaluation.protocols import CONDITIONS
from puma_gym.tasks.reference_bank import load_references

TRACKING = PROTOCOLS["tracking"]
METRIC = {"PumaTrack-v0": "position_error", "PumaTrackJoint-v0": "joint_error"}


def hand_rms(env_id, condition, index, policy_of, metric, split="test"):
    """The RMS of the tracking error of one bank episode rolled out here, in mm or mrad: an independent loop."""
    env = gym.make(env_id, split=split, **CONDITIONS[condition])
    policy = policy_of(env)
    observation, _ = env.reset(seed=0, options={"index": index})
    errors, successes = [], []
    while True:
        action, _ = policy.predict(observation, deterministic=True)
        observation, _, terminated, truncated, info = env.step(action)
        errors.append(info[metric])
        successes.append(info["is_success"])
        if terminated or truncated:
            break
    env.close()
    return 1e3 * math.sqrt(sum(e * e for e in errors) / len(errors)), successes[-1], len(errors)


def check_files(result):
    card = json.loads(result.files["json"].read_text())
    validate(card)
    assert card == json.loads(json.dumps(result.card))
    assert result.files["md"].read_text().startswith(f"# Scorecard: {card['policy']['label']} on tracking v2")
    assert result.files["png"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    return card


@pytest.fixture(scope="module")
def joint_pd_card(tmp_path_factory):
    out = tmp_path_factory.mktemp("joint_pd")
    result = evaluate(EvaluateConfig(policy="joint_pd", protocol="tracking", episodes=2, out=str(out), jobs=2))
    return result, check_files(result)


def test_a_registered_policy_is_scored_on_the_reduced_protocol(joint_pd_card):
    result, card = joint_pd_card
    banks = {task: load_references("test", space) for task, space in (("PumaTrack-v0", "task"),
                                                                         ("PumaTrackJoint-v0", "joint"))}  # fmt: skip
    assert card["protocol"] | {"description": ""} == {
        "name": "tracking", "version": 2, "objective": "tracking", "split": "test", "description": "",
        "held_out": True, "tasks": ["PumaTrack-v0", "PumaTrackJoint-v0"],
        "conditions": {"nominal": {}, "friction": {"friction_scale": 1.0}},
        "episodes_per_group": 2, "complete": False,
        "source": {"reference_banks": {task: {"split": "test", "version": bank.version, "sha256": bank.sha256,
                                              "episodes": 256} for task, bank in banks.items()}},
    }  # fmt: skip
    assert card["package"] == {"name": "puma_gym", "version": puma_gym.__version__}
    assert card["policy"] == {
        "spec": "joint_pd", "kind": "registered", "algo": None, "label": "joint_pd", "sha256": None, "seeds": None,
        "model": "nominal",  # the model of the plant it is built on
    }  # fmt: skip
    # The first 2 test references of each id, nominal and with friction.
    keys = [(r["task"], r["condition"], r["index"]) for r in card["episodes"]]
    assert keys == [(t, c, k) for t in banks for c in ("nominal", "friction") for k in (0, 1)]
    for row in card["episodes"]:
        rms, success, steps = hand_rms(
            row["task"], row["condition"], row["index"], lambda env: make_policy("joint_pd", env), METRIC[row["task"]]
        )
        assert row["rms_error"] == pytest.approx(rms, rel=1e-9) and row["success"] == success and row["steps"] == steps
        assert row["unit"] == ("mm" if row["task"] == "PumaTrack-v0" else "mrad") and row["policy_seed"] is None
    # The aggregates: the RMS over every step of a group's episodes, the mean success, and the
    # statistics over the episodes' own RMS errors.
    rows = [r for r in card["episodes"] if r["task"] == "PumaTrack-v0" and r["condition"] == "friction"]
    aggregate = next(a for a in card["aggregates"] if a["task"] == "PumaTrack-v0" and a["condition"] == "friction")
    pooled = math.sqrt(sum(r["rms_error"] ** 2 * r["steps"] for r in rows) / sum(r["steps"] for r in rows))
    assert aggregate["rms_error"] == pytest.approx(pooled, rel=1e-12) and aggregate["episodes"] == 2
    stats = aggregate["statistics"]["rms_error"]
    values = [r["rms_error"] for r in rows]
    assert stats["mean"] == pytest.approx(np.mean(values), rel=1e-12) and stats["count"] == 2
    assert stats["std"] == pytest.approx(np.std(values, ddof=1), rel=1e-12)  # the sample std
    assert min(values) <= stats["mean_ci"][0] <= stats["mean"] <= stats["mean_ci"][1] <= max(values)
    assert stats["iqm"] == stats["mean"]  # two values: nothing to cut
    saturated = aggregate["statistics"]["saturated_steps"]
    assert saturated["mean"] == np.mean([r["saturated_steps"] for r in rows])
    assert all(0 <= r["joint_limit_steps"] <= r["steps"] for r in card["episodes"])
    assert [r["policy"]["label"] for r in card["references"]] == ["computed_torque"]
    text = result.files["md"].read_text()
    assert "| computed_torque (reference) | PumaTrack-v0 | friction | 2 |" in text and "sample std" in text


def test_compare_gives_the_same_numbers_for_the_same_episodes(joint_pd_card, tmp_path):
    from puma_gym.compare import summarize
    from puma_gym.evaluation.engine import Request, run
    from puma_gym.evaluation.policies import PolicySource

    _, card = joint_pd_card
    # The same episodes through compare's path (the engine and summarize), grouped by (task, condition).
    specs = selected_episodes(TRACKING, "test", 2)
    records = run([Request(PolicySource("joint_pd", "registered"), specs)]).records[0]
    groups = {}
    for record in records:
        groups.setdefault((record["task"], record["condition"]), []).append(record)
    rows = {key: summarize(group) for key, group in groups.items()}
    assert len(rows) == len(card["aggregates"]) == 4
    for aggregate in card["aggregates"]:
        summary = rows[(aggregate["task"], aggregate["condition"])]
        assert summary.episodes == aggregate["episodes"] and summary.unit == aggregate["unit"]
        for name in ("rms_error", "max_error", "final_error", "success_rate"):
            assert read_number(aggregate[name]) == getattr(summary, name), name  # the same code: to the last digit
        assert aggregate["statistics"]["rms_error"]["mean_ci"] == list(summary.statistics["rms_error"].mean_ci)


def test_the_course_protocol_is_the_course_once_each_and_not_held_out(tmp_path):
    course = PROTOCOLS["course"]
    assert course.version == 1 and not course.held_out and course.splits == ("test",)
    assert [(s.task, s.condition, s.seed) for s in course.episodes("test")] == [
        (t, c, 0) for t in ("PumaReach-v0", "PumaCircle-v0", "PumaCircleBlend-v0") for c in ("nominal", "friction")
    ]
    config = EvaluateConfig(policy="osc", protocol="course", references=False, out=str(tmp_path), jobs=1)
    card = evaluate(config).card
    validate(card)
    assert card["protocol"]["held_out"] is False and card["protocol"]["complete"]
    assert "Not held out" in (tmp_path / "osc_course_test.md").read_text()


@pytest.mark.heavy
def test_a_factory_policy_is_scored_and_jobs_do_not_change_the_scorecard(tmp_path):
    spec = "scorecard_policies:gravity_hold"
    cards = []
    for jobs in (1, 2):
        config = EvaluateConfig(
            protocol="tracking", policy=spec, episodes=1, references=False, out=str(tmp_path / str(jobs)), jobs=jobs
        )
        cards.append(check_files(evaluate(config)))
    assert cards[0] == cards[1]
    card = cards[0]
    assert card["policy"] == {"spec": spec, "kind": "factory", "algo": None, "label": spec, "sha256": None,
                              "model": None, "seeds": None}  # fmt: skip
    assert card["references"] == []
    from scorecard_policies import gravity_hold

    row = card["episodes"][-1]  # the joint bank's first reference, with friction
    assert (row["task"], row["condition"], row["index"]) == ("PumaTrackJoint-v0", "friction", 0)
    rms, success, _ = hand_rms(row["task"], row["condition"], row["index"], gravity_hold, "joint_error")
    assert row["rms_error"] == pytest.approx(rms, rel=1e-12) and row["success"] == success
    assert (tmp_path / "1" / "scorecard_policies_gravity_hold_tracking_test.json").is_file()


def test_a_policy_of_several_training_seeds_is_scored_with_each_seeds_figures(tmp_path):
    specs = ["scorecard_policies:gravity_hold", "scorecard_policies:gravity_hold_soft"]
    config = EvaluateConfig(protocol="tracking", policy=specs, policy_seeds=[3, 7], label="gravity_hold",
                            episodes=2, references=False, out=str(tmp_path), jobs=1)  # fmt: skip
    card = evaluate(config).card
    validate(card)
    assert card["policy"]["label"] == "gravity_hold"
    assert [s["seed"] for s in card["policy"]["seeds"]] == [3, 7] and card["policy"]["seeds"][1]["spec"] == specs[1]
    assert [r["policy_seed"] for r in card["episodes"]] == [3] * 8 + [7] * 8  # every seed on every episode
    aggregate = card["aggregates"][0]
    rows = {s: [r["rms_error"] for r in card["episodes"] if r["policy_seed"] == s and r["task"] == aggregate["task"]
                and r["condition"] == aggregate["condition"]] for s in (3, 7)}  # fmt: skip
    stats = aggregate["statistics"]["rms_error"]
    assert stats["count"] == aggregate["episodes"] == 4
    assert [(s["seed"], s["mean"]) for s in stats["seeds"]] == [
        (3, pytest.approx(np.mean(rows[3]), rel=1e-12)),
        (7, pytest.approx(np.mean(rows[7]), rel=1e-12)),
    ]
    assert stats["mean"] == pytest.approx(np.mean(rows[3] + rows[7]), rel=1e-12)
    assert stats["std"] == pytest.approx(np.std(rows[3] + rows[7], ddof=1), rel=1e-12)
    assert "3: " in (tmp_path / "gravity_hold_tracking_test.md").read_text()
    with pytest.raises(ValueError, match="policy_seeds must be 2 distinct seeds"):
        EvaluateConfig(protocol="tracking", policy=specs, policy_seeds=[1, 1])
    with pytest.raises(ValueError, match="several policies are one policy's training seeds"):
        EvaluateConfig(protocol="tracking", policy=["osc", "joint_pd"])


@pytest.mark.heavy
def test_an_sb3_zip_is_scored_with_its_algorithm(tmp_path):
    import torch
    from stable_baselines3 import SAC

    torch.set_num_threads(1)  # as the training code does: one core per run
    # On the minimum-time protocol: its two episodes (one pair, nominal and with friction) are
    # short, and SAC's predict, not the physics, is what such a test pays for per step.
    env = gym.make("PumaReachMinTime-v0")
    model = SAC("MlpPolicy", env, seed=0, learning_starts=10, buffer_size=200)
    model.learn(50)  # a tiny, barely trained agent
    path = tmp_path / "tiny_sac.zip"
    model.save(path)
    result = evaluate(
        EvaluateConfig(
            protocol="min_time", policy=str(path), algo="sac", episodes=1, references=False, out=str(tmp_path), jobs=1
        )
    )
    card = json.loads(result.files["json"].read_text())
    validate(card)
    assert card["policy"] == {"spec": str(path), "kind": "sb3_zip", "algo": "sac", "label": "tiny_sac", "model": None,
                              "sha256": hashlib.sha256(path.read_bytes()).hexdigest(), "seeds": None}  # fmt: skip
    loaded = SAC.load(path, device="cpu")
    row = card["episodes"][1]  # the test bank's first pair, with friction
    assert (row["condition"], row["index"]) == ("friction", 0)
    hand = gym.make("PumaReachMinTime-v0", bank="test", **CONDITIONS["friction"])
    observation, _ = hand.reset(seed=0, options={"pair": 0})
    steps = 0
    while True:  # an independent loop: the loaded agent on the env, no rollout module
        observation, _, terminated, truncated, info = hand.step(loaded.predict(observation, deterministic=True)[0])
        steps += 1
        if terminated or truncated:
            break
    assert row["steps"] == steps and row["success"] == info["is_success"]
    assert read_number(row["time_to_goal"]) == info["time_to_goal"]


def test_a_zip_that_does_not_load_or_does_not_fit_is_refused_before_anything_runs(tmp_path):
    from stable_baselines3 import SAC

    broken = tmp_path / "broken.zip"
    broken.write_bytes(b"not a zip at all")
    with pytest.raises(ValueError, match=r"policy '.*broken.zip' is not a sac model zip that loads"):
        evaluate(EvaluateConfig(protocol="tracking", policy=str(broken), algo="sac", out=str(tmp_path / "a")))
    other = tmp_path / "min_time_agent.zip"
    SAC("MlpPolicy", gym.make("PumaReachMinTime-v0"), seed=0).save(other)  # 16 observations, not 37
    with pytest.raises(ValueError, match=r"was trained on observations of shape \(16,\), PumaTrack-v0 has \(37,\)"):
        evaluate(EvaluateConfig(protocol="tracking", policy=str(other), algo="sac", out=str(tmp_path / "b")))
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


def test_without_stable_baselines3_a_zip_or_a_learned_name_is_refused_naming_the_rl_extra(
    tmp_path, monkeypatch, capsys
):
    import importlib.util

    from puma_gym.baselines import registry
    from puma_gym.cli import main

    real = importlib.util.find_spec
    monkeypatch.setattr(registry, "find_spec", lambda name: None if name == "stable_baselines3" else real(name))
    model = tmp_path / "agent.zip"
    model.write_bytes(b"never read")
    assert (
        main(
            [
                "evaluate",
                "--protocol",
                "tracking",
                "--policy",
                str(model),
                "--algo",
                "sac",
                "--out",
                str(tmp_path / "a"),
            ]
        )
        == 2
    )
    assert f"policy '{model}' needs the rl extra: pip install -e \".[rl]\"" in capsys.readouterr().err
    assert (
        main(["evaluate", "--protocol", "tracking", "--policy", "residual_sac_osc", "--out", str(tmp_path / "b")]) == 2
    )
    assert "policy 'residual_sac_osc' cannot run here: the rl extra is not installed" in capsys.readouterr().err
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


def test_a_policy_that_fails_mid_run_leaves_nothing_written(tmp_path):
    out = tmp_path / "out"
    with pytest.raises(RuntimeError, match="the policy broke"):
        evaluate(
            EvaluateConfig(protocol="tracking", policy="scorecard_policies:failing", episodes=1, out=str(out), jobs=1)
        )
    assert not out.exists()


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (
            ["--policy", "joint_pd", "--protocol", "golf"],
            "protocol must be one of ['tracking', 'course', 'min_time'], got 'golf'",
        ),
        (["--policy", "joint_pd", "--split", "train"], "split must be one of ['validation', 'test'] for the tracking"),
        (["--policy", "joint_pd", "--episodes", "0"], "episodes must be an integer >= 1, got 0"),
        (
            ["--policy", "joint_pd", "--episodes", "257"],
            "episodes must be an integer in [1, 256] for the tracking protocol",
        ),
        (["--policy", "joint_pd", "--jobs", "0"], "jobs must be an integer >= 1, got 0"),
        (["--policy", "joint_pd", "--tasks", "PumaReach-v0"], "tasks must be a non-empty selection of the tracking"),
        ([], "policy must be given"),
        (["--policy", "joint_pd"], "protocol must be given: one of ['tracking', 'course', 'min_time']"),
        (["--policy", "magic"], "policy must be a registered name (joint_pd, "),
        (["--policy", "time_optimal"], "policy 'time_optimal' is a min_time policy, not for PumaTrack-v0"),
        (["--policy", "joint_pd", "--algo", "sac"], "algo is for an SB3 model zip only"),
        (["--policy", "model.zip"], "algo must name the algorithm of the model zip model.zip"),
        (["--policy", "model.zip", "--algo", "dqn"], "algo must be one of ['a2c', 'ddpg', 'ppo', 'sac', 'td3']"),
        (["--policy", "missing.zip", "--algo", "sac"], "policy 'missing.zip' is no file"),
        (["--policy", "no_such_module:factory"], "policy 'no_such_module:factory' does not load: No module named"),
        (["--policy", "scorecard_policies:absent"], "policy 'scorecard_policies:absent' does not load"),
        (["--policy", "scorecard_policies:NOT_CALLABLE"], "is not callable"),
        (["--policy", "scorecard_policies:no_predict"], "returned object, which has no predict"),
    ],
)
def test_bad_input_is_a_clear_error_naming_the_argument_and_writes_nothing(tmp_path, capsys, flags, message):
    out = tmp_path / "out"
    protocol = [] if "--protocol" in flags or flags == ["--policy", "joint_pd"] else ["--protocol", "tracking"]
    assert main(["evaluate", *flags, *protocol, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not out.exists()


def test_out_must_not_be_a_file(tmp_path):
    target = tmp_path / "file"
    target.write_text("")
    with pytest.raises(ValueError, match="out must be a folder"):
        EvaluateConfig(protocol="tracking", policy="joint_pd", out=str(target))


def test_the_reduced_protocol_keeps_the_first_episodes_of_each_group():
    full = TRACKING.episodes("test")
    reduced = selected_episodes(TRACKING, "test", 3)
    assert [s.index for s in reduced if s.group == ("PumaTrackJoint-v0", "friction")] == [0, 1, 2]
    assert [s for s in full if s in reduced] == reduced and len(reduced) == 3 * 4
    assert selected_episodes(TRACKING, "test", None) == full and len(full) == 4 * 256


@pytest.mark.heavy
def test_a_residual_zip_of_puma_gym_train_is_scored_as_its_residual_policy(tmp_path):
    # The bundled minimum-time model is such a zip (+ sidecar naming its base and that it acts on the
    # plan): given as a file it must score what the registered name scores, not a bare agent's actions.
    from puma_gym.rl.registry import PRETRAINED

    bundled = PRETRAINED["residual_sac_plan"]
    if not bundled.present():
        pytest.skip("no bundled model in this checkout")
    cards = [
        evaluate(EvaluateConfig(protocol="min_time", policy=spec, algo=algo, episodes=1, references=False,
                                out=str(tmp_path / name), jobs=1)).card
        for name, spec, algo in (("zip", str(bundled.path), "sac"), ("name", "residual_sac_plan", None))
    ]  # fmt: skip
    assert cards[0]["policy"]["kind"] == "sb3_zip" and cards[1]["policy"]["kind"] == "registered"
    assert cards[0]["episodes"] == cards[1]["episodes"] and cards[0]["aggregates"] == cards[1]["aggregates"]
    with pytest.raises(ValueError, match=r"is a residual agent of puma-gym train: its algo is sac, not td3"):
        evaluate(EvaluateConfig(protocol="min_time", policy=str(bundled.path), algo="td3", out=str(tmp_path / "b")))


@pytest.mark.heavy
def test_a_zip_of_puma_gym_train_on_the_track_task_is_scored_on_the_tracking_protocol(tmp_path):
    # A tiny residual on osc, trained on the bank's train references and chosen on validation ones,
    # scored as its residual policy (its sidecar's base and scale), not as a bare agent.
    from puma_gym.rl.registry import residual_policy

    argv = ["train", "--env", "PumaTrack-v0", "--base", "osc", "--bank", "--eval-episodes", "1", "--timesteps", "60",
            "--eval-every", "30", "--no-progress", "--out", str(tmp_path / "runs")]  # fmt: skip
    assert main(argv) == 0
    (zip_path,) = (tmp_path / "runs").glob("*/best_model.zip")
    # Trained on the task space's references: refused on the joint-space id, scored on its own.
    config = EvaluateConfig(protocol="tracking", policy=str(zip_path), algo="sac", episodes=1, out=str(tmp_path / "a"))
    with pytest.raises(ValueError, match="not for the track task \\(its error in joint space\\)"):
        evaluate(config)
    config = EvaluateConfig(protocol="tracking", tasks=["PumaTrack-v0"], policy=str(zip_path), algo="sac",
                            episodes=1, references=False, out=str(tmp_path / "card"), jobs=1)  # fmt: skip
    card = evaluate(config).card
    validate(card)
    assert card["protocol"]["tasks"] == ["PumaTrack-v0"] and not card["protocol"]["complete"]
    assert not (tmp_path / "a").exists()
    assert card["policy"]["kind"] == "sb3_zip" and card["policy"]["sha256"] is not None
    row = card["episodes"][0]
    assert (row["task"], row["condition"], row["index"]) == ("PumaTrack-v0", "nominal", 0)
    rms, success, steps = hand_rms("PumaTrack-v0", "nominal", 0, lambda env: residual_policy(zip_path, env),
                                   "position_error")  # fmt: skip
    assert row["rms_error"] == pytest.approx(rms, rel=1e-9) and row["steps"] == steps and row["success"] == success
    assert card["aggregates"][0]["statistics"]["rms_error"]["count"] == 1
