#!/usr/bin/env python3
"""Search schedules side by side: fixed episodes against rungs (short episodes to
explore, long ones to decide), as the default CPU tune runs them, per second of search.

A schedule is `mjxbot tune --rungs`, e.g. ``10x8,30x8``: 8 generations of 10 s episodes,
then 8 of 30 s (``30x16`` is the default tune's). Episode length is a traced input of the
rollout, so a schedule never recompiles. Each schedule searches from each seed with the
default settings otherwise (ES, 16 candidates, 3 maps x 4 robots); then every gain set found, and
the seed gains, run on the same fresh held-out robots (600 s), and each gets its
objective's ratio to the seed gains', with its stuck-aware 95 % interval.

    python scripts/compare_rungs.py --schedules "30x16;10x8,30x8;10x10,30x4,60x2;15x16" \\
        --seeds 0,1,2,3,4 --heldout-robots 96 --json rungs.json

Search times leave out the compilation (a warm-up generation runs first), so they
compare the schedules, not the first one's compile.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from mjxbot.tuning import objective as scoring
from mjxbot.tuning import settings as tune_settings
from mjxbot.tuning.tune import Tuner

from mjxbot import config, files, provenance, sim
from mjxbot.cli import tables
from mjxbot.controllers import SEED_GAINS
from mjxbot.sim import evaluate
from mjxbot.world import load_maps

HELDOUT_SEED = 987_654


def search(rungs: str, seed: int, maps) -> tuple[dict, float]:
    """The gains the default tune with these rungs finds from ``seed`` and the search's
    wall time (s); nothing is written (no checkpoint)."""
    settings = tune_settings.from_given({"seed": seed, "rungs": rungs}, "cpu")
    tuner = Tuner(settings, maps, Path("unused.checkpoint.json"), "compare_rungs",
                  {"out": "", "plot": ""})
    began = time.perf_counter()
    for index in range(settings.generations):
        tuner.history.append(tuner.generation(index))
    return tuner.tuned_gains(), time.perf_counter() - began


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--schedules", default="30x16;10x8,30x8;10x10,30x4,60x2;15x16",
                        help="';'-separated schedules, the first being today's")
    parser.add_argument("--seeds", default="0,1,2")
    parser.add_argument("--heldout-robots", type=int, default=96, help="per map")
    parser.add_argument("--heldout-seconds", type=float, default=config.REPORT_SECONDS)
    parser.add_argument("--json", help="write the results here")
    args = parser.parse_args(argv)
    schedules = args.schedules.split(";")
    seeds = [int(s) for s in args.seeds.split(",")]
    maps = load_maps(",".join(config.DEFAULT_MAPS), 0, sim.SimConfig().robot)
    first = tune_settings.rung_lengths(schedules[0])[0]
    search(f"{first:g}x1", seeds[0], maps)  # compiles
    found = []
    for text in schedules:
        for seed in seeds:
            gains, wall = search(text, seed, maps)
            found.append({"schedule": text, "seed": seed, "search_s": wall, "gains": gains})
            print(f"{text:>18} seed {seed}: {wall:5.1f} s", flush=True)

    defaults = tune_settings.from_given({}, "cpu")
    evaluator = evaluate.Evaluator(maps, sim.SimConfig(controller="seed", start_mode="free"),
                                   args.heldout_robots)
    per_robot = evaluator.run(evaluate.gain_sets_of([SEED_GAINS] + [f["gains"] for f in found]),
                              args.heldout_seconds, HELDOUT_SEED)
    for i, record in enumerate(found, start=1):
        pair = {k: np.asarray(v)[[0, i]] for k, v in per_robot.items()}
        record["heldout_ratio"] = scoring.ratio_interval(
            pair, defaults.objective, defaults.weights, defaults.relative_error)
        record["heldout_stuck"] = int(np.asarray(per_robot["stuck"])[i].sum())
    print(f"held out: {args.heldout_robots} robots/map x {args.heldout_seconds:g} s, "
          f"objective ratio to the seed gains [95 %]; the seed gains' robots stuck: "
          f"{int(np.asarray(per_robot['stuck'])[0].sum())}")
    for text in schedules:
        rows = [f for f in found if f["schedule"] == text]
        ratios = [r["heldout_ratio"].estimate for r in rows]
        cells = "  ".join(f"{tables.fmt_interval(r['heldout_ratio'])} "
                          f"({r['heldout_stuck']} stuck)" for r in rows)
        print(f"{text:>18}: search {np.median([r['search_s'] for r in rows]):5.1f} s (median); "
              f"ratio mean {np.mean(ratios):.3f}, median {np.median(ratios):.3f}; {cells}")
    if args.json:
        files.write_json_atomic(args.json, {
            "command": " ".join(sys.argv), **provenance.stamp(),
            "heldout": {"robots_per_map": args.heldout_robots,
                        "seconds": args.heldout_seconds, "seed": HELDOUT_SEED},
            "found": found})
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
