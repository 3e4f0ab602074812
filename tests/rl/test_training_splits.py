"""A training run learns on a bank's train split, chooses on its validation split and never reads its test split."""

from __future__ import annotations

import pytest

from puma_gym.registration import REGISTRATIONS
from puma_gym.rl.train_config import TRAINING_SPLITS, TrainConfig, refuse_test_split

BANKED = [env_id for env_id, registration in REGISTRATIONS.items() if registration.has_bank]


def test_every_id_with_a_bank_says_how_its_split_and_its_episodes_are_chosen():
    assert "PumaReachMinTime-v0" in BANKED
    for env_id in BANKED:
        registration = REGISTRATIONS[env_id]
        assert registration.split_argument and registration.episode_option, env_id


@pytest.mark.parametrize("env_id", BANKED)
def test_a_config_on_the_test_split_is_refused(env_id):
    argument = REGISTRATIONS[env_id].split_argument
    with pytest.raises(ValueError, match="test split is kept for the reported figures"):
        TrainConfig(env_id=env_id, base="none", env_kwargs={argument: "test"})
    config = TrainConfig(env_id=env_id, base="none", bank=True)
    assert config.env_arguments("train")[argument] == "train"
    assert config.env_arguments("validation")[argument] == "validation"
    with pytest.raises(ValueError, match="split must be one of"):
        config.env_arguments("test")


def test_the_refusal_reads_only_the_split_argument():
    refuse_test_split("PumaReachMinTime-v0", {"bank": "validation", "friction_scale": 1.0}, "env")
    refuse_test_split("PumaCircle-v0", {"split": "test"}, "env")  # no bank: nothing to keep apart
    with pytest.raises(ValueError, match="bank='test'"):
        refuse_test_split("PumaReachMinTime-v0", {"bank": "test"}, "env")
    assert TRAINING_SPLITS == ("train", "validation")


def test_training_refuses_the_test_split_at_run_time_even_when_the_config_was_changed_after_it_was_checked(tmp_path):
    pytest.importorskip("stable_baselines3")
    from puma_gym.rl.training import train

    config = TrainConfig(
        env_id="PumaReachMinTime-v0", base="none", timesteps=1, eval_every=1, out=str(tmp_path), progress=False
    )
    config.env_kwargs["bank"] = "test"  # past __post_init__'s check
    with pytest.raises(ValueError, match="test split is kept for the reported figures"):
        train(config)
    assert not any(tmp_path.iterdir())  # refused before anything was trained or written
