"""Scoring the study's models on PumaTrack-v0's test references, and its page computed from the records.

Every seed's chosen checkpoint (chosen on validation references during its training) and the
analytic and adaptive controllers beside them run every test reference, nominal and with the
documented friction, each policy and condition as one batch of the native vector env; the records
are one row per episode. ``render`` computes the page from them alone: per policy and condition the mean
and IQM of the RMS tracking error with their 95 % stratified-bootstrap intervals (a learned
policy's seeds and references resampled, ``puma_gym.evaluation.statistics``), the sample std,
every seed's mean, and whether each learned policy beats osc and osc_adaptive: the interval of
its paired difference (the same references) entirely below zero, entirely above, or neither.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from puma_gym.evaluation.statistics import aggregate

TASK = "PumaTrack-v0"
BESIDE = ("task_pd", "osc", "osc_adaptive")  # what the learned policies are compared with
BASES = {"residual_sac": "task_pd", "residual_sac_osc": "osc"}
CONDITIONS = ("nominal", "friction")
METRIC = "rms_error"  # mm over the whole episode: every bank reference starts at rest on the arm
KEPT = ("condition", "index", "rms_error", "max_error", "success", "diverged", "saturated_steps", "joint_limit_steps")


def test_specs(references: int | None = None) -> list:
    """The tracking protocol's test episodes of PumaTrack-v0 (its first ``references`` of each condition)."""
    from puma_gym.evaluation.protocols import PROTOCOLS

    specs = [spec for spec in PROTOCOLS["tracking"].episodes("test") if spec.task == TASK]
    if references is None:
        return specs
    return [spec for spec in specs if spec.options["index"] < references]


def _unit(policy: str, model: str | None, condition: str, references: int | None) -> list[dict[str, Any]]:
    """One (policy, condition)'s test episodes as one batch of the native vector env, as records."""
    from puma_gym.evaluation.summaries import episode_record
    from puma_gym.rl.registry import load_residual, residual_from
    from puma_gym.rollout import run_specs

    specs = [spec for spec in test_specs(references) if spec.condition == condition]
    build = None
    if model is not None:
        loaded = load_residual(model)
        build = lambda env: residual_from(loaded, env)  # noqa: E731
    return [{key: episode_record(e)[key] for key in KEPT} for e in run_specs(specs, policy, build=build)]


def score(runs: Sequence[dict[str, Any]], jobs: int, references: int | None = None) -> list[dict]:
    """Every test episode of ``BESIDE`` and of each run's chosen model, as records.

    Each (policy, condition) runs as one batch of the native vector env, a learned one too: its
    network acts on the batch, whose float32 round-off can differ from one row alone in the last
    bits (the bundled models' test holds a row to 1e-3)."""
    from puma_gym.workers import fresh_pool

    units = [(name, None, None, c) for name in BESIDE for c in CONDITIONS]
    units += [(r["policy"], r["seed"], r["model"], c) for r in runs for c in CONDITIONS]
    with fresh_pool(jobs) as pool:
        futures = [pool.submit(_unit, policy, model, c, references) for policy, _, model, c in units]
        results = [future.result() for future in futures]
    return [
        {"policy": policy, "seed": seed, **record}
        for (policy, seed, _, _), records in zip(units, results)
        for record in records
    ]


def _table(episodes: list[dict], policy: str, condition: str) -> tuple[np.ndarray, list[int] | None]:
    """(values, seeds): a policy's errors on ``condition`` by reference; (seeds, references) for a learned one."""
    rows = [e for e in episodes if e["policy"] == policy and e["condition"] == condition]
    seeds = sorted({e["seed"] for e in rows if e["seed"] is not None}) or None
    if seeds is None:
        return np.array([e[METRIC] for e in sorted(rows, key=lambda e: e["index"])]), None
    table = [[e[METRIC] for e in sorted((e for e in rows if e["seed"] == s), key=lambda e: e["index"])] for s in seeds]
    return np.array(table), seeds


def _interval(low: float, high: float) -> str:
    return f"[{low:.3f}, {high:.3f}]"


def verdict(episodes: list[dict], learned: str, other: str, condition: str) -> tuple[str, Any]:
    """Whether ``learned`` tracks better than ``other`` on ``condition``'s references: the paired
    difference (learned minus other, per reference and seed) with its interval."""
    mine, seeds = _table(episodes, learned, condition)
    theirs, _ = _table(episodes, other, condition)
    difference = aggregate([mine - theirs[None, :]], seeds)
    low, high = difference.mean_ci
    word = "better" if high < 0 else "worse" if low > 0 else "not distinguishable"
    return word, difference


def render(records: dict[str, Any]) -> tuple[str, str]:
    """(headline, body) of the page, from the records alone."""
    episodes, runs = records["episodes"], records["runs"]
    learned = [name for name in BASES if any(r["policy"] == name for r in runs)]
    order = [*BESIDE, *learned]
    tables = {(p, c): _table(episodes, p, c) for p in order for c in CONDITIONS}
    stats = {key: aggregate([values], seeds) for key, (values, seeds) in tables.items()}
    references = len({e["index"] for e in episodes})
    lines = [
        f"{records['what']}",
        "",
        f"Test: {references} test references of {TASK} (reference bank sha256 "
        f"`{records['bank_sha256'][:12]}`), nominal and with the documented joint friction (`friction_scale=1`), "
        "one episode each of 4 s; the error is the tool's RMS position error over the whole episode (mm; "
        "every reference starts at rest on the arm). Mean and interquartile mean (IQM) with 95 % stratified-"
        "bootstrap intervals (2,000 resamples; a learned policy's seeds and references resampled), the "
        "sample std over the episodes (ddof 1), and every seed's mean.",
        "",
        "| policy | condition | seeds | mean [95 % CI] | IQM [95 % CI] | sample std | each seed's mean | "
        "success | saturated steps |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for condition in CONDITIONS:
        for policy in order:
            s = stats[(policy, condition)]
            rows = [e for e in episodes if e["policy"] == policy and e["condition"] == condition]
            each = " / ".join(f"{m:.3f}" for _, m, _ in s.seeds) if s.seeds else "-"
            count = len(s.seeds) if s.seeds else "-"
            success = np.mean([e["success"] for e in rows])
            saturated = np.mean([e["saturated_steps"] for e in rows])
            lines.append(
                f"| {policy} | {condition} | {count} | {s.mean:.3f} {_interval(*s.mean_ci)} | {s.iqm:.3f} "
                f"{_interval(*s.iqm_ci)} | {'-' if s.std is None else f'{s.std:.3f}'} | {each} | {success:.1%} | "
                f"{saturated:.1f} |"
            )
    lines += [
        "",
        "Does the learned policy track better than the controller? The paired difference of the RMS error "
        "(learned minus controller, the same references; mm) with its 95 % interval: better when the whole "
        "interval is below zero, worse when above.",
        "",
        "| learned | against | condition | difference [95 % CI] | verdict |",
        "|---|---|---|---|---|",
    ]
    verdicts = {}
    for name in learned:
        for other in dict.fromkeys((BASES[name], "osc", "osc_adaptive")):
            for condition in CONDITIONS:
                word, d = verdict(episodes, name, other, condition)
                verdicts[(name, other, condition)] = word
                lines.append(f"| {name} | {other} | {condition} | {d.mean:+.3f} {_interval(*d.mean_ci)} | {word} |")
    lines += ["", "Training (each seed; the checkpoint chosen on validation references, never on a test one):", ""]
    lines += ["| learned | seed | agent steps | chosen at | validation (mm) | untrained (mm) | minutes | bundled |"]
    lines += ["|---|---|---|---|---|---|---|---|"]
    for r in sorted(runs, key=lambda r: (r["policy"], r["seed"])):
        lines.append(
            f"| {r['policy']} | {r['seed']} | {r['steps']:,} | {r['chosen_at']:,} | {1e3 * r['validation_score']:.3f} "
            f"| {1e3 * r['untrained_validation_score']:.3f} | {r['minutes']:.0f} | {'yes' if r['bundled'] else ''} |"
        )
    lines += ["", records["notes"]]

    def figure(policy: str) -> str:
        f = stats[(policy, "friction")]
        seeds = f" ({len(f.seeds)} seeds; {_verdicts(policy)})" if f.seeds else ""
        return f"{policy} {f.mean:#.3g} [{f.mean_ci[0]:#.3g}, {f.mean_ci[1]:#.3g}]{seeds}"

    def _verdicts(policy: str) -> str:
        against = dict.fromkeys((BASES[policy], "osc", "osc_adaptive"))
        return ", ".join(
            f"{verdicts[(policy, other, 'friction')]} than {other}".replace(
                "not distinguishable than", "not distinguishable from"
            )
            for other in against
        )

    groups = [[p for p in ("osc", "osc_adaptive", "residual_sac_osc") if p in order],
              [p for p in ("task_pd", "residual_sac") if p in order]]  # fmt: skip
    headline = (
        f"{references} held-out PumaTrack-v0 test references with the unmodelled friction, RMS error, mean "
        "[95 % CI] in mm: " + "; ".join(", ".join(figure(p) for p in group) for group in groups if group)
    )
    return headline, "\n".join(lines)
