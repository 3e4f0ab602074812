"""Animated GIFs of rollouts through the rgb_array renderer (imageio; no display needed)."""

from __future__ import annotations

from pathlib import Path

import imageio.v2 as imageio
import numpy as np

from puma_gym.baselines import make_policy
from puma_gym.compare import episode_length, make_env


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
    if not isinstance(fps, int) or fps < 1:
        raise ValueError(f"fps must be a positive integer, got {fps!r}")
    env = make_env(task, condition, render_mode="rgb_array", width=width, height=height)
    policy = make_policy(policy_name, env)
    every = max(1, round(1.0 / (fps * env.unwrapped.dt)))
    steps = episode_length(env, max_steps)
    observation, _ = env.reset(seed=seed)
    frames = [env.render()]
    state = None
    for k in range(1, steps + 1):
        action, state = policy.predict(observation, state, np.array([k == 1]), deterministic=True)
        observation, _, terminated, truncated, _ = env.step(action)
        if k % every == 0:
            frames.append(env.render())
        if terminated or truncated:
            break
    env.close()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    imageio.mimsave(path, [np.asarray(frame) for frame in frames], duration=1000 * every * env.unwrapped.dt, loop=0)
    return path
