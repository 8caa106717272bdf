"""Per-robot metrics summed up over robots (NumPy): means and spreads, and the robots
that failed, one line each."""

from __future__ import annotations

import numpy as np

from mjxbot import controllers, units
from mjxbot.metrics import registry
from mjxbot.metrics.accumulate import FAILURES


def summarize(per_robot: dict) -> dict:
    """Mean, spread and count over the healthy robots of each metric (NumPy)."""
    failed = np.asarray(per_robot["failure"]) != 0
    out = {"robots": int(failed.size), "failed_robots": int(failed.sum())}
    for name in registry.SUMMARIZED:
        values = np.asarray(per_robot[name], np.float64)[~failed]
        values = values[np.isfinite(values)]
        out[name] = {
            "mean": float(values.mean()) if values.size else None,
            "std": float(values.std()) if values.size else None,
            "min": float(values.min()) if values.size else None,
            "max": float(values.max()) if values.size else None,
            "n": int(values.size),
        }
    states = np.asarray(per_robot["time_in_state_s"], np.float64)[~failed]
    out["time_in_state_s"] = {
        name: float(states[:, i].mean()) if len(states) else None
        for i, name in enumerate(controllers.STATE_NAMES)}
    out["overflow_cycles"] = int(np.asarray(per_robot["overflow_cycles"]).sum())
    out["left_map_robots"] = int(np.count_nonzero(np.asarray(per_robot["left_map"])))
    return out


def failure_report(per_robot: dict, map_names: list[str], gain_labels: list[str]) -> list[str]:
    """One line per failed robot of a (gain set, map, robot) batch: which, where it
    started (with ``start_pose`` in ``per_robot``), when and why."""
    failure = np.asarray(per_robot["failure"])
    when = np.asarray(per_robot["failure_time_s"])
    starts = per_robot.get("start_pose")
    lines = []
    for g, m, r in zip(*np.nonzero(failure)):
        where = ""
        if starts is not None:
            x, y, th = np.asarray(starts[g, m, r], np.float64)
            where = (f" (from x {units.m_to_mm(x):.0f} mm, y {units.m_to_mm(y):.0f} mm, "
                     f"heading {units.rad_to_deg(th):.1f} deg)")
        lines.append(f"robot {r} on {map_names[m]}{where} with {gain_labels[g]} failed at "
                     f"{when[g, m, r]:.1f} s: {FAILURES[failure[g, m, r]]}")
    return lines
