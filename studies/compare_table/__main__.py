"""The comparison table of the docs: `puma-gym compare` with its defaults, written to docs/results/compare.md.

Every registered policy on every task, nominal and with the joint friction, seeds 0, 1 and 2
(errors in mm for the circles, mrad for Reach; "peak" is the torque the controller asked for over
its limit, before the motors clip it; a task whose seeds give the same episode is rolled out once).

    python -m studies.compare_table [--jobs 2]
"""

from __future__ import annotations

import json
import tempfile
import time
from dataclasses import asdict, dataclass
from typing import Any

from benchmarks import pages
from puma_gym.compare import CompareConfig, compare
from puma_gym.config import parse
from puma_gym.rl.agent_files import sidecar_path
from puma_gym.rl.registry import PRETRAINED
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


def measure(args: Args) -> dict[str, Any]:
    """Every episode's record (``evaluation.summaries.episode_record``) by (task, condition, policy), and the run."""
    with tempfile.TemporaryDirectory() as folder:
        config = CompareConfig(out=folder, jobs=args.jobs, plots=False, max_steps=args.max_steps or None)
        start = time.perf_counter()
        result = compare(config)
        elapsed = time.perf_counter() - start
    groups = [{"task": t, "condition": c, "policy": p, "episodes": rows} for (t, c, p), rows in result.records.items()]
    # The headline's policies, the bundled models named with their seed and base.
    names = [["task_pd", "task_pd"], ["osc", "osc"], ["osc_adaptive", "osc_adaptive"],
             *([name, bundled_label(name)] for name in ("residual_sac", "residual_sac_osc"))]  # fmt: skip
    run = {"runs": len(config.runs), "jobs": config.jobs, "seconds": elapsed, "start_transient": START_TRANSIENT}
    return pages.jsonable({"args": asdict(args), **run, "headline_policies": names, "groups": groups})


def main() -> None:
    args = parse(Args, description=__doc__)
    page = pages.write_page(
        "compare", "Comparison", measure(args), "studies.compare_table.report:render", args.out or None
    )
    print(page.read_text())


if __name__ == "__main__":
    main()
