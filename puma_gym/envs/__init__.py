"""The Gymnasium env: one ``PumaEnv`` running a task, its registered ids, its observation layout."""

from puma_gym.envs.env import PumaEnv
from puma_gym.envs.observation import OBSERVATION_SIZE, OBSERVATION_SLICES
from puma_gym.registration import ENV_IDS, REGISTRATIONS

__all__ = ["ENV_IDS", "OBSERVATION_SIZE", "OBSERVATION_SLICES", "REGISTRATIONS", "PumaEnv"]
