"""Sweep engines: cells per second with 1 and 2 local workers, and Ray beside the local engine.

Each run is given as a ratio to its anchor in the same run: 2 local workers' cells/s to 1
worker's, and the Ray engine's on the same machine to the local engine's for cells of about 1 s
(its per-cell overhead is reported). Each figure is the wall time of a whole engine run into a
fresh store, process start-up included; Ray's is measured on a local instance started before the
timing (its start-up is reported on its own).

    python -m benchmarks.bench_sweep [--scaling-cells 48] [--ray-cells 24]
"""

from __future__ import annotations

import json
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from benchmarks import pages
from puma_gym.config import parse
from puma_gym.sweep import SweepConfig, run

# About 0.2 s cells (PumaCircle-v0) for the worker scaling, about 0.7 s cells (PumaCircleBlend-v0) for Ray.
SCALING = {
    "tasks": ["PumaCircle-v0"],
    "policies": ["joint_pd", "task_pd", "osc", "computed_torque"],
    "grid": {"payload": [0.0, 1.0, 2.0]},
}
LONG = {
    "tasks": ["PumaCircleBlend-v0"],
    "policies": ["joint_pd", "osc", "computed_torque"],
    "grid": {"payload": [0.0, 1.0]},
}


@dataclass
class Args:
    scaling_cells: int = 48  # cells of the worker-scaling run (a multiple of 12)
    ray_cells: int = 24  # cells of the Ray comparison (a multiple of 6)
    out: str = ""  # folder for the results page (default docs/results, and README's headline)


def timed(spec: dict, folder: Path, name: str, **options) -> dict[str, float]:
    """The cells and the wall time (s) of one engine run of ``spec`` into a fresh store."""
    path = folder / f"{name}.json"
    path.write_text(json.dumps(spec))
    config = SweepConfig(config=str(path), store=str(folder / f"{name}.sqlite"), plots=False, quiet=True, **options)
    start = time.perf_counter()
    result = run(config)
    seconds = time.perf_counter() - start
    assert result.failed == 0 and result.done == result.cells
    return {"cells": result.cells, "seconds": seconds}


def measure(args: Args) -> dict[str, Any]:
    """The cells and wall time of each engine run, and Ray's start-up (None without Ray)."""
    scaling = {**SCALING, "seeds": list(range(max(1, args.scaling_cells // 12)))}
    long = {**LONG, "seeds": list(range(max(1, args.ray_cells // 6)))}
    with tempfile.TemporaryDirectory() as temporary:
        folder = Path(temporary)
        records = {"args": asdict(args), "one": timed(scaling, folder, "one", workers=1),
                   "two": timed(scaling, folder, "two", workers=2), "local": timed(long, folder, "local", workers=2),
                   "ray": None}  # fmt: skip
        try:
            import ray

            start = time.perf_counter()
            ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
            startup = time.perf_counter() - start
            try:
                records["ray"] = {**timed(long, folder, "ray", workers=2, engine="ray"), "startup": startup,
                                  "version": ray.__version__}  # fmt: skip
            finally:
                ray.shutdown()
        except ImportError:
            pass
    return records


def render(records: dict[str, Any]) -> tuple[str, str]:
    """(headline, body) of the page: cells/s of each run, 2 workers' against 1, Ray's against the local engine."""
    one, cells = records["one"]["cells"] / records["one"]["seconds"], records["one"]["cells"]
    two = records["two"]["cells"] / records["two"]["seconds"]
    local, long_cells = records["local"]["cells"] / records["local"]["seconds"], records["local"]["cells"]
    ray_line, ray_notes, headline_ray = "| Ray engine | - | - | not installed (the ray extra) |", [], ""
    if records["ray"] is not None:
        ray = records["ray"]
        remote, startup = ray["cells"] / ray["seconds"], ray["startup"]
        overhead = (1 / remote - 1 / local) * 2  # per cell, on each of the 2 CPUs
        ray_line = (
            f"| Ray engine, local instance of 2 CPUs ({ray['version']}) | {long_cells} | {remote:.2f} | "
            f"{remote / local:.2f}x the local engine's |"
        )
        headline_ray = (
            f"; Ray on the same 2 cores {remote / local:.2f}x the local engine ({overhead * 1e3:+.0f} ms per cell)"
        )
        ray_notes = [
            "",
            f"Ray's local instance started in {startup:.1f} s (not in the timing); its per-cell overhead "
            f"over the local engine is {overhead * 1e3:+.0f} ms on each CPU.",
        ]
    lines = [
        "Wall time of whole engine runs into fresh stores, worker start-up included. Each run's cells/s is "
        "given as a ratio to its anchor's: 2 workers' to 1 worker's, Ray's to the local engine's on the same cells.",
        "",
        "| engine | cells | cells/s | vs the anchor |",
        "|---|---|---|---|",
        f"| local, 1 worker (cells of about 0.2 s: PumaCircle-v0; anchor) | {cells} | {one:.2f} | - |",
        f"| local, 2 workers | {cells} | {two:.2f} | {two / one:.2f}x 1 worker's |",
        f"| local, 2 workers (cells of about 0.7 s: PumaCircleBlend-v0; anchor) | {long_cells} | {local:.2f} | - |",
        ray_line,
        *ray_notes,
    ]
    headline = f"2 local workers run {two / one:.2f}x the cells/s of 1{headline_ray}"
    return headline, "\n".join(lines)


def main() -> None:
    args = parse(Args, description=__doc__)
    renderer = "benchmarks.bench_sweep:render"
    print(pages.write_page("sweep_engines", "Sweep engines", measure(args), renderer, args.out or None).read_text())


if __name__ == "__main__":
    main()
