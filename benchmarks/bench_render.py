"""Rendering speed: an env's rgb_array frame beside MuJoCo's bare renderer on the same scene.

The anchor is ``mujoco.Renderer`` (update_scene + render, nothing else) on the same scene,
state and camera, with the scene's shadows (4096) and 4x multisampling (what the env's
"pretty" uses) and with neither (what "fast" uses), measured in the same run. The page gives the
env's frame as a ratio to its anchor's; the difference is what the env adds (the reference path,
the marker of the point the tool tracks, its bookkeeping).

    python -m benchmarks.bench_render [--frames 30] [--repeat 5] [--size 480]
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np

import puma_gym  # noqa: F401  (registers the envs)
from benchmarks import pages
from puma_gym.config import parse
from puma_gym.models import load_model


@dataclass
class Args:
    frames: int = 30  # frames per timing
    repeat: int = 5  # timings; the best is reported
    size: int = 480  # px, square frames
    seed: int = 0
    out: str = ""  # folder for the results page (default docs/results)


def frame_ms(render, args: Args) -> list[float]:
    """Milliseconds per frame in each of ``repeat`` timings of ``frames`` frames (after a warm-up frame)."""
    render()
    times = []
    for _ in range(args.repeat):
        start = time.perf_counter()
        for _ in range(args.frames):
            render()
        times.append(1e3 * (time.perf_counter() - start) / args.frames)
    return times


def bare_renderer(data: mujoco.MjData, args: Args, pretty: bool):
    """``mujoco.Renderer`` on the bundled scene: the anchor."""
    model = load_model()
    model.vis.quality.offsamples = 4 if pretty else 0
    renderer = mujoco.Renderer(model, height=args.size, width=args.size)

    def render() -> np.ndarray:
        renderer.update_scene(data, "side")
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = pretty
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = pretty
        return renderer.render()

    return render, renderer


def measure(args: Args) -> dict[str, Any]:
    """Per quality, the env's and the bare renderer's milliseconds per frame in each timing."""
    rows = []
    for quality in ("fast", "pretty"):
        env = gym.make(
            "PumaCircle-v0", render_mode="rgb_array", width=args.size, height=args.size, render_quality=quality
        )
        # Seeding: one seeded reset and a few steps, so the arm is off its start pose.
        env.reset(seed=args.seed)
        for _ in range(200):
            env.step(np.zeros(3, dtype=np.float32))
        bare, renderer = bare_renderer(env.unwrapped.data, args, pretty=quality == "pretty")
        rows.append({"quality": quality, "env_ms": frame_ms(env.render, args), "bare_ms": frame_ms(bare, args)})
        renderer.close()
        env.close()
    return {"args": asdict(args), "rows": rows}


def render(records: dict[str, Any]) -> tuple[str, str]:
    """(headline, body) of the page: each quality's best timing, the env's beside the bare renderer's."""
    args = records["args"]
    rows = [(row["quality"], min(row["env_ms"]), min(row["bare_ms"])) for row in records["rows"]]

    settings = {"fast": "no shadows, no reflections, no multisampling", "pretty": "shadows 4096, reflections, 4x MSAA"}
    lines = [
        f'`PumaCircle-v0`, `render_mode="rgb_array"`, {args["size"]}x{args["size"]}, best of {args["repeat"]} '
        f"timings of {args['frames']} frames; MuJoCo's bare renderer on the same scene, state and camera in the "
        "same run.",
        "",
        "| render_quality | scene settings | env (ms/frame) | MuJoCo bare renderer (ms/frame) | env / bare "
        "| env adds (ms) |",
        "|---|---|---|---|---|---|",
    ]
    for quality, env_ms, bare_ms in rows:
        lines.append(
            f"| {quality} | {settings[quality]} | {env_ms:.1f} | {bare_ms:.1f} | {env_ms / bare_ms:.2f}x "
            f"| {env_ms - bare_ms:+.1f} |"
        )
    (_, fast, fast_bare), (_, pretty, pretty_bare) = rows
    headline = (
        f"a {args['size']}x{args['size']} rgb_array frame takes {fast:.1f} ms in fast mode, {fast / fast_bare:.2f}x "
        f"MuJoCo's bare renderer on the same scene ({fast_bare:.1f} ms); {pretty:.1f} ms pretty, "
        f"{pretty / pretty_bare:.2f}x ({pretty_bare:.1f} ms)"
    )
    return headline, "\n".join(lines)


def main() -> None:
    args = parse(Args, description=__doc__)
    page = pages.write_page("rendering", "Rendering", measure(args), "benchmarks.bench_render:render", args.out or None)
    print(page.read_text())


if __name__ == "__main__":
    main()
