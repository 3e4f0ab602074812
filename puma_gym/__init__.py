"""puma_gym: the planar PUMA 560 in MuJoCo, its analytic model, and Gymnasium tasks on it."""

from puma_gym.registration import ENV_IDS, register_all
from puma_gym.robot import Puma

__version__ = "0.1.0"

register_all()

__all__ = ["ENV_IDS", "Puma", "__version__"]
