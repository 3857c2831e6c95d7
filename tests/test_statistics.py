import numpy as np
import pytest
from scipy import stats

from backlash_envs.statistics import bootstrap_interval, iqm, performance_profile, ratio_interval, wilson_interval


def test_iqm_is_the_mean_of_the_middle_half_and_diverged_runs_rank_worst():
    values = np.arange(1.0, 9.0)  # 1..8: the middle half is 3, 4, 5, 6
    assert iqm(values) == pytest.approx(4.5)
    assert iqm(np.r_[values[:6], np.inf, np.inf]) == pytest.approx(4.5)  # a quarter diverged: trimmed
    assert iqm(np.r_[values[:5], np.inf, np.inf, np.inf]) == np.inf  # more than a quarter: the IQM is inf


def test_bootstrap_interval_covers_the_iqm_and_narrows_with_more_scenarios():
    rng = np.random.default_rng(0)
    small = [rng.lognormal(-4.0, 0.5, 20) for _ in range(5)]
    large = [rng.lognormal(-4.0, 0.5, 400) for _ in range(5)]
    for per_seed in (small, large):
        low, high = bootstrap_interval(per_seed)
        assert low < iqm(np.concatenate(per_seed)) < high
    assert np.subtract(*bootstrap_interval(large)[::-1]) < np.subtract(*bootstrap_interval(small)[::-1])
    assert bootstrap_interval(small) == bootstrap_interval(small)  # reproducible


def test_bootstrap_interval_with_divergences():
    rng = np.random.default_rng(1)
    some = [np.r_[rng.lognormal(-4.0, 0.5, 90), np.full(10, np.inf)] for _ in range(3)]
    low, high = bootstrap_interval(some)
    assert np.isfinite(low) and np.isfinite(high) and low < high
    many = [np.r_[rng.lognormal(-4.0, 0.5, 50), np.full(50, np.inf)] for _ in range(3)]
    assert bootstrap_interval(many) == (np.inf, np.inf)


def test_wilson_interval_matches_scipy_and_is_not_degenerate_at_zero():
    low, high = wilson_interval(0, 500)
    assert low == 0.0 and 0.0 < high < 0.01
    expected = stats.binomtest(7, 100).proportion_ci(method="wilson")
    assert wilson_interval(7, 100) == pytest.approx((expected.low, expected.high))


def test_performance_profile_counts_and_bands():
    per_seed = [np.array([0.01, 0.02, np.inf]), np.array([0.03, 0.04, 0.05])]
    profile = performance_profile(per_seed, [0.015, 0.045, 1.0], resamples=200)
    np.testing.assert_allclose(profile["share"], [1 / 6, 4 / 6, 5 / 6])
    assert np.all(profile["low"] <= profile["share"]) and np.all(profile["share"] <= profile["high"])


def test_ratio_interval_of_two_iqms():
    rng = np.random.default_rng(3)
    better = [rng.uniform(0.004, 0.006, 100) for _ in range(5)]
    base = [rng.uniform(0.009, 0.011, 100) for _ in range(5)]
    ratio, low, high = ratio_interval(better, base)
    assert ratio == pytest.approx(iqm(np.concatenate(better)) / iqm(np.concatenate(base)))
    assert low < ratio < high and 0.45 < low and high < 0.55
    assert ratio_interval(better, base) == (ratio, low, high)  # reproducible
    same, same_low, same_high = ratio_interval(base, base)
    assert same == 1.0 and same_low < 1.0 < same_high
    # A policy that diverges on most episodes has an infinite ratio; an infinite reference has none.
    diverging = [np.where(np.arange(100) < 60, np.inf, 0.005) for _ in range(5)]
    assert ratio_interval(diverging, base)[0] == np.inf and ratio_interval(diverging, base)[2] == np.inf
    assert all(np.isnan(value) for value in ratio_interval(base, diverging))
