"""The minimum-time goal bank: its rule, its splits, its stored optima against fresh solves, its file's
checksum, and resets from it that cost no solve."""

import json
import math
import shutil

import gymnasium as gym
import numpy as np
import pytest

import puma_gym  # noqa: F401  (registers the ids)
from puma_gym import Puma
from puma_gym.planning import min_time_point_to_point
from puma_gym.tasks import goal_bank
from puma_gym.tasks.goal_bank import BANK_FILE, PLANTS, SPLITS, load_bank

ENV_ID = "PumaReachMinTime-v0"


@pytest.fixture(scope="module")
def banks():
    return {split: load_bank(split) for split in SPLITS}


def test_the_splits_are_as_documented_and_never_share_a_pair(banks):
    sizes = {split: len(bank) for split, bank in banks.items()}
    assert sizes == goal_bank.SPLIT_SIZES
    keys = {split: {(*p.start.tolist(), *p.goal.tolist()) for p in bank.pairs} for split, bank in banks.items()}
    assert all(len(keys[s]) == sizes[s] for s in SPLITS)  # no pair twice within a split
    assert not (keys["train"] & keys["validation"] or keys["train"] & keys["test"] or keys["validation"] & keys["test"])
    assert BANK_FILE.stat().st_size < 1_000_000  # small enough to ship


def test_every_pair_obeys_the_rule(banks):
    robot = Puma()
    limits, holdable = robot.joint_limits, goal_bank.HOLDING_HEADROOM * robot.torque_limits
    for bank in banks.values():
        assert bank.version == goal_bank.BANK_VERSION and bank.rule == goal_bank.RULE
        for pair in bank.pairs:
            for q in (pair.start, pair.goal):
                assert np.all(q >= limits[:, 0] + goal_bank.MARGIN) and np.all(q <= limits[:, 1] - goal_bank.MARGIN)
                assert np.all(np.abs(robot.gravity(q)) <= holdable)  # holdable, with headroom
            assert np.max(np.abs(pair.goal - pair.start)) >= goal_bank.SHORTEST_MOVE  # not trivial
            assert set(pair.optimal_time) == set(PLANTS) and all(t > 0 for t in pair.optimal_time.values())


def test_stored_optima_equal_fresh_solves(banks):
    """A sample of every split re-solved with the options the file records: every optimum to 1e-5 of
    itself. The file was solved by the planner's first formulation (the NLP as one expanded graph);
    the mapped one solves the same problem, and IPOPT's tolerance (1e-6) leaves its durations within
    a few 1e-6 of each other's (the same code reproduces them to the last digit)."""
    robot = Puma()
    recorded = banks["test"].solver
    rng = np.random.default_rng(0)
    for split, bank in banks.items():
        for index in rng.choice(len(bank), size=2, replace=False):
            pair = bank[int(index)]
            for plant in PLANTS:
                options = {k: v for k, v in recorded["options"][plant].items()}
                fresh = min_time_point_to_point(robot, pair.start, pair.goal, **options)
                assert fresh.success, (split, index, plant)
                assert fresh.duration == pytest.approx(pair.optimal_time[plant], rel=1e-5), (split, index, plant)


def test_a_bank_file_that_fails_its_checksum_is_refused(tmp_path):
    edited = tmp_path / "bank.json"
    shutil.copy(BANK_FILE, edited)
    data = json.loads(edited.read_text())
    data["splits"]["test"][0]["optimal_time"]["nominal"] *= 0.5  # a flattering optimum
    edited.write_text(json.dumps(data))
    with pytest.raises(ValueError, match="fails its checksum"):
        load_bank("test", edited)
    with pytest.raises(ValueError, match=r"split must be one of \['train', 'validation', 'test'\]"):
        load_bank("holdout")
    with pytest.raises(ValueError, match="no goal bank at"):
        load_bank("test", tmp_path / "missing.json")


@pytest.mark.parametrize(("kwargs", "plant"), [({}, "nominal"), ({"friction_scale": 1.0}, "friction")])
def test_a_bank_reset_costs_no_solve_and_reports_the_plants_optimum(kwargs, plant, monkeypatch, banks):
    env = gym.make(ENV_ID, bank="validation", **kwargs)
    from puma_gym.planning import references

    def no_solve(*args, **kw):
        raise AssertionError("a bank reset solved")

    monkeypatch.setattr(references, "plant_min_time_motion", no_solve)
    monkeypatch.setattr(references, "min_time_motion", no_solve)
    for seed in range(5):
        observation, info = env.reset(seed=seed)
        pair = banks["validation"][info["pair"]]
        np.testing.assert_array_equal(observation[0:3], pair.start)
        np.testing.assert_array_equal(observation[6:9], pair.goal)
        assert info["optimal_time"] == pair.optimal_time[plant]
        assert info["nominal_optimal_time"] == pair.optimal_time["nominal"]
    observation, info = env.reset(options={"pair": 7})  # a pair by its index
    assert info["pair"] == 7 and info["optimal_time"] == banks["validation"][7].optimal_time[plant]


def test_any_other_start_and_goal_still_solves_at_reset():
    env = gym.make(ENV_ID, bank="test", friction_scale=2.0)  # a plant the bank does not hold
    start, goal = np.array([0.1, 0.2, 0.0]), np.array([0.3, 0.5, -0.2])
    _, info = env.reset(seed=0, options={"start": start, "goal": goal})
    from puma_gym.planning.references import plant_min_time_motion

    expected = plant_min_time_motion(Puma(), start, goal, friction_scale=2.0)
    assert info["optimal_time"] == expected.duration and info["plan_status"] == "SOLVED"
    _, info = env.reset(seed=0, options={"pair": 3})  # the bank's pair, its plant not stored: solved
    assert info["pair"] == 3 and math.isfinite(info["optimal_time"])


@pytest.mark.parametrize(
    ("kwargs", "options", "message"),
    [
        ({"bank": "holdout"}, None, r"split must be one of"),
        ({"bank": "test", "goal": "random"}, None, "give a goal or a bank, not both"),
        ({"bank": "test", "reset_noise_scale": 0.01}, None, "reset_noise_scale must be 0 with a bank"),
        ({"bank": "test"}, {"pair": 10_000}, r"reset option 'pair' must be an integer in \[0, 249\]"),
        ({}, {"pair": 0}, "reset option 'pair' needs a bank"),
        ({}, {"start": [0.0, 0.0, 0.0]}, "reset options 'start' and 'goal' go together"),
        ({}, {"goal_pose": [0.0, 0.0, 0.0]}, "reset options must be 'pair'"),
        ({}, {"start": [0.0, 0.0, 9.0], "goal": [0.1, 0.1, 0.1]}, "start"),
    ],
)
def test_bad_bank_arguments_and_reset_options_are_named(kwargs, options, message):
    with pytest.raises(ValueError, match=message):
        env = gym.make(ENV_ID, **kwargs)
        env.reset(seed=0, options=options)


def test_tracking_tasks_take_no_reset_options():
    with pytest.raises(ValueError, match="the 'circle' task takes no reset options"):
        gym.make("PumaCircle-v0").reset(seed=0, options={"pair": 0})
