"""Domain randomisation of the joint friction: a new ``friction_scale`` drawn for every episode.

``RandomFriction(env, low, high)`` draws the episode's friction scale uniformly from
``[low, high]`` at each reset and sets the plant's joints to the documented friction times it
(viscous damping and Coulomb friction loss, as ``friction_scale`` does when the env is built), so
one env trains a policy across the friction axis. ``reset(options={"friction_scale": s})`` fixes
an episode's scale instead (validation and test episodes at chosen points of the axis). The
episode's scale is in the reset info as ``friction_scale``.

Only the plant changes: the tracking tasks do not depend on the friction. The minimum-time task
does (its optimum is solved for the plant's friction when the env is built), so it is refused.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from puma_gym.models import FRICTION_SCALE_RANGE
from puma_gym.tasks.objectives import MinTime

# Mixed into the reset seed, so that the friction draws are not the start noise's own numbers.
_SEED_SALT = 0x46524943  # "FRIC"


class RandomFriction(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """``env`` (a ``PumaEnv`` built without friction) whose joint friction is drawn per episode.

    Args:
        env: a tracking-task ``PumaEnv`` (or a wrapper of one) with ``friction_scale=0``.
        low, high: the range of the drawn scale, times the documented friction, within
            ``FRICTION_SCALE_RANGE`` and ``low <= high``.

    Raises:
        ValueError: for a range outside ``FRICTION_SCALE_RANGE`` or reversed, an env built with
            friction (the two would compound), or the minimum-time task.
    """

    def __init__(self, env: gym.Env, low: float = 0.0, high: float = 2.0) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, low=low, high=high)
        gym.Wrapper.__init__(self, env)
        self.low = FRICTION_SCALE_RANGE.check(low, "low")
        self.high = FRICTION_SCALE_RANGE.check(high, "high")
        if self.low > self.high:
            raise ValueError(f"low must be at most high, got low={low!r}, high={high!r}")
        base = env.unwrapped
        if base.settings.friction_scale != 0.0:
            raise ValueError(
                f"RandomFriction sets the friction itself: build the env with friction_scale=0, "
                f"got {base.settings.friction_scale!r}"
            )
        if isinstance(base.objective, MinTime):
            raise ValueError(
                "RandomFriction is for the tracking tasks: a minimum-time task's optimum depends on the friction"
            )
        # The documented friction per joint (the model file's numerics, zeros without them), as
        # load_model applies it.
        self._viscous = np.array(base.robot.params.friction_viscous, dtype=float)
        self._coulomb = np.array(base.robot.params.friction_coulomb, dtype=float)
        self._rng = np.random.default_rng()
        self.friction_scale = 0.0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        """Reset ``env``, then set this episode's friction: ``options["friction_scale"]`` if given
        (in ``FRICTION_SCALE_RANGE``), else a uniform draw from ``[low, high]`` (seeded by ``seed``)."""
        if seed is not None:
            self._rng = np.random.default_rng([seed, _SEED_SALT])
        options = dict(options or {})
        fixed = options.pop("friction_scale", None)
        observation, info = self.env.reset(seed=seed, options=options or None)
        if fixed is None:
            self.friction_scale = float(self._rng.uniform(self.low, self.high))
        else:
            self.friction_scale = FRICTION_SCALE_RANGE.check(fixed, "options['friction_scale']")
        # The state at reset is at rest and measured without the friction: setting it now changes
        # the episode's physics from its first step on, as a plant built with it would.
        self._apply()
        return observation, {**info, "friction_scale": self.friction_scale}

    def _apply(self) -> None:
        model = self.env.unwrapped.model
        model.dof_damping[:] = self.friction_scale * self._viscous
        model.dof_frictionloss[:] = self.friction_scale * self._coulomb

    def __setstate__(self, state: dict) -> None:
        # The env inside is rebuilt from its arguments (no friction): the episode's plant is this one's.
        self.__dict__.update(state)
        self._apply()
