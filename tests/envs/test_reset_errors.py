"""A refused reset names what was wrong and leaves the env usable, through ``gym.make``, on every id.

Gymnasium 1.4's ``PassiveEnvChecker`` marks its first reset checked before calling it, so a first
reset that raises leaves it unable to check the first step (a TypeError). The ids are registered
with this package's checker (``puma_gym.envs.checker``), which keeps the checks without that flaw.
"""

import re
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.error import ResetNeeded
from gymnasium.spaces import Box
from gymnasium.wrappers import OrderEnforcing, PassiveEnvChecker

import puma_gym
from puma_gym.envs import PumaEnv
from puma_gym.envs.checker import EnvChecker
from puma_gym.registration import MIN_TIME_IDS, REGISTRATIONS

ZERO = np.zeros(3, dtype=np.float32)


def assert_usable(env):
    """A valid reset and a step work after whatever the env refused."""
    observation, info = env.reset(seed=0)
    assert env.observation_space.contains(observation) and isinstance(info, dict)
    observation, reward, *_, info = env.step(ZERO)
    assert np.all(np.isfinite(observation)) and np.isfinite(reward) and not info["diverged"]


def checker_of(env):
    """The checker wrappers between ``gym.make``'s outermost wrapper and the env."""
    found = []
    while isinstance(env, gym.Wrapper):
        if isinstance(env, PassiveEnvChecker):
            found.append(env)
        env = env.env
    return found


@pytest.mark.parametrize("env_id", puma_gym.ENV_IDS)
def test_gym_make_checks_every_id_with_one_checker_that_survives_a_refused_first_reset(env_id):
    env = gym.make(env_id)
    assert isinstance(env, OrderEnforcing) and [type(c) for c in checker_of(env)] == [EnvChecker]
    with pytest.raises(ValueError, match="'no_such_option'"):
        env.reset(seed=0, options={"no_such_option": 1})
    with pytest.raises(ResetNeeded):  # the refused reset left no episode to step on
        env.step(ZERO)
    assert_usable(env)
    checker = checker_of(env)[0]
    assert checker.checked_reset and checker.checked_step  # the checks ran, on the calls that returned
    # The spec rebuilds the same env, still with one checker (not Gymnasium's on top of this one).
    assert env.spec.disable_env_checker and [type(c) for c in checker_of(gym.make(env.spec))] == [EnvChecker]


def test_gymnasiums_own_checker_still_needs_the_workaround():
    # If this fails, Gymnasium marks a reset checked only after it returned: puma_gym.envs.checker
    # and the registration's disable_env_checker=True can go.
    env = PassiveEnvChecker(PumaEnv("reach"))
    with pytest.raises(ValueError):
        env.reset(options={"no_such_option": 1})
    env.reset(seed=0)
    with pytest.raises(TypeError, match="cannot unpack non-iterable NoneType"):
        env.step(ZERO)


def test_the_checker_keeps_gymnasiums_checks():
    class WrongObservation(gym.Env):
        observation_space = Box(-1.0, 1.0, (2,), np.float32)
        action_space = Box(-1.0, 1.0, (1,), np.float32)

        def reset(self, *, seed=None, options=None):
            super().reset(seed=seed)
            return np.zeros(3, dtype=np.float64), {}  # not in the observation space

        def step(self, action):
            return np.zeros(3, dtype=np.float64), 0.0, False, False, {}

    env = EnvChecker(WrongObservation())
    with pytest.warns(UserWarning, match="reset"):
        env.reset(seed=0)
    with pytest.warns(UserWarning, match="step"):
        env.step(np.zeros(1, dtype=np.float32))


def test_a_refused_first_step_is_checked_at_the_next_one():
    env = gym.make("PumaReach-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(np.full(3, np.nan, dtype=np.float32))
    checker = checker_of(env)[0]
    assert not checker.checked_step
    env.step(ZERO)
    assert checker.checked_step


@pytest.mark.parametrize("env_id", puma_gym.ENV_IDS)
@pytest.mark.parametrize("options", [["pair"], "index", 3])
def test_reset_options_that_are_not_a_dict_are_refused(env_id, options):
    env = gym.make(env_id)
    with pytest.raises(ValueError, match="reset options must be a dict"):
        env.reset(seed=0, options=options)
    assert_usable(env)


@pytest.mark.parametrize("env_id", puma_gym.ENV_IDS)
def test_an_unknown_reset_option_is_named_with_the_accepted_ones(env_id):
    env = gym.make(env_id)
    with pytest.raises(ValueError) as error:
        env.reset(seed=0, options={"no_such_option": 1})
    message = str(error.value)
    assert "no_such_option" in message
    # The accepted options: the id's own (its bank's episode option among them), or none at all.
    option = REGISTRATIONS[env_id].episode_option
    assert (option is not None and f"'{option}'" in message) or "takes no reset options" in message, message
    assert_usable(env)


BANK_IDS = [env_id for env_id in puma_gym.ENV_IDS if REGISTRATIONS[env_id].has_bank]


@pytest.mark.parametrize("env_id", BANK_IDS)
@pytest.mark.parametrize("index", [10**6, -1, 2.0, True, "0", None])
def test_an_episode_index_out_of_range_is_named_with_the_range(env_id, index):
    registration = REGISTRATIONS[env_id]
    env = gym.make(env_id, **{registration.split_argument: "validation"})
    with pytest.raises(ValueError) as error:
        env.reset(seed=0, options={registration.episode_option: index})
    message = str(error.value)
    assert f"'{registration.episode_option}'" in message
    assert re.search(r"\[0, [0-9]+\]", message), message  # the accepted range
    assert_usable(env)


HOME = [0.0, 0.0, 0.0]


@pytest.mark.parametrize("env_id", MIN_TIME_IDS)
@pytest.mark.parametrize(
    ("options", "message"),
    [
        (
            {"start": HOME, "goal": [0.0, 0.0, 9.0]},
            r"reset option 'goal' \[0.0, 0.0, 9.0\] must lie within the joint limits \[\[",
        ),
        (
            {"start": [0.0, 5.0, 0.0], "goal": HOME},
            r"reset option 'start' \[0.0, 5.0, 0.0\] must lie within the joint limits",
        ),
        (
            {"start": [0.0, 0.0], "goal": [0.1, 0.2, 0.3]},
            r"reset option 'start' must have shape \(3,\), got shape \(2,\)",
        ),
        ({"start": [[0.0, 0.0, 0.0]], "goal": [0.1, 0.2, 0.3]}, r"reset option 'start' must have shape \(3,\)"),
        ({"start": [0.0, np.nan, 0.0], "goal": [0.1, 0.2, 0.3]}, "reset option 'start' must be finite"),
        ({"start": "home", "goal": [0.1, 0.2, 0.3]}, "reset option 'start' must be real numbers"),
        ({"start": HOME, "goal": None}, "reset option 'goal' must be real numbers"),
        ({"start": HOME}, "reset options 'start' and 'goal' go together"),
        ({"goal": [0.1, 0.2, 0.3]}, "reset options 'start' and 'goal' go together"),
        ({"start": HOME, "goal": HOME}, "reset options 'start' and 'goal' are the same configuration"),
        ({"pair": 0}, "reset option 'pair' needs a bank: make the env with bank='train', 'validation' or 'test'"),
    ],
)
def test_bad_start_and_goal_options_are_named_with_the_accepted_range(env_id, options, message):
    env = gym.make(env_id)
    with pytest.raises(ValueError, match=message):
        env.reset(seed=0, options=options)
    assert_usable(env)


@pytest.mark.parametrize("env_id", MIN_TIME_IDS)
def test_a_pair_goes_alone(env_id):
    env = gym.make(env_id, bank="validation")
    with pytest.raises(ValueError, match="reset option 'pair' runs the pair's own start and goal: give it alone"):
        env.reset(seed=0, options={"pair": 0, "goal": [0.1, 0.2, 0.3]})
    assert_usable(env)


@pytest.mark.parametrize("env_id", puma_gym.ENV_IDS)
def test_a_vector_env_refuses_bad_options_and_keeps_its_episodes(env_id):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        venv = gym.make_vec(env_id, 2, vectorization_mode="vector_entry_point")
    before, _ = venv.reset(seed=0)
    with pytest.raises(ValueError, match="no_such_option"):
        venv.reset(seed=1, options={"no_such_option": 1})
    observations, *_ = venv.step(np.zeros((2, 3), dtype=np.float32))
    assert np.all(np.isfinite(observations)) and observations.shape == before.shape
    venv.close()
