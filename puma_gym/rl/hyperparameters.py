"""The residual agent's SAC settings, free of torch: ``residual_agent`` builds its agent with them, and
the training config reads the discount from them without importing torch."""

from __future__ import annotations

from typing import Any

# One set of hyperparameters for the residual agent and for SAC from scratch: the two differ in the base alone.
HYPERPARAMETERS: dict[str, Any] = {
    "learning_rate": 3e-4,
    "buffer_size": 100_000,
    "batch_size": 256,
    "gamma": 0.98,  # at 50 Hz agent steps: a horizon of about a second
    "tau": 0.005,
    "train_freq": 1,
    "gradient_steps": 1,
    "learning_starts": 0,  # SB3 would act uniformly at random before: not calm
    "ent_coef": "auto_0.01",  # a small initial entropy weight: calm exploration
    "policy_kwargs": {"net_arch": [128, 128]},
}
INITIAL_STD = 0.05  # of the pre-squash Gaussian: exploration noise = scale * 0.05 of the torque limits
