"""No training or study script trains on, or chooses with, a test episode: their configurations read for it."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from puma_gym.registration import REGISTRATIONS
from puma_gym.rl.train_config import TRAINING_SPLITS

ROOT = Path(__file__).resolve().parents[2]
SCRIPTS = sorted((ROOT / "studies").rglob("*.py"))
SPLIT_ARGUMENTS = {r.split_argument for r in REGISTRATIONS.values() if r.has_bank}
TRAINING_CALLS = {"TrainConfig", "PlanTrainConfig", "train", "train_plan_residual", "run_trainings"}


def _name(call: ast.Call) -> str:
    function = call.func
    return function.attr if isinstance(function, ast.Attribute) else getattr(function, "id", "")


def offenders_in(text: str) -> list[str]:
    """Where a training call in ``text`` names a bank split other than train or validation."""
    tree = ast.parse(text)
    offenders = []
    for call in (node for node in ast.walk(tree) if isinstance(node, ast.Call) and _name(node) in TRAINING_CALLS):
        for node in ast.walk(call):
            pairs = []  # (argument, its literal value): keyword arguments and dict entries
            if isinstance(node, ast.keyword) and isinstance(node.value, ast.Constant):
                pairs.append((node.arg, node.value))
            if isinstance(node, ast.Dict):
                pairs += [(k.value, v) for k, v in zip(node.keys, node.values) if isinstance(k, ast.Constant)]
            offenders += [
                f"line {value.lineno}: {argument}={value.value!r}"
                for argument, value in pairs
                if argument in SPLIT_ARGUMENTS | {"split"}
                and isinstance(value, ast.Constant)
                and isinstance(value.value, str)  # bank=True asks for the bank, not a split
                and value.value not in TRAINING_SPLITS
            ]
    return offenders


def test_the_reading_finds_a_test_split_in_a_training_call():
    assert offenders_in('TrainConfig(env_id="PumaTrack-v0", env_kwargs={"split": "test"})') == ["line 1: split='test'"]
    assert offenders_in('train(TrainConfig(bank=True), split="test")') == ["line 1: split='test'"]
    assert offenders_in('TrainConfig(env_kwargs={"bank": "validation"})') == []
    assert offenders_in('evaluate(split="test")') == []  # scoring on the test split is what it is for


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_training_configuration_in_a_script_names_a_test_split(script):
    assert offenders_in(script.read_text()) == []


def test_the_tracking_residual_study_trains_on_train_references_and_chooses_on_validation_ones():
    from studies.tracking_residuals.training import TrainingArgs, training_configs

    configs = training_configs(TrainingArgs())
    assert len(configs) == 6 and {c.seed for c in configs} == {0, 1, 2}
    for config in configs:
        assert config.bank and config.env_id == "PumaTrack-v0"
        assert config.env_arguments("train")["split"] == "train"
        assert config.evaluation_env().unwrapped.spec.kwargs["split"] == "validation"
        assert all(set(e["options"]) <= {"index", "friction_scale"} for e in config.evaluation_episodes())


def test_the_break_even_study_trains_on_train_references_and_chooses_on_validation_ones_at_drawn_plants():
    from studies.break_even.axes import TRAINING_RANGES
    from studies.break_even.training import TrainingArgs, training_configs

    configs = training_configs(TrainingArgs())
    assert len(configs) == 3 and {c.seed for c in configs} == {0, 1, 2}
    for config in configs:
        assert config.bank and config.env_id == "PumaTrack-v0" and config.plant_ranges == TRAINING_RANGES
        assert config.make_env().unwrapped.spec.kwargs["split"] == "train"
        assert config.evaluation_env().unwrapped.spec.kwargs["split"] == "validation"
        assert all(set(e["options"]) == {"index", "plant"} for e in config.evaluation_episodes())
