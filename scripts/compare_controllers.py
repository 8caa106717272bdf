#!/usr/bin/env python3
"""Controllers side by side: each entry (a gains file, or CONTROLLER:seed|defaults) on the
same maps, robots, starts and random draws, with every ratio to the first entry paired
over the robots (95 % bootstrap intervals; of the means over all robots and over those
never stuck) and each entry's stuck and trapped rates (Wilson intervals).

    python scripts/compare_controllers.py --maps map1,map2,map3 --robots 64 --seconds 600 \\
        seed:seed results/seed-controller.json results/robust-controller.json --json out.json

``--robot NAME`` runs another robot model (every entry on it, whatever robot its gains
file names).

``fixed:results/seed-controller.json`` runs a gains file on another controller with the
same parameters. The first entry is the baseline (by default the report's controller
with its gains). Entries of one controller run in one batch; each controller compiles
once.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from mjxbot import config, controllers, files, gains, provenance, sim, stats
from mjxbot.cli import tables
from mjxbot.robot import models
from mjxbot.robot.model import RobotModel
from mjxbot.sim import evaluate
from mjxbot.world import load_maps

METRICS = ("rmse_mm", "settled_rmse_mm", "seed_rmse_mm", "true_rmse_mm", "follow_fraction",
           "stalled_fraction")
LABELS = {"rmse_mm": "rmse", "settled_rmse_mm": "settled", "seed_rmse_mm": "report-style",
          "true_rmse_mm": "true rmse", "follow_fraction": "follow",
          "stalled_fraction": "stalled"}


def resolve(entry: str) -> tuple[str, gains.GainsFile]:
    """``CONTROLLER:seed|defaults|FILE`` (a gains file run on another controller with the
    same parameters, e.g. ``fixed:results/seed-controller.json``) or a gains file;
    (label, gains)."""
    name, sep, spec = entry.partition(":")
    if not (sep and name in controllers.names()):
        return entry, gains.load(entry)
    chosen = gains.resolve(spec, name)
    gains.check_controller(chosen, name, spec)
    return entry, chosen._replace(controller=name)


def evaluate_all(entries, loaded, robots: int, seconds: float, seed: int,
                 robot: RobotModel) -> list[dict]:
    """Per entry: per-robot metrics with axes (map, robot), on the same seeds."""
    out: list[dict | None] = [None] * len(entries)
    by_controller: dict[str, list[int]] = {}
    for k, (_, chosen) in enumerate(entries):
        by_controller.setdefault(chosen.controller, []).append(k)
    for name, indices in by_controller.items():
        evaluator = evaluate.Evaluator(loaded, sim.SimConfig(controller=name, robot=robot),
                                       robots)
        result = evaluator.run(evaluate.gain_sets_of([entries[k][1].gains for k in indices]),
                               seconds, seed)
        for g, k in enumerate(indices):
            out[k] = {key: v[g] for key, v in result.items()}
    return out


def summarize(entries, loaded, results: list[dict]) -> dict:
    base = results[0]
    maps = {}
    for i, m in enumerate(loaded):
        rows = []
        for (label, chosen), res in zip(entries, results):
            row = {"entry": label, "controller": chosen.controller,
                   "stuck": stats.stuck_rate(res["stuck"][i]),
                   "trapped": stats.stuck_rate(res["trapped"][i]),
                   "failed": int(np.count_nonzero(res["failure"][i])),
                   "metrics": {}}
            for name in METRICS:
                values = np.asarray(res[name][i], np.float64)
                wedged = stats.wedged_values(np.stack([base[name], res[name]]),
                                             np.stack([base["stuck"], res["stuck"]]))
                row["metrics"][name] = {
                    **stats.robust(values, res["stuck"][i]),
                    "ratio": stats.ratio_row(base[name][i], values, base["stuck"][i],
                                             res["stuck"][i], wedged)}
            rows.append(row)
        maps[m.name] = rows
    return maps


def print_table(maps: dict, robots: int, seconds: float) -> None:
    print(f"{robots} robots per map, {seconds:g} s, the same starts and draws for every "
          "entry; ratio of the means to the first entry's [95 %], and of the means over "
          "the robots never stuck; paired bootstrap over robots")
    for name, rows in maps.items():
        print(f"{name}")
        for row in rows:
            cells = "  ".join(
                f"{LABELS[k]} {v['mean']:.3g} ({tables.fmt_interval(v['ratio']['mean'])}; "
                f"never stuck {tables.fmt_interval(v['ratio']['moving_mean'])})"
                if v["mean"] is not None else f"{LABELS[k]} -"
                for k, v in row["metrics"].items())
            print(f"  {row['entry']}: stuck {tables.fmt_rate(row['stuck'])}, trapped "
                  f"{tables.fmt_rate(row['trapped'])}, failed "
                  f"{row['failed']}; {cells}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("entries", nargs="+", metavar="ENTRY",
                        help="a gains file, or CONTROLLER:seed|defaults|FILE")
    parser.add_argument("--maps", default=",".join(config.DEFAULT_MAPS))
    parser.add_argument("--robots", type=int, default=64)
    parser.add_argument("--seconds", type=float, default=600.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--robot", default=models.DEFAULT)
    parser.add_argument("--json", metavar="PATH")
    args = parser.parse_args(argv)
    try:
        entries = [resolve(e) for e in args.entries]
        robot = models.get(args.robot)
        loaded = load_maps(args.maps, args.seed, robot)
    except gains.InputError as err:
        sys.stderr.write(f"compare_controllers: {err}\n")
        return 2
    results = evaluate_all(entries, loaded, args.robots, args.seconds, args.seed, robot)
    maps = summarize(entries, loaded, results)
    print_table(maps, args.robots, args.seconds)
    if args.json:
        files.write_json_atomic(args.json, {
            **provenance.stamp(), "command": provenance.command_line(
                "python scripts/compare_controllers.py", sys.argv[1:]),
            "settings": {"robot": args.robot, "maps": args.maps, "robots": args.robots,
                         "seconds": args.seconds,
                         "seed": args.seed, "entries": args.entries},
            "maps": maps})
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
