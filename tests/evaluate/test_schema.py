"""The scorecard's schema and its hand-written validator, held to jsonschema on valid and broken scorecards."""

import copy
import dataclasses
import json
import math

import numpy as np
import pytest

from puma_gym.evaluate import PROTOCOLS, SCHEMA_PATH, SCHEMA_VERSION, scorecard_schema
from puma_gym.evaluate.schema import is_valid, validate
from puma_gym.evaluate.scorecard import number, read_number, scorecard
from puma_gym.evaluation.summaries import episode_record
from puma_gym.rollout import Episode

jsonschema = pytest.importorskip("jsonschema")


def entry(name):
    return {"spec": name, "kind": "registered", "algo": None, "label": name, "sha256": None, "seeds": None}


def episode(task, error, success=True, optimal=None, nominal=None, arrival=None, index=None):
    n = len(error)
    return Episode(
        task=task, condition="nominal", policy="p", seed=0, time=np.arange(1, n + 1) * 0.002, q=np.zeros((n, 3)),
        q_reference=np.zeros((n, 3)), x=np.zeros((n, 3)), x_reference=np.zeros((n, 3)),
        demanded_torque=np.zeros((n, 3)), applied_torque=np.zeros((n, 3)), error=np.array(error, dtype=float),
        torque_limits=np.ones(3), success=success, diverged=False, wall_time=0.1, optimal_time=optimal,
        time_to_goal=arrival, nominal_optimal_time=nominal, joint_limits=np.array([[-1.0, 1.0]] * 3), index=index,
    )  # fmt: skip


def tracking_card():
    episodes = [episode("PumaTrack-v0", [0.001, 0.002], index=0), episode("PumaTrack-v0", [0.003], False, index=1)]
    records = [episode_record(e) for e in episodes]
    return scorecard(PROTOCOLS["tracking"], "test", None, True, entry("joint_pd"), records,
                     [(entry("computed_torque"), records)])  # fmt: skip


def min_time_card():
    # The min_time protocol's rules without its bank: a protocol object whose source says nothing.
    protocol = dataclasses.replace(PROTOCOLS["min_time"], source=lambda split: {})
    task = "PumaReachMinTime-v0"
    episodes = [
        episode(task, [0.5, 0.004], optimal=0.2, nominal=0.19, arrival=0.21, index=0),
        episode(task, [0.5, 0.004], optimal=0.3, nominal=0.28, arrival=0.36, index=1),
        episode(task, [0.5, 0.1], success=False, optimal=0.25, nominal=0.24, arrival=math.inf, index=2),
    ]
    records = [episode_record(e) | {"condition": "friction"} for e in episodes]
    return scorecard(protocol, "test", 3, False, entry("time_optimal"), records)


def test_the_schema_is_the_shipped_file_of_its_version():
    assert scorecard_schema() == json.loads(SCHEMA_PATH.read_text())
    assert scorecard_schema()["properties"]["scorecard_version"] == {
        "const": SCHEMA_VERSION,
        "description": "the version of this schema",
    }
    jsonschema.Draft202012Validator.check_schema(scorecard_schema())


def test_a_min_time_scorecard_holds_the_gaps_against_both_optima():
    card = min_time_card()
    rows = card["episodes"]
    assert [r["gap"] for r in rows[:2]] == [pytest.approx(0.21 / 0.2 - 1), pytest.approx(0.36 / 0.3 - 1)]
    assert rows[1]["nominal_gap"] == pytest.approx(0.36 / 0.28 - 1)
    assert rows[2]["gap"] == rows[2]["time_to_goal"] == "inf" and rows[2]["index"] == 2
    assert [r["score"] for r in rows] == [pytest.approx(0.2 / 0.21), pytest.approx(0.3 / 0.36), 0.0]
    (aggregate,) = card["aggregates"]
    assert aggregate["success_rate"] == pytest.approx(2 / 3)
    assert aggregate["mean_time_to_goal"] == pytest.approx((0.21 + 0.36) / 2)
    arrived = (0.21 / 0.2 - 1 + 0.36 / 0.3 - 1) / 2
    assert aggregate["gap"] == {
        "mean": "inf",
        "median": pytest.approx(0.2),
        "worst": "inf",
        "arrived_mean": pytest.approx(arrived),
    }
    assert aggregate["nominal_gap"]["median"] == pytest.approx(0.36 / 0.28 - 1)
    gap = aggregate["statistics"]["gap"]
    assert gap["mean"] == gap["mean_ci"][1] == gap["std"] == "inf" and gap["count"] == 3
    assert gap["iqm"] == "inf"  # three values: nothing is cut, the pair not reached stays
    assert aggregate["statistics"]["score"]["mean"] == pytest.approx((0.2 / 0.21 + 0.3 / 0.36) / 3)


def test_number_writes_infinity_as_a_string_and_refuses_nan():
    assert number(math.inf) == "inf" and read_number("inf") == math.inf and number(1) == 1.0
    with pytest.raises(ValueError, match="NaN"):
        number(math.nan)


def broken(card, change):
    card = copy.deepcopy(card)
    change(card)
    return card


def _set(path, value):
    def change(card):
        node = card
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value

    return change


def _delete(path):
    def change(card):
        node = card
        for key in path[:-1]:
            node = node[key]
        del node[path[-1]]

    return change


TRACKING_BREAKS = [
    _set(["scorecard_version"], 1),
    _set(["protocol", "name"], "Golf course"),  # a name is lower-case letters, digits and _
    _set(["protocol", "objective"], "min_time"),  # then its rows must be gaps
    _set(["protocol", "split"], "train"),
    _set(["protocol", "version"], 0),
    _set(["protocol", "complete"], "yes"),
    _set(["protocol", "episodes_per_group"], 0),
    _delete(["package", "version"]),
    _set(["package", "extra"], 1),
    _set(["policy", "kind"], "magic"),
    _set(["policy", "sha256"], "abc"),
    _set(["episodes"], []),
    _set(["episodes", 0, "success"], 1),  # a number is no boolean
    _set(["episodes", 0, "seed"], True),  # a boolean is no integer
    _set(["episodes", 0, "rms_error"], "infinite"),
    _set(["episodes", 0, "rms_error"], None),
    _set(["episodes", 0, "saturated_steps"], -1),
    _delete(["episodes", 0, "joint_limit_steps"]),
    _set(["episodes", 0, "gap"], 0.1),  # nor a gap
    _delete(["episodes", 1, "unit"]),
    _set(["aggregates", 0, "success_rate"], 1.5),
    _set(["aggregates", 0, "unit"], "inch"),
    _delete(["aggregates", 0, "rms_error"]),
    _delete(["aggregates", 0, "statistics", "rms_error"]),
    _set(["aggregates", 0, "statistics", "rms_error", "mean_ci"], [0.1]),
    _set(["aggregates", 0, "statistics", "rms_error", "std"], "large"),
    _delete(["aggregates", 0, "statistics", "success", "iqm"]),
    _set(["policy", "seeds"], [{"seed": 0, "spec": "a.zip", "sha256": None}]),  # one seed is no seeds
    _set(["references", 0, "aggregates", 0, "episodes"], 0),
    _set(["references", 0, "surprise"], True),
]
MIN_TIME_BREAKS = [
    _set(["episodes", 0, "gap"], None),
    _delete(["episodes", 0, "nominal_gap"]),
    _set(["episodes", 0, "optimal_time"], -0.1),
    _set(["episodes", 0, "rms_error"], 1.0),  # a tracking column
    _set(["aggregates", 0, "gap", "mean"], "nan"),
    _delete(["aggregates", 0, "nominal_gap", "worst"]),
    _set(["aggregates", 0, "mean_time_to_goal"], "inf"),
    _set(["aggregates", 0, "gap", "arrived_mean"], "inf"),  # over arrivals: always finite
    _set(["episodes", 0, "score"], 1.2),
    _delete(["aggregates", 0, "statistics", "score"]),
]


@pytest.mark.parametrize("make", [tracking_card, min_time_card])
def test_both_validators_accept_a_scorecard_and_its_json_round_trip(make):
    card = json.loads(json.dumps(make()))
    validate(card)
    jsonschema.validate(card, scorecard_schema())


@pytest.mark.parametrize(
    ("make", "change"), [(tracking_card, c) for c in TRACKING_BREAKS] + [(min_time_card, c) for c in MIN_TIME_BREAKS]
)
def test_both_validators_reject_a_broken_scorecard(make, change):
    card = broken(json.loads(json.dumps(make())), change)
    assert not jsonschema.Draft202012Validator(scorecard_schema()).is_valid(card)
    assert not is_valid(card)
    with pytest.raises(ValueError, match=r"the scorecard does not follow its schema: \$"):
        validate(card)


def test_the_validator_refuses_a_keyword_it_does_not_implement():
    with pytest.raises(ValueError, match=r"does not implement: \['uniqueItems'\]"):
        validate([1, 1], {"type": "array", "uniqueItems": True})
