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
    half = stats.binomtest(7, 100).proportion_ci(confidence_level=0.5, method="wilson")
    assert wilson_interval(7, 100, confidence=0.5) == pytest.approx((half.low, half.high))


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
    assert ratio_interval(diverging, base) == (np.inf, np.inf, np.inf)
    assert all(np.isnan(value) for value in ratio_interval(base, diverging))


def stratified_percentile_bootstrap(per_seed, statistic, confidence, resamples, seed):
    """A stratified percentile bootstrap written out: each seed's scores resampled on their own."""
    rng = np.random.default_rng(seed)
    draws = [statistic(np.concatenate([sample[rng.integers(0, sample.size, sample.size)] for sample in per_seed])) for _ in range(resamples)]
    alpha = (1.0 - confidence) / 2.0
    return np.quantile(draws, alpha), np.quantile(draws, 1.0 - alpha)


@pytest.mark.parametrize("confidence", [0.95, 0.6])
def test_the_interval_is_the_stratified_percentile_bootstrap(confidence):
    rng = np.random.default_rng(4)
    per_seed = [rng.lognormal(-4.0 + 0.2 * k, 0.5, 60) for k in range(4)]
    low, high = bootstrap_interval(per_seed, confidence=confidence, resamples=2000)
    expected = stratified_percentile_bootstrap(per_seed, iqm, confidence, 2000, seed=123)
    # Two Monte Carlo estimates of the same interval: they agree to a few per cent of its width.
    width = expected[1] - expected[0]
    assert low == pytest.approx(expected[0], abs=0.1 * width) and high == pytest.approx(expected[1], abs=0.1 * width)
    assert bootstrap_interval(per_seed, statistic=np.median) != bootstrap_interval(per_seed)  # the statistic is used
    assert bootstrap_interval(per_seed) == bootstrap_interval(per_seed, seed=0) != bootstrap_interval(per_seed, seed=1)
    assert bootstrap_interval(per_seed, resamples=50) != bootstrap_interval(per_seed, resamples=51)  # the resamples asked for


def test_one_score_is_its_own_interval_and_one_seed_still_has_a_spread():
    assert bootstrap_interval([[0.3]]) == (0.3, 0.3)
    one_seed = [np.linspace(0.01, 0.05, 40)]
    low, high = bootstrap_interval(one_seed)
    assert low < iqm(one_seed[0]) < high
    # One scenario per seed (``compare --scenarios 1``): each stratum of one resamples to itself.
    assert bootstrap_interval([np.array([0.2]), np.array([0.4]), np.array([0.9])]) == pytest.approx((0.5, 0.5))  # three values: none trimmed


def test_divergences_are_ranked_worst_at_any_scale_of_the_scores():
    # Scores around 1000 (a badly tracking policy) with one diverged episode in ten: still finite.
    rng = np.random.default_rng(5)
    per_seed = [np.r_[rng.uniform(900.0, 1100.0, 45), np.full(5, np.inf)] for _ in range(3)]
    low, high = bootstrap_interval(per_seed)
    assert 900.0 < low < high < 1100.0
    # Small scores, none diverged: the interval is not cut at 1 (the scale floor).
    small = [rng.uniform(0.2, 0.4, 50) for _ in range(3)]
    assert 0.2 < bootstrap_interval(small)[0] < bootstrap_interval(small)[1] < 0.4
    # Everything diverged: +inf both ends.
    assert bootstrap_interval([np.full(10, np.inf), np.full(10, np.inf)]) == (np.inf, np.inf)


def test_the_profile_band_is_the_stratified_bootstrap_of_the_shares():
    rng = np.random.default_rng(6)
    # Scores on a grid of 0.1, so that many sit exactly on a threshold: "at most" counts them.
    per_seed = [np.round(rng.uniform(0.0, 1.0, 50), 1), np.r_[np.round(rng.uniform(0.0, 2.0, 45), 1), np.full(5, np.inf)]]
    tau = np.array([0.2, 0.5, 1.0, 1.5])
    profile = performance_profile(per_seed, tau, confidence=0.9, resamples=2000)
    pooled = np.concatenate(per_seed)
    np.testing.assert_allclose(profile["share"], [(pooled <= t).mean() for t in tau])
    np.testing.assert_array_equal(profile["tau"], tau)
    for k, t in enumerate(tau):
        # The written-out bootstrap draws its resamples in the same order from the same seed: the
        # same band, to rounding.
        low, high = stratified_percentile_bootstrap(per_seed, lambda x, t=t: (x <= t).mean(), 0.9, 2000, seed=0)
        assert profile["low"][k] == pytest.approx(low, abs=1e-12) and profile["high"][k] == pytest.approx(high, abs=1e-12)
    narrow = performance_profile(per_seed, tau, confidence=0.5, resamples=2000)
    assert np.all(narrow["high"] - narrow["low"] < profile["high"] - profile["low"])
    assert (
        performance_profile(per_seed, tau, resamples=50)["low"].tolist() == performance_profile(per_seed, tau, resamples=50, seed=0)["low"].tolist()
    )


def test_the_ratio_interval_is_the_bootstrap_of_the_ratio_of_the_two_groups():
    rng = np.random.default_rng(8)
    policy = [rng.uniform(0.0045, 0.0055, 60) for _ in range(3)]  # the base's spread dominates the ratio's
    base = [rng.uniform(0.005, 0.015, 60) for _ in range(3)]
    ratio, low, high = ratio_interval(policy, base, confidence=0.9, resamples=2000)
    draws_rng = np.random.default_rng(9)
    draws = []
    for _ in range(2000):
        a = np.concatenate([s[draws_rng.integers(0, s.size, s.size)] for s in policy])
        b = np.concatenate([s[draws_rng.integers(0, s.size, s.size)] for s in base])
        draws.append(iqm(a) / iqm(b))
    expected = np.quantile(draws, [0.05, 0.95])
    width = expected[1] - expected[0]
    assert low == pytest.approx(expected[0], abs=0.05 * width) and high == pytest.approx(expected[1], abs=0.05 * width)
    assert ratio_interval(policy, base)[1:] == ratio_interval(policy, base, seed=0)[1:]
    # Twice the policy's scores: twice the ratio and its interval.
    doubled = ratio_interval([2.0 * s for s in policy], base, confidence=0.9, resamples=2000)
    assert doubled == pytest.approx((2.0 * ratio, 2.0 * low, 2.0 * high), rel=1e-9)


def test_float32_scores_with_divergences_give_the_float64_intervals_without_a_warning():
    # The +inf of a diverged run becomes the surrogate 1e300, which float32 cannot hold (casting it
    # overflows, with a warning): the scores are read as float64 first, so a float32 recording gives
    # the float64 interval exactly and warns of nothing.
    import warnings

    rng = np.random.default_rng(3)
    scores = [np.append(rng.uniform(0.01, 0.02, 19), np.inf).astype(np.float32) for _ in range(3)]
    as_double = [sample.astype(np.float64) for sample in scores]
    reference = [rng.uniform(0.02, 0.04, 20) for _ in range(2)]
    reference32 = [np.append(sample[:-1], np.inf).astype(np.float32) for sample in reference]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert bootstrap_interval(scores, resamples=200) == bootstrap_interval(as_double, resamples=200)
        assert ratio_interval(scores, reference, resamples=200) == ratio_interval(as_double, reference, resamples=200)
        assert ratio_interval(as_double, reference32, resamples=200) == ratio_interval(
            as_double, [r.astype(np.float64) for r in reference32], resamples=200
        )


def test_divergences_raise_no_floating_point_warning():
    import warnings

    scores = [np.array([0.01, 0.02, np.inf, np.inf]), np.array([0.015, np.inf, 0.03, 0.02])]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        low, high = bootstrap_interval(scores, resamples=100)
        ratio = ratio_interval(scores, [np.array([0.01, 0.02, 0.03, 0.04])], resamples=100)
    assert low <= high and ratio[1] <= ratio[2]


def test_a_statistic_of_the_documented_form_f_values_axis_is_called_with_its_axis():
    def mean(values, axis):  # axis is required: the documented signature
        return np.mean(values, axis=axis)

    assert bootstrap_interval([np.array([1.0]), np.array([3.0])], statistic=mean) == (2.0, 2.0)
    low, high = bootstrap_interval([np.array([1.0, 2.0]), np.array([3.0, 4.0])], statistic=mean, resamples=100)
    assert 1.0 <= low <= high <= 4.0


def test_integer_thresholds_give_a_float64_profile():
    profile = performance_profile([np.array([0.5, 1.5, 2.5])], [0, 1, 2, 3], resamples=20)
    assert profile["tau"].dtype == np.float64 and profile["tau"].tolist() == [0.0, 1.0, 2.0, 3.0]
    assert profile["share"].tolist() == [0.0, 1 / 3, 2 / 3, 1.0]


def test_the_probability_of_improvement_counts_every_pair_as_rliable_does():
    from backlash_envs.statistics import probability_of_improvement

    # Pairs (x, y), lower is better: 1<2, 1<4, 2=2 (1/2), 2<4, 3>2, 3<4: 4.5 of 6.
    assert probability_of_improvement([[1.0, 2.0, 3.0]], [[2.0, 4.0]])[0] == pytest.approx(0.75)
    # Seeds pool: the same pairs split over two seeds of the policy and two of the reference.
    assert probability_of_improvement([[1.0], [2.0, 3.0]], [[4.0], [2.0]])[0] == pytest.approx(0.75)
    # Diverged (+inf) loses to any finite score and ties with itself.
    assert probability_of_improvement([[np.inf, 1.0]], [[np.inf]])[0] == pytest.approx(0.75)
    assert probability_of_improvement([[np.inf]], [[5.0]])[0] == 0.0
    # It is rliable's: one minus the Mann-Whitney U of the policy over the pairs, and the two directions add to one.
    rng = np.random.default_rng(3)
    x, y = rng.lognormal(0.0, 1.0, 40), rng.lognormal(0.3, 1.0, 30)
    u = stats.mannwhitneyu(x, y, alternative="two-sided").statistic
    forward, low, high = probability_of_improvement([x], [y])
    assert forward == pytest.approx(1.0 - u / (40 * 30)) and low < forward < high
    assert forward + probability_of_improvement([y], [x])[0] == pytest.approx(1.0)


def test_the_probability_of_improvement_interval_is_the_stratified_bootstrap():
    from backlash_envs.statistics import probability_of_improvement

    rng = np.random.default_rng(4)
    mine, theirs = [rng.normal(0.0, 1.0, 15), rng.normal(0.5, 1.0, 10)], [rng.normal(1.0, 1.0, 12)]
    _, low, high = probability_of_improvement(mine, theirs, resamples=400, seed=9)
    # The same draws by hand: each seed of each group resampled within itself, in that order.
    draws = np.random.default_rng(9)
    picks = [sample[draws.integers(0, sample.size, (400, sample.size))] for sample in (*mine, *theirs)]
    x, y = np.concatenate(picks[:2], axis=1), picks[2]
    by_hand = np.array([np.mean(x[b][:, None] < y[b][None, :]) + 0.5 * np.mean(x[b][:, None] == y[b][None, :]) for b in range(400)])
    assert (low, high) == pytest.approx((np.quantile(by_hand, 0.025), np.quantile(by_hand, 0.975)))
    assert probability_of_improvement(mine, theirs, seed=9) == probability_of_improvement(mine, theirs, seed=9)


def test_the_average_over_tasks_is_the_mean_of_each_tasks_probability():
    from backlash_envs.statistics import average_probability_of_improvement, probability_of_improvement

    tasks = [([[1.0, 2.0, 3.0]], [[2.0, 4.0]]), ([[5.0]], [[1.0, 6.0]])]  # 0.75 and 0.5
    point, low, high = average_probability_of_improvement(tasks)
    assert point == pytest.approx(0.625) and low <= point <= high
    assert point == pytest.approx(np.mean([probability_of_improvement(*task)[0] for task in tasks]))
    with pytest.raises(ValueError, match="at least one task"):
        average_probability_of_improvement([])
    with pytest.raises(ValueError, match="scores in both groups"):
        average_probability_of_improvement([([[1.0]], [[]])])


def test_the_normalised_profile_divides_by_the_references_iqm():
    from backlash_envs.statistics import normalized, normalized_profile

    reference = [np.array([1.0, 2.0, 3.0, 4.0])]  # IQM 2.5
    mine = [np.array([1.25, 2.5, 5.0, np.inf])]
    assert [list(sample) for sample in normalized(mine, reference)] == [[0.5, 1.0, 2.0, np.inf]]
    profile = normalized_profile(mine, reference, [0.5, 1.0, 1.5, 100.0], resamples=50)
    np.testing.assert_array_equal(profile["share"], [0.25, 0.5, 0.5, 0.75])  # a diverged episode never reaches any tau
    with pytest.raises(ValueError, match="reference's IQM must be positive and finite"):
        normalized(mine, [np.array([0.0, 0.0, 0.0, 0.0])])
    with pytest.raises(ValueError, match="positive and finite"):
        normalized(mine, [np.full(4, np.inf)])


def test_the_probability_of_improvement_compares_the_scores_as_float64_and_says_what_it_needs():
    from backlash_envs.statistics import average_probability_of_improvement, probability_of_improvement

    # Integers beyond float64's 53 bits meet as floats: 2**53 + 1 and 2**53 are the same error.
    big = np.array([2**53 + 1], dtype=np.int64)
    assert probability_of_improvement([big], [np.array([2**53], dtype=np.int64)], resamples=5)[0] == 0.5
    mine, theirs = [np.array([1.0, 3.0, 2.5])], [np.array([2.0, 2.2])]
    assert probability_of_improvement(mine, theirs) == probability_of_improvement(mine, theirs, seed=0)
    assert average_probability_of_improvement([(mine, theirs)]) == average_probability_of_improvement([(mine, theirs)], seed=0)
    assert probability_of_improvement(mine, theirs, resamples=50, seed=0) != probability_of_improvement(mine, theirs, resamples=50, seed=1)
    with pytest.raises(ValueError, match="^the probability of improvement needs at least one task"):
        average_probability_of_improvement([])


def test_the_normalised_profile_passes_its_band_settings_on_and_keeps_float64():
    from backlash_envs.statistics import normalized, normalized_profile

    reference = [np.array([0.1, 0.2, 0.3, 0.4])]  # IQM 0.25: a reference below one is normalised by too
    mine = [np.array([0.05, 0.25, 0.5, 0.3], dtype=np.float32)]
    scaled = normalized(mine, reference)
    assert scaled[0].dtype == np.float64
    np.testing.assert_allclose(scaled[0], np.array([0.05, 0.25, 0.5, 0.3], dtype=np.float32).astype(np.float64) / 0.25)
    band = normalized_profile(mine, reference, [1.0, 2.0], resamples=7, seed=3, confidence=0.5)
    same = performance_profile(scaled, [1.0, 2.0], resamples=7, seed=3, confidence=0.5)
    for key in ("share", "low", "high"):
        np.testing.assert_array_equal(band[key], same[key])
