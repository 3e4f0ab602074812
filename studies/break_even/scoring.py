"""The measurement of ``python -m studies.break_even report``: every policy along every axis, by the evaluation engine.

Each episode is one ``EpisodeSpec`` of PumaTrack-v0's test split at one point of the grid
(``axes.conditions``); every policy is one ``Request`` of the engine (a learned seed's chosen
checkpoint is its residual zip, labelled with its training seed), and every record goes to one
SQLite store as it arrives, so a stopped run resumes where it stopped. The records of the page are
the store's rows, cut to ``report.COLUMNS``.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import puma_gym  # noqa: F401  (registers the envs)
from benchmarks.pages import write_page
from puma_gym.baselines import register_policy
from puma_gym.baselines.registry import make_policy
from puma_gym.evaluation.engine import Request, run
from puma_gym.evaluation.policies import SB3_ZIP, PolicySource, parse_policy
from puma_gym.evaluation.protocols import EpisodeSpec
from puma_gym.evaluation.store import Store
from puma_gym.registration import REGISTRATIONS
from studies.break_even.axes import GRID, TRAINING_RANGES, conditions
from studies.break_even.report import COLUMNS, TITLE, plot_all
from studies.break_even.training import ENV_ID, LEARNED, SETTINGS

PAGE = "break_even"
RENDERER = "studies.break_even.report:render"
# The declared wrong model: the MPC told the documented friction (right at friction_scale 1 only).
TOLD_FRICTION = {"friction_scale": 1.0}
MODEL_BASED = ("osc", "osc_adaptive", "mpc", "mpc_offset_free", "mpc_told_friction")
DEFAULT_REFERENCES = 16


def told_friction_mpc(env: Any) -> Any:
    """``mpc`` on a declared model with the documented joint friction (``TOLD_FRICTION``)."""
    return make_policy("mpc", env, model=TOLD_FRICTION)


def register_study_policies() -> None:
    register_policy(
        "mpc_told_friction",
        told_friction_mpc,
        tasks=(ENV_ID,),
        overwrite=True,
        description="mpc on a declared model with the documented joint friction",
    )


def specs(references: int, axes: list[str] | None = None, points: int | None = None) -> list[EpisodeSpec]:
    """Every episode: each point of the grid (``axes.conditions``) on the first ``references`` test references."""
    registration = REGISTRATIONS[ENV_ID]
    return [
        EpisodeSpec(
            ENV_ID, label, 0, k, {**kwargs, registration.split_argument: "test"}, {registration.episode_option: k}
        )
        for label, kwargs in conditions(axes, points).items()
        for k in range(references)
    ]


def collect_runs(out: Path) -> list[dict[str, Any]]:
    """Every seed trained under ``out``: its chosen checkpoint (copied to ``out/models/seed<k>/<LEARNED>.zip``,
    so that the scored file carries the policy's name) and what its training chose."""
    saved = out / "training.json"
    if not saved.is_file():
        raise SystemExit(f"no training under {out}: run `python -m studies.break_even train` first")
    runs = []
    for run_ in json.loads(saved.read_text())["runs"]:
        model = Path(run_["model"])
        target = out / "models" / f"seed{run_['seed']}" / f"{LEARNED}.zip"
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(model, target)
        shutil.copyfile(model.with_suffix(".json"), target.with_suffix(".json"))
        runs.append({**run_, "model": str(target), "steps": run_["learning_curve"][-1][0]})
    return runs


def requests(runs: list[dict[str, Any]], episodes: list[EpisodeSpec], model_based: tuple[str, ...]) -> list[Request]:
    out = [Request(parse_policy(name), episodes) for name in model_based]
    out += [Request(PolicySource(r["model"], SB3_ZIP, "sac"), episodes, policy_seed=r["seed"]) for r in runs]
    return out


def measure(
    out: Path,
    jobs: int,
    references: int,
    axes: list[str] | None = None,
    points: int | None = None,
    model_based: tuple[str, ...] = MODEL_BASED,
) -> dict[str, Any]:
    from puma_gym.tasks.reference_bank import load_references

    register_study_policies()
    runs = collect_runs(out)
    store = Store(out / "episodes.sqlite")
    try:
        work = requests(runs, specs(references, axes, points), model_based)
        results = run(work, jobs, store=store, description="break-even episodes")
    finally:
        store.close()
    rows = []
    for records in results.records:
        for record in records:
            if record["status"] != "done":
                raise SystemExit(f"{record['policy']} failed on {record['condition']} reference {record['index']}")
            values = {**record, "error": record[REGISTRATIONS[ENV_ID].objective.metric.name]}
            rows.append([values[column] for column in COLUMNS])
    return {
        "what": (
            f"The model-based trackers and a residual on osc trained across every mismatch axis at once "
            f"({LEARNED}: residual_sac_osc's settings, each training episode's plant drawn from the axes' ranges), "
            "scored along each axis on held-out references. mpc_told_friction is mpc on a declared model with the "
            "documented joint friction: a model that is right at one point of one axis."
        ),
        "task": ENV_ID,
        "bank_sha256": load_references("test").sha256,
        "grid": GRID,
        "training_ranges": TRAINING_RANGES,
        "learned_settings": {k: v for k, v in SETTINGS.items() if k != "plant_ranges"},
        "model_based": list(model_based),
        "runs": [{k: v for k, v in r.items() if k != "model"} for r in runs],
        "columns": list(COLUMNS),
        "episodes": rows,
    }


def report(
    out: str | Path,
    jobs: int,
    references: int | None,
    page_dir: str | None = None,
    axes: list[str] | None = None,
    points: int | None = None,
    model_based: tuple[str, ...] = MODEL_BASED,
) -> Path:
    """Measure (resuming from the store), write the records and the page, draw the figures beside it."""
    unknown = sorted(set(model_based) - set(MODEL_BASED))
    if unknown:
        raise ValueError(f"model_based must be among {MODEL_BASED}, got {unknown}")
    records = measure(Path(out), jobs, references or DEFAULT_REFERENCES, axes, points, tuple(model_based))
    page = write_page(PAGE, TITLE, records, RENDERER, page_dir)
    plot_all(records, page.parent)
    return page
