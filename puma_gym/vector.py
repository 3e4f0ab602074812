"""The batched vector env and its stable-baselines3 face.

``make_vector_env(env_id, num_envs, **kwargs)`` is ``gym.make_vec(..., vectorization_mode=
"vector_entry_point")``; ``as_sb3_vec_env(venv)`` turns a ``PumaVectorEnv`` made with
``autoreset_mode="same_step"`` into a stable-baselines3 ``VecEnv`` (SB3 is imported only here, on
use), with each finished env's last observation in ``infos[i]["terminal_observation"]`` and
``infos[i]["TimeLimit.truncated"]``, as SB3's own vector envs give them.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode

from puma_gym.envs.vector_env import PumaVectorEnv


def make_vector_env(env_id: str, num_envs: int, **kwargs: Any) -> PumaVectorEnv:
    """``num_envs`` arms of the registered ``env_id`` in one ``PumaVectorEnv``."""
    return gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point", **kwargs)


def as_sb3_vec_env(venv: PumaVectorEnv):
    """A stable-baselines3 ``VecEnv`` over ``venv`` (which must reset its arms within the step).

    Raises:
        ValueError: when ``venv`` is not a ``PumaVectorEnv`` with ``autoreset_mode="same_step"``.
    """
    from stable_baselines3.common.vec_env import VecEnv

    unwrapped = getattr(venv, "unwrapped", venv)
    if not isinstance(unwrapped, PumaVectorEnv):
        raise ValueError(f"venv must be a puma_gym PumaVectorEnv, got {type(unwrapped).__name__}")
    if unwrapped.metadata["autoreset_mode"] is not AutoresetMode.SAME_STEP:
        raise ValueError('stable-baselines3 needs autoreset_mode="same_step": make the vector env with it')

    class PumaSB3VecEnv(VecEnv):
        """SB3's ``VecEnv`` API over one ``PumaVectorEnv``."""

        def __init__(self) -> None:
            self.venv = unwrapped
            self.render_mode = unwrapped.render_mode
            super().__init__(unwrapped.num_envs, unwrapped.single_observation_space, unwrapped.single_action_space)
            self._actions: np.ndarray | None = None

        def reset(self) -> np.ndarray:
            seeds = None if any(s is None for s in self._seeds) else [int(s) for s in self._seeds]
            observations, info = self.venv.reset(seed=seeds)
            self.reset_infos = _per_env(info, self.num_envs)
            self._reset_seeds()
            self._reset_options()
            return observations

        def step_async(self, actions: np.ndarray) -> None:
            self._actions = np.asarray(actions)

        def step_wait(self):
            observations, rewards, terminated, truncated, info = self.venv.step(self._actions)
            done = terminated | truncated
            infos = _per_env(info, self.num_envs)
            if done.any():
                finals = _per_env(info["final_info"], self.num_envs)
                for i in np.flatnonzero(done):
                    infos[i] = finals[i]
                    infos[i]["terminal_observation"] = info["final_obs"][i]
                    self.reset_infos[i] = _per_env(info, self.num_envs)[i]
            for i in range(self.num_envs):
                infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
            return observations, rewards.astype(np.float32), done, infos

        def close(self) -> None:
            self.venv.close()

        def get_attr(self, attr_name: str, indices=None) -> list[Any]:
            return [getattr(self.venv, attr_name) for _ in self._get_indices(indices)]

        def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
            raise AttributeError(f"the arms of a PumaVectorEnv share their attributes; cannot set {attr_name!r}")

        def env_method(self, method_name: str, *args, indices=None, **kwargs) -> list[Any]:
            return [getattr(self.venv, method_name)(*args, **kwargs) for _ in self._get_indices(indices)]

        def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
            return [False for _ in self._get_indices(indices)]

        def get_images(self):
            return [self.venv.render()] + [None] * (self.num_envs - 1)

    return PumaSB3VecEnv()


def _per_env(info: dict[str, Any], count: int) -> list[dict[str, Any]]:
    """Gymnasium's dict of arrays with ``_key`` masks as one dict per env (SB3's infos)."""
    infos: list[dict[str, Any]] = [{} for _ in range(count)]
    for key, value in info.items():
        if key.startswith("_") or key in ("final_obs", "final_info"):
            continue
        mask = info.get(f"_{key}")
        for i in np.flatnonzero(mask) if mask is not None else range(count):
            item = value[i]
            infos[i][key] = item.item() if isinstance(item, np.generic) else item
    return infos
