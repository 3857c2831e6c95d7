"""Statistics that carry a claim, defined once (Agarwal et al., "Deep RL at the edge of the
statistical precipice", NeurIPS 2021): the interquartile mean, stratified-bootstrap confidence
intervals, Wilson intervals for rates, and performance profiles.

Scores come as one array per seed (the strata) of one value per scenario; a diverged episode's
error is ``+inf``, so it ranks as the worst in every statistic and is never dropped. The intervals
resample the scenarios within each seed (``scipy.stats.bootstrap`` with one sample per seed): they
cover the uncertainty of the scenario draw; the seeds themselves are kept as strata.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from scipy import stats

#: Confidence level of every interval.
CONFIDENCE = 0.95
#: Bootstrap resamples.
RESAMPLES = 2000


def iqm(values: Any, axis: int = -1) -> Any:
    """The interquartile mean: the mean of the middle 50 % (``scipy.stats.trim_mean`` at 25 %).

    ``+inf`` entries (diverged episodes) rank as the worst: they are trimmed while fewer than a
    quarter, and make the IQM ``+inf`` beyond.

    :param values: the scores.
    :param axis: the axis to reduce.
    """
    array = np.asarray(values, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        return stats.trim_mean(array, 0.25, axis=axis)


def _pooled(statistic: Callable[..., Any]) -> Callable[..., Any]:
    def pooled(*samples: np.ndarray, axis: int = -1) -> Any:
        return statistic(np.concatenate(samples, axis=axis), axis=axis)

    return pooled


def _percentile_bootstrap(
    samples: list[np.ndarray], statistic: Callable[..., Any], confidence: float, resamples: int, seed: int
) -> tuple[float, float]:
    # scipy's percentile bootstrap, each sample (one per seed) resampled on its own: the strata.
    with np.errstate(all="ignore"):
        result = stats.bootstrap(
            samples,
            statistic,
            n_resamples=resamples,
            confidence_level=confidence,
            method="percentile",
            vectorized=True,
            random_state=np.random.default_rng(seed),
        )
    return float(result.confidence_interval.low), float(result.confidence_interval.high)


def bootstrap_interval(
    per_seed: Sequence[Any], statistic: Callable[..., Any] = iqm, confidence: float = CONFIDENCE, resamples: int = RESAMPLES, seed: int = 0
) -> tuple[float, float]:
    """A stratified-bootstrap percentile interval of ``statistic`` over all scores pooled.

    :param per_seed: one array of per-scenario scores per seed.
    :param statistic: ``f(values, axis) -> value`` (default: the IQM).
    :param confidence: the confidence level.
    :param resamples: bootstrap resamples.
    :param seed: the resampling generator's seed (the interval is reproducible).
    :return: ``(low, high)``; both ``+inf`` where the statistic is.
    """
    samples = [np.asarray(sample, dtype=np.float64) for sample in per_seed]
    if all(sample.size == 1 for sample in samples):
        # One score per seed: each stratum resamples to itself, so the interval is the point.
        value = float(statistic(np.concatenate(samples), axis=-1))
        return value, value
    # Rank-based statistics and +inf: resample finite surrogates, map the top values back to +inf.
    finite = np.concatenate(samples)
    top = np.nanmax(finite[np.isfinite(finite)]) if np.isfinite(finite).any() else 0.0
    surrogate = 1e300 if not np.isfinite(finite).all() else None
    if surrogate is not None:
        samples = [np.where(np.isfinite(sample), sample, surrogate) for sample in samples]
    low, high = _percentile_bootstrap(samples, _pooled(statistic), confidence, resamples, seed)
    bound = 10.0 * max(abs(top), 1.0)
    return (np.inf if low > bound else low), (np.inf if high > bound else high)


def ratio_interval(
    per_seed: Sequence[Any], reference_per_seed: Sequence[Any], confidence: float = CONFIDENCE, resamples: int = RESAMPLES, seed: int = 0
) -> tuple[float, float, float]:
    """The ratio of two IQMs (``IQM(per_seed) / IQM(reference_per_seed)``) with a stratified-bootstrap
    percentile interval: the scenarios are resampled within every seed of both groups, independently.

    :param per_seed: the scores of the policy, one array per seed.
    :param reference_per_seed: the scores of the reference it is compared with, one array per seed.
    :param confidence: the confidence level.
    :param resamples: bootstrap resamples.
    :param seed: the resampling generator's seed.
    :return: ``(ratio, low, high)``; ``+inf`` where the policy's IQM is (it diverges on a quarter of
        its episodes or more), ``nan`` where the reference's is.
    """
    samples = [np.asarray(sample, dtype=np.float64) for sample in per_seed]
    reference = [np.asarray(sample, dtype=np.float64) for sample in reference_per_seed]
    reference_iqm = float(iqm(np.concatenate(reference)))
    if not np.isfinite(reference_iqm):
        return math.nan, math.nan, math.nan
    point = float(iqm(np.concatenate(samples))) / reference_iqm
    split = len(samples)

    def ratio(*resampled: np.ndarray, axis: int = -1) -> Any:
        return iqm(np.concatenate(resampled[:split], axis=axis), axis=axis) / iqm(np.concatenate(resampled[split:], axis=axis), axis=axis)

    # As in bootstrap_interval: +inf (diverged) as a huge finite surrogate, mapped back after.
    surrogate = [np.where(np.isfinite(sample), sample, 1e300) for sample in samples + reference]
    low, high = _percentile_bootstrap(surrogate, ratio, confidence, resamples, seed)
    return point, (np.inf if low > 1e100 else low), (np.inf if high > 1e100 else high)


def wilson_interval(successes: int, trials: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """The Wilson score interval of a rate (``scipy.stats.binomtest``).

    :param successes: events counted (diverged episodes).
    :param trials: episodes.
    :param confidence: the confidence level.
    """
    interval = stats.binomtest(int(successes), int(trials)).proportion_ci(confidence_level=confidence, method="wilson")
    return float(interval.low), float(interval.high)


def performance_profile(
    per_seed: Sequence[Any], thresholds: Any, confidence: float = CONFIDENCE, resamples: int = RESAMPLES, seed: int = 0
) -> dict[str, np.ndarray]:
    """The share of episodes whose score is at most each threshold, with a stratified-bootstrap band.

    :param per_seed: one array of per-scenario scores per seed (``+inf`` for diverged).
    :param thresholds: the thresholds ``tau``.
    :param confidence: the band's confidence level.
    :param resamples: bootstrap resamples.
    :param seed: the resampling generator's seed.
    :return: ``tau``, ``share``, ``low``, ``high``.
    """
    tau = np.asarray(thresholds, dtype=np.float64)
    samples = [np.asarray(sample, dtype=np.float64) for sample in per_seed]
    pooled = np.concatenate(samples)
    share = (pooled[:, None] <= tau[None, :]).mean(axis=0)
    rng = np.random.default_rng(seed)
    picks = [np.empty((resamples, sample.size), dtype=np.int64) for sample in samples]
    for b in range(resamples):  # the draws in the order of one resample after another, seed by seed
        for pick, sample in zip(picks, samples):
            pick[b] = rng.integers(0, sample.size, sample.size)
    # A resample's count under each tau: how often it drew each scenario times the scenario's 0/1
    # row, summed; integers, exact in float64, so each share equals the resample's mean of 0/1.
    counts = np.zeros((resamples, tau.size))
    for pick, sample in zip(picks, samples):
        offsets = np.arange(resamples)[:, None] * sample.size
        drawn = np.bincount((pick + offsets).ravel(), minlength=resamples * sample.size).reshape(resamples, sample.size)
        counts += drawn.astype(np.float64) @ (sample[:, None] <= tau[None, :]).astype(np.float64)
    draws = counts / pooled.size
    alpha = (1.0 - confidence) / 2.0
    return {"tau": tau, "share": share, "low": np.quantile(draws, alpha, axis=0), "high": np.quantile(draws, 1.0 - alpha, axis=0)}
