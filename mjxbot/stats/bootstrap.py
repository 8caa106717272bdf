"""The building blocks of the intervals: Wilson's interval of a rate, the paired
percentile bootstrap of a ratio, the small-sample widening of a bootstrap, and the
delta-method interval with Student's t for a few pairs.

Two gain sets evaluated in one batch meet the same robots (start poses, random draws), so
their per-robot results come in pairs. A ratio of means is then bootstrapped over robots,
*paired*: each resample draws robot indices once and takes both gain sets' results of
those robots, so the robot-to-robot spread they share (a hard start, an unlucky draw)
cancels in the ratio instead of widening it. The interval is the percentile interval of
the resampled ratios, for a mean read at a wider level (`expanded_level`: a bootstrap of
8 robots is otherwise too narrow); resampling is seeded, so the same data give the same
interval. For a handful of pairs (a MobileSim check: a few starts per map) a bootstrap
has too few distinct resamples; `paired_ratio_t` gives a delta-method interval with
Student's t instead, and the wider interval where a rerun's ratio would fall.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from statistics import NormalDist

import numpy as np

from mjxbot.stats.interval import Interval, Rate, Rerun

LEVEL = 0.95
RESAMPLES = 2000
SEED = 19  # fixed: the same data give the same interval


def _z(level: float) -> float:
    return NormalDist().inv_cdf(0.5 + level / 2.0)


def wilson(k: int, n: int, level: float = LEVEL) -> tuple[float, float] | None:
    """Wilson score interval of a binomial proportion ``k`` of ``n`` (None for n = 0)."""
    if n <= 0:
        return None
    z = _z(level)
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (0.0 if k == 0 else max(0.0, centre - half),
            1.0 if k == n else min(1.0, centre + half))


def stuck_rate(stuck: np.ndarray, level: float = LEVEL) -> Rate:
    """Share of robots (or runs) that got stuck, with its Wilson interval."""
    stuck = np.asarray(stuck, bool).ravel()
    k, n = int(stuck.sum()), int(stuck.size)
    interval = wilson(k, n, level)
    return Rate(k, n, k / n if n else None,
                None if interval is None else interval[0],
                None if interval is None else interval[1])


def finite_mean(x: np.ndarray, axis: int = -1) -> np.ndarray:
    """Mean over the finite values along ``axis``; NaN where there are none."""
    finite = np.isfinite(x)
    count = finite.sum(axis=axis)
    total = np.where(finite, x, 0.0).sum(axis=axis)
    return np.where(count > 0, total / np.maximum(count, 1), np.nan)


def finite_median(x: np.ndarray, axis: int = -1) -> np.ndarray:
    """Median over the finite values along ``axis``; NaN where there are none."""
    x = np.where(np.isfinite(x), x, np.nan)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN slices give NaN
        return np.nanmedian(x, axis=axis)


STATISTICS: dict[str, Callable[[np.ndarray, int], np.ndarray]] = {
    "mean": finite_mean, "median": finite_median}


def finite_or_none(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def small_sample_spread(n: int, level: float = LEVEL) -> float:
    """How much wider than a bootstrap's the spread of a mean over ``n`` values is, at
    ``level``: resampled means spread by sqrt((n - 1) / n) of the standard error and with
    normal tails, where Student's t on n - 1 degrees of freedom describes the mean of a
    small sample. sqrt(n / (n - 1)) t / z (Hesterberg's expanded percentile interval):
    1.29 for 8 robots, 1.01 for 128."""
    from scipy import stats as scipy_stats

    if n < 2:
        return 1.0
    t = float(scipy_stats.t.ppf(0.5 + level / 2.0, n - 1))
    return math.sqrt(n / (n - 1)) * t / _z(level)


def expanded_level(level: float, n: int) -> float:
    """The level at which to read a bootstrap's percentiles so that a mean over ``n``
    values gets the coverage ``level`` asks for (`small_sample_spread`): 0.989 for 8
    robots at 0.95, 0.953 for 128."""
    return 2.0 * NormalDist().cdf(_z(level) * small_sample_spread(n, level)) - 1.0


def percentile_interval(samples: np.ndarray, level: float = LEVEL
                        ) -> tuple[float | None, float | None]:
    """The percentile interval of resampled values (the finite ones), read at ``level``
    (`expanded_level` gives the one for means over a small sample)."""
    samples = np.asarray(samples, np.float64).ravel()
    samples = samples[np.isfinite(samples)]
    if samples.size == 0:
        return None, None
    low, high = np.quantile(samples, [0.5 - level / 2.0, 0.5 + level / 2.0])
    return float(low), float(high)


def resamples(n: int, count: int, seed: int = SEED) -> np.ndarray:
    """``count`` bootstrap resamples of ``n`` indices, (count, n), seeded."""
    return np.random.default_rng([seed, n]).integers(0, n, size=(count, n))


def paired_ratio(reference: np.ndarray, other: np.ndarray, statistic: str = "mean",
                 count: int = RESAMPLES, seed: int = SEED, level: float = LEVEL
                 ) -> Interval:
    """statistic(other) / statistic(reference) over paired robots, with a paired
    percentile-bootstrap interval (for means, read at the `expanded_level` of the
    pairs; none with ``count`` 0).

    ``reference[j]`` and ``other[j]`` are robot ``j``'s values under the two gain sets;
    non-finite values (a robot with no value for a metric, or left out, e.g. as stuck)
    are left out of their side's statistic, as the objective does.
    """
    a, b = (np.asarray(v, np.float64).ravel() for v in (reference, other))
    if a.shape != b.shape:
        raise ValueError(f"paired values differ in length: {a.size} and {b.size}")
    f = STATISTICS[statistic]
    undefined = Interval(None, n=int(a.size))
    if a.size == 0:
        return undefined
    sa, sb = f(a, -1), f(b, -1)
    if not (np.isfinite(sa) and np.isfinite(sb)) or sa == 0:
        return undefined
    ratio = float(sb / sa)
    if count == 0:
        return Interval(ratio, n=int(a.size))
    idx = resamples(a.size, count, seed)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratios = f(b[idx], -1) / f(a[idx], -1)
    if statistic == "mean":
        level = expanded_level(level, int(min(np.isfinite(a).sum(), np.isfinite(b).sum())))
    low, high = percentile_interval(ratios, level)
    return Interval(ratio, low, high, int(a.size))


def median_ratio(reference: np.ndarray, other: np.ndarray) -> Interval:
    """median(other) / median(reference) of the finite values, without an interval (too
    few pairs for one)."""
    a, b = (np.asarray(v, np.float64).ravel() for v in (reference, other))
    ma, mb = finite_median(a), finite_median(b)
    if np.isfinite(ma) and np.isfinite(mb) and ma != 0:
        return Interval(float(mb / ma), n=int(a.size))
    return Interval(None, n=int(a.size))


def paired_ratio_t(reference: np.ndarray, other: np.ndarray, level: float = LEVEL
                   ) -> Interval:
    """mean(other) / mean(reference) over the pairs where both are finite, with a
    delta-method interval and Student's t on n - 1 degrees of freedom (for a few pairs,
    where a bootstrap has too few distinct resamples). With one pair, or where the pairs
    are exactly proportional though they vary (rare events: all of one side 0), no
    interval.

    ``rerun`` is where the ratio of a second check of as many pairs would fall: a
    prediction interval, sqrt(2) times as wide, since that check's ratio carries its own
    sampling error as well as this one's. Compare a fresh run's ratio with ``rerun``;
    ``low`` and ``high`` bound the ratio of the means themselves."""
    from scipy import stats as scipy_stats

    a, b = (np.asarray(v, np.float64).ravel() for v in (reference, other))
    keep = np.isfinite(a) & np.isfinite(b)
    a, b = a[keep], b[keep]
    n = int(a.size)
    if a.size == 0 or a.mean() == 0:
        return Interval(None, n=n)
    ratio = b.mean() / a.mean()
    if a.size < 2:
        return Interval(float(ratio), n=n)
    residual = b - ratio * a  # the ratio's linearisation
    se = residual.std(ddof=1) / (math.sqrt(a.size) * abs(a.mean()))
    if se == 0.0 and np.ptp(a) > 0.0:
        # Exactly proportional pairs that vary, as counts of rare events give (no stall
        # in any run of one side, or in all but one run of both): the spread is unknown,
        # not zero.
        return Interval(float(ratio), n=n)
    t = float(scipy_stats.t.ppf(0.5 + level / 2.0, a.size - 1))
    non_negative = bool((a >= 0).all() and (b >= 0).all())

    def bounds(half: float) -> tuple[float, float]:
        low = ratio - half
        if non_negative:
            low = max(low, 0.0)  # a ratio of non-negative means is not negative
        return float(low), float(ratio + half)

    low, high = bounds(t * se)
    rerun = Rerun(*bounds(t * se * math.sqrt(2.0)), pairs=n)
    return Interval(float(ratio), low, high, n, rerun)
