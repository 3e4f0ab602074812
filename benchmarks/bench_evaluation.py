"""The evaluation engine's speed: the bare `puma-gym compare`, and a batch of the vector env against one by one.

Targets: the bare `puma-gym compare` (the quick overview, every bundled policy, tables and
figures) in at most 30 s on this 2-core machine, timed three times, each in a fresh process (its
imports included; its CPU seconds, its workers' included, beside the wall time: on a machine that
other jobs share, the wall time is theirs too); osc over the 256 PumaTrack-v0 test references as
the engine runs them (batches of the native vector env, one process) at least 5x faster per
episode than one by one (timed on the first ``--alone`` of them), their records equal to round-off.
The page is written after each compare run, so a long run's figures are never lost.

    python benchmarks/bench_evaluation.py [--compare-runs 3] [--references 256] [--alone 64]
"""

from __future__ import annotations

import resource
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass

from _common import write_results

from puma_gym.config import parse

COMPARE_TARGET = 30.0  # s, the bare compare
BATCH_TARGET = 5.0  # x, the vector env's batches against one by one, per episode


@dataclass
class Args:
    compare_runs: int = 3  # fresh processes of the bare `puma-gym compare` (0: none, the tests' smoke run)
    references: int = 256  # PumaTrack-v0 test references osc runs in batches (the split has 256)
    alone: int = 64  # of them, the first this many also one by one
    out: str = ""  # folder for the page instead of docs/results (the tests' smoke run)


def time_compare() -> tuple[float, float]:
    """(wall s, CPU s) of the bare `puma-gym compare` in a fresh interpreter, start-up and imports
    included; the CPU seconds are its own and its worker processes'."""
    with tempfile.TemporaryDirectory() as folder:
        command = [sys.executable, "-m", "puma_gym.cli", "compare", "--out", folder]
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        subprocess.run(command, check=True, capture_output=True, text=True)
        wall = time.perf_counter() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    print(f"bare compare: {wall:.1f} s wall, {cpu:.1f} s CPU", file=sys.stderr, flush=True)  # a long run's progress
    return wall, cpu


def time_batches(references: int, alone: int) -> dict[str, float]:
    """osc on the first ``references`` PumaTrack-v0 test references in the engine's batches, and on the
    first ``alone`` one by one (one process each): seconds per episode, wall and CPU, and the largest
    difference between the two runs' per-episode RMS errors."""
    from puma_gym.evaluation.engine import Request, run
    from puma_gym.evaluation.policies import PolicySource
    from puma_gym.evaluation.protocols import bank_episode

    specs = [bank_episode("PumaTrack-v0", "nominal", "test", k) for k in range(references)]
    osc = PolicySource("osc", "registered")
    timings = {}
    for name, chosen, batch in (("batch", specs, True), ("alone", specs[:alone], False)):
        wall, cpu = time.perf_counter(), time.process_time()
        timings[name] = run([Request(osc, chosen)], 1, batch=batch, quiet=True).records[0]
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        timings[f"{name}_wall"], timings[f"{name}_cpu"] = wall / len(chosen), cpu / len(chosen)
        print(f"osc {name}: {wall:.1f} s wall, {cpu:.1f} s CPU", file=sys.stderr, flush=True)
    difference = max(abs(a["rms_error"] - b["rms_error"]) for a, b in zip(timings["batch"], timings["alone"]))
    return {key: value for key, value in timings.items() if key not in ("batch", "alone")} | {"difference": difference}


def page(args: Args, compare: list[tuple[float, float]], batches: dict[str, float]) -> tuple[str, str]:
    """(body, headline) of the results page from the runs so far."""
    speedup = batches["alone_wall"] / batches["batch_wall"]
    cpu_speedup = batches["alone_cpu"] / batches["batch_cpu"]
    rows = [
        "| what | wall s | CPU s | target |",
        "|---|---|---|---|",
        *(f"| bare `puma-gym compare`, run {k + 1} of {args.compare_runs} (fresh process) | {wall:.1f} | {cpu:.1f} "
          f"| <= {COMPARE_TARGET:g} s wall |" for k, (wall, cpu) in enumerate(compare)),
        f"| osc per episode, {args.references} PumaTrack-v0 test references in the engine's batches of the vector "
        f"env | {batches['batch_wall']:.3f} | {batches['batch_cpu']:.3f} | |",
        f"| osc per episode, the first {args.alone} one by one | {batches['alone_wall']:.3f} | "
        f"{batches['alone_cpu']:.3f} | |",
        f"| speed-up of the batches | {speedup:.1f}x | {cpu_speedup:.1f}x | >= {BATCH_TARGET:g}x |",
    ]  # fmt: skip
    body = "\n".join(rows) + (
        "\n\nThe bare compare is the quick overview (every bundled policy on PumaReach-v0, PumaCircle-v0 and "
        "the minimum-time task's default goal once each and 4 PumaTrack-v0 test references, nominal and with "
        "friction; tables and figures) from a fresh interpreter; its CPU seconds are its own and its two "
        "workers'. Both osc runs are one process; their per-episode RMS errors agree to "
        f"{batches['difference']:.1e} mm (to round-off at most: a batch takes the controller's vectorised path, "
        "one episode its float path). Other jobs shared the machine's cores: the wall times hold their share."
    )
    walls = [wall for wall, _ in compare]
    timed = " / ".join(f"{wall:.1f}" for wall in walls) or "not timed"
    met = bool(walls) and max(walls) <= COMPARE_TARGET and speedup >= BATCH_TARGET
    headline = (
        f"bare `puma-gym compare` {timed} s wall ({len(walls)} of {args.compare_runs} runs; CPU "
        f"{' / '.join(f'{cpu:.1f}' for _, cpu in compare) or '-'} s; target <= {COMPARE_TARGET:g} s); osc on "
        f"PumaTrack-v0 test references {speedup:.1f}x faster per episode in the vector env's batches than one "
        f"by one (target >= {BATCH_TARGET:g}x){'' if met else ': not every target met'}"
    )
    return body, headline


def main(args: Args) -> None:
    batches = time_batches(args.references, min(args.alone, args.references))
    compare: list[tuple[float, float]] = []
    for _ in range(max(args.compare_runs, 1)):
        if args.compare_runs:
            compare.append(time_compare())
        body, headline = page(args, compare, batches)
        path = write_results("evaluation", "Evaluation engine", body, headline, args.out)
    print(path.read_text())


if __name__ == "__main__":
    main(parse(Args, description=__doc__))
