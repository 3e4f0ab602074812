"""The tracking MPC on the held-out tracking references: its weights chosen on validation references,
then every model-based tracker scored on test references by the evaluation engine.

1. Weights: each (position, velocity) design of ``GRID`` runs ``mpc`` on the first
   ``--validation`` PumaTrack-v0 validation references, nominal and with the documented friction;
   the design with the lowest mean RMS error after the start transient over both is chosen (the
   package's ``MpcWeights`` default is that choice, which a test holds to these records).
2. Test: osc, osc_adaptive, mpc, mpc_offset_free and mpc_oracle on the first ``--test`` PumaTrack-v0
   test references, both conditions: every episode's figures, the mean and its 95 % bootstrap
   interval per policy and condition (``puma-gym evaluate``'s scorecards).

    python -m studies.mpc_tracking [--validation 16] [--test 64] [--jobs 2] [--grid-values N]
"""

from __future__ import annotations

import functools
import itertools
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import puma_gym  # noqa: F401  (registers the envs)
from benchmarks import pages
from puma_gym.baselines import register_policy
from puma_gym.baselines.mpc import MpcWeights
from puma_gym.config import parse
from puma_gym.evaluate import EvaluateConfig, evaluate
from studies.mpc_tracking.report import GRID, TASK, TESTED, chosen
from studies.mpc_tracking.weights import weighted_mpc

KEPT = ("task", "condition", "index", "rms_error", "rms_after_start", "max_error", "diverged", "saturated_steps")


@dataclass
class Args:
    validation: int = 16  # validation references the weights are chosen on
    test: int = 64  # test references each policy is scored on
    grid_values: int = 0  # the first N values of each weight's grid (0: all of them)
    policies: list[str] = field(default_factory=lambda: list(TESTED))  # the policies scored on test references
    jobs: int = 2
    out: str = ""  # folder for the page (default docs/results) and the scorecards (default out/mpc_tracking)


def scored(policy: str, split: str, episodes: int, args: Args) -> list[dict[str, Any]]:
    """Every episode's figures of ``policy`` on ``split``'s first ``episodes`` references, both conditions."""
    folder = Path(args.out or "out/mpc_tracking") / "scorecards" / f"{policy}_{split}"
    # Each policy's episodes in a store: a rerun (after a stop) runs only what is missing.
    store = folder.parent / f"{policy}_{split}.sqlite"
    folder.parent.mkdir(parents=True, exist_ok=True)
    config = EvaluateConfig(protocol="tracking", split=split, policy=[policy], episodes=episodes, tasks=[TASK],
                            references=False, out=str(folder), jobs=args.jobs, store=str(store))  # fmt: skip
    card = evaluate(config).card
    return [{key: episode[key] for key in KEPT} | {"policy": policy} for episode in card["episodes"]]


def measure(args: Args) -> dict[str, Any]:
    designs = []
    values = [grid[: args.grid_values or None] for grid in GRID.values()]
    for position, velocity in itertools.product(*values):
        name = f"mpc_weights_{position:g}_{velocity:g}"
        factory = functools.partial(weighted_mpc, position=position, velocity=velocity)
        register_policy(name, factory, description=f"mpc, weights {position:g} rad, {velocity:g} rad/s",
                        tasks=(TASK,), overwrite=True)  # fmt: skip
        episodes = scored(name, "validation", args.validation, args)
        designs.append({"position": position, "velocity": velocity, "episodes": episodes})
    best = chosen({"designs": designs})
    whole = not args.grid_values  # a reduced grid (a smoke run) chooses nothing the package uses
    if whole and (best["position"], best["velocity"]) != (MpcWeights().position, MpcWeights().velocity):
        # The test figures are the package's mpc: they are reported for the weights validation chose.
        raise SystemExit(
            f"the validation references chose the weights {best['position']:g} rad, {best['velocity']:g} rad/s; "
            f"the package's MpcWeights are {MpcWeights().position:g}, {MpcWeights().velocity:g}: make the choice "
            "the default and run again (the validation episodes are kept)"
        )
    tested = [episode for policy in args.policies for episode in scored(policy, "test", args.test, args)]
    return {"args": asdict(args), "designs": designs, "test": tested}


def main() -> None:
    args = parse(Args, description=__doc__)
    records = measure(args)
    page = pages.write_page("mpc_tracking", "Model-predictive tracking on the held-out references", records,
                            "studies.mpc_tracking.report:render", args.out or None)  # fmt: skip
    print(page.read_text())


if __name__ == "__main__":
    main()
