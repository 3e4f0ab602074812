"""The trainings of the study: each learned tracking policy's settings, over its seeds, on the bank's train split.

The settings are those of the bundled models trained before the reference bank existed (the sidecars
in ``puma_gym/rl/pretrained`` record them), with the episodes drawn from PumaTrack-v0's train
references instead of the course's one circle, and the checkpoint chosen on validation references
(``TrainConfig(bank=True)``): no test reference plays any part in a choice.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from puma_gym.rl.train_config import TrainConfig

ENV_ID = "PumaTrack-v0"
# What each learned policy is, as TrainConfig arguments beyond the episodes and the seed.
LEARNED: dict[str, dict[str, Any]] = {
    # A residual on the course's task-space PD, trained with the documented friction.
    "residual_sac": {"base": "task_pd", "friction_scale": 1.0, "eval_every": 5_000},
    # A residual on osc that observes the torque the nominal model does not explain and the error in mm,
    # trained with the friction drawn per episode from [0, 2]x and a reward scaled to millimetres.
    "residual_sac_osc": {
        "base": "osc",
        "friction_range": (0.0, 2.0),
        "observe_disturbance": True,
        "error_gain": 1000.0,
        "env_kwargs": {"tracking_scale": (0.002, 0.002, 0.02)},
        "eval_every": 10_000,
    },
}


@dataclass
class TrainingArgs:
    """The trainings' budget: agent steps per policy, seeds, validation references, processes."""

    timesteps: dict[str, int] = field(default_factory=lambda: {"residual_sac": 30_000, "residual_sac_osc": 100_000})
    seeds: list[int] = field(default_factory=lambda: [0, 1, 2])
    eval_episodes: int = 12  # validation references 0 .. N-1 the checkpoints are chosen on
    jobs: int = 3
    out: str = "runs/tracking_residuals"
    policies: list[str] = field(default_factory=lambda: list(LEARNED))  # which learned policies to train


def training_configs(args: TrainingArgs) -> list[TrainConfig]:
    """Every run of the study, the longest first (so that the processes finish together)."""
    configs = [
        TrainConfig(
            env_id=ENV_ID,
            bank=True,
            eval_episodes=args.eval_episodes,
            timesteps=args.timesteps[name],
            seed=seed,
            out=args.out,
            progress=False,
            **settings,
        )
        for name, settings in LEARNED.items()
        if name in args.policies
        for seed in args.seeds
    ]
    return sorted(configs, key=lambda config: -config.timesteps)


def policy_of(config: TrainConfig) -> str:
    """The learned policy a run trains (its base says which)."""
    return next(name for name, settings in LEARNED.items() if settings["base"] == config.base)


def train_all(args: TrainingArgs) -> dict[str, Any]:
    """Run every training, ``args.jobs`` at a time; write and return what each run chose."""
    from puma_gym.rl.training import run_summary, run_trainings  # the rl extra

    configs = training_configs(args)
    start = time.perf_counter()
    results = run_trainings(configs, args.jobs)
    runs = [
        {
            "policy": policy_of(config),
            "seed": config.seed,
            "config": {k: v for k, v in asdict(config).items() if k != "progress"},
            **run_summary(result),
            "learning_curve": result["learning_curve"],
        }
        for config, result in zip(configs, results)
    ]
    saved = {"runs": runs, "hours": (time.perf_counter() - start) / 3600, "args": asdict(args)}
    Path(args.out).mkdir(parents=True, exist_ok=True)
    (Path(args.out) / f"training_{'_'.join(args.policies)}.json").write_text(json.dumps(saved, indent=1))
    return saved
