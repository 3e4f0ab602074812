"""Domain randomisation of the whole plant: every mismatch axis drawn anew for every episode.

``RandomPlant("PumaTrack-v0", {"payload": (0, 5), "action_delay": (0, 5)}, split="train")`` is a
tracking env whose plant (any of ``PLANT_AXES``: the joint friction's scale and shape, the payload,
the motors' strength, the action delay, the observation noise) is drawn uniformly from the given
ranges at each reset, each axis on its own (an integer axis over its whole numbers); the axes not
named keep the values the env is built with. Each draw builds the id anew with the drawn
arguments (``gym.make``, about 40 ms against the seconds of an episode), so the episode's plant is
exactly the env that id and those arguments make: nothing is patched into a built model.

``reset(options={"plant": {...}})`` fixes the episode's plant instead (a validation episode at a
chosen plant; axes it leaves out are drawn); the episode's plant is in the reset info as
``plant``. ``draw_plant(ranges, rng)`` is the draw itself, for choosing such plants ahead.

The tracking tasks only: a minimum-time task's optimum is solved for its plant when it is built.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np

from puma_gym.envs.arguments import RANGES
from puma_gym.registration import REGISTRATIONS

# The plant's mismatch axes: the env arguments a controller's model can be wrong about.
PLANT_AXES = ("friction_scale", "friction_shape", "payload", "torque_limit_scale", "action_delay", "observation_noise")
# Mixed into the reset seed, so that the plant draws are not the episode's own random numbers.
_SEED_SALT = 0x504C4E54  # "PLNT"


def check_plant_ranges(ranges: Mapping[str, Any], what: str = "ranges") -> dict[str, tuple[float, float]]:
    """``ranges`` checked: {axis of ``PLANT_AXES``: (low, high)} with both ends in the axis's env range
    and low <= high. ValueError naming ``what``, the axis and the accepted values otherwise."""
    if not isinstance(ranges, Mapping) or not ranges:
        raise ValueError(f"{what} must map at least one of {PLANT_AXES} to (low, high), got {ranges!r}")
    checked = {}
    for axis, bounds in ranges.items():
        if axis not in PLANT_AXES:
            raise ValueError(f"{what}: {axis!r} is no plant axis; the axes are {PLANT_AXES}")
        if not isinstance(bounds, (tuple, list)) or len(bounds) != 2:
            raise ValueError(f"{what}[{axis!r}] must be (low, high), got {bounds!r}")
        low, high = (RANGES[axis].check(value, f"{what}[{axis!r}]") for value in bounds)
        if low > high:
            raise ValueError(f"{what}[{axis!r}] must have low <= high, got {tuple(bounds)!r}")
        checked[axis] = (low, high)
    return checked


def draw_plant(ranges: Mapping[str, tuple[float, float]], rng: np.random.Generator) -> dict[str, float | int]:
    """One plant: each axis of ``ranges`` (checked) uniform in its range, an integer axis over its whole
    numbers low .. high; the axes in the order of ``PLANT_AXES``, so one seed gives one plant."""
    plant: dict[str, float | int] = {}
    for axis in PLANT_AXES:
        if axis in ranges:
            low, high = ranges[axis]
            if RANGES[axis].integer:
                plant[axis] = int(rng.integers(int(low), int(high) + 1))
            else:
                plant[axis] = float(rng.uniform(low, high))
    return plant


class RandomPlant(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """The tracking id ``env_id`` built with ``env_kwargs``, rebuilt at each reset with a plant drawn
    from ``ranges`` ({axis of ``PLANT_AXES``: (low, high)}).

    Raises:
        ValueError: for an id that is not a tracking task, a range that is not one of the plant's
            axes or not within the axis's env range (``check_plant_ranges``), or an axis given both
            a range and a fixed value in ``env_kwargs``.
    """

    def __init__(self, env_id: str, ranges: Mapping[str, Any], **env_kwargs: Any) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, env_id=env_id, ranges=ranges, **env_kwargs)
        if env_id not in REGISTRATIONS or REGISTRATIONS[env_id].objective.arrives:
            tracking = [i for i, r in REGISTRATIONS.items() if not r.objective.arrives]
            raise ValueError(f"env_id must be a tracking id ({', '.join(tracking)}), got {env_id!r}")
        self.ranges = check_plant_ranges(ranges)
        both = sorted(set(self.ranges) & set(env_kwargs))
        if both:
            raise ValueError(f"give {both} as a range or in env_kwargs, not both")
        self.env_id = env_id
        self.env_kwargs = dict(env_kwargs)
        self.plant: dict[str, float | int] = {}
        self._rng = np.random.default_rng()
        gym.Wrapper.__init__(self, gym.make(env_id, **env_kwargs))
        self._reseed = np.random.default_rng()  # the seeds of the rebuilt envs' resets

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        """Draw (or take ``options["plant"]``) the episode's plant, build the env with it, reset it.

        The plant and the env's episode both follow ``seed``; without one they continue the last
        seeded sequence, as a Gymnasium env's resets do."""
        if seed is not None:
            self._rng = np.random.default_rng([seed, _SEED_SALT])
            self._reseed = np.random.default_rng(seed)
        options = dict(options or {})
        fixed = options.pop("plant", None) or {}
        unknown = sorted(set(fixed) - set(PLANT_AXES))
        if unknown:
            raise ValueError(f"options['plant']: {unknown} are no plant axes; the axes are {PLANT_AXES}")
        plant = draw_plant(self.ranges, self._rng)  # drawn even when fixed: a fixed episode moves no later draw
        plant.update({axis: RANGES[axis].check(value, f"options['plant'][{axis!r}]") for axis, value in fixed.items()})
        if plant != self.plant:
            self.env.close()
            self.env = gym.make(self.env_id, **{**self.env_kwargs, **plant})
            self.plant = plant
        # The rebuilt env is seeded from this wrapper's sequence: a run is reproducible from its first seed.
        episode_seed = int(self._reseed.integers(2**31)) if seed is None else seed
        observation, info = self.env.reset(seed=episode_seed, options=options or None)
        return observation, {**info, "plant": dict(plant)}
