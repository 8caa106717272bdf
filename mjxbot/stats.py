"""Uncertainty of batch results: intervals of ratios between two gain sets run on the
same seeds, robust companions of the means, and binomial intervals of stuck rates.

Two gain sets evaluated in one batch meet the same robots (start poses, random draws), so
their per-robot results come in pairs. A ratio of means is then bootstrapped over robots,
*paired*: each resample draws robot indices once and takes both gain sets' results of
those robots, so the robot-to-robot spread they share (a hard start, an unlucky draw)
cancels in the ratio instead of widening it. With several maps the robots are resampled
within each map (stratified), as the batch drew them. The interval is the percentile
interval of the resampled ratios, for a mean read at a wider level (`expanded_level`: a
bootstrap of 8 robots is otherwise too narrow); resampling is seeded, so the same data
give the same interval. For a handful of pairs (a MobileSim check: a few starts per map) a
bootstrap has too few distinct resamples; `paired_ratio_t` gives a delta-method interval
with Student's t instead, and the wider interval where a rerun's ratio would fall.

Per-robot metrics have heavy tails: the few robots that wedge against a wall for good
carry errors tens of times the others', and a sample of 8 robots at a 1-4 % rate usually
holds none, so no plain bootstrap of it can see them. The means' intervals therefore
carry the stuck rate's uncertainty: each resample mixes its never-stuck robots' mean with
its stuck robots' (or a stand-in's) at a stuck rate drawn from the Jeffreys posterior of
the stuck count (`mixture_means`, `stuck_aware_ratio`). Beside every mean
this module gives the median and the mean over the robots that never got stuck, and the
stuck rate with its Wilson score interval.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from statistics import NormalDist

import numpy as np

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


def stuck_rate(stuck: np.ndarray, level: float = LEVEL) -> dict:
    """Share of robots (or runs) that got stuck, with its Wilson interval."""
    stuck = np.asarray(stuck, bool).ravel()
    k, n = int(stuck.sum()), int(stuck.size)
    interval = wilson(k, n, level)
    return {"k": k, "n": n, "rate": k / n if n else None,
            "low": None if interval is None else interval[0],
            "high": None if interval is None else interval[1]}


def _finite_mean(x: np.ndarray, axis: int = -1) -> np.ndarray:
    """Mean over the finite values along ``axis``; NaN where there are none."""
    finite = np.isfinite(x)
    count = finite.sum(axis=axis)
    total = np.where(finite, x, 0.0).sum(axis=axis)
    return np.where(count > 0, total / np.maximum(count, 1), np.nan)


def _finite_median(x: np.ndarray, axis: int = -1) -> np.ndarray:
    x = np.where(np.isfinite(x), x, np.nan)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN slices give NaN
        return np.nanmedian(x, axis=axis)


STATISTICS: dict[str, Callable[[np.ndarray, int], np.ndarray]] = {
    "mean": _finite_mean, "median": _finite_median}


def _none(x: float) -> float | None:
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


def _percentiles(samples: np.ndarray, level: float) -> tuple[float | None, float | None]:
    samples = samples[np.isfinite(samples)]
    if samples.size == 0:
        return None, None
    low, high = np.quantile(samples, [0.5 - level / 2.0, 0.5 + level / 2.0])
    return float(low), float(high)


def resamples(n: int, count: int, seed: int = SEED) -> np.ndarray:
    """``count`` bootstrap resamples of ``n`` indices, (count, n), seeded."""
    return np.random.default_rng([seed, n]).integers(0, n, size=(count, n))


def paired_ratio(reference: np.ndarray, other: np.ndarray, statistic: str = "mean",
                 count: int = RESAMPLES, seed: int = SEED, level: float = LEVEL) -> dict:
    """statistic(other) / statistic(reference) over paired robots, with a paired
    percentile-bootstrap interval (for means, read at the `expanded_level` of the
    pairs).

    ``reference[j]`` and ``other[j]`` are robot ``j``'s values under the two gain sets;
    non-finite values (a robot with no value for a metric, or left out, e.g. as stuck)
    are left out of their side's statistic, as the objective does. Returns ``ratio``,
    ``low``, ``high`` (None where undefined) and ``n`` (pairs).
    """
    a, b = (np.asarray(v, np.float64).ravel() for v in (reference, other))
    if a.shape != b.shape:
        raise ValueError(f"paired values differ in length: {a.size} and {b.size}")
    f = STATISTICS[statistic]
    out = {"ratio": None, "low": None, "high": None, "n": int(a.size)}
    if a.size == 0:
        return out
    sa, sb = f(a, -1), f(b, -1)
    if not (np.isfinite(sa) and np.isfinite(sb)) or sa == 0:
        return out
    out["ratio"] = float(sb / sa)
    idx = resamples(a.size, count, seed)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratios = f(b[idx], -1) / f(a[idx], -1)
    if statistic == "mean":
        level = expanded_level(level, int(min(np.isfinite(a).sum(), np.isfinite(b).sum())))
    out["low"], out["high"] = _percentiles(ratios, level)
    return out


def percentile_interval(samples: np.ndarray, level: float = LEVEL
                        ) -> tuple[float | None, float | None]:
    """The percentile interval of resampled values (the finite ones), read at ``level``
    (`expanded_level` gives the one for means over a small sample)."""
    return _percentiles(np.asarray(samples, np.float64).ravel(), level)


def stuck_rates(stuck: np.ndarray, uniforms: np.ndarray) -> np.ndarray:
    """Stuck rates at the quantiles ``uniforms`` of the Jeffreys posterior Beta(k + 1/2,
    n - k + 1/2) for ``k`` stuck of ``n`` robots: mass above 0 even where none got stuck."""
    from scipy.special import betaincinv

    stuck = np.asarray(stuck, bool)
    k, n = int(stuck.sum()), int(stuck.size)
    return betaincinv(k + 0.5, n - k + 0.5, np.asarray(uniforms, np.float64))


def rate_uniforms(count: int, seed: int = SEED, side: int = 0) -> np.ndarray:
    """The uniforms `stuck_rates` takes for one side of a comparison, seeded: each side
    its own, since whether one gain set wedges says little of whether another does."""
    return np.random.default_rng([seed, count, 7, side]).random(count)


def mixture_means(values: np.ndarray, stuck: np.ndarray, idx: np.ndarray,
                  rates: np.ndarray, stand_in: float, spread: float = 1.0) -> np.ndarray:
    """Resampled means of one gain set's robots as ``(1 - q) F + q S``: ``F`` the mean
    of the never-stuck robots of each resample ``idx`` (count, n), ``q`` its draw of
    ``rates`` (count,) and ``S`` the mean of its stuck robots, else of all the stuck
    robots given, else ``stand_in``. A plain bootstrap cannot see stuck robots that a
    small sample happens to miss (none of 8 is the usual case at a 1-4 % rate), yet one
    of them moves a mean by tens of percent; the rate's posterior can. Where the
    never-stuck values are all non-negative (every metric here), ``spread`` widens each
    ``F`` about their mean on a log scale (`small_sample_spread`: a bootstrap of a few
    robots is too narrow). Non-finite values are left out."""
    x = np.asarray(values, np.float64).ravel()
    stuck = np.asarray(stuck, bool).ravel()
    finite = np.isfinite(x)
    seen = finite & stuck
    whole = float(x[seen].mean()) if seen.any() else float(stand_in)
    xs, ss, fs = x[idx], stuck[idx], finite[idx]

    def mean_where(mask):
        count = mask.sum(axis=1)
        total = np.where(mask, xs, 0.0).sum(axis=1)
        return np.where(count > 0, total / np.maximum(count, 1), np.nan)

    free, caught = mean_where(fs & ~ss), mean_where(fs & ss)
    free_values = x[finite & ~stuck]
    if spread != 1.0 and free_values.size and (free_values >= 0.0).all():
        # On a log scale, so that a mean of non-negative values stays non-negative (a
        # linear stretch of counts that are mostly 0 crosses 0).
        centre = free_values.mean()
        if centre > 0.0:
            with np.errstate(divide="ignore"):
                free = centre * np.exp(spread * np.log(free / centre))
    caught = np.where(np.isfinite(caught), caught, whole)
    rates = np.asarray(rates, np.float64)
    return np.where(np.isfinite(free), (1.0 - rates) * free + rates * caught, caught)


def stuck_aware_ratio(reference: np.ndarray, other: np.ndarray,
                      stuck_reference: np.ndarray, stuck_other: np.ndarray,
                      wedged: float, count: int = RESAMPLES, seed: int = SEED,
                      level: float = LEVEL) -> dict:
    """mean(other) / mean(reference) over paired robots, with an interval that carries
    the uncertainty of the stuck rates as well as that of the other robots: each
    resample draws the robots jointly for both sides and each side's stuck rate from the
    posterior of its stuck count (`stuck_rates`, `mixture_means`), the two
    independently unless the sides are the same results (a gain set against itself: a
    ratio of exactly 1). ``wedged``: the stand-in for a stuck robot's value
    (`wedged_values`). The ratio is the plain ratio of the means."""
    a, b = (np.asarray(v, np.float64).ravel() for v in (reference, other))
    if a.shape != b.shape:
        raise ValueError(f"paired values differ in length: {a.size} and {b.size}")
    out = paired_ratio(a, b, "mean", count=0)
    if out["ratio"] is None:
        return out
    idx = resamples(a.size, count, seed)
    same = np.array_equal(a, b, equal_nan=True) and np.array_equal(stuck_reference,
                                                                   stuck_other)
    sides = [mixture_means(values, stuck, idx,
                           stuck_rates(stuck, rate_uniforms(count, seed, 0 if same else g)),
                           wedged, small_sample_spread(a.size, level))
             for g, (values, stuck) in enumerate(((a, stuck_reference), (b, stuck_other)))]
    with np.errstate(divide="ignore", invalid="ignore"):
        out["low"], out["high"] = _percentiles(sides[1] / sides[0], level)
    return out


# Metrics whose worst value is the smallest: a stuck robot spends no time following.
LOWER_IS_WORSE = frozenset({"follow_fraction"})


def wedged_values(values: np.ndarray, stuck: np.ndarray, fallback: float | None = None,
                  lower_is_worse: bool = False) -> float:
    """A stand-in for a stuck robot's value of a metric where a side has none: the mean
    over every stuck robot given (any gain set, any map), else ``fallback`` (e.g.
    mjxbot's stuck robots' for MobileSim runs), else the worst value seen (the largest,
    or the smallest with ``lower_is_worse``)."""
    x = np.asarray(values, np.float64)
    stuck = np.asarray(stuck, bool) & np.isfinite(x)
    if stuck.any():
        return float(x[stuck].mean())
    if fallback is not None and np.isfinite(fallback):
        return float(fallback)
    finite = x[np.isfinite(x)]
    if not finite.size:
        return float("nan")
    return float(finite.min() if lower_is_worse else finite.max())


def stand_ins(per_robot: dict) -> dict[str, float]:
    """`wedged_values` of each of `RATIO_METRICS` over arrays of any shape (failed
    robots left out): what a stuck robot's values look like, for checks that saw none."""
    failed, stuck = _usable(per_robot)
    return {name: _none(wedged_values(_without_failed(per_robot[name], failed), stuck,
                                      lower_is_worse=name in LOWER_IS_WORSE))
            for name in RATIO_METRICS if name in per_robot}


def paired_ratio_t(reference: np.ndarray, other: np.ndarray, level: float = LEVEL
                   ) -> dict:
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
    out = {"ratio": None, "low": None, "high": None, "n": int(a.size)}
    if a.size == 0 or a.mean() == 0:
        return out
    ratio = b.mean() / a.mean()
    out["ratio"] = float(ratio)
    if a.size < 2:
        return out
    residual = b - ratio * a  # the ratio's linearisation
    se = residual.std(ddof=1) / (math.sqrt(a.size) * abs(a.mean()))
    if se == 0.0 and np.ptp(a) > 0.0:
        # Exactly proportional pairs that vary, as counts of rare events give (no stall
        # in any run of one side, or in all but one run of both): the spread is unknown,
        # not zero.
        return out
    t = float(scipy_stats.t.ppf(0.5 + level / 2.0, a.size - 1))
    non_negative = bool((a >= 0).all() and (b >= 0).all())

    def bounds(half: float) -> tuple[float, float]:
        low = ratio - half
        if non_negative:
            low = max(low, 0.0)  # a ratio of non-negative means is not negative
        return float(low), float(ratio + half)

    out["low"], out["high"] = bounds(t * se)
    low, high = bounds(t * se * math.sqrt(2.0))
    out["rerun"] = {"low": low, "high": high, "pairs": int(a.size)}
    return out


def stuck_aware_ratio_t(reference: np.ndarray, other: np.ndarray,
                        stuck_reference: np.ndarray, stuck_other: np.ndarray,
                        wedged: float, pooled: tuple[np.ndarray, np.ndarray] | None = None,
                        count: int = 20 * RESAMPLES, seed: int = SEED,
                        level: float = LEVEL) -> dict:
    """mean(other) / mean(reference) over a few paired runs, with intervals that carry
    the chance of stuck runs as well as the spread of the others (`paired_ratio_t` is
    the never-stuck part alone).

    A mean over six runs moves several-fold with one stuck run, and six runs seldom
    hold one, so a t interval over them cannot foresee it. Here each side's mean is
    ``(1 - q) F + q S``: ``F`` its never-stuck runs' mean, ``S`` its stuck runs' mean
    (else ``wedged``) and ``q`` the stuck rate, drawn from the Jeffreys posterior of
    the stuck count, each side independently: in half the draws of these runs' count, in
    the other half of ``pooled``'s (each side's stuck flags over the whole check, every
    map), since a few runs per map cannot tell whether the maps' rates differ. The
    never-stuck ratio ``F_other / F_reference`` varies as `paired_ratio_t`'s
    linearisation over the pairs where neither got stuck, and ``F_reference`` on a log
    scale with its own t draw. ``low`` and ``high`` bound the ratio of the true means;
    ``rerun`` is where a second check of as many runs would fall: its never-stuck means
    off by sqrt(2) as much and its own stuck counts drawn, binomially, at the
    posterior's rates. Without an interval where `paired_ratio_t` has
    none over the never-stuck pairs, or where a side's never-stuck mean is 0."""
    from scipy import stats as scipy_stats

    a, b = (np.asarray(v, np.float64).ravel() for v in (reference, other))
    sa, sb = (np.asarray(v, bool).ravel() for v in (stuck_reference, stuck_other))
    keep = np.isfinite(a) & np.isfinite(b)
    a, b, sa, sb = a[keep], b[keep], sa[keep], sb[keep]
    out = {"ratio": None, "low": None, "high": None, "n": int(a.size)}
    if a.size == 0 or a.mean() == 0:
        return out
    out["ratio"] = float(b.mean() / a.mean())
    free = ~sa & ~sb
    never = paired_ratio_t(a[free], b[free], level)
    free_a = a[~sa]
    if never["low"] is None or free_a.size < 2 or free_a.mean() <= 0:
        return out
    rng = np.random.default_rng([seed, a.size, 23])
    dof = int(free.sum()) - 1
    t = float(scipy_stats.t.ppf(0.5 + level / 2.0, dof))
    ratio_se = (never["high"] - never["ratio"]) / t  # its half-width over t
    level_cv = free_a.std(ddof=1) / math.sqrt(free_a.size) / free_a.mean()
    draws = rng.standard_t(dof, (2, count))
    pooled = ((sa, sb) if pooled is None
              else tuple(np.asarray(p, bool).ravel() for p in pooled))
    # Half the draws from the map's own runs, half from the pooled ones: a few runs per
    # map cannot tell whether the maps' stuck rates differ.
    own = np.arange(count) % 2 == 1
    rates = [np.where(own, stuck_rates(s, u), stuck_rates(p, u))
             for s, p, u in ((sa, pooled[0], rate_uniforms(count, seed, 0)),
                             (sb, pooled[1], rate_uniforms(count, seed, 1)))]
    caught = [float(x[s].mean()) if s.any() else float(wedged)
              for x, s in ((a, sa), (b, sb))]
    non_negative = bool((a >= 0).all() and (b >= 0).all())

    def ratios(scale: float, stuck_shares: list[np.ndarray]) -> np.ndarray:
        ratio = never["ratio"] + scale * ratio_se * draws[0]
        if non_negative:
            ratio = np.maximum(ratio, 0.0)
        f_a = free_a.mean() * np.exp(scale * level_cv * draws[1])
        q_a, q_b = stuck_shares
        mean_a = (1.0 - q_a) * f_a + q_a * caught[0]
        mean_b = (1.0 - q_b) * ratio * f_a + q_b * caught[1]
        with np.errstate(divide="ignore", invalid="ignore"):
            return mean_b / mean_a

    out["low"], out["high"] = _percentiles(ratios(1.0, rates), level)
    rerun_counts = [rng.binomial(a.size, q) / a.size for q in rates]
    low, high = _percentiles(ratios(math.sqrt(2.0), rerun_counts), level)
    out["rerun"] = {"low": low, "high": high, "pairs": int(a.size)}
    return out


def half_width(interval: dict) -> float | None:
    """An interval's half-width relative to its ratio (0.05: +-5 %)."""
    if interval["low"] is None or not interval["ratio"]:
        return None
    return (interval["high"] - interval["low"]) / 2.0 / abs(interval["ratio"])


def mean_interval(values: np.ndarray, stuck: np.ndarray | None = None,
                  wedged: float | None = None, count: int = RESAMPLES, seed: int = SEED,
                  level: float = LEVEL) -> dict:
    """Mean of the finite values with a percentile-bootstrap interval (at the
    `expanded_level`); given ``stuck``, one that carries the stuck rate's uncertainty
    too (`mixture_means`; ``wedged``: the stuck robots' stand-in, by default
    `wedged_values` of these)."""
    x = np.asarray(values, np.float64).ravel()
    finite = np.isfinite(x)
    if not finite.any():
        return {"mean": None, "low": None, "high": None, "n": 0}
    if stuck is None:
        means = x[finite][resamples(int(finite.sum()), count, seed)].mean(axis=1)
        level = expanded_level(level, int(finite.sum()))
    else:
        stuck = np.asarray(stuck, bool).ravel()
        idx = resamples(x.size, count, seed)
        means = mixture_means(x, stuck, idx,
                              stuck_rates(stuck, rate_uniforms(count, seed)),
                              wedged_values(x, stuck) if wedged is None else wedged,
                              small_sample_spread(x.size, level))
    low, high = _percentiles(means, level)
    return {"mean": float(x[finite].mean()), "low": low, "high": high,
            "n": int(finite.sum())}


def robust(values: np.ndarray, stuck: np.ndarray) -> dict:
    """The mean and median of the finite values and their mean over the robots never
    stuck."""
    x = np.asarray(values, np.float64).ravel()
    moving = x[~np.asarray(stuck, bool).ravel()]
    return {"mean": _none(_finite_mean(x)), "median": _none(_finite_median(x)),
            "moving_mean": _none(_finite_mean(moving)),
            "moving_n": int(np.isfinite(moving).sum())}


def without_stuck(values: np.ndarray, stuck: np.ndarray) -> np.ndarray:
    """The values with those of stuck robots made NaN (left out of means)."""
    return np.where(np.asarray(stuck, bool), np.nan, np.asarray(values, np.float64))


def ratio_row(reference: np.ndarray, other: np.ndarray, stuck_reference: np.ndarray,
              stuck_other: np.ndarray, wedged: float | None = None,
              count: int = RESAMPLES, seed: int = SEED) -> dict:
    """One metric's ratio other/reference over paired robots: of the means (its interval
    carrying the stuck rates', `stuck_aware_ratio`), of the medians and of the
    never-stuck means, each with its 95 % interval. ``wedged`` defaults to these robots'
    own stand-in (`wedged_values`)."""
    if wedged is None:
        wedged = wedged_values(np.stack([reference, other]),
                               np.stack([stuck_reference, stuck_other]))
    return {
        "mean": stuck_aware_ratio(reference, other, stuck_reference, stuck_other, wedged,
                                  count, seed),
        "median": paired_ratio(reference, other, "median", count, seed),
        "moving_mean": paired_ratio(without_stuck(reference, stuck_reference),
                                    without_stuck(other, stuck_other), "mean", count, seed),
    }


def fmt_interval(interval: dict | None, digits: int = 2) -> str:
    """'0.41 [0.35, 0.48]', or '-' where undefined."""
    if not interval or interval.get("ratio") is None:
        return "-"
    if interval["low"] is None:
        return f"{interval['ratio']:.{digits}f}"
    return (f"{interval['ratio']:.{digits}f} [{interval['low']:.{digits}f}, "
            f"{interval['high']:.{digits}f}]")


def fmt_rate(rate: dict) -> str:
    """'2 of 96 (2.1 %, 0.6-7.3 %)'."""
    if not rate["n"]:
        return "-"
    return (f"{rate['k']} of {rate['n']} ({100 * rate['rate']:.1f} %, "
            f"{100 * rate['low']:.1f}-{100 * rate['high']:.1f} %)")


# Metrics whose ratio between two gain sets is reported (stuck: as two rates instead).
RATIO_METRICS = ("rmse_mm", "settled_rmse_mm", "seed_rmse_mm", "true_rmse_mm",
                 "follow_fraction", "collisions", "stalled_fraction")


def pair_summary(per_robot: dict, labels: tuple[str, str] = ("seed_gains", "tuned"),
                 few: bool = False, everything: dict | None = None,
                 fallbacks: dict[str, float] | None = None,
                 count: int = RESAMPLES, seed: int = SEED) -> dict:
    """Two gain sets on the same robots (or runs) of one map: per metric, the ratio
    second/first of the means, of the medians and of the never-stuck means, with 95 %
    intervals; per gain set, each metric's median and never-stuck mean and the stuck rate
    with its Wilson interval.

    ``per_robot`` holds arrays with leading axes (2, robots); robots that failed
    numerically (``failure`` != 0) are left out. ``everything``: the same arrays over
    the whole comparison (axes (2, ...), e.g. every map), whose stuck robots give the
    stand-ins for stuck robots in the means' intervals, else ``fallbacks`` (per metric,
    `stand_ins`) where none got stuck; by default ``per_robot`` itself. With ``few``
    (a handful of MobileSim runs) the means' intervals are `stuck_aware_ratio_t`'s, the
    stuck rates partly pooled over ``everything``, the never-stuck ones
    `paired_ratio_t`'s, and the medians' ratio has none.
    """
    failed, stuck = _usable(per_robot)
    everything = per_robot if everything is None else everything
    all_failed, all_stuck = _usable(everything)
    fallbacks = fallbacks or {}
    pooled = tuple(all_stuck[g] if all_failed is None else all_stuck[g][~all_failed[g]]
                   for g in range(2))  # each side's stuck flags over everything
    out: dict = {"labels": list(labels), "ratios": {}}
    for g, label in enumerate(labels):
        keep = slice(None) if failed is None else ~failed[g]
        out[label] = {"stuck_rate": stuck_rate(stuck[g][keep]), "robust": {}}
    for name in RATIO_METRICS:
        if name not in per_robot:
            continue
        values = _without_failed(per_robot[name], failed)
        a, b = values
        for g, label in enumerate(labels):
            out[label]["robust"][name] = robust(values[g], stuck[g])
        wedged = wedged_values(_without_failed(everything[name], all_failed), all_stuck,
                               fallbacks.get(name), name in LOWER_IS_WORSE)
        if few:
            median = {"ratio": None, "low": None, "high": None, "n": int(a.size)}
            ma, mb = _finite_median(a), _finite_median(b)
            if np.isfinite(ma) and np.isfinite(mb) and ma != 0:
                median["ratio"] = float(mb / ma)
            out["ratios"][name] = {
                "mean": stuck_aware_ratio_t(a, b, stuck[0], stuck[1], wedged, pooled,
                                            seed=seed),
                "median": median,
                "moving_mean": paired_ratio_t(without_stuck(a, stuck[0]),
                                              without_stuck(b, stuck[1]))}
        else:
            out["ratios"][name] = ratio_row(a, b, stuck[0], stuck[1], wedged, count, seed)
    return out


def _usable(per_robot: dict) -> tuple[np.ndarray | None, np.ndarray]:
    """Which robots failed numerically (None where not recorded), and which got stuck
    (failed ones not)."""
    failed = np.asarray(per_robot["failure"]) != 0 if "failure" in per_robot else None
    stuck = np.asarray(per_robot["stuck"], bool)
    return failed, stuck if failed is None else stuck & ~failed


def _without_failed(values, failed) -> np.ndarray:
    values = np.asarray(values, np.float64)
    return values if failed is None else np.where(failed, np.nan, values)


def single_summary(per_robot: dict, everything: dict | None = None,
                   count: int = RESAMPLES, seed: int = SEED) -> dict:
    """One gain set on one map's robots (arrays with a leading robot axis): per metric of
    `RATIO_METRICS`, the mean with its 95 % interval (`mean_interval`, the stuck robots'
    stand-in from ``everything``, the same arrays over every map, where given), the
    median and the never-stuck mean; the stuck rate with its Wilson interval. Failed
    robots left out."""
    failed = np.asarray(per_robot["failure"]) != 0
    stuck = np.asarray(per_robot["stuck"], bool)[~failed]
    everything = per_robot if everything is None else everything
    all_failed, all_stuck = _usable(everything)
    out: dict = {"stuck_rate": stuck_rate(stuck), "intervals": {}, "robust": {}}
    for name in RATIO_METRICS:
        values = np.asarray(per_robot[name], np.float64)[~failed]
        wedged = wedged_values(_without_failed(everything[name], all_failed), all_stuck,
                               lower_is_worse=name in LOWER_IS_WORSE)
        out["intervals"][name] = mean_interval(values, stuck, wedged, count, seed)
        out["robust"][name] = robust(values, stuck)
    return out
