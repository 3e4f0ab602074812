"""Gymnasium's passive env checker for this package's ids, with a refused call left harmless.

Gymnasium 1.4's ``PassiveEnvChecker`` (which ``gymnasium.make`` puts around every env) marks its
first ``reset`` checked before calling it and keeps what that call returned, to compare it with
the first step's data. When that first reset raises (a ValueError for bad reset options), nothing
is kept, and the first ``step`` after a later, valid reset fails inside the checker with
``TypeError: cannot unpack non-iterable NoneType object``: the env is no longer usable, through no
fault of its own. Its first ``step`` has the same order, so a refused first step (a NaN action)
would skip the step checks for good.

``EnvChecker`` keeps every one of Gymnasium's checks but marks a call checked only once it has
returned, so a refused call is checked again at the next one. The ids are registered with
``make_env`` as their entry point and ``disable_env_checker=True``: ``gymnasium.make(id)`` then
builds ``OrderEnforcing<EnvChecker<PumaEnv>>``, the checker in the place Gymnasium's would have.
The checker is part of the entry point, so ``gymnasium.make(id, disable_env_checker=True)`` keeps
it (it only warns, at the first reset and step), and ``disable_env_checker=False`` adds
Gymnasium's own around it, whose first refused reset breaks the env as above.
"""

from __future__ import annotations

from typing import Any

from gymnasium.utils.passive_env_checker import (
    env_data_reuse_passive_checker,
    env_reset_passive_checker,
    env_step_passive_checker,
)
from gymnasium.wrappers import PassiveEnvChecker

from puma_gym.envs.env import PumaEnv


class EnvChecker(PassiveEnvChecker):
    """``PassiveEnvChecker`` whose first reset and step count as checked only once they returned."""

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        if self.checked_reset:
            return self.env.reset(seed=seed, options=options)
        result = env_reset_passive_checker(self.env, seed=seed, options=options)
        self.checked_reset = True
        self._previous_data = result
        return result

    def step(self, action):
        if self.checked_step:
            return super().step(action)
        result = env_step_passive_checker(self.env, action)
        self.checked_step = True
        observation, _, _, _, info = result
        if self._previous_data is not None:  # None: no reset has returned yet (the env then refuses the step)
            env_data_reuse_passive_checker(self._previous_data, (observation, info), "reset", "step")
        self._previous_data = (observation, info)
        return result

    @property
    def spec(self):
        """The env's spec as registered: this checker comes with the entry point, so the spec's
        ``disable_env_checker`` stays True (``gymnasium.make(env.spec)`` must not add Gymnasium's)."""
        return self.env.spec


def make_env(**kwargs: Any) -> EnvChecker:
    """The registered ids' entry point: a ``PumaEnv`` of ``kwargs`` inside ``EnvChecker``."""
    return EnvChecker(PumaEnv(**kwargs))


# gymnasium.make reads the render modes of the entry point (e.g. to serve "rgb_array_list").
make_env.metadata = PumaEnv.metadata
