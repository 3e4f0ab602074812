"""The default robustness sweep: every policy against payload, friction, observation noise and delay.

Runs `puma-gym sweep`'s default grid (payload 0-5 kg, friction 0-3x the documented, observation
noise 0-1e-3, action delay 0-5 steps, one axis at a time around the nominal model, on
PumaCircle-v0 and PumaReach-v0, every registered policy, 3 seeds) on the local engine into
``--store`` (a killed run resumes there), and writes the robustness figures, the table of the
largest mismatch each policy survives and the sweep's wall time to ``docs/results/sweep.md``.

    python experiments/robustness_sweep.py [--workers 2] [--store out/sweep/results.sqlite]
"""

from __future__ import annotations

import shutil
import sys
from dataclasses import dataclass
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from _common import RESULTS_DIR, write_results

from puma_gym.config import parse
from puma_gym.sweep import SweepConfig, run
from puma_gym.sweep.figures import TOLERANCES


@dataclass
class Args:
    workers: int = 2
    store: str = "out/sweep/results.sqlite"
    config: str = ""  # another spec (JSON or TOML) instead of the default grid, for a smoke test
    docs: str = ""  # folder for the page and figures (default docs/results, and README's headline)


def main() -> None:
    args = parse(Args, description=__doc__)
    result = run(SweepConfig(config=args.config or None, store=args.store, workers=args.workers))
    folder = Path(args.docs) if args.docs else RESULTS_DIR
    folder.mkdir(parents=True, exist_ok=True)
    figures = []
    for figure in result.figures:
        if figure.resolve() != (folder / figure.name).resolve():
            shutil.copy(figure, folder / figure.name)
        figures.append(f"![{figure.stem}]({figure.name})")
    resumed = "" if result.ran == result.cells else f" ({result.cells - result.ran} were already in the store)"
    tolerances = ", ".join(f"{task} {value:g}" for task, value in TOLERANCES.items())
    body = "\n".join(
        [
            f"{result.cells} cells, {result.ran} run in this call{resumed} on {args.workers} local workers in "
            f"{result.seconds:.0f} s ({result.ran / max(result.seconds, 1e-9):.1f} cells/s); {result.failed} failed.",
            "",
            *figures,
            "",
            f"The largest mismatch each policy survives: the largest value of each axis up to which the median "
            f"RMS tracking error over the seeds stays within the tolerance ({tolerances}, in mm or mrad), "
            "every smaller value included; '-': not even the nominal model.",
            "",
            result.survival,
        ]
    )
    headline = f"the default sweep ({result.cells} cells) ran in {result.seconds:.0f} s on {args.workers} workers"
    print(write_results("sweep", "Robustness sweep", body, headline, args.docs).read_text())


if __name__ == "__main__":
    main()
