"""The page and the figures of ``python -m studies.break_even``, computed from its records alone.

The records hold one row per episode (``COLUMNS``): a policy (a learned one with its training seed),
a point of the grid (``axes.conditions``), a test reference and its tracking error. Along each axis
every policy's mean error and its 95 % bootstrap interval are drawn and tabulated; for each pair of
the learned policy and a model-based one, the break-even point is where, moving away from the
nominal plant, the learned policy's mean error first drops below the other's (linear between the
grid's points), with a 95 % interval from the same stratified bootstrap (the references resampled
once for both policies and every point of the axis, the learned policy's seeds on their own).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from puma_gym.envs.arguments import RANGES
from puma_gym.evaluation.statistics import CONFIDENCE, RESAMPLES, SEED, aggregate
from studies.break_even.axes import GRID, LABELS

TITLE = "Where learning overtakes the model: the break-even map"
# One row per episode in the records.
COLUMNS = ("policy", "policy_seed", "condition", "index", "error", "diverged", "saturated_steps", "steps", "fallbacks")
NEVER = "never on this grid"
# An axis's value in a headline's few words.
SHORT = {
    "friction_scale": "friction x{}",
    "friction_shape": "friction shape x{}",
    "payload": "payload {} kg",
    "torque_limit_scale": "motor strength x{}",
    "action_delay": "delay {} steps",
    "observation_noise": "noise std {}",
}


def condition_of(axis: str, value: float) -> str:
    """The label of the grid's point ``value`` of ``axis`` (the nominal plant is every axis's first point)."""
    return "nominal" if value == GRID[axis][0] else f"{axis}={value:g}"


def episodes(records: dict[str, Any]) -> list[dict[str, Any]]:
    return [dict(zip(records["columns"], row)) for row in records["episodes"]]


def tables(records: dict[str, Any]) -> dict[tuple[str, str], tuple[np.ndarray, list[int] | None]]:
    """{(policy, condition): (errors, seeds)}: a model-based policy's errors by reference, (references,);
    a learned one's (seeds, references) with its seeds."""
    rows = episodes(records)
    out: dict[tuple[str, str], tuple[np.ndarray, list[int] | None]] = {}
    for policy, condition in sorted({(r["policy"], r["condition"]) for r in rows}):
        mine = [r for r in rows if r["policy"] == policy and r["condition"] == condition]
        seeds = sorted({r["policy_seed"] for r in mine if r["policy_seed"] is not None}) or None
        by = {(r["policy_seed"], r["index"]): float(r["error"]) for r in mine}
        indices = sorted({r["index"] for r in mine})
        if seeds is None:
            out[policy, condition] = np.array([by[None, k] for k in indices]), None
        else:
            out[policy, condition] = np.array([[by[s, k] for k in indices] for s in seeds]), seeds
    return out


def _mean_curves(table: np.ndarray, references: np.ndarray, seeds: np.ndarray | None) -> np.ndarray:
    """Each replicate's mean of ``table`` over the resampled ``references`` (R, n) and, for a learned
    policy, the resampled ``seeds`` (R, s): (R,)."""
    if table.ndim == 1:
        return table[references].mean(axis=1)
    return table[seeds[:, :, None], references[:, None, :]].mean(axis=(1, 2))


def crossing(values: list[float], differences: np.ndarray, discrete: bool = False) -> np.ndarray:
    """Where the difference (learned minus other, one column per point of ``values``, in the axis's
    order away from nominal; (R, points)) first turns negative, linear between the points (on a
    ``discrete`` axis, whose values between the points do not exist, the first point where it is
    negative): the nominal value where it is negative there already, NaN where it never is. (R,)."""
    d = np.atleast_2d(differences)
    x = np.asarray(values, dtype=float)
    out = np.full(d.shape[0], np.nan)
    below = d < 0
    first = np.where(below.any(axis=1), below.argmax(axis=1), -1)
    out[first == 0] = x[0]
    for r in np.flatnonzero(first > 0):
        k = first[r]
        a, b = d[r, k - 1], d[r, k]  # a >= 0 > b
        share = 1.0 if discrete or not math.isfinite(a) else a / (a - b)
        out[r] = x[k - 1] + share * (x[k] - x[k - 1])
    return out


def break_even(
    tabled: dict[tuple[str, str], tuple[np.ndarray, list[int] | None]], learned: str, other: str, axis: str
) -> dict[str, Any]:
    """The break-even point of ``learned`` against ``other`` along ``axis``: the point of the means and
    the 95 % percentile interval over ``RESAMPLES`` replicates (a replicate that never crosses counts
    as beyond the grid), and the share of replicates that cross."""
    values = [
        v for v in GRID[axis] if (learned, condition_of(axis, v)) in tabled and (other, condition_of(axis, v)) in tabled
    ]
    if len(values) < 2:
        return {"values": values, "point": None, "interval": None, "crossing_share": None}
    mine = [tabled[learned, condition_of(axis, v)][0] for v in values]
    theirs = [tabled[other, condition_of(axis, v)][0] for v in values]
    point_difference = np.array([[float(np.mean(m)) - float(np.mean(t)) for m, t in zip(mine, theirs)]])
    discrete = RANGES[axis].integer
    point = crossing(values, point_difference, discrete)[0]
    rng = np.random.default_rng(SEED)
    count = len(theirs[0])
    references = rng.integers(0, count, size=(RESAMPLES, count))
    seeds = rng.integers(0, mine[0].shape[0], size=(RESAMPLES, mine[0].shape[0])) if mine[0].ndim == 2 else None
    replicates = np.stack(
        [_mean_curves(m, references, seeds) - _mean_curves(t, references, None) for m, t in zip(mine, theirs)], axis=1
    )
    crossings = crossing(values, replicates, discrete)
    # Beyond the grid's last point for a replicate that never crosses: the interval's far end says so.
    order = np.where(np.isnan(crossings), np.inf, _distance(axis, crossings))
    tail = (1 - CONFIDENCE) / 2
    low, high = (np.quantile(order, q, method="inverted_cdf") for q in (tail, 1 - tail))
    return {
        "values": values,
        "point": None if math.isnan(point) else float(point),
        "interval": [_from_distance(axis, low), _from_distance(axis, high)],
        "crossing_share": float(np.mean(~np.isnan(crossings))),
    }


def _distance(axis: str, value: np.ndarray) -> np.ndarray:
    """How far from nominal ``value`` is along ``axis`` (the motor strength's grid runs downwards)."""
    return np.abs(np.asarray(value, dtype=float) - GRID[axis][0])


def _from_distance(axis: str, distance: float) -> float | None:
    if not math.isfinite(distance):
        return None
    sign = -1.0 if GRID[axis][-1] < GRID[axis][0] else 1.0
    return float(GRID[axis][0] + sign * distance)


def _point(value: float | None) -> str:
    return NEVER if value is None else f"{value:.3g}"


def describe_break_even(result: dict[str, Any], axis: str) -> str:
    """A table cell: the point and its interval ("beyond" for an end past the grid), or never."""
    if result["point"] is None and result["interval"] is not None and result["interval"][0] is None:
        return NEVER
    ends = _ends(result["interval"], axis)
    if result["point"] is None:
        return f"{NEVER} (mean); {ends}"
    where = "from nominal" if result["point"] == GRID[axis][0] else _point(result["point"])
    return f"{where} {ends}"


def learned_policies(records: dict[str, Any]) -> list[str]:
    return sorted({r["policy"] for r in episodes(records) if r["policy_seed"] is not None})


def model_based_policies(records: dict[str, Any]) -> list[str]:
    present = {r["policy"] for r in episodes(records) if r["policy_seed"] is None}
    return [p for p in records["model_based"] if p in present]


def statistics(tabled: dict, policy: str, axis: str) -> list[tuple[float, Any]]:
    """(value, Statistics) of ``policy`` at each point of ``axis`` it was scored at."""
    out = []
    for value in GRID[axis]:
        key = (policy, condition_of(axis, value))
        if key in tabled:
            table, seeds = tabled[key]
            out.append((value, aggregate([table], seeds)))
    return out


def _figure_value(value: float) -> str:
    return f"{value:.3g}"


def render(records: dict[str, Any]) -> tuple[str, str]:
    """(headline, body) of the page, from the records alone."""
    tabled = tables(records)
    learned, others = learned_policies(records), model_based_policies(records)
    scored = {condition for _, condition in tabled}
    axes = [axis for axis in GRID if any(condition_of(axis, v) in scored for v in GRID[axis][1:])]
    references = len({r["index"] for r in episodes(records)})
    seeds = sorted({r["policy_seed"] for r in episodes(records) if r["policy_seed"] is not None})
    lines = [
        records["what"],
        "",
        *reading(records, tabled, learned),
        f"Test: the first {references} test references of {records['task']} (reference bank sha256 "
        f"`{records['bank_sha256'][:12]}`), one episode of 4 s each at every point of each axis, the other axes "
        f"nominal; the error is the tool's RMS position error over the episode (mm). Mean with its 95 % "
        f"stratified-bootstrap interval ({RESAMPLES:,} resamples; the learned policy's {len(seeds)} seeds and the "
        "references resampled), every seed's mean beside it.",
        "",
        "### Break-even points",
        "",
        "Where the learned policy's mean error drops below the model-based one's, moving away from the nominal "
        "plant along the axis (linear between the grid's points), with its 95 % bootstrap interval; "
        f'"{NEVER}": the learned policy\'s mean stays above at every point; "beyond": that end of the interval '
        "lies past the grid.",
        "",
    ]
    pairs = [(mine, other) for mine in learned for other in others]
    lines += ["| learned | against | " + " | ".join(LABELS[a] for a in axes) + " |", "|---" * (2 + len(axes)) + "|"]
    results = {}
    for mine, other in pairs:
        cells = []
        for axis in axes:
            results[mine, other, axis] = break_even(tabled, mine, other, axis)
            cells.append(describe_break_even(results[mine, other, axis], axis))
        lines.append(f"| {mine} | {other} | " + " | ".join(cells) + " |")
    for axis in axes:
        lines += ["", f"### {LABELS[axis]}", "", f"![every policy's error along the axis](break_even_{axis}.png)", ""]
        lines += [
            "| policy | " + " | ".join(_figure_value(v) for v in GRID[axis]) + " |",
            "|---" * (1 + len(GRID[axis])) + "|",
        ]
        for policy in [*others, *learned]:
            cells = {value: s for value, s in statistics(tabled, policy, axis)}
            row = []
            for value in GRID[axis]:
                s = cells.get(value)
                if s is None:
                    row.append("-")
                    continue
                text = f"{_figure_value(s.mean)} [{_figure_value(s.mean_ci[0])}, {_figure_value(s.mean_ci[1])}]"
                if s.seeds is not None:
                    text += " (" + " / ".join(_figure_value(m) for _, m, _ in s.seeds) + ")"
                row.append(text)
            lines.append(f"| {policy} | " + " | ".join(row) + " |")
    rows = episodes(records)
    diverged = sum(bool(r["diverged"]) for r in rows)
    lines += ["", f"Diverged episodes: {diverged} of {len(rows)}."]
    solving = [p for p in others if any(r["policy"] == p and r["fallbacks"] is not None for r in rows)]
    if solving:
        counts = []
        for policy in solving:
            mine = [r for r in rows if r["policy"] == policy]
            counts.append(f"{policy} {sum(r['fallbacks'] for r in mine):,} of {sum(r['steps'] for r in mine):,}")
        lines.append("Control steps at which an MPC's QP failed and its fallback acted: " + ", ".join(counts) + ".")
    lines.append("")
    lines += training_lines(records)
    base = records["learned_settings"]["base"]
    counts = {}
    for mine in learned:
        counts[mine] = f"{len(seeds)} seeds, {references} test references"
        if (mine, "nominal") in tabled and (base, "nominal") in tabled:
            ours, theirs = (float(np.mean(tabled[p, "nominal"][0])) for p in (mine, base))
            counts[mine] += f"; nominal plant {ours:.3g} mm, {base} {theirs:.3g}"
    return headline(results, learned, others, axes, counts), "\n".join(lines)


def reading(records: dict[str, Any], tabled: dict, learned: list[str]) -> list[str]:
    """What the nominal plant and the training's choice say, in numbers from the records: the learned
    policy's error beside its base's where nothing is mismatched, and the validation scores it was chosen by."""
    base, runs = records["learned_settings"]["base"], records["runs"]
    if (base, "nominal") not in tabled:
        return []
    lines = []
    for mine in learned:
        if (mine, "nominal") not in tabled:
            continue
        ours, theirs = float(np.mean(tabled[mine, "nominal"][0])), float(np.mean(tabled[base, "nominal"][0]))
        untrained = sorted({1e3 * r["untrained_validation_score"] for r in runs})
        chosen = ", ".join(f"{1e3 * r['validation_score']:.1f}" for r in runs)
        lines += [
            f"On the nominal plant {mine} tracks at {ours:.3g} mm, its base {base} at {theirs:.3g} mm: a residual "
            "trained across every axis trades the precision of the plant nothing is wrong with for the plants it "
            "was trained on, and overtakes a model-based tracker only where that tracker's error has grown past "
            "its own. Each seed's checkpoint was chosen by its mean validation error over plants drawn from the "
            "training ranges, a mean that the plants the arm cannot follow (weak motors with a heavy payload) "
            f"weigh most in: the untrained residual (its base itself) scored "
            f"{', '.join(f'{u:.1f}' for u in untrained)} mm there, the chosen checkpoints {chosen} mm.",
            "",
        ]
    return lines


def training_lines(records: dict[str, Any]) -> list[str]:
    runs = records["runs"]
    lines = [
        "Training (each seed; its checkpoint chosen on validation references, each at its own plant drawn from the "
        "training ranges, never on a test reference):",
        "",
        "| seed | agent steps | chosen at | validation RMS (mm) | untrained (mm) | minutes |",
        "|---|---|---|---|---|---|",
    ]
    for r in runs:
        lines.append(
            f"| {r['seed']} | {r['steps']:,} | {r['chosen_at']:,} | {1e3 * r['validation_score']:.3f} | "
            f"{1e3 * r['untrained_validation_score']:.3f} | {r['minutes']:.0f} |"
        )
    ranges = ", ".join(f"{axis} [{low:g}, {high:g}]" for axis, (low, high) in records["training_ranges"].items())
    lines += ["", f"Training ranges, each axis drawn uniformly and on its own for every episode: {ranges}."]
    return lines


def headline(results: dict, learned: list[str], others: list[str], axes: list[str], counts: dict[str, str]) -> str:
    """Per pair of the learned policy and a model-based one, the axes where the learned one becomes
    the better, each at its break-even value with its interval; "never on this grid" where it does on none."""
    parts = []
    for mine in learned:
        against = []
        for other in others:
            where = [
                SHORT[axis].format(_point(results[mine, other, axis]["point"]))
                + " "
                + _ends(results[mine, other, axis]["interval"], axis)
                for axis in axes
                if results[mine, other, axis]["point"] is not None
            ]
            against.append(f"{other} at " + ", ".join(where) if where else f"{other} {NEVER}")
        parts.append(f"{mine} ({counts[mine]}) becomes better than " + "; ".join(against))
    return "; ".join(parts)


def _ends(interval: list[float | None], axis: str) -> str:
    """The interval in the axis's numbers, the smaller first; "beyond" for an end past the grid."""
    near, far = (_point(v) if v is not None else "beyond" for v in interval)
    return f"[{far}, {near}]" if GRID[axis][-1] < GRID[axis][0] else f"[{near}, {far}]"


def plot_axis(records: dict[str, Any], axis: str, path: str | Path) -> Path:
    """The figure of ``axis``: every policy's mean error with its 95 % interval at each point, the
    learned policy's seeds as dots; written to ``path`` (PNG, no timestamp: the same records draw the
    same bytes)."""
    from matplotlib.figure import Figure

    tabled = tables(records)
    figure = Figure(figsize=(5.6, 4.0), layout="constrained")
    panel = figure.subplots()
    learned = learned_policies(records)
    for k, policy in enumerate([*model_based_policies(records), *learned]):
        points = statistics(tabled, policy, axis)
        if not points:
            continue
        x = np.array([v for v, _ in points], dtype=float)
        means = np.array([s.mean for _, s in points])
        low = np.array([s.mean_ci[0] for _, s in points])
        high = np.array([s.mean_ci[1] for _, s in points])
        style = "s-" if policy in learned else "o-"
        panel.plot(x, means, style, color=f"C{k}", label=policy, markersize=4)
        panel.fill_between(x, low, high, color=f"C{k}", alpha=0.2, linewidth=0)
        if policy in learned:
            for value, s in points:
                panel.plot([value] * len(s.seeds), [m for _, m, _ in s.seeds], ".", color=f"C{k}", markersize=3)
    panel.set_yscale("log")
    panel.set(xlabel=LABELS[axis], ylabel="RMS tool error [mm]")
    if GRID[axis][-1] < GRID[axis][0]:
        panel.invert_xaxis()  # away from nominal to the right
    panel.grid(True, alpha=0.3, which="both")
    panel.legend(fontsize=7, loc="best")
    figure.suptitle("mean over test references, 95 % interval; dots: each seed", fontsize=9)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=100, metadata={"Software": None})
    return path


def plot_all(records: dict[str, Any], folder: str | Path) -> list[Path]:
    """Every axis's figure, ``break_even_<axis>.png`` in ``folder``."""
    return [plot_axis(records, axis, Path(folder) / f"break_even_{axis}.png") for axis in GRID]
