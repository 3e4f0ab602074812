"""What the benchmark and study scripts share: per-call timing, scoring on the goal bank, and the cells of the
minimum-time tables (a mean gap with its 95 % interval, against half of time_optimal's).

Every script writes its page through ``benchmarks.pages``: its records, and the page they render.
"""

from __future__ import annotations

import math
import timeit
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from puma_gym.evaluation.statistics import Statistics

ROOT = Path(__file__).resolve().parents[1]


def percent(value: float | None) -> str:
    """A fraction as a signed percentage with one decimal ("+12.3 %"); "-" for None or a value that is not finite."""
    return f"{100 * value:+.1f} %" if value is not None and math.isfinite(value) else "-"


def spread(values: Sequence[float], scale: float = 100.0, unit: str = " %") -> str:
    """Seeds' figures as "mean +- sample std" (ddof 1; fractions as percentages by default); "-" if any
    is not finite or there is one figure."""
    import numpy as np

    values = np.array(values, dtype=float)
    if len(values) < 2 or not np.all(np.isfinite(values)):
        return "-"
    return f"{scale * values.mean():+.1f} +- {scale * values.std(ddof=1):.1f}{unit} (sample std)"


def timings_us(function: Callable[[], object], number: int, repeat: int) -> list[float]:
    """Microseconds per call in each of ``repeat`` timings of ``number`` calls (a page reports their
    minimum, the least disturbed by the machine's other load)."""
    return [total / number * 1e6 for total in timeit.repeat(function, number=number, repeat=repeat)]


def bank_score(
    policy: object, pairs: int | Sequence[int], split: str = "validation", **env_kwargs: object
) -> dict[str, float]:
    """``rl.training.evaluate`` of ``policy`` on the goal bank's ``split`` of PumaReachMinTime-v0
    made with ``env_kwargs``: its first ``pairs`` pairs, or the pairs listed. ``score`` (the mean gap, a
    failure at its time limit: the training study's criterion), ``gap`` (over the arrived pairs),
    ``success``."""
    import gymnasium as gym

    from puma_gym.rl.training import evaluate  # the rl extra

    chosen = range(pairs) if isinstance(pairs, int) else pairs
    env = gym.make("PumaReachMinTime-v0", bank=split, **env_kwargs)
    try:
        return evaluate(policy, env, [{"seed": 0, "options": {"pair": k}} for k in chosen])
    finally:
        env.close()


def bank_scorecard(
    name: str, out: str, scorecards: Path, pairs: int, jobs: int, algo: str | None = None, label: str | None = None
) -> dict:
    """The scorecard of ``puma-gym evaluate --protocol min_time`` of the registered policy ``name`` (or,
    with ``algo``, of the model zip ``name``) on the test bank (its first ``pairs`` pairs; 0: the
    protocol's), written to ``<out>/scorecards/<label>`` (the tests' folder) or, without ``out``,
    ``<scorecards>/<label>`` (``label`` defaults to ``name``)."""
    from puma_gym.evaluate import EvaluateConfig, evaluate

    folder = (Path(out) / "scorecards" if out else scorecards) / (label or name)
    config = EvaluateConfig(protocol="min_time", split="test", policy=name, algo=algo, episodes=pairs or None,
                            references=False, out=str(folder), jobs=jobs)  # fmt: skip
    return evaluate(config).card


def scorecard_records(card: dict) -> dict[str, dict]:
    """What a results page keeps of a ``bank_scorecard``: its aggregates by condition, and each
    condition's gap per episode in the protocol's order (a scorecard number: "inf" for no arrival)."""
    gaps: dict[str, list] = {}
    for episode in card["episodes"]:
        gaps.setdefault(episode["condition"], []).append(episode["gap"])
    return {"aggregates": {a["condition"]: a for a in card["aggregates"]}, "gaps": gaps}


def arrived_mean(aggregate: dict) -> float:
    """A scorecard aggregate's mean gap over the arrived pairs (inf when none arrived)."""
    value = aggregate["gap"]["arrived_mean"]
    return math.inf if value is None else value


# What the minimum-time studies compare a design with: half of time_optimal's mean gap with friction,
# the design's mean over the arrived pairs counting only if at least this fraction of the test pairs
# arrives (over fewer, the mean of the arrivals flatters it).
ARRIVING = 0.95


def arrived_statistics(gaps: Sequence[float | str | None]) -> Statistics | None:
    """``puma_gym.evaluation.statistics.aggregate`` of the gaps of the episodes that arrived (a failure's
    gap is inf, or "inf" as records hold it): their mean and its 95 % stratified-bootstrap interval; None
    when none arrived."""
    import numpy as np

    from puma_gym.evaluation.statistics import aggregate

    arrived = [value for value in map(_number, gaps) if math.isfinite(value)]
    return aggregate([np.array(arrived)]) if arrived else None


def gap_interval(gaps: Sequence[float | str | None]) -> str:
    """``arrived_statistics``' mean with its 95 % interval, "+36.1 % [+34.9, +37.5]"; no interval over one
    arrival, "no arrival" over none."""
    stats = arrived_statistics(gaps)
    if stats is None:
        return "no arrival"
    if stats.count == 1:
        return percent(stats.mean)
    low, high = stats.mean_ci
    return f"{percent(stats.mean)} [{100 * low:+.1f}, {100 * high:+.1f}]"


def against_half(aggregate: dict, gaps: Sequence, base_gaps: Sequence) -> str:
    """How a design's mean gap (its scorecard ``aggregate`` and episodes' ``gaps``) stands against half of
    time_optimal's (``base_gaps``, the same pairs), by their 95 % intervals: "below", "above" or "not
    distinguishable from"; "not compared (fewer than 95% arrive) with" under ``ARRIVING``."""
    if aggregate["success_rate"] < ARRIVING:
        return f"not compared (fewer than {ARRIVING:.0%} arrive) with"
    mine, half = arrived_statistics(gaps), arrived_statistics([_number(g) / 2 for g in base_gaps])
    if mine is None or half is None:  # time_optimal arrived nowhere: nothing to compare with
        return "not compared (time_optimal arrives nowhere) with"
    if mine.mean_ci[1] < half.mean_ci[0]:
        return "below"
    return "above" if mine.mean_ci[0] > half.mean_ci[1] else "not distinguishable from"


def _number(value: float | str | None) -> float:
    """A gap as records hold it as a float: "inf" and None (no arrival) as inf."""
    return math.inf if value is None else float(value)


def gap_cells(aggregate: dict, gaps: Sequence[float | str | None] | None = None) -> str:
    """A scorecard aggregate as table cells: mean gap of the arrived (with its 95 % interval, given the
    episodes' ``gaps``) | median (a failure is inf) | success."""
    from puma_gym.evaluate.scorecard import read_number

    gap = aggregate["gap"]
    mean = percent(gap["arrived_mean"]) if gaps is None else gap_interval(gaps)
    return f"{mean} | {percent(read_number(gap['median']))} | {aggregate['success_rate']:.1%}"
