"""The learned side of the study: the residual on osc trained once across every mismatch axis at once.

Its settings are ``residual_sac_osc``'s (it observes the torque the nominal model does not explain and
the error in mm, its reward scaled to millimetres), with each training episode's plant drawn from
``axes.TRAINING_RANGES`` (``TrainConfig.plant_ranges``: every axis uniform in its range, on its own)
instead of the friction alone. It learns on PumaTrack-v0's train references; each checkpoint is chosen
on validation references, each at its own plant drawn from the same ranges; no test reference plays
any part in a choice.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from puma_gym.rl.train_config import TrainConfig
from studies.break_even.axes import TRAINING_RANGES

ENV_ID = "PumaTrack-v0"
LEARNED = "residual_sac_osc_plant"
SETTINGS: dict[str, Any] = {
    "base": "osc",
    "plant_ranges": TRAINING_RANGES,
    "observe_disturbance": True,
    "error_gain": 1000.0,
    "env_kwargs": {"tracking_scale": (0.002, 0.002, 0.02)},
}


@dataclass
class TrainingArgs:
    """The trainings' budget: agent steps per seed, seeds, validation references, processes."""

    timesteps: int = 50_000
    eval_every: int = 10_000
    seeds: list[int] = field(default_factory=lambda: [0, 1, 2])
    eval_episodes: int = 12  # validation references 0 .. N-1 the checkpoints are chosen on
    jobs: int = 3
    out: str = "runs/break_even"


def training_configs(args: TrainingArgs) -> list[TrainConfig]:
    """One run per seed."""
    return [
        TrainConfig(
            env_id=ENV_ID,
            bank=True,
            eval_episodes=args.eval_episodes,
            timesteps=args.timesteps,
            eval_every=args.eval_every,
            seed=seed,
            out=args.out,
            progress=False,
            **SETTINGS,
        )
        for seed in args.seeds
    ]


def train_all(args: TrainingArgs) -> dict[str, Any]:
    """Run every seed, ``args.jobs`` at a time; write (``training.json`` in ``args.out``) and return what each chose."""
    from puma_gym.rl.training import run_summary, run_trainings  # the rl extra

    configs = training_configs(args)
    start = time.perf_counter()
    results = run_trainings(configs, args.jobs)
    runs = [
        {
            "policy": LEARNED,
            "seed": config.seed,
            **run_summary(result),
            "learning_curve": [[row["steps"], row["score"]] for row in result["history"]],
        }
        for config, result in zip(configs, results)
    ]
    saved = {"runs": runs, "hours": (time.perf_counter() - start) / 3600, "args": asdict(args)}
    Path(args.out).mkdir(parents=True, exist_ok=True)
    (Path(args.out) / "training.json").write_text(json.dumps(saved, indent=1))
    return saved
