"""The default robustness sweep: every policy against payload, friction, observation noise and delay.

Runs `puma-gym sweep`'s default grid (payload 0-5 kg, friction 0-3x the documented, observation
noise 0-1e-3, action delay 0-5 steps, one axis at a time around the nominal model, on
PumaCircle-v0 and PumaReach-v0, every registered policy, 3 reset seeds) on the local engine into
``--store`` (a killed run resumes there), then writes every cell's record and the page
docs/results/sweep.md computed from them (``studies.robustness_sweep.report``), with the
robustness figures beside it.

    python -m studies.robustness_sweep [--workers 2] [--store out/sweep/results.sqlite]
"""

from __future__ import annotations

import json
import shutil
from dataclasses import asdict, dataclass
from pathlib import Path

from benchmarks import pages
from puma_gym.config import parse
from puma_gym.sweep import SweepConfig, run

PAGE, TITLE, RENDERER = "sweep", "Robustness sweep", "studies.robustness_sweep.report:render"
# What a cell's record keeps of its store row: what the page and its figures are computed from.
FIELDS = ("task", "policy", "seed", "condition", "unit", "status", "rms_error", "rms_after_start", "diverged")


@dataclass
class Args:
    workers: int = 2
    store: str = "out/sweep/results.sqlite"
    config: str = ""  # another spec (JSON or TOML) instead of the default grid, for a smoke test
    out: str = ""  # folder for the page, its records and figures (default docs/results)


def main() -> None:
    args = parse(Args, description=__doc__)
    result = run(SweepConfig(config=args.config or None, store=args.store, workers=args.workers, quiet=True))
    folder = Path(args.out) if args.out else pages.RESULTS_DIR
    folder.mkdir(parents=True, exist_ok=True)
    for figure in result.figures:
        if figure.resolve() != (folder / figure.name).resolve():
            shutil.copy(figure, folder / figure.name)
    rows = [{k: row[k] for k in FIELDS} for row in result.rows]
    for row in rows:
        row["condition"] = json.loads(row["condition"])
    records = {
        "args": asdict(args),
        "cells": sorted(rows, key=lambda r: (r["task"], r["policy"], json.dumps(r["condition"]), r["seed"])),
        "seconds": result.seconds,
        "ran": result.ran,
        "figures": sorted(f.name for f in result.figures),
    }
    print(pages.write_page(PAGE, TITLE, records, RENDERER, args.out or None).read_text())


if __name__ == "__main__":
    main()
