"""Summaries of batch results with their uncertainty: two gain sets on the same robots
(`pair_summary`: every paired metric's ratios) and one gain set's robots
(`single_summary`: every paired metric's mean with its interval); beside every mean the
median and the mean over the robots that never got stuck, and the stuck rate with its
Wilson interval."""

from __future__ import annotations

import numpy as np

from mjxbot.metrics import registry
from mjxbot.stats.bootstrap import (
    RESAMPLES,
    SEED,
    finite_mean,
    finite_median,
    finite_or_none,
    median_ratio,
    paired_ratio,
    paired_ratio_t,
    stuck_rate,
)
from mjxbot.stats.stuck import (
    mean_interval,
    stuck_aware_ratio,
    stuck_aware_ratio_t,
    usable,
    wedged_values,
    without_failed,
)


def robust(values: np.ndarray, stuck: np.ndarray) -> dict:
    """The mean and median of the finite values and their mean over the robots never
    stuck."""
    x = np.asarray(values, np.float64).ravel()
    moving = x[~np.asarray(stuck, bool).ravel()]
    return {"mean": finite_or_none(finite_mean(x)), "median": finite_or_none(finite_median(x)),
            "moving_mean": finite_or_none(finite_mean(moving)),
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


def pair_summary(per_robot: dict, labels: tuple[str, str] = ("seed_gains", "tuned"),
                 few: bool = False, everything: dict | None = None,
                 fallbacks: dict[str, float] | None = None,
                 count: int = RESAMPLES, seed: int = SEED) -> dict:
    """Two gain sets on the same robots (or runs) of one map: per paired metric, the
    ratio second/first of the means, of the medians and of the never-stuck means, with
    95 % intervals; per gain set, each metric's median and never-stuck mean and the stuck
    rate with its Wilson interval.

    ``per_robot`` holds arrays with leading axes (2, robots); robots that failed
    numerically (``failure`` != 0) are left out. ``everything``: the same arrays over
    the whole comparison (axes (2, ...), e.g. every map), whose stuck robots give the
    stand-ins for stuck robots in the means' intervals, else ``fallbacks`` (per metric,
    `stand_ins`) where none got stuck; by default ``per_robot`` itself. With ``few``
    (a handful of MobileSim runs) the means' intervals are `stuck_aware_ratio_t`'s, the
    stuck rates partly pooled over ``everything``, the never-stuck ones
    `paired_ratio_t`'s, and the medians' ratio has none.
    """
    failed, stuck = usable(per_robot)
    everything = per_robot if everything is None else everything
    all_failed, all_stuck = usable(everything)
    fallbacks = fallbacks or {}
    pooled = tuple(all_stuck[g] if all_failed is None else all_stuck[g][~all_failed[g]]
                   for g in range(2))  # each side's stuck flags over everything
    out: dict = {"labels": list(labels), "ratios": {}}
    for g, label in enumerate(labels):
        keep = slice(None) if failed is None else ~failed[g]
        out[label] = {"stuck_rate": stuck_rate(stuck[g][keep]), "robust": {}}
    for name in registry.PAIRED:
        if name not in per_robot:
            continue
        values = without_failed(per_robot[name], failed)
        a, b = values
        for g, label in enumerate(labels):
            out[label]["robust"][name] = robust(values[g], stuck[g])
        wedged = wedged_values(without_failed(everything[name], all_failed), all_stuck,
                               fallbacks.get(name), registry.lower_is_worse(name))
        if few:
            out["ratios"][name] = {
                "mean": stuck_aware_ratio_t(a, b, stuck[0], stuck[1], wedged, pooled,
                                            seed=seed),
                "median": median_ratio(a, b),
                "moving_mean": paired_ratio_t(without_stuck(a, stuck[0]),
                                              without_stuck(b, stuck[1]))}
        else:
            out["ratios"][name] = ratio_row(a, b, stuck[0], stuck[1], wedged, count, seed)
    return out


def single_summary(per_robot: dict, everything: dict | None = None,
                   count: int = RESAMPLES, seed: int = SEED) -> dict:
    """One gain set on one map's robots (arrays with a leading robot axis): per paired
    metric, the mean with its 95 % interval (`mean_interval`, the stuck robots' stand-in
    from ``everything``, the same arrays over every map, where given), the median and
    the never-stuck mean; the stuck rate with its Wilson interval. Failed robots left
    out."""
    failed = np.asarray(per_robot["failure"]) != 0
    stuck = np.asarray(per_robot["stuck"], bool)[~failed]
    everything = per_robot if everything is None else everything
    all_failed, all_stuck = usable(everything)
    out: dict = {"stuck_rate": stuck_rate(stuck), "intervals": {}, "robust": {}}
    for name in registry.PAIRED:
        values = np.asarray(per_robot[name], np.float64)[~failed]
        wedged = wedged_values(without_failed(everything[name], all_failed), all_stuck,
                               lower_is_worse=registry.lower_is_worse(name))
        out["intervals"][name] = mean_interval(values, stuck, wedged, count, seed)
        out["robust"][name] = robust(values, stuck)
    return out
