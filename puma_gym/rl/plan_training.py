"""Training the plan residual (``rl.plan_residual``): SAC on ``PlanResidualEnv``, one seed per call.

A run trains on the goal bank's ``train`` pairs of PumaReachMinTime-v0 with the documented joint
friction (or, with several ``friction_scales``, each episode on one of those plants), evaluates the
deterministic agent on the first ``eval_pairs`` ``validation`` pairs (of each plant) every
``eval_every`` agent steps (the untrained agent, which is ``time_optimal``, included), scored as
``rl.training.evaluate`` scores the minimum-time task (the mean gap, a failure at its time
limit; over several plants the mean of theirs), keeps the best as an SB3 zip with its sidecar and
writes the learning curve as CSV as it goes. The test pairs are never seen: ``puma-gym evaluate``
scores the chosen zip on them.
"""

from __future__ import annotations

import csv
import math
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from puma_gym.baselines.adaptive_planning import ESTIMATE_STEPS
from puma_gym.rl.plan_residual import PLAN_SCALE_MAX, PlanResidualEnv, plan_friction_scale
from puma_gym.rl.registry import PLAN
from puma_gym.rl.residual_agent import make_agent, save_agent
from puma_gym.rl.training import evaluate
from puma_gym.validation import check_count, check_number

ENV_ID = "PumaReachMinTime-v0"
BASE = "time_optimal"
# The agent's settings beside hyperparameters.HYPERPARAMETERS. An agent step is a whole episode (about
# 0.3 s of planning and simulation), so 8 gradient steps per agent step at 1e-3 cost little beside it
# and learn from each costly sample; the wider initial noise (0.2 of the action range, a friction
# scale of +-0.8) explores the scales in tens of episodes. A scratch comparison on 10 validation
# pairs, seed 0: +3.9 % after 200 episodes with these, +19.3 % with 4 gradient steps at 3e-4.
GRADIENT_STEPS = 8
LEARNING_RATE = 1e-3
INITIAL_STD = 0.2
# SAC's entropy target. SB3's default, -1 per action dimension, holds the policy at a pre-squash std
# of about 0.09: a friction scale of +-0.36 around its mean, wide beside the reward's peak at the
# plant's friction (an over-estimate overshoots the goal). With it the chosen scale drifted low after
# a few hundred episodes (on seed 0's validation pairs the scale rose to 0.96 at 200 episodes, +4.6 %,
# and was 0.68 at 1,000, +16.8 %). -3.2 is a std of about 0.01 (a scale of +-0.04), chosen on seed 0's
# validation curve before any test pair scored it (docs/results/min_time_plan_residual.md has every
# seed's curve).
TARGET_ENTROPY = -3.2
CURVE_COLUMNS = ["steps", "minutes", "score", "gap", "success", "mean_scale"]


@dataclass(frozen=True)
class PlanTrainConfig:
    """One run. ``timesteps`` and ``eval_every`` are agent steps (episodes); ``out`` the run's folder."""

    seed: int = 0
    timesteps: int = 1000
    eval_every: int = 100
    eval_pairs: int = 25
    friction_scales: tuple[float, ...] = (1.0,)  # each episode's plant drawn from these (the bank's: 0, 1)
    estimate_steps: int = ESTIMATE_STEPS
    out: str = "runs/plan_residual"

    def __post_init__(self) -> None:
        check_count(self.timesteps, "timesteps", 1)
        check_count(self.eval_every, "eval_every", 1)
        check_count(self.eval_pairs, "eval_pairs", 1)
        check_count(self.estimate_steps, "estimate_steps", 1)
        if not self.friction_scales:
            raise ValueError("friction_scales must name at least one plant's friction scale")
        for scale in self.friction_scales:
            check_number(scale, "friction_scales")
        if len(set(self.friction_scales)) != len(self.friction_scales):
            raise ValueError(f"friction_scales must name each plant once, got {list(self.friction_scales)}")


def train_plan_residual(config: PlanTrainConfig) -> dict[str, Any]:
    """Train one seed; returns the config, the chosen zip (``model``), the ``best`` checkpoint's steps and
    validation score, the run's minutes and its ``learning_curve`` CSV."""
    folder = Path(config.out) / f"plan_residual_seed{config.seed}"
    folder.mkdir(parents=True, exist_ok=True)
    env = _plan_env(config, "train")
    validations = [_plan_env(replace(config, friction_scales=(s,)), "validation") for s in config.friction_scales]
    model = make_agent(
        env,
        config.seed,
        initial_std=INITIAL_STD,
        gradient_steps=GRADIENT_STEPS,
        learning_rate=LEARNING_RATE,
        target_entropy=TARGET_ENTROPY,
    )
    episodes = [{"seed": 0, "options": {"pair": k}} for k in range(config.eval_pairs)]
    start, best = time.perf_counter(), {"steps": None, "score": math.inf}
    path, curve = folder / "best_model.zip", folder / "learning_curve.csv"
    with curve.open("w", newline="") as handle:  # written as it goes: a long run's curve is never lost
        writer = csv.DictWriter(handle, fieldnames=CURVE_COLUMNS)
        writer.writeheader()
        steps = 0
        while True:
            # Several plants: each scored on its own validation pairs, the run's score their mean.
            results = [evaluate(model, validation, episodes) for validation in validations]
            row = {
                "steps": steps,
                "minutes": (time.perf_counter() - start) / 60,
                **{key: float(np.mean([r[key] for r in results])) for key in ("score", "gap", "success")},
                "mean_scale": float(np.mean([_mean_scale(model, v, episodes) for v in validations])),
            }
            writer.writerow(row)
            handle.flush()
            if row["score"] < best["score"]:
                best = {"steps": steps, "score": row["score"]}
                save_agent(model, path, _sidecar(config, best))
            if steps >= config.timesteps:
                break
            chunk = min(config.eval_every, config.timesteps - steps)
            model.learn(chunk, reset_num_timesteps=False)
            steps += chunk
    for opened in (env, *validations):
        opened.close()
    return {
        "config": asdict(config),
        "model": str(path),
        "best": best,
        "minutes": (time.perf_counter() - start) / 60,
        "learning_curve": str(curve),
    }


def _plan_env(config: PlanTrainConfig, split: str) -> PlanResidualEnv:
    """The agent's env on ``split`` of the bank, one plant per friction scale of ``config``."""
    first, *others = (gym.make(ENV_ID, friction_scale=scale, bank=split) for scale in config.friction_scales)
    return PlanResidualEnv(first, config.estimate_steps, others)


def _mean_scale(model: Any, env: PlanResidualEnv, episodes: list[dict[str, Any]]) -> float:
    """The mean friction scale the deterministic agent chooses on the episodes' windows (no rollout)."""
    scales = []
    for reset in episodes:
        observation, _ = env.reset(**reset)
        scales.append(plan_friction_scale(model.predict(observation, deterministic=True)[0]))
    return sum(scales) / len(scales)


def _sidecar(config: PlanTrainConfig, best: dict[str, Any]) -> dict[str, Any]:
    return {
        "env_id": ENV_ID,
        "env_kwargs": {"bank": "train"},
        "friction_scales": list(config.friction_scales),
        "base_policy": BASE,
        "acts_on": PLAN,
        "estimate_steps": config.estimate_steps,
        "plan_scale_max": PLAN_SCALE_MAX,
        "seed": config.seed,
        "timesteps": config.timesteps,
        "chosen_at": best["steps"],
        "validation_score": best["score"],
        "validation_pairs": config.eval_pairs,
        "gradient_steps": GRADIENT_STEPS,
        "learning_rate": LEARNING_RATE,
        "target_entropy": TARGET_ENTROPY,
        "initial_std": INITIAL_STD,
    }
