"""Every per-robot metric a table, the objective or a comparison names, in one place: its
name (the key of the per-robot results), unit, label, which way is worse, and the
reports it takes part in. Each group below is read off this table, in its order."""

from __future__ import annotations

import dataclasses


@dataclasses.dataclass(frozen=True)
class Metric:
    """One per-robot metric (`mjxbot.metrics.accumulate` defines how it is computed)."""

    name: str
    label: str  # how tables name it
    column: str  # its header in eval's narrow columns
    unit: str
    worse: str  # "higher" or "lower": which way a value is worse
    digits: int  # decimals shown
    error: bool = False  # a wall-follow error the objective may minimise
    paired: bool = False  # its ratio between two gain sets is reported
    summarized: bool = True  # summed up per map (`mjxbot.metrics.summarize`)
    in_eval_table: bool = False  # a column of eval's table
    compared: bool = False  # set beside MobileSim's runs (`mjxbot.mobilesim.compare`)
    flag: bool = False  # 0 or 1 per robot: summed up as a count or a rate

    def __post_init__(self):
        if self.worse not in ("higher", "lower"):
            raise ValueError(f"{self.name}: worse must be 'higher' or 'lower'")


METRICS = (
    Metric("rmse_mm", "rmse mm", "rmse mm", "mm", "higher", 1, error=True, paired=True,
           in_eval_table=True, compared=True),
    Metric("settled_rmse_mm", "settled rmse mm", "settled mm", "mm", "higher", 1,
           error=True, paired=True, in_eval_table=True, compared=True),
    Metric("seed_rmse_mm", "report-style rmse mm", "report-st mm", "mm", "higher", 1,
           error=True, paired=True, in_eval_table=True, compared=True),
    Metric("true_rmse_mm", "true rmse mm", "true rmse mm", "mm", "higher", 1, error=True,
           paired=True, in_eval_table=True, compared=True),
    Metric("follow_fraction", "follow fraction", "follow frac", "share of cycles", "lower",
           3, paired=True, in_eval_table=True, compared=True),
    Metric("collisions", "stalls", "stalls", "stalls (blocked moves)", "higher", 1,
           paired=True, in_eval_table=True),
    Metric("min_clearance_mm", "min clearance mm", "min clear mm", "mm", "lower", 0),
    Metric("stalled_fraction", "stalled fraction", "stalled frac", "share of cycles",
           "higher", 4, paired=True, compared=True),
    Metric("stuck", "stuck", "stuck", "robot stuck (0 or 1)", "higher", 3,
           in_eval_table=True, compared=True, flag=True),
    Metric("trapped", "trapped", "trapped", "robot trapped (0 or 1)", "higher", 3,
           in_eval_table=True, compared=True, flag=True),
)
BY_NAME = {m.name: m for m in METRICS}

ERRORS = tuple(m.name for m in METRICS if m.error)
PAIRED = tuple(m.name for m in METRICS if m.paired)
SUMMARIZED = tuple(m.name for m in METRICS if m.summarized)
EVAL_TABLE = tuple(m.name for m in METRICS if m.in_eval_table)
COMPARED = tuple(m.name for m in METRICS if m.compared)


def get(name: str) -> Metric:
    """The metric ``name``; KeyError naming the known ones."""
    try:
        return BY_NAME[name]
    except KeyError:
        raise KeyError(f"unknown metric '{name}' (known: {', '.join(BY_NAME)})") from None


def label(name: str) -> str:
    """How tables name ``name`` (its own name where it is no registered metric)."""
    return BY_NAME[name].label if name in BY_NAME else name


def is_flag(name: str) -> bool:
    """Whether ``name`` is a registered 0-or-1 metric (counted, not averaged)."""
    return name in BY_NAME and BY_NAME[name].flag


def lower_is_worse(name: str) -> bool:
    """Whether the smallest value of ``name`` is its worst (a stuck robot's follow
    fraction, its clearance)."""
    return name in BY_NAME and BY_NAME[name].worse == "lower"
