"""The tuning objective: wall-follow error plus penalties, in mm (lower is better).

For one gain candidate, over all its robots (maps x robots per map, one generation's
seeds):

    J = error + collision + stuck + clearance + coverage + oscillation

- ``error``: mean over maps of the mean over robots of ``rmse_mm``; or of another error
  metric, or a sum of several (``rmse_mm+settled_rmse_mm``): ``rmse_mm`` is dominated by
  the capture from up to 1000 mm, ``settled_rmse_mm`` and ``seed_rmse_mm`` by tracking
  once captured, so a sum weighs the two (robots without a value for a metric are left
  out of its mean). With ``relative``, each map's error in percent of the seed gains';
- ``collision``: ``collision_mm`` per stall (a move a wall blocked; consecutive blocked
  cycles are one), per robot. The default (`Weights` holds every default) makes a touch
  cost more than the whole wall-follow error of the seed gains (about 90 mm), so no gain
  set can buy accuracy with contact;
- ``stuck``: ``stuck_mm`` per robot that stopped moving for `metrics.STUCK_S` or more
  (wedged against a wall, as robots in MobileSim can be for good) or was trapped (stayed
  within `metrics.TRAP_RADIUS_MM` of one place for `metrics.TRAPPED_S`, turning back and
  forth in a corner), per robot (`caught`). For a user either is a failed run, so by
  default one such robot in 12 outweighs any accuracy gained;
- ``clearance``: ``clearance_mm_per_mm`` for every mm a robot came closer than
  `CLEARANCE_REQUIRED_MM` to a wall (the seed's own requirement), averaged over robots;
- ``coverage``: ``coverage_mm_per_percent`` for every percentage point a map's follow
  fraction falls below ``coverage_floor`` times the seed gains' on that map (measured in
  the same batch, on the same seeds), averaged over maps. By default better tracking may
  cost a little coverage (the capture is slower when the robot dives less at the wall),
  but gains that avoid or drop walls, whose rmse is computed over few easy cycles, cannot
  win;
- ``oscillation``: ``oscillation_mm_per_deg_s`` times the RMS heading rate (deg/s). Off
  by default: the RMS error already punishes weaving.

A candidate any of whose robots failed numerically (NaN, flung, inside a wall), or whose
objective is not finite, gets `WORST`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from mjxbot import stats
from mjxbot.metrics import registry

WORST = 1e9
CLEARANCE_REQUIRED_MM = 100.0
ERROR_METRICS = registry.ERRORS  # the wall-follow errors an objective may sum


def error_terms(spec: str) -> list[str]:
    """The metrics of an objective spec such as ``rmse_mm+seed_rmse_mm``."""
    terms = spec.split("+")
    unknown = [t for t in terms if t not in ERROR_METRICS]
    if unknown or not terms:
        raise ValueError(f"objective '{spec}': use one or more of "
                         f"{', '.join(ERROR_METRICS)} joined by '+'")
    return terms


class Weights(NamedTuple):
    """The penalty weights, with the tuning's defaults (the one place they are set)."""

    collision_mm: float = 200.0
    stuck_mm: float = 2000.0
    clearance_mm_per_mm: float = 2.0
    coverage_mm_per_percent: float = 10.0
    coverage_floor: float = 0.9
    oscillation_mm_per_deg_s: float = 0.0


def caught(per_robot: dict) -> np.ndarray:
    """The robots the objective counts as failed runs: stuck or trapped."""
    return np.asarray(per_robot["stuck"], bool) | np.asarray(per_robot["trapped"], bool)


def objective_fields(per_robot: dict, error_metric: str) -> dict[str, np.ndarray]:
    """The per-robot values the objective averages: every error metric of
    ``error_metric``, the follow fraction, stalls, stuck or trapped robots (``stuck``),
    the shortfall below the required clearance and the RMS heading rate (axes as
    ``per_robot``'s)."""
    fields = {name: np.asarray(per_robot[name], np.float64)
              for name in (*error_terms(error_metric), *MEAN_FIELDS)
              if name not in ("clearance_shortfall_mm", "stuck")}
    fields["stuck"] = caught(per_robot).astype(np.float64)
    fields["clearance_shortfall_mm"] = np.maximum(
        0.0, CLEARANCE_REQUIRED_MM - np.asarray(per_robot["min_clearance_mm"], np.float64))
    return fields


def map_means(per_robot: dict, error_metric: str) -> dict[str, np.ndarray]:
    """The per-map means the objective is made of (`objective_fields`), (candidates,
    maps) each: an error metric over the robots that have a value (one that never
    followed has none), the rest over all robots."""
    return {name: _map_mean(values)
            for name, values in objective_fields(per_robot, error_metric).items()}


def _map_mean(values: np.ndarray) -> np.ndarray:
    """(candidates, maps): the mean over the robots (axis 2) with a finite value."""
    finite = np.isfinite(values)
    counts = finite.sum(axis=2)
    return np.where(counts > 0, np.where(finite, values, 0.0).sum(axis=2)
                    / np.maximum(counts, 1), np.nan)


# Fields averaged over all robots of a map (`map_means`) besides the error metrics.
MEAN_FIELDS = ("follow_fraction", "collisions", "stuck", "clearance_shortfall_mm",
               "heading_rate_rms_deg_s")


def objective_terms(means: dict[str, np.ndarray], reference: int, error_metric: str,
                    weights: Weights = Weights(), relative: bool = False
                    ) -> dict[str, np.ndarray]:
    """The objective's terms from `map_means`' per-map means, whose last two axes are
    (candidate, map) (any axes before them are kept, e.g. bootstrap resamples)."""
    errors = [means[metric] for metric in error_terms(error_metric)]
    if relative:
        errors = [100.0 * e / e[..., reference:reference + 1, :] for e in errors]
    follow = means["follow_fraction"]
    shortfall = np.maximum(0.0, weights.coverage_floor * follow[..., reference:reference + 1, :]
                           - follow)
    return {
        "error": sum(e.mean(axis=-1) for e in errors),
        "collision": weights.collision_mm * means["collisions"].mean(axis=-1),
        "stuck": weights.stuck_mm * means["stuck"].mean(axis=-1),
        "clearance": weights.clearance_mm_per_mm
        * means["clearance_shortfall_mm"].mean(axis=-1),
        "coverage": weights.coverage_mm_per_percent * 100.0 * shortfall.mean(axis=-1),
        "oscillation": weights.oscillation_mm_per_deg_s
        * means["heading_rate_rms_deg_s"].mean(axis=-1),
    }


def score(per_robot: dict, reference: int, error_metric: str = "rmse_mm",
          weights: Weights = Weights(), relative: bool = False) -> dict:
    """The objective and its terms for each candidate.

    ``per_robot`` holds arrays with axes (candidate, map, robot, ...); candidate
    ``reference`` is the seed gains, run on the same seeds. With ``relative``, each map's
    error (each metric of ``error_metric``) counts as a percentage of the reference's on
    that map, so every map and metric weighs the same and the seed gains score 100 per
    metric. Returns arrays of shape (candidates,) under ``objective`` and each term's
    name. Every map is taken to hold the same number of robots.
    """
    n = np.asarray(per_robot["failure"]).shape[0]

    def per_candidate(name):
        return np.asarray(per_robot[name], np.float64).reshape(n, -1)

    failed = (per_candidate("failure") != 0).any(axis=1)
    means = map_means(per_robot, error_metric)
    terms = objective_terms(means, reference, error_metric, weights, relative)
    rmse = _map_mean(np.asarray(per_robot["rmse_mm"], np.float64))
    followed = np.isfinite(rmse).sum(axis=1)
    total = sum(terms.values())
    bad = failed | ~np.isfinite(total)
    return {"objective": np.where(bad, WORST, total), "failed": failed,
            "follow_fraction": per_candidate("follow_fraction").mean(axis=1),
            "rmse_mm": np.where(followed > 0, np.nansum(rmse, axis=1)
                                / np.maximum(followed, 1), np.nan),
            "collisions": per_candidate("collisions").sum(axis=1),
            "stuck_robots": caught(per_robot).reshape(n, -1).sum(axis=1), **terms}


def score_inputs(spec: str) -> tuple[str, ...]:
    """The per-robot metrics `score` reads for an objective spec."""
    return tuple(dict.fromkeys(("failure", "follow_fraction", "collisions", "stuck", "trapped",
                                "min_clearance_mm", "heading_rate_rms_deg_s", "rmse_mm",
                                *error_terms(spec))))


def ratio_interval(per_robot: dict, error_metric: str, weights: Weights = Weights(),
                   relative: bool = False, count: int = 1000) -> stats.Interval:
    """The objective of gain set 1 over that of gain set 0 (the reference), both run on
    the same robots, with a 95 % interval that carries the stuck rates' uncertainty.

    Each resample draws robots within each map, jointly for both gain sets, and each gain
    set's stuck rate on the map from the Jeffreys posterior of its stuck count there
    (`mjxbot.stats.stuck_rates`); every per-map mean of the objective is then the mixture
    of its never-stuck robots' mean (its spread widened for a small sample) and its stuck
    robots' at that rate (`mjxbot.stats.mixture_means`), so that stuck robots a small
    sample happens to miss still widen the interval. ``per_robot``: axes
    (2, map, robot)."""
    n_robots = int(np.asarray(per_robot["stuck"])[0].size)
    j = score(per_robot, 0, error_metric, weights, relative)["objective"]
    if not ((j < WORST).all() and j[0] > 0):
        return stats.Interval(None, n=n_robots)
    stuck = caught(per_robot)
    n_maps, n = stuck.shape[1:3]
    idx = [stats.resamples(n, count, stats.SEED + m) for m in range(n_maps)]
    rates = [[stats.stuck_rates(stuck[g, m], stats.rate_uniforms(count, stats.SEED + m, g))
              for m in range(n_maps)] for g in range(2)]
    spread = stats.small_sample_spread(n)
    means = {}
    for name, values in objective_fields(per_robot, error_metric).items():
        # A caught robot's share of "stuck" is 1 by definition, whatever this batch saw.
        stand_in = 1.0 if name == "stuck" else stats.wedged_values(
            values, stuck, lower_is_worse=registry.lower_is_worse(name))
        means[name] = np.stack([np.stack([
            stats.mixture_means(values[g, m], stuck[g, m], idx[m], rates[g][m], stand_in,
                                spread)
            for m in range(n_maps)], axis=-1) for g in range(2)], axis=1)
    total = sum(objective_terms(means, 0, error_metric, weights, relative).values())
    with np.errstate(divide="ignore", invalid="ignore"):
        ratios = total[:, 1] / total[:, 0]
    low, high = stats.percentile_interval(ratios)
    return stats.Interval(float(j[1] / j[0]), low, high, n_robots)
