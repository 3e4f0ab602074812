"""Training the residual (or from-scratch) SAC agent: `puma-gym train` is ``report``.

A run trains SAC on a ``ResidualWrapper``-ed env, evaluates it deterministically on its
validation episodes every ``eval_every`` agent steps (scored by the tool's RMS tracking error
after the start transient, or on the minimum-time task by the optimality gap with a failed
episode counted at its time limit), keeps the best model as an SB3 zip with its sidecar JSON,
and writes the learning curve as CSV.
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
from stable_baselines3.common.vec_env import VecMonitor

from puma_gym.rl.disturbance import DISTURBANCE_UNIT
from puma_gym.rl.error_view import ERROR_VIEW_BOUND
from puma_gym.rl.hyperparameters import HYPERPARAMETERS, INITIAL_STD
from puma_gym.rl.residual_agent import make_agent, save_agent
from puma_gym.rl.train_config import (
    TRAIN_RESET_NOISE,
    TRAINING_SPLITS,
    TrainConfig,
    refuse_test_split,
)
from puma_gym.tasks.transient import START_TRANSIENT, after_start

CURVE_COLUMNS = ["steps", "minutes", "score", "rms_error", "rms_after_start", "max_error", "reward", "gap", "success"]


def evaluate(model: Any, env: gym.Env, episodes: list[dict[str, Any]]) -> dict[str, float]:
    """Deterministic episodes, one per ``reset`` keyword arguments in ``episodes`` (e.g.
    ``{"seed": 1000}`` or ``{"seed": 0, "options": {"pair": 3}}``): RMS and max tool position
    error (m), mean reward per step, and the ``score`` the best model is chosen by (lower is
    better): the RMS error after the start transient (``rms_after_start``: the steps after
    ``tasks.transient.START_TRANSIENT``, the transient every policy pays alike), or on the minimum-time
    task the mean optimality gap with a failed episode counted at its time limit (``gap`` is the
    mean over the episodes that arrived, ``success`` their fraction)."""
    errors, weights, late, rewards, counted_gaps, gaps, arrived = [], [], [], [], [], [], []
    diverged = False
    dt = env.unwrapped.dt
    for reset in episodes:
        observation, reset_info = env.reset(**reset)
        done, first_step = False, 1  # the episode's control step the next agent step starts at
        while not done:
            action, _ = model.predict(observation, deterministic=True)
            observation, reward, terminated, truncated, info = env.step(action)
            # An agent step's error is the RMS over its control steps: weighted by how many ran.
            steps = info.get("control_steps", 1)
            errors.append(info["position_error"])
            weights.append(steps)
            # After the start if all its control steps are: counted on the episode's own clock, since a
            # diverged step reports MuJoCo's reset time. (With the default repeat, 0.2 s is a whole
            # number of agent steps and this is compare's mask exactly.)
            late.append(bool(after_start(first_step * dt)))
            first_step += steps
            diverged |= bool(info.get("diverged", False))
            rewards.append(reward)
            done = terminated or truncated
        if "optimal_time" in reset_info:
            optimum = max(reset_info["optimal_time"], env.unwrapped.dt)
            arrived.append(bool(info["is_success"]))
            if info["is_success"]:  # scored at its arrival, the start of its final stay at the goal
                gaps.append(info["optimality_gap"])
                counted_gaps.append(info["optimality_gap"])
            else:  # truncated or diverged: at its time limit, whenever it ended
                counted_gaps.append(env.unwrapped.episode_steps * env.unwrapped.dt / optimum - 1.0)
    errors, weights, late = np.array(errors), np.array(weights, dtype=float), np.array(late)
    squares = errors**2 * weights
    mean_late = squares[late].sum() / weights[late].sum() if late.any() and not diverged else math.inf
    result = {
        # A checkpoint whose validation episode diverged is never the best tracker.
        "rms_error": float(np.sqrt(squares.sum() / weights.sum())) if not diverged else math.inf,
        "rms_after_start": float(np.sqrt(mean_late)),
        "max_error": float(errors.max()),
        "reward": float(np.mean(rewards)),
    }
    if counted_gaps:
        result.update(
            score=float(np.mean(counted_gaps)),
            gap=float(np.mean(gaps)) if gaps else math.inf,
            success=float(np.mean(arrived)),
        )
    else:
        result.update(score=result["rms_after_start"], gap=math.nan, success=math.nan)
    return result


def write_curve(path: Path, history: list[dict[str, float]]) -> Path:
    """The learning curve ``history`` (one row per evaluation, ``CURVE_COLUMNS``) as CSV at ``path``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=CURVE_COLUMNS)
        writer.writeheader()
        writer.writerows(history)
    return path


class TrackingEvalCallback(BaseCallback):
    """SB3's EvalCallback, on fixed seeds and scored by ``evaluate``'s score (lower is better).

    Evaluates before training (the untrained agent = its base) and every ``eval_every`` steps;
    saves the best model with ``save_agent`` and keeps the learning curve in ``history``.
    """

    def __init__(self, config: TrainConfig, eval_env: gym.Env, best_path: Path, info: dict[str, Any]) -> None:
        super().__init__()
        self.config, self.eval_env, self.best_path, self.info = config, eval_env, best_path, info
        self.history: list[dict[str, float]] = []
        self.best = math.inf
        self.started = time.perf_counter()
        # The curve is written as it grows: a run stopped early keeps every evaluation it made.
        self.curve = best_path.parent / "learning_curve.csv"

    def _evaluate(self) -> None:
        result = evaluate(self.model, self.eval_env, self.config.evaluation_episodes())
        result.update(steps=self.num_timesteps, minutes=(time.perf_counter() - self.started) / 60)
        self.history.append(result)
        write_curve(self.curve, self.history)
        if result["score"] < self.best:
            self.best = result["score"]
            save_agent(self.model, self.best_path, {**self.info, "best_at_step": self.num_timesteps, "eval": result})

    def _on_training_start(self) -> None:
        self._evaluate()
        self._next = self.config.eval_every

    def _on_step(self) -> bool:
        # With n_envs arms the count grows by n_envs per step: evaluate at the first step past each mark.
        if self.num_timesteps >= self._next:
            self._evaluate()
            while self._next <= self.num_timesteps:
                self._next += self.config.eval_every
        return True


def train(config: TrainConfig) -> dict[str, Any]:
    """Run ``config``; return the paths written, the learning curve (file and rows), the best evaluation."""
    torch.set_num_threads(1)  # one core per run: two seeds train side by side on this machine
    # Checked again here, on the envs as built: a config changed after construction cannot reach the test split.
    for split in TRAINING_SPLITS:
        refuse_test_split(config.env_id, config.env_arguments(split), f"the {split} env")
    out = Path(config.out) / config.run_name
    if config.n_envs == 1:
        env = Monitor(config.make_env())
        env.reset(seed=config.seed)
    else:  # the arms' resets seeded from the run's seed: arm i by seed + i
        env = VecMonitor(config.make_vec_env())
        env.seed(config.seed)
    env.action_space.seed(config.seed)
    model = make_agent(env, config.seed, gradient_steps=config.gradient_steps)
    info = {
        "env_id": config.env_id,
        "env_kwargs": {"friction_scale": config.friction_scale, **config.env_kwargs},
        "friction_range": None if config.friction_range is None else list(config.friction_range),
        "plant_ranges": None if config.plant_ranges is None else {a: list(r) for a, r in config.plant_ranges.items()},
        "base_policy": config.base,
        "scale": config.scale,
        "observe_disturbance": config.observe_disturbance,
        # The feature's unit, times the torque limits (disturbance.DisturbanceObserver.scale).
        "disturbance_scale": DISTURBANCE_UNIT if config.observe_disturbance else None,
        # The magnified error's gain (error_view.magnified_error), None if the agent does not see it.
        "error_gain": config.error_gain,
        "error_bound": ERROR_VIEW_BOUND if config.error_gain is not None else None,
        "action_repeat": config.action_repeat,
        "algorithm": "SAC",
        "hyperparameters": {**HYPERPARAMETERS, "gradient_steps": config.gradient_steps, "initial_std": INITIAL_STD},
        "timesteps": config.timesteps,
        "seed": config.seed,
        "train_reset_noise": TRAIN_RESET_NOISE,
        "eval_seeds": list(config.eval_seeds),
        "n_envs": config.n_envs,
    }
    if config.bank:  # trained on the train split, chosen on the validation split's first episodes
        info.update(
            bank={"trained_on": "train", "chosen_on": "validation", "validation_episodes": config.eval_episodes}
        )
        del info["eval_seeds"], info["train_reset_noise"]
    callback = TrackingEvalCallback(config, config.evaluation_env(), out / "best_model.zip", info)
    start = time.perf_counter()
    model.learn(total_timesteps=config.timesteps, callback=callback, progress_bar=config.progress)
    minutes = (time.perf_counter() - start) / 60
    if callback.history[-1]["steps"] != model.num_timesteps:
        callback._evaluate()
    curve = write_curve(out / "learning_curve.csv", callback.history)
    best = min(callback.history, key=lambda row: row["score"])
    return {
        "config": asdict(config),
        "model": str(out / "best_model.zip"),
        "learning_curve": str(curve),
        "best": best,
        "untrained": callback.history[0],
        "history": callback.history,
        "minutes": minutes,
    }


def _score(config: TrainConfig, row: dict[str, float]) -> str:
    """An evaluation row in words: the optimality gap and success, or the RMS error and reward."""
    if config.min_time:
        gap = f"optimality gap {100 * row['score']:+.1f} % (failures at the time limit)"
        return f"{gap}, success {row['success']:.0%}"
    return (
        f"RMS error {1e3 * row['rms_error']:.3f} mm ({1e3 * row['rms_after_start']:.3f} mm after the first "
        f"{START_TRANSIENT:g} s), reward {row['reward']:.4f}"
    )


def report(config: TrainConfig) -> str:
    """``puma-gym train``: run ``config``; the untrained and the best evaluation, and where the files are."""
    result = train(config)
    best, untrained = result["best"], result["untrained"]
    return "\n".join(
        [
            f"{config.run_name}: {config.timesteps} agent steps in {result['minutes']:.1f} min",
            f"  untrained (= the base): {_score(config, untrained)}",
            f"  best, at step {best['steps']}: {_score(config, best)}",
            f"  model {result['model']} (+ sidecar .json), learning curve {result['learning_curve']}",
        ]
    )


def run_trainings(configs: list[TrainConfig], jobs: int) -> list[dict[str, Any]]:
    """``train`` of every config, in their order, ``jobs`` at a time on spawned workers (one: in
    this process, without a worker's imports)."""
    if jobs == 1:
        return [train(config) for config in configs]
    from puma_gym.baselines.policy_workers import policy_pool

    with policy_pool(jobs, {config.base for config in configs}) as pool:
        return list(pool.map(train, configs))


def run_summary(result: dict[str, Any]) -> dict[str, Any]:
    """What a study keeps of one ``train`` result: the chosen model and where, its validation score
    and the untrained one's, the minutes it took."""
    return {
        "model": result["model"],
        "chosen_at": result["best"]["steps"],
        "validation_score": result["best"]["score"],
        "untrained_validation_score": result["untrained"]["score"],
        "minutes": result["minutes"],
    }
