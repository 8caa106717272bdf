"""What a user has without mjxbot: how many robots MobileSim keeps in real time here.

Each robot is one MobileSim process with the report's controller (seed gains) connected to
it, as `mjxbot mobilesim` runs them; ``robots`` of them run at once for ``seconds``. The
controller logs each cycle's wall time since its first (``t_ms``), so a run's pace is its
cycles over that time: 10 cycles/s is real time. A batch of robots keeps real time when
every run completes and its slowest run is within `REAL_TIME_SHARE` of 10 cycles/s.
Robot-cycles/s are the cycles of all runs over the wall time the slowest took: for a batch
that keeps real time, about 10 x robots.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from mjxbot import config, gains, maps
from mjxbot.mobilesim import runlog, session, tools
from mjxbot.robot import models

REAL_TIME_SHARE = 0.95  # the slowest run's pace, as a share of real time, still counted
MAP = "map1"


def measure(toolchain: tools.Toolchain, robots: int, seconds: float,
            folder: Path | None = None) -> dict:
    """``robots`` MobileSim robots at once for ``seconds``: their pace and throughput."""
    m = maps.load_map(MAP)
    robot = models.builtin(models.DEFAULT)
    plan = session.Plan(robot=robot, maps=[m], starts=[session.choose_starts(m, robots, 0, robot)],
                        repeats=1,
                        seconds=seconds, chosen=gains.resolve("seed", "seed"),
                        gains_label="seed")
    with tempfile.TemporaryDirectory(prefix="mjxbot-throughput-", dir=folder) as logs:
        began = time.perf_counter()
        _, statuses, _ = session.run_mobilesim(plan, toolchain, Path(logs), reuse=False)
        wall_s = time.perf_counter() - began
        failed = [s.error for s in statuses if s.error is not None]
        paces, cycles = [], 0
        for status in statuses:
            if status.error is not None:
                continue
            t_ms = runlog.load(status.spec.log).columns["t_ms"]
            cycles += len(t_ms)
            paces.append(float((len(t_ms) - 1) / max(t_ms[-1] / 1000.0, 1e-9)
                               / config.cycles(1.0)))
    slowest = min(paces) if paces else 0.0
    span_s = seconds / max(slowest, 1e-9)
    return {"robots": robots, "seconds": seconds, "failed_runs": len(failed),
            "errors": sorted(set(failed))[:3],
            "pace_min": slowest, "pace_median": float(np.median(paces)) if paces else 0.0,
            "real_time": bool(not failed and slowest >= REAL_TIME_SHARE),
            "robot_cycles_per_s": cycles / span_s if paces else 0.0,
            "wall_s": wall_s}


def sweep(toolchain: tools.Toolchain, counts: list[int], seconds: float) -> dict:
    """`measure` for each count of robots, in order, until a batch loses real time; the
    largest batch that kept it is the baseline."""
    rows = []
    for robots in counts:
        rows.append(measure(toolchain, robots, seconds))
        if not rows[-1]["real_time"]:
            break
    kept = [row for row in rows if row["real_time"]]
    best = max(kept, key=lambda row: row["robots"]) if kept else None
    return {"simulator": toolchain.simulator_name, "map": MAP, "controller": "seed",
            "rows": rows, "real_time_robots": best["robots"] if best else 0,
            "robot_cycles_per_s": best["robot_cycles_per_s"] if best else 0.0,
            "limited": bool(kept) and len(kept) == len(rows)}
