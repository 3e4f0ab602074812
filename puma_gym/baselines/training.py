"""Training the residual (or from-scratch) SAC agent: the logic behind `puma-gym train`.

A run trains SAC on a ``ResidualWrapper``-ed env, evaluates it deterministically on fixed seeds
every ``eval_every`` agent steps (scored by the tool's RMS tracking error), keeps the best model
as an SB3 zip with its sidecar JSON, and writes the learning curve as CSV.
"""

from __future__ import annotations

import csv
import math
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.monitor import Monitor

from puma_gym.baselines.residual_agent import HYPERPARAMETERS, INITIAL_STD, make_agent, save_agent
from puma_gym.baselines.train_config import TRAIN_RESET_NOISE, TrainConfig


def evaluate(model: Any, env: gym.Env, seeds: tuple[int, ...]) -> dict[str, float]:
    """Deterministic episodes on ``seeds``: RMS and max tool position error (m), mean reward per step."""
    errors, rewards = [], []
    for seed in seeds:
        observation, _ = env.reset(seed=seed)
        done = False
        while not done:
            action, _ = model.predict(observation, deterministic=True)
            observation, reward, terminated, truncated, info = env.step(action)
            errors.append(info["position_error"])
            rewards.append(reward)
            done = terminated or truncated
    errors = np.array(errors)
    return {
        "rms_error": float(np.sqrt(np.mean(errors**2))),
        "max_error": float(errors.max()),
        "reward": float(np.mean(rewards)),
    }


class TrackingEvalCallback(BaseCallback):
    """SB3's EvalCallback, on fixed seeds and scored by the RMS tracking error (lower is better).

    Evaluates before training (the untrained agent = its base) and every ``eval_every`` steps;
    saves the best model with ``save_agent`` and keeps the learning curve in ``history``.
    """

    def __init__(self, config: TrainConfig, eval_env: gym.Env, best_path: Path, info: dict[str, Any]) -> None:
        super().__init__()
        self.config, self.eval_env, self.best_path, self.info = config, eval_env, best_path, info
        self.history: list[dict[str, float]] = []
        self.best = math.inf
        self.started = time.perf_counter()

    def _evaluate(self) -> None:
        result = evaluate(self.model, self.eval_env, self.config.eval_seeds)
        result.update(steps=self.num_timesteps, minutes=(time.perf_counter() - self.started) / 60)
        self.history.append(result)
        if result["rms_error"] < self.best:
            self.best = result["rms_error"]
            save_agent(self.model, self.best_path, {**self.info, "best_at_step": self.num_timesteps, "eval": result})

    def _on_training_start(self) -> None:
        self._evaluate()

    def _on_step(self) -> bool:
        if self.num_timesteps % self.config.eval_every == 0:
            self._evaluate()
        return True


def train(config: TrainConfig) -> dict[str, Any]:
    """Run ``config``; return the paths written, the learning curve and the best evaluation."""
    torch.set_num_threads(1)  # one core per run: two seeds train side by side on this machine
    out = Path(config.out) / config.run_name
    env = Monitor(config.make_env())
    env.reset(seed=config.seed)
    env.action_space.seed(config.seed)
    model = make_agent(env, config.seed)
    info = {
        "env_id": config.env_id,
        "env_kwargs": {"friction": config.friction, **config.env_kwargs},
        "base_policy": config.base,
        "scale": config.scale,
        "action_repeat": config.action_repeat,
        "algorithm": "SAC",
        "hyperparameters": {**HYPERPARAMETERS, "initial_std": INITIAL_STD},
        "timesteps": config.timesteps,
        "seed": config.seed,
        "train_reset_noise": TRAIN_RESET_NOISE,
        "eval_seeds": list(config.eval_seeds),
    }
    callback = TrackingEvalCallback(config, config.make_env(), out / "best_model.zip", info)
    start = time.perf_counter()
    model.learn(total_timesteps=config.timesteps, callback=callback, progress_bar=config.progress)
    minutes = (time.perf_counter() - start) / 60
    if callback.history[-1]["steps"] != model.num_timesteps:
        callback._evaluate()
    curve = out / "learning_curve.csv"
    with curve.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=["steps", "minutes", "rms_error", "max_error", "reward"])
        writer.writeheader()
        writer.writerows(callback.history)
    best = min(callback.history, key=lambda row: row["rms_error"])
    return {
        "config": asdict(config),
        "model": str(out / "best_model.zip"),
        "learning_curve": str(curve),
        "best": best,
        "untrained": callback.history[0],
        "minutes": minutes,
    }
