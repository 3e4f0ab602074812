"""The aggregates of a set of episodes: the mean and the interquartile mean (IQM), each with its 95 %
stratified-bootstrap confidence interval, and the sample standard deviation.

As Agarwal et al. (NeurIPS 2021, "Deep RL at the edge of the statistical precipice") recommend,
and as their ``rliable`` computes them: the IQM is the mean of the middle half of the sorted values
(``scipy.stats.trim_mean(values, 0.25)``: a quarter of the values, rounded down, cut from each
end); an interval is the percentile interval of ``RESAMPLES`` bootstrap replicates in which every
stratum (a task and condition, say) is resampled on its own, keeping its size. A stratum of a
learned policy is a (seeds, episodes) table: its seeds and its episodes (the same episodes for
every seed) are resampled independently. Seeded, so a scorecard is reproducible. A value may be
+inf (an episode that never arrived): a mean over it is inf, an IQM only once it reaches the
middle half.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

RESAMPLES = 2000
CONFIDENCE = 0.95
SEED = 0


def iqm(values: np.ndarray) -> float:
    """The interquartile mean of ``values`` (every entry pooled)."""
    ordered = np.sort(np.asarray(values, dtype=float).reshape(-1))
    cut = len(ordered) // 4
    return float(np.mean(ordered[cut : len(ordered) - cut]))


def mean(values: np.ndarray) -> float:
    return float(np.mean(np.asarray(values, dtype=float)))


def sample_std(values: np.ndarray) -> float | None:
    """The sample standard deviation (ddof=1) of ``values``; None for fewer than two, inf over an inf."""
    values = np.asarray(values, dtype=float).reshape(-1)
    if len(values) < 2:
        return None
    if not np.all(np.isfinite(values)):
        return float("inf")
    return float(np.std(values, ddof=1))


def _percentile(ordered: np.ndarray, q: float) -> float:
    """The linear-interpolation percentile (numpy's default) of sorted ``ordered``, exact where the two
    neighbours are equal (inf and inf is inf, where numpy's interpolation gives NaN)."""
    position = q * (len(ordered) - 1)
    low, high = int(np.floor(position)), int(np.ceil(position))
    if ordered[low] == ordered[high]:
        return float(ordered[low])
    return float(ordered[low] + (ordered[high] - ordered[low]) * (position - low))


def _resample(stratum: np.ndarray, rng: np.random.Generator, count: int) -> np.ndarray:
    """``count`` bootstrap replicates of one stratum, (count, size): its episodes drawn with replacement
    and, for a (seeds, episodes) table, its seeds too, independently."""
    if stratum.ndim == 1:
        return stratum[rng.integers(0, len(stratum), size=(count, len(stratum)))]
    seeds, episodes = stratum.shape
    rows = rng.integers(0, seeds, size=(count, seeds, 1))
    columns = rng.integers(0, episodes, size=(count, 1, episodes))
    return stratum[rows, columns].reshape(count, seeds * episodes)


def bootstrap_interval(
    strata: Sequence[np.ndarray],
    statistic: Callable[[np.ndarray], np.ndarray],
    resamples: int = RESAMPLES,
    confidence: float = CONFIDENCE,
    seed: int = SEED,
) -> tuple[float, float]:
    """The percentile interval of ``statistic`` over stratified bootstrap replicates of ``strata``.

    ``statistic`` maps replicates (resamples, values) to (resamples,); each replicate pools one
    resample of every stratum (a 1-d array of episodes, or a (seeds, episodes) table).
    """
    rng = np.random.default_rng(seed)
    arrays = [np.asarray(s, dtype=float) for s in strata]
    replicates = np.concatenate([_resample(s, rng, resamples) for s in arrays], axis=1)
    ordered = np.sort(statistic(replicates))
    tail = (1.0 - confidence) / 2
    return _percentile(ordered, tail), _percentile(ordered, 1.0 - tail)


def _means(replicates: np.ndarray) -> np.ndarray:
    return np.mean(replicates, axis=1)


def _iqms(replicates: np.ndarray) -> np.ndarray:
    ordered = np.sort(replicates, axis=1)
    cut = replicates.shape[1] // 4
    return np.mean(ordered[:, cut : replicates.shape[1] - cut], axis=1)


@dataclass(frozen=True)
class Statistics:
    """An aggregate of per-episode values: count, mean and IQM with their intervals, the sample std
    (ddof=1; None for one value) and, for a policy of several seeds, each seed's mean and IQM."""

    count: int
    mean: float
    mean_ci: tuple[float, float]
    iqm: float
    iqm_ci: tuple[float, float]
    std: float | None
    seeds: tuple[tuple[int, float, float], ...] | None = None  # (seed, mean, iqm) per seed

    def describe(self, number: Callable[[float], object] = float) -> dict[str, object]:
        """As a scorecard entry, each number through ``number`` (the scorecard's writes inf as "inf")."""
        return {
            "count": self.count,
            "mean": number(self.mean),
            "mean_ci": [number(v) for v in self.mean_ci],
            "iqm": number(self.iqm),
            "iqm_ci": [number(v) for v in self.iqm_ci],
            "std": None if self.std is None else number(self.std),
            "seeds": None
            if self.seeds is None
            else [{"seed": s, "mean": number(m), "iqm": number(q)} for s, m, q in self.seeds],
        }


def aggregate(
    strata: Sequence[np.ndarray], seeds: Sequence[int] | None = None, resamples: int = RESAMPLES, seed: int = SEED
) -> Statistics:
    """The ``Statistics`` of ``strata`` (1-d arrays of episodes; with ``seeds``, (seeds, episodes) tables
    whose rows are those seeds'), the intervals from one stratified bootstrap each."""
    arrays = [np.asarray(s, dtype=float) for s in strata]
    pooled = np.concatenate([a.reshape(-1) for a in arrays])
    if not len(pooled):
        raise ValueError("an aggregate needs at least one value")
    per_seed = None
    if seeds is not None:
        if any(a.ndim != 2 or a.shape[0] != len(seeds) for a in arrays):
            raise ValueError(f"with seeds, every stratum must be a ({len(seeds)}, episodes) table")
        per_seed = tuple(
            (int(s), mean(np.concatenate([a[k] for a in arrays])), iqm(np.concatenate([a[k] for a in arrays])))
            for k, s in enumerate(seeds)
        )
    return Statistics(
        count=len(pooled),
        mean=mean(pooled),
        mean_ci=bootstrap_interval(arrays, _means, resamples, seed=seed),
        iqm=iqm(pooled),
        iqm_ci=bootstrap_interval(arrays, _iqms, resamples, seed=seed),
        std=sample_std(pooled),
        seeds=per_seed,
    )
