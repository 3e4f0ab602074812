"""A task of your own, as docs/environments.md shows it: an objective built on ``Tracking``, a task
builder and ``register_task``; compare, a scorecard and a sweep then run it without an edit to the package.

Spawned worker processes are handed the task's registration as they are handed the policies
registered here (``baselines.policy_workers``).
"""

import dataclasses
import json

import gymnasium as gym
import pytest

from puma_gym.compare import CompareConfig, compare
from puma_gym.evaluate import EvaluateConfig, evaluate
from puma_gym.evaluation.protocols import PROTOCOLS, Protocol, condition_episode, register_protocol
from puma_gym.evaluation.summaries import episode_record
from puma_gym.registration import REGISTRATIONS, Registration, register_task
from puma_gym.rollout import run_spec, task_objective
from puma_gym.sweep import SweepConfig
from puma_gym.sweep import run as run_sweep
from puma_gym.tasks import Tracking, circle_task

ENV_ID = "MyShortCircle-v0"
STEPS = 100  # 0.2 s of the circle


class SquaredTracking(Tracking):
    """Tracking with a squared error term: the observation, the metric and the columns are Tracking's."""

    name = "squared_tracking"

    def reward(self, state, action, progress, success, values, ops):
        terms = super().reward(state, action, progress, success, values, ops)
        terms["tracking"] = -self.settings.tracking_weight * terms["tracking"] ** 2
        return terms


OBJECTIVE = SquaredTracking()


def short_circle(context, **kwargs):
    return dataclasses.replace(circle_task(context, **kwargs), objective=OBJECTIVE, steps=STEPS)


@pytest.fixture(scope="module")
def registered():
    register_task(ENV_ID, Registration(short_circle, summary="the circle's first 0.2 s", objective=OBJECTIVE,
                                       survival_tolerance=5.0))  # fmt: skip
    yield ENV_ID
    REGISTRATIONS.pop(ENV_ID)
    gym.registry.pop(ENV_ID)


def test_the_task_is_an_env_and_its_registration_answers(registered):
    env = gym.make(registered)
    env.reset(seed=0)
    assert env.unwrapped.task.objective is OBJECTIVE and env.unwrapped.episode_steps == STEPS
    assert task_objective(registered) is OBJECTIVE and REGISTRATIONS[registered].error_unit == "mm"
    with pytest.raises(ValueError, match="registered already"):
        register_task(registered, REGISTRATIONS[registered])


def test_compare_runs_the_task_with_the_tracking_policies(registered, tmp_path):
    config = CompareConfig(tasks=[registered], policies=["osc"], seeds=[0], max_steps=50, out=str(tmp_path),
                           plots=False, jobs=1)  # fmt: skip
    (summary,) = [s for s in compare(config).summaries if s.condition == "nominal"]
    assert summary.task == registered and summary.unit == "mm" and summary.objective is OBJECTIVE
    assert summary.rms_error < 5.0 and summary.optimality_gap is None
    assert (tmp_path / "comparison.md").read_text().count(registered) >= 1


def test_worker_processes_are_given_the_task_and_score_it_as_this_process_does(registered, tmp_path):
    # Two spawned workers know only the built-in ids until the payload hands them this one.
    kwargs = {"tasks": [registered], "policies": ["osc", "joint_pd"], "seeds": [0], "max_steps": 50, "plots": False}
    alone = compare(CompareConfig(**kwargs, out=str(tmp_path / "alone"), jobs=1)).records
    spawned = compare(CompareConfig(**kwargs, out=str(tmp_path / "spawned"), jobs=2)).records
    assert set(spawned) == set(alone) and len(alone) == 4
    for key, rows in alone.items():
        assert [r["rms_error"] for r in spawned[key]] == [r["rms_error"] for r in rows]
        assert {r["worker"] for r in spawned[key]} != {r["worker"] for r in rows}  # run elsewhere


def test_evaluate_scores_a_protocol_of_the_task_as_its_objective_says(registered, tmp_path):
    protocol = Protocol(
        name="my_circle",
        version=1,
        description="the short circle from two seeds",
        objective=OBJECTIVE.name,
        tasks=(registered,),
        splits=("test",),
        references=(),
        episodes=lambda split: [condition_episode(registered, c, s) for c in ("nominal", "friction") for s in (0, 1)],
        held_out=False,
    )
    register_protocol(protocol)
    try:
        with pytest.raises(ValueError, match="the protocol 'my_circle' exists"):
            register_protocol(protocol)
        # puma-gym evaluate by name, on two spawned workers: the card is validated against the shipped schema.
        card = evaluate(EvaluateConfig(protocol="my_circle", policy="osc", out=str(tmp_path), jobs=2)).card
    finally:
        PROTOCOLS.pop("my_circle")
    assert card["protocol"]["name"] == "my_circle" and card["protocol"]["objective"] == "squared_tracking"
    assert [a["condition"] for a in card["aggregates"]] == ["nominal", "friction"]
    assert all(a["unit"] == "mm" and list(a["statistics"]) == list(Tracking.statistics) for a in card["aggregates"])
    assert [set(row) - {"task", "condition", "seed", "index", "policy_seed", "success", "diverged", "steps",
                        "saturated_steps", "joint_limit_steps"} for row in card["episodes"]] == [
        set(Tracking.record_fields)
    ] * 4  # fmt: skip
    # Each episode's figure is the one this process rolls out.
    records = [episode_record(run_spec(spec, "osc")) for spec in protocol.episodes("test")]
    assert [row["rms_error"] for row in card["episodes"]] == [pytest.approx(r["rms_error"], rel=1e-12) for r in records]
    with pytest.raises(ValueError, match="lower-case"):
        register_protocol(dataclasses.replace(protocol, name="My Circle"))
    with pytest.raises(ValueError, match="registered ids"):
        register_protocol(dataclasses.replace(protocol, name="other", tasks=("Nowhere-v0",)))


def test_a_sweep_runs_the_task_against_its_survival_tolerance(registered, tmp_path):
    spec = {"tasks": [registered], "policies": ["osc"], "seeds": [0], "conditions": [{}, {"payload": 2.0}]}
    path = tmp_path / "sweep.json"
    path.write_text(json.dumps(spec))
    config = SweepConfig(config=str(path), store=str(tmp_path / "s.sqlite"), workers=1, quiet=True, plots=False)
    result = run_sweep(config)
    rows = [row for row in result.rows if row["status"] == "done"]
    assert len(rows) == 2 and all(row["task"] == registered for row in rows)
    assert f"| {registered} | 5 mm | osc |" in result.survival
