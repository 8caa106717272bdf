"""MobileSim's runs beside mjxbot's prediction: the same metrics, their spread, and the
differences that exceed what MobileSim's own run-to-run spread allows.

A metric is flagged where |mjxbot - MobileSim| > max(15 % of MobileSim's mean, 1.5 x the
standard deviation of MobileSim's runs, 2 standard errors of the difference of the two
means): the last keeps a mean that a few of mjxbot's robots carry (one robot's 40 s of
recovery among 96 that had none), or one of a few MobileSim runs, from being flagged
where the other side's zero is as likely a draw. Means are over runs (MobileSim) and over robots
(mjxbot) that never got stuck: a stuck run is a failed run, whose errors say nothing about
tracking and would swamp the means; it is counted under ``stuck runs`` instead. There, and
under ``trapped runs``, the question is whether MobileSim's count is a likely draw from
mjxbot's rate:
it is flagged when the count lies outside the central 95 % of the binomial distribution
of that many runs at that rate. Where every run on one side got stuck, both sides' means
are over all runs instead (each row says which, ``over``): a map where everything wedges
still shows how the runs went until then. Standard deviations are sample ones (n - 1).
"""

from __future__ import annotations

import math

import numpy as np

from mjxbot import controllers
from mjxbot.metrics import registry

RELATIVE_TOLERANCE = 0.15
SD_TOLERANCE = 1.5
SE_TOLERANCE = 2.0
COMPARED = (
    *((name, registry.label(name) + (" runs" if registry.is_flag(name) else ""))
      for name in registry.COMPARED),
    *((f"time_{name}_s", f"time {name} s") for name in controllers.STATE_NAMES),
)


def metric_columns(per_run: dict) -> dict[str, np.ndarray]:
    """The compared metrics of a set of runs (or robots): name -> (n,) values."""
    out = {name: np.asarray(per_run[name], np.float64) for name, _ in COMPARED
           if not name.startswith("time_")}
    times = np.asarray(per_run["time_in_state_s"], np.float64)
    times = times.reshape(-1, len(controllers.STATE_NAMES))
    for k, name in enumerate(controllers.STATE_NAMES):
        out[f"time_{name}_s"] = times[:, k]
    return out


def stack_runs(scores: list[dict]) -> dict:
    """Per-run metric dicts as one dict of arrays with a leading run axis."""
    return {k: np.stack([np.asarray(s[k]) for s in scores]) for k in scores[0]}


def statistics(values: np.ndarray) -> dict:
    """Mean, sample standard deviation and count of the finite values."""
    values = np.asarray(values, np.float64)
    values = values[np.isfinite(values)]
    if values.size == 0:
        return {"mean": None, "sd": None, "n": 0}
    sd = float(values.std(ddof=1)) if values.size > 1 else 0.0
    return {"mean": float(values.mean()), "sd": sd, "n": int(values.size)}


def _binomial_tail(k: int, n: int, p: float) -> tuple[float, float]:
    """P(X <= k) and P(X >= k) for X ~ Binomial(n, p)."""
    pmf = [math.comb(n, i) * p**i * (1 - p) ** (n - i) for i in range(n + 1)]
    return sum(pmf[: k + 1]), sum(pmf[k:])


def compare(mobilesim: dict, predicted: dict) -> list[dict]:
    """One row per compared metric: both sides' statistics, the difference, the tolerance
    and whether it is exceeded (``flagged``; None where a side has no value)."""
    ms, mj = metric_columns(mobilesim), metric_columns(predicted)
    moving_ms, moving_mj = ms["stuck"] == 0, mj["stuck"] == 0
    over = "not stuck"
    if not moving_ms.any() or not moving_mj.any():
        moving_ms, moving_mj, over = np.ones_like(moving_ms), np.ones_like(moving_mj), "all"
    rows = []
    for name, label in COMPARED:
        if registry.is_flag(name):
            a, b = statistics(ms[name]), statistics(mj[name])
        else:
            a, b = statistics(ms[name][moving_ms]), statistics(mj[name][moving_mj])
        row = {"metric": name, "label": label, "over": over, "mobilesim": a, "mjxbot": b,
               "difference": None, "tolerance": None, "flagged": None}
        if a["mean"] is not None and b["mean"] is not None:
            difference = b["mean"] - a["mean"]
            if registry.is_flag(name):
                n = a["n"]
                low, high = _binomial_tail(round(a["mean"] * n), n, b["mean"])
                flagged = min(low, high) < 0.025
                row.update(difference=difference, tolerance=None,
                           p_count=min(low, high), flagged=bool(flagged))
            else:
                se = math.sqrt(a["sd"] ** 2 / a["n"] + b["sd"] ** 2 / b["n"])
                tolerance = max(RELATIVE_TOLERANCE * abs(a["mean"]), SD_TOLERANCE * a["sd"],
                                SE_TOLERANCE * se)
                row.update(difference=difference, tolerance=tolerance,
                           flagged=bool(abs(difference) > tolerance))
        rows.append(row)
    return rows
