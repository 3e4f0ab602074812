"""The evaluation engine's speed: the bare `puma-gym compare`, and a batch of the vector env against one by one.

The bare `puma-gym compare` (the quick overview: every bundled policy, its tables and figures) is
timed ``--compare-runs`` times, each in a fresh process, its imports included; its CPU seconds
(its workers' included) stand beside the wall time, since on a machine that other jobs share the
wall time holds their share too. osc runs over the first ``--references`` PumaTrack-v0 test
references as the engine runs them (batches of the native vector env, one process) and over the
first ``--alone`` of them one by one, the anchor: the speed-up per episode, and the largest
difference between the two runs' per-episode RMS errors. The page is written after each compare
run, so a long run's figures are never lost.

    python -m benchmarks.bench_evaluation [--compare-runs 3] [--references 256] [--alone 64]
"""

from __future__ import annotations

import re
import resource
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from benchmarks import pages
from puma_gym.config import parse


@dataclass
class Args:
    compare_runs: int = 3  # fresh processes of the bare `puma-gym compare` (0: none, the tests' smoke run)
    references: int = 256  # PumaTrack-v0 test references osc runs in batches (the split has 256)
    alone: int = 64  # of them, the first this many also one by one
    out: str = ""  # folder for the page instead of docs/results (the tests' smoke run)


def time_compare() -> dict[str, Any]:
    """The bare `puma-gym compare` in a fresh interpreter, start-up and imports included: its wall and
    CPU seconds (its own and its worker processes') and the episodes it says it ran."""
    with tempfile.TemporaryDirectory() as folder:
        command = [sys.executable, "-m", "puma_gym.cli", "compare", "--out", folder]
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        result = subprocess.run(command, check=True, capture_output=True, text=True)
        wall = time.perf_counter() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        figures = len(list(Path(folder).glob("*.png")))
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    episodes = int(re.search(r"\n(\d+) episodes, their tables and figures", result.stdout).group(1))
    print(f"bare compare: {wall:.1f} s wall, {cpu:.1f} s CPU", file=sys.stderr, flush=True)  # a long run's progress
    return {"wall": wall, "cpu": cpu, "episodes": episodes, "figures": figures}


def time_batches(references: int, alone: int) -> dict[str, Any]:
    """osc on the first ``references`` PumaTrack-v0 test references in the engine's batches, and on the
    first ``alone`` one by one (one process each): seconds per episode, wall and CPU, and each
    episode's RMS error (mm) in both runs."""
    from puma_gym.evaluation.engine import Request, run
    from puma_gym.evaluation.policies import PolicySource
    from puma_gym.evaluation.protocols import bank_episode

    specs = [bank_episode("PumaTrack-v0", "nominal", "test", k) for k in range(references)]
    osc = PolicySource("osc", "registered")
    timings: dict[str, Any] = {}
    for name, chosen, batch in (("batch", specs, True), ("alone", specs[:alone], False)):
        wall, cpu = time.perf_counter(), time.process_time()
        rows = run([Request(osc, chosen)], 1, batch=batch, quiet=True).records[0]
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        timings[name] = {"episodes": len(chosen), "wall": wall, "cpu": cpu, "rms_error": [r["rms_error"] for r in rows]}
        print(f"osc {name}: {wall:.1f} s wall, {cpu:.1f} s CPU", file=sys.stderr, flush=True)
    return timings


def render(records: dict[str, Any]) -> tuple[str, str]:
    """(headline, body) of the page from the runs its records hold."""
    args, runs = records["args"], records["compare"]
    batch, alone = records["batches"]["batch"], records["batches"]["alone"]
    per = {name: {k: run[k] / run["episodes"] for k in ("wall", "cpu")} for name, run in records["batches"].items()}
    speedup, cpu_speedup = (per["alone"][k] / per["batch"][k] for k in ("wall", "cpu"))
    difference = max(abs(a - b) for a, b in zip(batch["rms_error"], alone["rms_error"]))
    rows = [
        "| what | wall s | CPU s |",
        "|---|---|---|",
        *(f"| bare `puma-gym compare`, run {k + 1} of {args['compare_runs']} (fresh process; {run['episodes']} "
          f"episodes, {run['figures']} figures) | {run['wall']:.1f} | {run['cpu']:.1f} |"
          for k, run in enumerate(runs)),
        f"| osc per episode, {batch['episodes']} PumaTrack-v0 test references in the engine's batches of the vector "
        f"env | {per['batch']['wall']:.3f} | {per['batch']['cpu']:.3f} |",
        f"| osc per episode, the first {alone['episodes']} one by one | {per['alone']['wall']:.3f} | "
        f"{per['alone']['cpu']:.3f} |",
        f"| speed-up of the batches | {speedup:.1f}x | {cpu_speedup:.1f}x |",
    ]  # fmt: skip
    body = "\n".join(rows) + (
        "\n\nThe bare compare is the quick overview (every bundled policy on PumaReach-v0, PumaCircle-v0 and "
        "the minimum-time task's default goal once each and 4 PumaTrack-v0 test references, nominal and with "
        "friction; its tables and, per task and condition, the overlay of every policy) from a fresh "
        "interpreter, imports included; its CPU seconds are its own and its two workers'. Both osc runs are "
        "one process; their per-episode RMS errors agree to "
        f"{difference:.1e} mm (to round-off at most: a batch takes the controller's vectorised path, "
        "one episode its float path). The load average under the title is what else the machine ran."
    )
    walls = " / ".join(f"{run['wall']:.1f}" for run in runs) or "not timed"
    cpus = " / ".join(f"{run['cpu']:.1f}" for run in runs) or "-"
    headline = (
        f"bare `puma-gym compare` {walls} s wall ({len(runs)} fresh processes; CPU {cpus} s); osc on "
        f"{batch['episodes']} PumaTrack-v0 test references {speedup:.1f}x faster per episode in the vector env's "
        "batches than one by one"
    )
    return headline, body


def main(args: Args) -> None:
    batches = time_batches(args.references, min(args.alone, args.references))
    runs: list[dict[str, Any]] = []
    renderer = "benchmarks.bench_evaluation:render"
    for _ in range(max(args.compare_runs, 1)):
        if args.compare_runs:
            runs.append(time_compare())
        records = {"args": asdict(args), "compare": runs, "batches": batches}
        path = pages.write_page("evaluation", "Evaluation engine", records, renderer, args.out or None)
    print(path.read_text())


if __name__ == "__main__":
    main(parse(Args, description=__doc__))
