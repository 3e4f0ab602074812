"""RandomFriction: the friction drawn per episode is the plant a model built with it would be."""

import gymnasium as gym
import numpy as np
import pytest

import puma_gym  # noqa: F401
from puma_gym.envs.random_friction import RandomFriction
from puma_gym.rl.train_config import TrainConfig


@pytest.mark.parametrize("scale", [0.5, 2.0])
def test_a_fixed_scale_is_the_env_built_with_that_friction(scale):
    built = gym.make("PumaCircle-v0", friction_scale=scale)
    drawn = RandomFriction(gym.make("PumaCircle-v0"))
    first, _ = built.reset(seed=3)
    second, info = drawn.reset(seed=3, options={"friction_scale": scale})
    assert info["friction_scale"] == scale
    np.testing.assert_array_equal(first, second)
    rng = np.random.default_rng(0)
    for _ in range(200):  # random torques: the joints move both ways, the friction acts
        action = rng.uniform(-1, 1, 3)
        np.testing.assert_array_equal(built.step(action)[0], drawn.step(action)[0])


def test_each_episode_draws_its_scale_from_the_range_reproducibly():
    env = RandomFriction(gym.make("PumaCircle-v0"), low=0.5, high=1.5)
    scales = [env.reset(seed=0)[1]["friction_scale"]] + [env.reset()[1]["friction_scale"] for _ in range(30)]
    assert all(0.5 <= s <= 1.5 for s in scales) and len(set(scales)) == len(scales)
    again = [env.reset(seed=0)[1]["friction_scale"]] + [env.reset()[1]["friction_scale"] for _ in range(30)]
    assert again == scales
    model = env.unwrapped.model
    viscous = np.array(model.numeric("friction_viscous").data)
    np.testing.assert_allclose(model.dof_damping, again[-1] * viscous)  # the plant holds the last draw


def test_a_low_equal_to_high_is_that_one_plant():
    env = RandomFriction(gym.make("PumaCircle-v0"), low=1.0, high=1.0)
    assert {env.reset(seed=k)[1]["friction_scale"] for k in range(3)} == {1.0}


@pytest.mark.parametrize(
    ("build", "message"),
    [
        (lambda: RandomFriction(gym.make("PumaCircle-v0"), low=2.0, high=1.0), "low must be at most high"),
        (lambda: RandomFriction(gym.make("PumaCircle-v0"), low=0.0, high=11.0), r"high must be a number in \[0, 10\]"),
        (lambda: RandomFriction(gym.make("PumaCircle-v0", friction_scale=1.0)), "friction_scale=0"),
        (lambda: RandomFriction(gym.make("PumaReachMinTime-v0")), "tracking tasks"),
    ],
)
def test_bad_ranges_and_envs_are_refused(build, message):
    with pytest.raises(ValueError, match=message):
        build()


def test_a_fixed_scale_outside_the_range_of_the_model_is_refused():
    env = RandomFriction(gym.make("PumaCircle-v0"))
    with pytest.raises(ValueError, match=r"options\['friction_scale'\] must be a number in \[0, 10\]"):
        env.reset(seed=0, options={"friction_scale": -1.0})


def test_training_across_the_friction_axis_validates_at_its_ends_and_middle():
    config = TrainConfig(base="osc", friction_range=(0, 2), eval_seeds=(1000, 1001))
    assert config.run_name == "PumaCircle-v0_friction0-2x_residual_osc_seed0"
    episodes = config.evaluation_episodes()
    assert [(e["seed"], e["options"]["friction_scale"]) for e in episodes] == [
        (1000, 0.0), (1001, 0.0), (1000, 1.0), (1001, 1.0), (1000, 2.0), (1001, 2.0)
    ]  # fmt: skip
    env = config.evaluation_env()
    assert env.reset(**episodes[2])[1]["friction_scale"] == 1.0
    assert 0.0 <= config.make_env().reset(seed=0)[1]["friction_scale"] <= 2.0


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"friction_range": (2, 1)}, "low <= high"),
        ({"friction_range": (1,)}, r"must be \(low, high\)"),
        ({"friction_range": (0, 2), "friction_scale": 1.0}, "not both"),
        ({"friction_range": (0, 2), "env_id": "PumaReachMinTime-v0"}, "tracking tasks"),
        ({"friction_range": (0, 2), "n_envs": 4}, "n_envs=1"),
    ],
)
def test_bad_training_ranges_are_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        TrainConfig(base="osc", **kwargs)


def test_a_copied_or_pickled_env_keeps_its_episodes_friction():
    import copy
    import pickle

    env = RandomFriction(gym.make("PumaCircle-v0"))
    env.reset(seed=0, options={"friction_scale": 1.5})
    for twin in (copy.deepcopy(env), pickle.loads(pickle.dumps(env))):
        np.testing.assert_array_equal(twin.unwrapped.model.dof_damping, env.unwrapped.model.dof_damping)
        np.testing.assert_array_equal(twin.unwrapped.model.dof_frictionloss, env.unwrapped.model.dof_frictionloss)
        assert twin.friction_scale == 1.5


def test_a_range_of_one_scale_validates_once_per_seed():
    config = TrainConfig(base="osc", friction_range=(1, 1), eval_seeds=(1000, 1001))
    assert config.validation_friction == (1.0,) and len(config.evaluation_episodes()) == 2
