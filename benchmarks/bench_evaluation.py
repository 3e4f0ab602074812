"""The evaluation engine's speed: the bare `puma-gym compare`, and a batch of the vector env against one by one.

Targets: the bare `puma-gym compare` (the quick overview, every bundled policy, tables and
figures) in at most 30 s on this 2-core machine, timed three times, each in a fresh process (its
imports included); osc over the PumaTrack-v0 test references as the engine runs it (batches of
the native vector env, one process) at least 5x faster than the same episodes one by one, their
records equal to round-off.

    python benchmarks/bench_evaluation.py [--compare-runs 3] [--references 256]
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass

from _common import write_results

from puma_gym.config import parse

COMPARE_TARGET = 30.0  # s, the bare compare
BATCH_TARGET = 5.0  # x, the vector env's batches against one by one


@dataclass
class Args:
    compare_runs: int = 3  # fresh processes of the bare `puma-gym compare`
    references: int = 256  # PumaTrack-v0 test references osc runs (the split has 256)
    out: str = ""  # folder for the page instead of docs/results (the tests' smoke run)


def time_compare(runs: int) -> list[float]:
    """Seconds of the bare `puma-gym compare`, each in a fresh interpreter, start-up and imports included."""
    seconds = []
    for _ in range(runs):
        with tempfile.TemporaryDirectory() as folder:
            command = [sys.executable, "-m", "puma_gym.cli", "compare", "--out", folder]
            start = time.perf_counter()
            subprocess.run(command, check=True, capture_output=True, text=True)
            seconds.append(time.perf_counter() - start)
    return seconds


def time_batches(references: int) -> dict[str, float]:
    """osc on the first ``references`` PumaTrack-v0 test references: the engine's batches and one by one
    (one process each), and the largest difference between their per-episode RMS errors."""
    from puma_gym.evaluation.engine import Request, run
    from puma_gym.evaluation.policies import PolicySource
    from puma_gym.evaluation.protocols import bank_episode

    specs = [bank_episode("PumaTrack-v0", "nominal", "test", k) for k in range(references)]
    request = [Request(PolicySource("osc", "registered"), specs)]
    start = time.perf_counter()
    batched = run(request, 1, quiet=True).records[0]
    batch_seconds = time.perf_counter() - start
    start = time.perf_counter()
    alone = run(request, 1, batch=False, quiet=True).records[0]
    alone_seconds = time.perf_counter() - start
    difference = max(abs(a["rms_error"] - b["rms_error"]) for a, b in zip(batched, alone))
    return {"batch": batch_seconds, "alone": alone_seconds, "difference": difference}


def main(args: Args) -> None:
    compare = time_compare(args.compare_runs)  # none: the tests' smoke run
    batches = time_batches(args.references)
    speedup = batches["alone"] / batches["batch"]
    rows = [
        "| what | seconds | target |",
        "|---|---|---|",
        *(f"| bare `puma-gym compare`, run {k + 1} (fresh process) | {s:.1f} | <= {COMPARE_TARGET:g} |"
          for k, s in enumerate(compare)),
        f"| osc, {args.references} PumaTrack-v0 test references, the engine's batches of the vector env | "
        f"{batches['batch']:.1f} | |",
        f"| the same episodes one by one | {batches['alone']:.1f} | |",
        f"| speed-up of the batches | {speedup:.1f}x | >= {BATCH_TARGET:g}x |",
    ]  # fmt: skip
    body = "\n".join(rows) + (
        f"\n\nThe bare compare is the quick overview (every bundled policy on the course's ids and the "
        f"minimum-time task's default goal once each and a few PumaTrack-v0 test references, nominal and "
        f"with friction; tables and figures), its wall time from a fresh interpreter. Both osc runs are one "
        f"process; the per-episode RMS errors of the two agree to {batches['difference']:.1e} mm (round-off: "
        "the batch takes the controller's vectorised path, one episode its float path)."
    )
    met = max(compare, default=0.0) <= COMPARE_TARGET and speedup >= BATCH_TARGET
    timed = " / ".join(f"{s:.1f}" for s in compare) or "not timed"
    headline = (
        f"bare `puma-gym compare` {timed} s (target <= {COMPARE_TARGET:g} s); "
        f"osc on {args.references} PumaTrack-v0 test references {speedup:.1f}x faster in the vector env's "
        f"batches than one by one (target >= {BATCH_TARGET:g}x){'' if met else ': not every target met'}"
    )
    print(write_results("evaluation", "Evaluation engine", body, headline, args.out).read_text())


if __name__ == "__main__":
    main(parse(Args, description=__doc__))
