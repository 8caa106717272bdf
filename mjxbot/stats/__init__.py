"""Uncertainty of batch results and MobileSim checks.

- `interval`: the typed results (`Interval`, `Rate`);
- `bootstrap`: the building blocks (Wilson's interval, the paired bootstrap and its
  small-sample widening, the t interval of a few pairs);
- `stuck`: the stuck-aware method, whose intervals carry the chance of wedged robots;
- `summary`: every paired metric's ratios (two gain sets) or means (one).
"""

from mjxbot.stats.bootstrap import (
    LEVEL,
    RESAMPLES,
    SEED,
    expanded_level,
    paired_ratio,
    paired_ratio_t,
    percentile_interval,
    resamples,
    small_sample_spread,
    stuck_rate,
    wilson,
)
from mjxbot.stats.interval import Interval, Rate, Rerun
from mjxbot.stats.stuck import (
    mean_interval,
    mixture_means,
    rate_uniforms,
    stand_ins,
    stuck_aware_ratio,
    stuck_aware_ratio_t,
    stuck_rates,
    wedged_values,
)
from mjxbot.stats.summary import pair_summary, ratio_row, robust, single_summary

__all__ = ["LEVEL", "RESAMPLES", "SEED", "Interval", "Rate", "Rerun", "expanded_level",
           "mean_interval", "mixture_means", "pair_summary", "paired_ratio",
           "paired_ratio_t", "percentile_interval", "rate_uniforms", "ratio_row", "resamples",
           "robust", "single_summary", "small_sample_spread", "stand_ins",
           "stuck_aware_ratio", "stuck_aware_ratio_t", "stuck_rate", "stuck_rates",
           "wedged_values", "wilson"]
