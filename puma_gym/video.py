"""Animated GIFs of rollouts through the rgb_array renderer (imageio; no display needed)."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import imageio.v2 as imageio
import numpy as np

from puma_gym.rollout import run_episode
from puma_gym.validation import check_count


def record_rollout(
    task: str,
    policy_name: str,
    path: str | Path,
    *,
    seed: int = 0,
    condition: str = "nominal",
    fps: int = 25,
    max_steps: int | None = None,
    width: int = 480,
    height: int = 480,
) -> Path:
    """Write a GIF of one rollout at ``fps`` frames per second of simulated time; return its path.

    Rendering needs an OpenGL context: headless, set ``MUJOCO_GL=egl`` (or ``osmesa``).
    """
    fps = check_count(fps, "fps")
    frames: list[np.ndarray] = []
    timing = {}  # control steps per frame and ms per frame, known once the env is made

    def keep_frame(env: gym.Env, step: int) -> None:
        if step == 0:
            dt = env.unwrapped.dt
            timing["every"] = max(1, round(1.0 / (fps * dt)))
            timing["ms"] = 1000 * timing["every"] * dt
        if step % timing["every"] == 0:
            frames.append(np.asarray(env.render()))

    env_kwargs = {"render_mode": "rgb_array", "width": width, "height": height}
    run_episode(
        task, policy_name, seed, condition=condition, max_steps=max_steps, env_kwargs=env_kwargs, on_step=keep_frame
    )
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    imageio.mimsave(path, frames, duration=timing["ms"], loop=0)
    return path
