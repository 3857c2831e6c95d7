"""Statistics that carry a claim, defined once (Agarwal et al., "Deep RL at the edge of the
statistical precipice", NeurIPS 2021): the interquartile mean, stratified-bootstrap confidence
intervals, Wilson intervals for rates, performance profiles, and the probability of improvement.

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


def _improvement(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    # P(X < Y) + P(X = Y) / 2 over every pair, along the last axis: lower is better (an error), and
    # +inf ties with +inf. By ranks: the Mann-Whitney U of x counts the pairs where x > y (ties 1/2).
    n, m = x.shape[-1], y.shape[-1]
    ranks = stats.rankdata(np.concatenate([x, y], axis=-1), axis=-1)
    above = ranks[..., :n].sum(axis=-1) - n * (n + 1) / 2.0
    return 1.0 - above / (n * m)


def _resampled(per_seed: list[np.ndarray], rng: np.random.Generator, resamples: int) -> np.ndarray:
    # ``resamples`` stratified draws, (resamples, all scores): each seed's scenarios resampled within it.
    return np.concatenate([sample[rng.integers(0, sample.size, (resamples, sample.size))] for sample in per_seed], axis=1)


def _flat(per_seed: Sequence[Any]) -> list[np.ndarray]:
    return [np.asarray(sample, dtype=np.float64).ravel() for sample in per_seed]


def probability_of_improvement(
    per_seed: Sequence[Any],
    reference_per_seed: Sequence[Any],
    confidence: float = CONFIDENCE,
    resamples: int = RESAMPLES,
    seed: int = 0,
) -> tuple[float, float, float]:
    """The probability that an episode of the policy has a lower score (an error) than an episode of
    the reference, ties counting one half: rliable's ``probability_of_improvement`` on one task (the
    Mann-Whitney U statistic over every pair of scores, divided by the pairs), for scores where lower
    is better; ``+inf`` (diverged) is worse than any finite score and ties with ``+inf``.

    The interval is the stratified-bootstrap percentile interval: the scenarios are resampled within
    every seed of both groups, independently (as :func:`ratio_interval`).

    :param per_seed: the policy's scores, one array per seed.
    :param reference_per_seed: the reference's scores, one array per seed.
    :param confidence: the confidence level.
    :param resamples: bootstrap resamples.
    :param seed: the resampling generator's seed.
    :return: ``(probability, low, high)``.
    """
    return average_probability_of_improvement([(per_seed, reference_per_seed)], confidence, resamples, seed)


def average_probability_of_improvement(
    tasks: Sequence[tuple[Sequence[Any], Sequence[Any]]], confidence: float = CONFIDENCE, resamples: int = RESAMPLES, seed: int = 0
) -> tuple[float, float, float]:
    """rliable's probability of improvement over several tasks: the mean over the tasks of
    :func:`probability_of_improvement`, with the interval of the same stratified bootstrap (every
    task's seeds of both groups resampled in each draw).

    :param tasks: per task, ``(policy's per-seed scores, reference's per-seed scores)``.
    :param confidence: the confidence level.
    :param resamples: bootstrap resamples.
    :param seed: the resampling generator's seed.
    :return: ``(probability, low, high)``.
    :raises ValueError: if no task is given, or a group has no score.
    """
    groups = [(_flat(mine), _flat(theirs)) for mine, theirs in tasks]
    if not groups or any(sum(s.size for s in mine) == 0 or sum(s.size for s in theirs) == 0 for mine, theirs in groups):
        raise ValueError("the probability of improvement needs at least one task, and scores in both groups of every task")
    point = float(np.mean([_improvement(np.concatenate(mine), np.concatenate(theirs)) for mine, theirs in groups]))
    rng = np.random.default_rng(seed)
    draws = np.mean([_improvement(_resampled(mine, rng, resamples), _resampled(theirs, rng, resamples)) for mine, theirs in groups], axis=0)
    alpha = (1.0 - confidence) / 2.0
    return point, float(np.quantile(draws, alpha)), float(np.quantile(draws, 1.0 - alpha))


def normalized_profile(per_seed: Sequence[Any], reference_per_seed: Sequence[Any], ratios: Any, **kwargs: Any) -> dict[str, np.ndarray]:
    """The performance profile of scores normalised by the reference's IQM on the same task and split
    (rliable's normalised scores, the reference here ``nmpc``): the share of episodes whose score is at
    most ``tau`` times the reference's IQM, with :func:`performance_profile`'s band.

    :param per_seed: the policy's scores, one array per seed.
    :param reference_per_seed: the reference's scores, one array per seed.
    :param ratios: the thresholds ``tau`` (multiples of the reference's IQM).
    :param kwargs: :func:`performance_profile`'s ``confidence``, ``resamples``, ``seed``.
    :raises ValueError: if the reference's IQM is not a positive finite number.
    """
    return performance_profile(normalized(per_seed, reference_per_seed), ratios, **kwargs)


def normalized(per_seed: Sequence[Any], reference_per_seed: Sequence[Any]) -> list[np.ndarray]:
    """``per_seed``'s scores divided by the IQM of the reference's (on the same task and split).

    :param per_seed: the policy's scores, one array per seed.
    :param reference_per_seed: the reference's scores, one array per seed.
    :raises ValueError: if the reference's IQM is not a positive finite number.
    """
    scale = float(iqm(np.concatenate(_flat(reference_per_seed))))
    if not (math.isfinite(scale) and scale > 0.0):
        raise ValueError(f"the reference's IQM must be positive and finite to normalise by it, got {scale}")
    return [np.asarray(sample, dtype=np.float64) / scale for sample in per_seed]
