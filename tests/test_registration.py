"""Each id's registration carries its own facts, and they are what the env it makes does."""

from __future__ import annotations

import gymnasium as gym
import pytest

import puma_gym  # noqa: F401  (registers the ids)
from puma_gym.registration import ENV_IDS, REGISTRATIONS


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_the_registration_says_the_error_space_and_the_bank_the_env_has(env_id):
    registration = REGISTRATIONS[env_id]
    env = gym.make(env_id)
    try:
        task = env.unwrapped.task
        assert registration.error_space == task.error_space.name
        assert registration.task == task.name
        if registration.has_bank:  # the split argument and the episode option pick one episode of the bank
            banked = gym.make(env_id, **{registration.split_argument: "validation"})
            first = banked.reset(seed=0, options={registration.episode_option: 1})[0]
            again = banked.reset(seed=5, options={registration.episode_option: 1})[0]
            other = banked.reset(seed=0, options={registration.episode_option: 2})[0]
            banked.close()
            assert (first == again).all() and not (first == other).all()
    finally:
        env.close()
