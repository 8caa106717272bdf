#!/usr/bin/env python3
"""How often the final comparison's intervals hold: a gains file and the seed gains on many
fresh robots per map, cut into chunks of the comparison's size; for each chunk, each
map, metric and statistic, whether its 95 % interval (as `mjxbot tune` prints it) holds the
ratio over all the robots.

    python scripts/interval_coverage.py results/seed-controller.json --robots 128 \\
        --chunk 8 --seconds 600 --seed 777

A calibrated 95 % interval holds the all-robot ratio in about 95 % of the chunks (less the
all-robot ratio's own noise). The seeds are not the tune's: its generations and final
comparison draw theirs from other streams.

It also checks the intervals the tune printed for this gains file (its ``evaluation``
record): for each map, metric and statistic, and the objective, whether the ratio over
all the fresh robots lies within them.
"""

from __future__ import annotations

import argparse

import numpy as np
from mjxbot.tuning import objective
from mjxbot.tuning.settings import DEFAULT_OBJECTIVE

from mjxbot import config, gains, sim, stats
from mjxbot.cli import tables
from mjxbot.controllers import SEED_GAINS
from mjxbot.sim import evaluate
from mjxbot.world import load_maps

METRICS = ("rmse_mm", "settled_rmse_mm", "seed_rmse_mm")


def per_robot(chosen: gains.GainsFile, loaded, robots: int, seconds: float, seed: int):
    """Per-robot metrics, axes (gain set: seed gains then chosen, map, robot)."""
    cfg = sim.SimConfig(controller=chosen.controller, start_mode="free")
    if chosen.controller == "seed":
        return evaluate.Evaluator(loaded, cfg, robots).run(
            evaluate.gain_sets_of([SEED_GAINS, chosen.gains]), seconds, seed)
    base = evaluate.Evaluator(loaded, cfg._replace(controller="seed"), robots).run(
        evaluate.gain_sets_of([SEED_GAINS]), seconds, seed)
    ours = evaluate.Evaluator(loaded, cfg, robots).run(
        evaluate.gain_sets_of([chosen.gains]), seconds, seed)
    return {k: np.concatenate([base[k], ours[k]]) for k in base}


def all_robot_ratios(data: dict) -> list[dict]:
    """Per map, each metric's ratios over all the robots (`stats.pair_summary`)."""
    return [stats.pair_summary({k: v[:, m] for k, v in data.items()},
                               everything=data)["ratios"]
            for m in range(data["stuck"].shape[1])]


def coverage(data: dict, chunk: int, every_map: list[dict]) -> dict:
    """Per (metric, statistic): chunks whose interval holds the all-robot ratio
    (``every_map``: `all_robot_ratios`), chunks with an interval, and the intervals'
    mean half-width."""
    n_maps, n = data["stuck"].shape[1:3]
    out = {}
    for name in METRICS:
        for m in range(n_maps):
            every = every_map[m][name]
            for c in range(n // chunk):
                chunk_maps = {k: v[:, :, c * chunk:(c + 1) * chunk] for k, v in data.items()}
                part = {k: v[:, m] for k, v in chunk_maps.items()}
                rows = stats.pair_summary(part, everything=chunk_maps)["ratios"][name]
                for statistic, row in rows.items():
                    truth = every[statistic].estimate
                    if row.low is None or truth is None:
                        continue
                    held, total, width = out.get((name, statistic), (0, 0, 0.0))
                    out[name, statistic] = (held + (row.low <= truth <= row.high),
                                            total + 1, width + row.half_width())
    truth = objective.ratio_interval(data, DEFAULT_OBJECTIVE, relative=True, count=0).estimate
    held = total = 0
    width = 0.0
    for c in range(n // chunk):
        part = {k: v[:, :, c * chunk:(c + 1) * chunk] for k, v in data.items()}
        row = objective.ratio_interval(part, DEFAULT_OBJECTIVE, relative=True)
        if row.low is None or truth is None:
            continue
        held, total = held + (row.low <= truth <= row.high), total + 1
        width += row.half_width()
    out["objective (the tune's)", "ratio"] = (held, total, width)
    return out


def printed_held(record: dict, data: dict, map_names: list[str], every_map: list[dict]
                 ) -> list[tuple]:
    """The tune's printed intervals (a gains file's ``evaluation``) against the ratios
    over all of ``data``'s robots (``every_map``: `all_robot_ratios`): (where, printed
    interval, all-robot ratio, held)."""
    out = []
    evaluation = record.get("evaluation") or {}
    for name, every in zip(map_names, every_map):
        printed = evaluation.get("maps", {}).get(name, {}).get("ratios", {})
        for metric in METRICS:
            for statistic, printed_row in printed.get(metric, {}).items():
                row = stats.Interval.from_json(printed_row)
                truth = every[metric][statistic].estimate
                if row.low is None or truth is None:
                    continue
                out.append((f"{name} {metric} {statistic}", row, truth,
                            row.low <= truth <= row.high))
    printed_row = (evaluation.get("objective") or {}).get("ratio")
    truth = objective.ratio_interval(data, DEFAULT_OBJECTIVE, relative=True, count=0).estimate
    row = None if printed_row is None else stats.Interval.from_json(printed_row)
    if row and row.low is not None and truth is not None:
        out.append(("objective (the tune's)", row, truth, row.low <= truth <= row.high))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("gains", help="a gains file (compared with the seed gains)")
    parser.add_argument("--maps", default=",".join(config.DEFAULT_MAPS))
    parser.add_argument("--robots", type=int, default=128, help="robots per map")
    parser.add_argument("--chunk", type=int, default=8, help="robots per map in a chunk")
    parser.add_argument("--seconds", type=float, default=600.0)
    parser.add_argument("--seed", type=int, default=777)
    parser.add_argument("--save", metavar="PATH.npz",
                        help="also write the per-robot results, for --load")
    parser.add_argument("--load", metavar="PATH.npz",
                        help="take the per-robot results from an earlier --save "
                             "instead of simulating (--robots is then theirs)")
    args = parser.parse_args()
    loaded = load_maps(args.maps, 0, sim.SimConfig().robot)
    if args.load:
        with np.load(args.load) as saved:
            data = dict(saved)
        args.robots = data["stuck"].shape[2]
    else:
        data = per_robot(gains.load(args.gains), loaded, args.robots, args.seconds,
                         args.seed)
    if args.save:
        np.savez_compressed(args.save, **{k: np.asarray(v) for k, v in data.items()})
    for m, name in enumerate(loaded):
        print(f"{name.name}: stuck {int(data['stuck'][0, m].sum())} (seed gains) and "
              f"{int(data['stuck'][1, m].sum())} of {args.robots}")
    print(f"chunks of {args.chunk} robots per map; 95 % intervals holding the ratio over "
          f"all {args.robots}:")
    every_map = all_robot_ratios(data)
    for (name, statistic), (held, total, width) in coverage(data, args.chunk,
                                                            every_map).items():
        print(f"  {name:16} {statistic:12} {held:4d} of {total:<4d} "
              f"({100 * held / total:3.0f} %), mean half-width {100 * width / total:.0f} %")
    checks = printed_held(gains.load(args.gains).record, data, [m.name for m in loaded],
                          every_map)
    if checks:
        print(f"the intervals {args.gains} records (its tune's final comparison) against "
              f"the ratios over all {args.robots} robots per map:")
        for where, row, truth, held in checks:
            print(f"  {where:36} {tables.fmt_interval(row):>20}  all: {truth:.2f}"
                  f"{'' if held else '  (outside)'}")
        print(f"  {sum(c[3] for c in checks)} of {len(checks)} hold")


if __name__ == "__main__":
    main()
