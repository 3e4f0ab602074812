"""The comparison table of the docs: `puma-gym compare` with its defaults, written to docs/results/compare.md.

Every registered policy on every task, nominal and with the joint friction, seeds 0, 1 and 2
(errors in mm for the circles, mrad for Reach; "peak" is the torque the controller asked for over
its limit, before the motors clip it; a task whose seeds give the same episode is rolled out once).

    python benchmarks/compare_table.py [--jobs 2]
"""

from __future__ import annotations

import json
import tempfile
import time
from dataclasses import dataclass

from _common import write_results

from puma_gym.baselines.agent_files import sidecar_path
from puma_gym.baselines.registry import PRETRAINED
from puma_gym.compare import CompareConfig, compare, markdown_table
from puma_gym.config import parse
from puma_gym.tasks.transient import START_TRANSIENT


@dataclass
class Args:
    jobs: int = 2
    max_steps: int = 0  # 0: whole episodes (a smoke test cuts them)
    out: str = ""  # folder for the results page (default docs/results, and README's headline)


def bundled_label(name: str) -> str:
    """A bundled model's name with its seed and base, read from its sidecar."""
    sidecar = json.loads(sidecar_path(PRETRAINED[name].path).read_text())
    return f"{name} (the bundled seed {sidecar['seed']} on {sidecar['base_policy']})"


def main() -> None:
    args = parse(Args, description=__doc__)
    with tempfile.TemporaryDirectory() as folder:
        config = CompareConfig(out=folder, jobs=args.jobs, plots=False, max_steps=args.max_steps or None)
        start = time.perf_counter()
        result = compare(config)
        elapsed = time.perf_counter() - start
    rows = {(s.task, s.condition, s.policy): s for s in result.summaries}
    body = "\n".join(
        [
            f"`puma-gym compare` with its defaults ({len(config.runs)} runs, {config.jobs} processes, "
            f"{elapsed:.1f} s without figures).",
            "",
            markdown_table(result.summaries),
        ]
    )
    # After the start transient (the same for every policy): what the friction costs each of them.
    names = {"task_pd": "task_pd", "osc": "osc", "osc_adaptive": "osc_adaptive",
             **{name: bundled_label(name) for name in ("residual_sac", "residual_sac_osc")}}  # fmt: skip
    circle = [(label, rows.get(("PumaCircle-v0", "friction", name))) for name, label in names.items()]
    parts = [f"{label} {s.rms_after_start:.3f} mm" for label, s in circle if s is not None]
    headline = (
        "RMS tracking error on PumaCircle-v0 with the unmodelled joint friction, after the first "
        f"{START_TRANSIENT:g} s: " + ", ".join(parts)
    )
    print(write_results("compare", "Comparison", body, headline, args.out).read_text())


if __name__ == "__main__":
    main()
