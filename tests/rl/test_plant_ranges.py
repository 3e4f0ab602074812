"""TrainConfig(plant_ranges=...): the training episodes' plants drawn, the validation plants fixed by index."""

import pytest

import puma_gym  # noqa: F401
from puma_gym.envs.random_plant import RandomPlant
from puma_gym.rl.train_config import TrainConfig

RANGES = {"payload": (0.0, 5.0), "action_delay": (0, 5), "torque_limit_scale": (0.5, 1.0)}


def _config(**kwargs):
    settings = dict(env_id="PumaTrack-v0", base="osc", bank=True, plant_ranges=RANGES, eval_episodes=3)
    return TrainConfig(**{**settings, **kwargs})


def test_the_training_env_draws_its_plant_and_the_validation_episodes_fix_theirs():
    config = _config()
    env = config.make_env()
    assert isinstance(env.env, RandomPlant) and env.env.env_kwargs["split"] == "train"
    _, info = env.reset(seed=0)
    assert set(info["plant"]) == set(RANGES)
    episodes = config.evaluation_episodes()
    plants = [episode["options"]["plant"] for episode in episodes]
    assert [episode["options"]["index"] for episode in episodes] == [0, 1, 2]
    assert len({tuple(p.values()) for p in plants}) == 3  # each reference at its own plant
    assert plants == [_config(seed=7).validation_plant(k) for k in range(3)]  # the same plants for every seed
    evaluation = config.evaluation_env()
    _, info = evaluation.reset(**episodes[1])
    assert info["plant"] == plants[1] and evaluation.unwrapped.settings.payload == plants[1]["payload"]
    assert evaluation.env.env_kwargs["split"] == "validation"
    assert config.condition == "random_plant" and "random_plant" in config.run_name


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"friction_range": (0.0, 2.0)}, "not both"),
        ({"friction_scale": 1.0}, "not both"),
        ({"env_id": "PumaReachMinTime-v0", "bank": False}, "tracking tasks"),
        ({"n_envs": 4}, "n_envs=1"),
        ({"env_kwargs": {"payload": 1.0}}, r"\['payload'\] in plant_ranges or in env_kwargs"),
        ({"plant_ranges": {"payload": (0.0, 20.0)}}, r"plant_ranges\['payload'\] must be a number in \[0, 10\]"),
        ({"plant_ranges": {"wind": (0.0, 1.0)}}, "'wind' is no plant axis"),
    ],
)
def test_bad_plant_ranges_are_refused_naming_the_argument(kwargs, message):
    with pytest.raises(ValueError, match=message):
        _config(**kwargs)
