"""RandomPlant: each episode's plant is exactly the env its id builds with the drawn arguments."""

import gymnasium as gym
import numpy as np
import pytest

import puma_gym  # noqa: F401
from puma_gym.envs.random_plant import PLANT_AXES, RandomPlant, draw_plant

RANGES = {
    "friction_scale": (0.0, 3.0),
    "friction_shape": (0.0, 3.0),
    "payload": (0.0, 5.0),
    "torque_limit_scale": (0.5, 1.0),
    "action_delay": (0, 5),
    "observation_noise": (0.0, 1e-3),
}


def _steps(env, count=150):
    rng = np.random.default_rng(1)  # random torques: the joints move both ways, friction and delay act
    return np.array([env.step(rng.uniform(-1, 1, 3))[0] for _ in range(count)])


def test_a_fixed_plant_is_the_env_built_with_those_arguments():
    plant = {"friction_scale": 1.5, "friction_shape": 2.0, "payload": 3.0, "torque_limit_scale": 0.7,
             "action_delay": 3, "observation_noise": 5e-4}  # fmt: skip
    built = gym.make("PumaTrack-v0", split="validation", **plant)
    drawn = RandomPlant("PumaTrack-v0", RANGES, split="validation")
    first, _ = built.reset(seed=4, options={"index": 2})
    second, info = drawn.reset(seed=4, options={"index": 2, "plant": plant})
    assert info["plant"] == plant
    np.testing.assert_array_equal(first, second)
    np.testing.assert_array_equal(_steps(built), _steps(drawn))
    settings = drawn.unwrapped.settings
    assert (settings.payload, settings.action_delay, settings.friction_shape) == (3.0, 3, 2.0)


def test_each_episode_draws_every_axis_in_its_range_reproducibly():
    env = RandomPlant("PumaTrack-v0", RANGES, split="train")
    plants = [env.reset(seed=0)[1]["plant"]] + [env.reset()[1]["plant"] for _ in range(40)]
    again = [env.reset(seed=0)[1]["plant"]] + [env.reset()[1]["plant"] for _ in range(40)]
    assert plants == again
    for axis, (low, high) in RANGES.items():
        values = [plant[axis] for plant in plants]
        assert all(low <= v <= high for v in values)
        assert len(set(values)) > 1
    delays = {plant["action_delay"] for plant in plants}
    assert all(isinstance(d, int) for d in delays) and delays == set(range(6))  # both ends drawn
    # The env each episode ran on is the last draw's.
    assert env.unwrapped.settings.payload == plants[-1]["payload"]


def test_axes_without_a_range_keep_the_built_value_and_a_partial_fixed_plant_draws_the_rest():
    env = RandomPlant("PumaTrack-v0", {"payload": (1.0, 2.0)}, split="train", action_delay=2)
    _, info = env.reset(seed=0, options={"plant": {"friction_scale": 0.5}})
    assert set(info["plant"]) == {"payload", "friction_scale"} and 1.0 <= info["plant"]["payload"] <= 2.0
    assert env.unwrapped.settings.action_delay == 2 and env.unwrapped.settings.friction_scale == 0.5


def test_the_draw_follows_the_axes_order_whatever_the_ranges_order():
    forward = draw_plant(RANGES, np.random.default_rng(3))
    backward = draw_plant(dict(reversed(list(RANGES.items()))), np.random.default_rng(3))
    assert forward == backward and tuple(forward) == PLANT_AXES


@pytest.mark.parametrize(
    ("build", "message"),
    [
        (lambda: RandomPlant("PumaTrack-v0", {"mass": (0, 1)}), "'mass' is no plant axis"),
        (lambda: RandomPlant("PumaTrack-v0", {"payload": (2.0, 1.0)}), r"ranges\['payload'\] must have low <= high"),
        (
            lambda: RandomPlant("PumaTrack-v0", {"payload": (0.0, 11.0)}),
            r"ranges\['payload'\] must be a number in \[0, 10\]",
        ),
        (lambda: RandomPlant("PumaTrack-v0", {"payload": 1.0}), r"ranges\['payload'\] must be \(low, high\)"),
        (lambda: RandomPlant("PumaTrack-v0", {}), "at least one of"),
        (lambda: RandomPlant("PumaReachMinTime-v0", {"payload": (0, 1)}), "must be a tracking id"),
        (lambda: RandomPlant("PumaTrack-v0", {"payload": (0, 1)}, payload=1.0), "not both"),
    ],
)
def test_bad_ranges_and_ids_are_refused(build, message):
    with pytest.raises(ValueError, match=message):
        build()


def test_a_fixed_plant_outside_an_axis_range_or_off_the_axes_is_refused():
    env = RandomPlant("PumaTrack-v0", {"payload": (0, 1)})
    with pytest.raises(ValueError, match=r"options\['plant'\]\['action_delay'\] must be an integer in \[0, 50\]"):
        env.reset(seed=0, options={"plant": {"action_delay": 1.5}})
    with pytest.raises(ValueError, match="no plant axes"):
        env.reset(seed=0, options={"plant": {"gravity": 1.0}})
