"""Per-robot metrics: what they are (`registry`), how a robot accumulates them cycle by
cycle on the device (`accumulate`), and their summaries over robots (`summary`)."""

from mjxbot.metrics.accumulate import (
    EPISODE_MIN_CYCLES,
    EPISODE_MIN_S,
    FAILURES,
    FLUNG_SPEED_M_S,
    FLUNG_TURN_RAD_S,
    INSIDE_WALL_M,
    RELEASE_MM,
    SETTLE_CYCLES,
    SETTLE_S,
    STILL_DEG,
    STILL_MM,
    STUCK_CYCLES,
    STUCK_S,
    TRAP_RADIUS_MM,
    TRAPPED_CYCLES,
    TRAPPED_S,
    Accumulator,
    CycleRecord,
    account_contact,
    finalize,
    init,
    over_cycles,
    update,
)
from mjxbot.metrics.registry import METRICS, Metric
from mjxbot.metrics.summary import failure_report, summarize

__all__ = ["EPISODE_MIN_CYCLES", "EPISODE_MIN_S", "FAILURES", "FLUNG_SPEED_M_S",
           "FLUNG_TURN_RAD_S", "INSIDE_WALL_M", "METRICS", "RELEASE_MM", "SETTLE_CYCLES",
           "SETTLE_S", "STILL_DEG", "STILL_MM", "STUCK_CYCLES", "STUCK_S",
           "TRAPPED_CYCLES", "TRAPPED_S", "TRAP_RADIUS_MM", "Accumulator", "CycleRecord",
           "Metric", "account_contact", "failure_report", "finalize", "init",
           "over_cycles", "summarize", "update"]
