"""The residual agent's env for N arms at once: ``ResidualWrapper``'s rule over a stable-baselines3 ``VecEnv``.

``ResidualVecEnv(venv, base_policy, scale, action_repeat)`` wraps the SB3 face of a
``PumaVectorEnv`` (``puma_gym.vector.as_sb3_vec_env``): one agent step runs ``action_repeat``
control steps of every arm in one batch, the base recomputed from each arm's new observation at
every control step (one batched ``predict``) and the agent's residual held, as
``ResidualWrapper`` does for one env. An arm whose episode ends within the repeat reports that
end at this agent step (its reward the mean over its steps until then, its last observation in
``infos[i]["terminal_observation"]``); the vector env has already reset it, and for the rest of
the repeat its new episode runs on the base alone (no residual of the agent's yet), so its next
observation is where the agent's first decision of the new episode is taken. An episode whose
length is a multiple of the repeat (the tracking tasks': 2500 control steps) ends on a boundary
and runs exactly as in ``ResidualWrapper``. Needs the ``rl`` extra (stable-baselines3).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecEnvWrapper

from puma_gym.rl.residual_wrapper import base_action, check_scale, check_stateless, combine
from puma_gym.validation import check_count


class ResidualVecEnv(VecEnvWrapper):
    """An SB3 ``VecEnvWrapper``: the agent's residual on ``base_policy`` for every arm of ``venv``."""

    def __init__(self, venv: Any, base_policy: Any | None, scale: float = 0.2, action_repeat: int = 1) -> None:
        super().__init__(venv)
        if base_policy is not None and not callable(getattr(base_policy, "predict", None)):
            raise ValueError("base_policy must have predict(observation, deterministic=True), or be None")
        check_stateless(base_policy)  # validated and scored through ResidualWrapper / ResidualPolicy
        self.base_policy = base_policy
        self.scale = check_scale(scale)
        self.action_repeat = check_count(action_repeat, "action_repeat")
        self._observations: np.ndarray | None = None
        self._actions: np.ndarray | None = None

    def reset(self) -> np.ndarray:
        self._observations = self.venv.reset()
        return self._observations

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.clip(np.asarray(actions, dtype=np.float64).reshape(self.num_envs, 3), -1.0, 1.0)

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        if self._observations is None or self._actions is None:
            raise RuntimeError("call reset() and step_async() before step_wait()")
        count = self.num_envs
        acting = np.ones(count, dtype=bool)  # the arms still in this agent step's episode
        total, steps = np.zeros(count), np.zeros(count)
        dones = np.zeros(count, dtype=bool)
        infos: list[dict[str, Any]] = [{} for _ in range(count)]
        for _ in range(self.action_repeat):
            residual = np.where(acting[:, None], self._actions, 0.0)
            applied, _, _ = combine(base_action(self.base_policy, self._observations), residual, self.scale)
            self._observations, rewards, done, step_infos = self.venv.step(applied)
            total += np.where(acting, rewards, 0.0)
            steps += acting
            for i in np.flatnonzero(acting):
                infos[i] = step_infos[i]
            ended = done & acting
            dones |= ended
            acting &= ~done
            if not acting.any():
                break
        return self._observations, (total / steps).astype(np.float32), dones, infos
