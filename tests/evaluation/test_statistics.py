"""The aggregates against independent computations: the IQM by hand and by scipy, the bootstrap
interval's coverage on a known distribution and its agreement with a direct, slow implementation."""

import math
import statistics as python_statistics

import numpy as np
import pytest

from puma_gym.evaluation.statistics import aggregate, bootstrap_interval, iqm, sample_std


@pytest.mark.parametrize(
    ("values", "expected"),
    [
        ([3.0], 3.0),
        ([1.0, 2.0, 3.0], 2.0),  # fewer than 4: nothing is cut
        ([4.0, 1.0, 3.0, 2.0], 2.5),  # one cut from each end: (2 + 3) / 2
        ([1.0, 2.0, 3.0, 4.0, 100.0], 3.0),  # one cut from each end: the outlier goes
        ([8.0, 7.0, 6.0, 5.0, 4.0, 3.0, 2.0, 1.0], 4.5),  # two from each end: (3 + 4 + 5 + 6) / 4
        ([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, math.inf], 5.5),  # a non-arrival in the top quarter
    ],
)
def test_the_iqm_is_the_mean_of_the_middle_half_by_hand(values, expected):
    assert iqm(np.array(values)) == expected


def test_the_iqm_is_scipys_trimmed_mean():
    from scipy.stats import trim_mean

    rng = np.random.default_rng(3)
    for size in range(1, 40):
        values = rng.lognormal(size=size)
        assert iqm(values) == pytest.approx(trim_mean(values, 0.25), rel=1e-12)


def test_the_std_is_the_sample_std():
    values = [1.0, 4.0, 2.5, 7.0]
    assert sample_std(np.array(values)) == pytest.approx(python_statistics.stdev(values), rel=1e-12)
    assert sample_std(np.array([2.0])) is None
    assert sample_std(np.array([1.0, math.inf])) == math.inf


def slow_interval(strata, statistic, resamples, rng, confidence=0.95):
    """The stratified percentile bootstrap written directly: each stratum resampled on its own in a loop."""
    replicates = []
    for _ in range(resamples):
        drawn = []
        for stratum in strata:
            drawn += [stratum[rng.integers(len(stratum))] for _ in range(len(stratum))]
        replicates.append(statistic(np.array(drawn)))
    tail = 100 * (1 - confidence) / 2
    return np.percentile(replicates, tail), np.percentile(replicates, 100 - tail)


@pytest.mark.parametrize("name", ["mean", "iqm"])
def test_the_interval_agrees_with_a_direct_slow_implementation(name):
    rng = np.random.default_rng(0)
    strata = [rng.normal(0.0, 1.0, 12), rng.exponential(2.0, 30)]
    function = {"mean": np.mean, "iqm": iqm}[name]
    fast = aggregate(strata, resamples=4000)
    low, high = fast.mean_ci if name == "mean" else fast.iqm_ci
    slow_low, slow_high = slow_interval(strata, function, 4000, np.random.default_rng(1))
    width = slow_high - slow_low
    # Two Monte Carlo estimates of the same percentiles: equal within a few hundredths of the width.
    assert low == pytest.approx(slow_low, abs=0.06 * width) and high == pytest.approx(slow_high, abs=0.06 * width)


def test_each_stratum_keeps_its_size():
    # Two strata far apart: resampled within each, the pooled mean barely moves; pooled, the mix would.
    strata = [np.full(10, 0.0) + np.linspace(-0.1, 0.1, 10), np.full(30, 10.0) + np.linspace(-0.1, 0.1, 30)]
    low, high = bootstrap_interval(strata, lambda r: r.mean(axis=1))
    assert high - low < 0.05
    pooled_low, pooled_high = bootstrap_interval([np.concatenate(strata)], lambda r: r.mean(axis=1))
    assert pooled_high - pooled_low > 1.0


@pytest.mark.parametrize("name", ["mean", "iqm"])
def test_the_interval_covers_the_true_value_95_percent_of_the_time(name):
    # N(5, 2): its mean and its interquartile mean (by symmetry) are 5.
    rng = np.random.default_rng(11)
    trials, covered = 300, 0
    for trial in range(trials):
        stats = aggregate([rng.normal(5.0, 2.0, 60)], resamples=1000, seed=trial)
        low, high = stats.mean_ci if name == "mean" else stats.iqm_ci
        covered += low <= 5.0 <= high
    # 95 % nominal; the percentile bootstrap runs a little short at 60 values. Binomial sd 1.3 %.
    assert 0.90 <= covered / trials <= 0.99


def test_seeds_and_episodes_are_resampled_independently():
    rng = np.random.default_rng(5)
    episodes = rng.normal(0.0, 1.0, 40)
    alike = np.stack([episodes + rng.normal(0, 0.01, 40) for _ in range(3)])
    apart = alike + np.array([[-3.0], [0.0], [3.0]])  # the seeds disagree
    narrow, wide = aggregate([alike], seeds=[0, 1, 2]), aggregate([apart], seeds=[0, 1, 2])
    assert wide.mean_ci[1] - wide.mean_ci[0] > 3 * (narrow.mean_ci[1] - narrow.mean_ci[0])
    assert [s for s, _, _ in wide.seeds] == [0, 1, 2]
    assert wide.seeds[2][1] == pytest.approx(np.mean(apart[2]), rel=1e-12)
    assert wide.seeds[0][2] == pytest.approx(iqm(apart[0]), rel=1e-12)
    assert wide.count == 120 and wide.std == pytest.approx(np.std(apart, ddof=1), rel=1e-12)
    with pytest.raises(ValueError, match=r"a \(3, episodes\) table"):
        aggregate([episodes], seeds=[0, 1, 2])


def test_an_aggregate_is_seeded_and_holds_infinities():
    values = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, math.inf])
    first, second = aggregate([values]), aggregate([values])
    assert first == second
    assert first.mean == math.inf and first.mean_ci[1] == math.inf
    assert math.isfinite(first.iqm) and first.iqm_ci[0] <= first.iqm <= first.iqm_ci[1]
    assert first.describe(str)["mean"] == "inf"
