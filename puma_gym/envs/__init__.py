"""The Gymnasium envs: one ``PumaEnv`` running a task, ``PumaVectorEnv`` running N, and their settings."""

from puma_gym.envs.arguments import EnvSettings
from puma_gym.envs.env import PumaEnv
from puma_gym.envs.vector_env import PumaVectorEnv
from puma_gym.registration import ENV_IDS, REGISTRATIONS
from puma_gym.tasks.observation import OBSERVATION_SIZE, OBSERVATION_SLICES

__all__ = [
    "ENV_IDS",
    "OBSERVATION_SIZE",
    "OBSERVATION_SLICES",
    "REGISTRATIONS",
    "EnvSettings",
    "PumaEnv",
    "PumaVectorEnv",
]
