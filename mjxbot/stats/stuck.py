"""The stuck-aware method: intervals of means that carry the chance of robots that wedge.

Per-robot metrics have heavy tails: the few robots that wedge against a wall for good
carry errors tens of times the others', and a sample of 8 robots at a 1-4 % rate usually
holds none, so no plain bootstrap of it can see them. The means' intervals therefore
carry the stuck rate's uncertainty: each resample mixes its never-stuck robots' mean with
its stuck robots' (or a stand-in's) at a stuck rate drawn from the Jeffreys posterior of
the stuck count (`mixture_means`, `stuck_aware_ratio`); for a few MobileSim runs,
`stuck_aware_ratio_t` does the same around Student's t.
"""

from __future__ import annotations

import math

import numpy as np

from mjxbot.metrics import registry
from mjxbot.stats.bootstrap import (
    LEVEL,
    RESAMPLES,
    SEED,
    expanded_level,
    finite_or_none,
    paired_ratio,
    paired_ratio_t,
    percentile_interval,
    resamples,
    small_sample_spread,
)
from mjxbot.stats.interval import Interval, Rerun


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
                      level: float = LEVEL) -> Interval:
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
    plain = paired_ratio(a, b, "mean", count=0)
    if plain.estimate is None:
        return plain
    idx = resamples(a.size, count, seed)
    same = np.array_equal(a, b, equal_nan=True) and np.array_equal(stuck_reference,
                                                                   stuck_other)
    sides = [mixture_means(values, stuck, idx,
                           stuck_rates(stuck, rate_uniforms(count, seed, 0 if same else g)),
                           wedged, small_sample_spread(a.size, level))
             for g, (values, stuck) in enumerate(((a, stuck_reference), (b, stuck_other)))]
    with np.errstate(divide="ignore", invalid="ignore"):
        low, high = percentile_interval(sides[1] / sides[0], level)
    return Interval(plain.estimate, low, high, plain.n)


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


def usable(per_robot: dict) -> tuple[np.ndarray | None, np.ndarray]:
    """Which robots failed numerically (None where not recorded), and which got stuck
    (failed ones not)."""
    failed = np.asarray(per_robot["failure"]) != 0 if "failure" in per_robot else None
    stuck = np.asarray(per_robot["stuck"], bool)
    return failed, stuck if failed is None else stuck & ~failed


def without_failed(values, failed) -> np.ndarray:
    """The values with those of failed robots made NaN (None: no robot failed)."""
    values = np.asarray(values, np.float64)
    return values if failed is None else np.where(failed, np.nan, values)


def stand_ins(per_robot: dict) -> dict[str, float]:
    """`wedged_values` of each paired metric (`mjxbot.metrics.registry.PAIRED`) over
    arrays of any shape (failed robots left out): what a stuck robot's values look like,
    for checks that saw none."""
    failed, stuck = usable(per_robot)
    return {name: finite_or_none(wedged_values(without_failed(per_robot[name], failed),
                                               stuck,
                                               lower_is_worse=registry.lower_is_worse(name)))
            for name in registry.PAIRED if name in per_robot}


def stuck_aware_ratio_t(reference: np.ndarray, other: np.ndarray,
                        stuck_reference: np.ndarray, stuck_other: np.ndarray,
                        wedged: float, pooled: tuple[np.ndarray, np.ndarray] | None = None,
                        count: int = 20 * RESAMPLES, seed: int = SEED,
                        level: float = LEVEL) -> Interval:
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
    n = int(a.size)
    if a.size == 0 or a.mean() == 0:
        return Interval(None, n=n)
    plain = Interval(float(b.mean() / a.mean()), n=n)
    free = ~sa & ~sb
    never = paired_ratio_t(a[free], b[free], level)
    free_a = a[~sa]
    if never.low is None or free_a.size < 2 or free_a.mean() <= 0:
        return plain
    rng = np.random.default_rng([seed, a.size, 23])
    dof = int(free.sum()) - 1
    t = float(scipy_stats.t.ppf(0.5 + level / 2.0, dof))
    ratio_se = (never.high - never.estimate) / t  # its half-width over t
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
        ratio = never.estimate + scale * ratio_se * draws[0]
        if non_negative:
            ratio = np.maximum(ratio, 0.0)
        f_a = free_a.mean() * np.exp(scale * level_cv * draws[1])
        q_a, q_b = stuck_shares
        mean_a = (1.0 - q_a) * f_a + q_a * caught[0]
        mean_b = (1.0 - q_b) * ratio * f_a + q_b * caught[1]
        with np.errstate(divide="ignore", invalid="ignore"):
            return mean_b / mean_a

    low, high = percentile_interval(ratios(1.0, rates), level)
    rerun_counts = [rng.binomial(a.size, q) / a.size for q in rates]
    rerun = Rerun(*percentile_interval(ratios(math.sqrt(2.0), rerun_counts), level),
                  pairs=n)
    return Interval(plain.estimate, low, high, n, rerun)


def mean_interval(values: np.ndarray, stuck: np.ndarray | None = None,
                  wedged: float | None = None, count: int = RESAMPLES, seed: int = SEED,
                  level: float = LEVEL) -> Interval:
    """Mean of the finite values with a percentile-bootstrap interval (at the
    `expanded_level`); given ``stuck``, one that carries the stuck rate's uncertainty
    too (`mixture_means`; ``wedged``: the stuck robots' stand-in, by default
    `wedged_values` of these)."""
    x = np.asarray(values, np.float64).ravel()
    finite = np.isfinite(x)
    if not finite.any():
        return Interval(None, kind="mean")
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
    low, high = percentile_interval(means, level)
    return Interval(float(x[finite].mean()), low, high, int(finite.sum()), kind="mean")
