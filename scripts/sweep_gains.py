#!/usr/bin/env python3
"""Evaluate a grid of gains in one batch and rank them against the seed gains, per map.

Every candidate meets the same start poses and controller draws as the seed gains (the
batch shares keys across gain sets), so the ratios are paired comparisons. A candidate
passes a map when, on that map and relative to the seed gains, its settled and
report-style RMSE are at most ``--settled`` and ``--report`` times, its rmse at most
``--rmse`` times, its follow fraction at least ``--follow`` times, and no robot got
stuck. The ranking is the sweep's own: the three error ratios (rmse, settled,
report-style) to the seed gains', each over the robots that never got stuck, summed over
metrics and maps (the seed gains score 3 per map). Beside it stands the tune's default
objective (`tuning.objective.score`), which averages its errors over every robot with a
value, stuck or not, and charges each stuck robot a penalty; ``--rank tune`` ranks by
it. ``--out`` writes the best candidate as a gains file. ``--include FILE`` adds the
gains of a gains file (a tune's answer, say) to the same batch and says how far it lies
from the best of the grid by either measure.

    python scripts/sweep_gains.py --robots 32 --seconds 600 --json sweep.json --out gains.json
    python scripts/sweep_gains.py --include results/seed-controller.json --i '' --clamp '' \
        --json grid.json

On a GPU the whole default grid (about 400 gain sets x 3 maps x 32 robots) is one
batch; on a CPU use fewer robots or a smaller grid (``--p 0.1,0.2 --d 2``).
"""

from __future__ import annotations

import argparse
import itertools
import sys
import time

import numpy as np
from mjxbot.tuning import objective, settings

from mjxbot import config, controllers, files, gains, provenance, sim
from mjxbot.errors import InputError
from mjxbot.robot import models
from mjxbot.sim import evaluate
from mjxbot.world import load_maps

ERRORS = ("rmse_mm", "settled_rmse_mm", "seed_rmse_mm")


def _floats(text: str) -> list[float]:
    return [float(v) for v in text.split(",") if v.strip()]


def candidates(p: list[float], d: list[float], i: list[float], clamp: list[float]
               ) -> list[controllers.Params]:
    """The seed gains first, then every P x D x (I, clamp) combination (I = 0 once)."""
    integral = [(0.0, 0.0)] + [(gi, c) for gi in i if gi > 0 for c in clamp]
    out = [controllers.SEED_GAINS]
    for gp, gd, (gi, c) in itertools.product(p, d, integral):
        out.append({"p": gp, "i": gi, "d": gd, "i_min": 0.0 - c, "i_max": c})  # no -0.0
    return out


def map_summary(per_robot: dict, g: int, k: int) -> dict:
    """Candidate ``g`` on map ``k``: means over robots (NaN-free), the same over the robots
    that never got stuck (``moving``), and the stuck share."""
    stuck = np.asarray(per_robot["stuck"][g, k], bool)

    def mean(name, keep):
        values = np.asarray(per_robot[name][g, k], np.float64)[keep]
        return float(np.nanmean(values)) if np.isfinite(values).any() else float("nan")

    names = (*ERRORS, "follow_fraction", "stalled_fraction")
    everyone = np.ones_like(stuck)
    return {**{name: mean(name, everyone) for name in names},
            "moving": {name: mean(name, ~stuck) for name in names},
            "stuck": float(np.mean(stuck)),
            "failed": int(np.count_nonzero(per_robot["failure"][g, k]))}


def _ratio(value: float, reference: float) -> float:
    return value / reference if reference else float("nan")


def judge(row: dict, seed: dict, limits: argparse.Namespace) -> dict:
    ratios = {name: _ratio(row[name], seed[name]) for name in (*ERRORS, "follow_fraction")}
    moving = {name: _ratio(row["moving"][name], seed["moving"][name]) for name in ERRORS}
    passes = (ratios["settled_rmse_mm"] <= limits.settled
              and ratios["seed_rmse_mm"] <= limits.report
              and ratios["rmse_mm"] <= limits.rmse
              and ratios["follow_fraction"] >= limits.follow
              and row["stuck"] == 0 and row["failed"] == 0)
    return {"ratios": ratios, "moving_ratios": moving, "passes": bool(passes)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--maps", default=",".join(config.DEFAULT_MAPS))
    parser.add_argument("--robots", type=int, default=32, help="robots per map")
    parser.add_argument("--seconds", type=float, default=600.0)
    parser.add_argument("--seed", type=int, default=101)
    parser.add_argument("--p", default="0.1,0.14,0.2,0.28,0.4")
    parser.add_argument("--d", default="1,1.4,2,2.8,4")
    parser.add_argument("--i", default="3e-5,1e-4,3e-4,1e-3")
    parser.add_argument("--clamp", default="300,1000,3000,10000")
    parser.add_argument("--engine", default="auto")
    parser.add_argument("--settled", type=float, default=0.25)
    parser.add_argument("--report", type=float, default=0.25)
    parser.add_argument("--rmse", type=float, default=0.8)
    parser.add_argument("--follow", type=float, default=0.95)
    parser.add_argument("--include", action="append", default=[], metavar="FILE",
                        help="a gains file of the seed controller run beside the grid")
    parser.add_argument("--rank", choices=("moving", "tune"), default="moving",
                        help="rank by the sweep's never-stuck ratios or the tune's "
                             "default objective")
    parser.add_argument("--json", required=True)
    parser.add_argument("--out", help="write the best candidate as a gains file")
    args = parser.parse_args(argv)
    maps = load_maps(args.maps, 0, sim.SimConfig().robot)
    candidate_gains = candidates(_floats(args.p), _floats(args.d), _floats(args.i),
                                 _floats(args.clamp))
    try:
        included = [gains.load(path) for path in args.include]
        for path, chosen in zip(args.include, included):
            gains.check_controller(chosen, "seed", path)
    except InputError as err:
        print(f"sweep_gains.py: {err}", file=sys.stderr)
        return 2
    grid_size = len(candidate_gains)
    candidate_gains += [chosen.gains for chosen in included]
    ev = evaluate.Evaluator(maps, sim.SimConfig(), args.robots, args.engine)
    print(f"{len(candidate_gains)} gain sets x {len(maps)} maps x {args.robots} robots x "
          f"{args.seconds:g} s on {provenance.device_description()}", flush=True)
    began = time.perf_counter()
    n = len(candidate_gains) * len(maps) * args.robots

    def progress(done: int, total: int, elapsed: float) -> None:
        print(f"  {done}/{total} cycles, {n * done / max(elapsed, 1e-9):.3g} robot-cycles/s",
              flush=True)

    per_robot = ev.run(evaluate.gain_sets_of(candidate_gains), args.seconds, args.seed,
                       progress)
    # The tune's default objective (seed gains = 300), on the same robots.
    tune_objective = objective.score(per_robot, 0, settings.DEFAULT_OBJECTIVE,
                                     objective.Weights(), relative=True)["objective"]
    rows = []
    for g, gain in enumerate(candidate_gains):
        row = {"gains": {k: float(v) for k, v in gain.items()},
               "source": args.include[g - grid_size] if g >= grid_size else "grid",
               "tune_objective": float(tune_objective[g]), "maps": {}}
        for k, m in enumerate(maps):
            summary = map_summary(per_robot, g, k)
            row["maps"][m.name] = summary | judge(summary, map_summary(per_robot, 0, k), args)
        worst = max(r["ratios"][name] for r in row["maps"].values() for name in ERRORS)
        row["worst_error_ratio"] = worst
        row["objective"] = sum(r["moving_ratios"][name] for r in row["maps"].values()
                               for name in ERRORS)
        if any(r["failed"] for r in row["maps"].values()) or not np.isfinite(
                row["objective"]):
            row["objective"] = float("inf")
        row["passes"] = all(r["passes"] for r in row["maps"].values())
        rows.append(row)
    key = "objective" if args.rank == "moving" else "tune_objective"
    ranked = sorted(rows[1:grid_size], key=lambda r: r[key])
    against = [placement(row, ranked) for row in rows[grid_size:]]
    files.write_json_atomic(args.json, {
        **provenance.stamp(), "command": provenance.command_line(
            "python scripts/sweep_gains.py", sys.argv[1:]),
        "settings": vars(args), "robots_total": n,
        "wall_s": time.perf_counter() - began, "compile_s": ev.compile_s,
        "run_s": ev.run_s, "seed_gains": rows[0], "ranked": ranked,
        "included": against})
    print(f"ran in {ev.run_s:.0f} s (+{ev.compile_s:.0f} s compile); "
          f"{sum(r['passes'] for r in ranked)} of {len(ranked)} pass on every map")
    for r in ranked[:15] + [a["row"] for a in against]:
        g = r["gains"]
        cells = "  ".join(
            f"{name}: r{v['ratios']['rmse_mm']:.2f} s{v['ratios']['settled_rmse_mm']:.2f} "
            f"e{v['ratios']['seed_rmse_mm']:.2f} f{v['ratios']['follow_fraction']:.2f} "
            f"st{v['stuck']:.2f}" for name, v in r["maps"].items())
        print(f"P={g['p']:<5.4g} I={g['i']:<6.2g} D={g['d']:<5.4g} clamp={g['i_max']:<6g} "
              f"objective {r['objective']:.2f} tune {r['tune_objective']:.1f} "
              f"{'PASS' if r['passes'] else '    '}  {cells}  {r['source']}")
    for a in against:
        print(f"{a['row']['source']}: "
              + "; ".join(f"{what} {v['value']:.3f} against the grid's best {v['best']:.3f} "
                          f"({100 * (v['value'] / v['best'] - 1):+.1f} %)"
                          for what, v in a["measures"].items()))
    if args.out:
        write_best(args.out, ranked[0], rows[0], vars(args), key)
        print(f"wrote {args.out}: the best by the "
              f"{'ranking' if key == 'objective' else 'tune objective'}")
    return 0


def placement(row: dict, grid: list[dict]) -> dict:
    """An included gain set against the grid: by each measure, its value and the best of
    the grid."""
    measures = {}
    for what, key in (("never-stuck error ratios", "objective"),
                      ("tune objective", "tune_objective")):
        best = min(r[key] for r in grid)
        measures[what] = {"value": row[key], "best": best}
    return {"row": row, "measures": measures}


RANKINGS = {"objective": "sum over maps of rmse, settled and report-style rmse in ratio to "
                         "the seed gains', over robots never stuck",
            "tune_objective": "the tune's default objective (seed gains 300)"}


def write_best(path: str, best: dict, seed: dict, settings: dict,
               key: str = "objective") -> None:
    """The best candidate by ``key`` as a gains file, its sweep and its figures recorded."""
    tuning = {"method": "sweep", "settings": settings, "objective": RANKINGS[key],
              "best_objective": best[key], "seed_objective": seed[key]}
    gains.write(path, gains.record(
        best["gains"], "seed", models.DEFAULT, config.CONTROL_PERIOD_MS,
        tuning, {"maps": best["maps"], "seed_gains": seed["maps"]}, provenance.stamp(),
        provenance.command_line("python scripts/sweep_gains.py", sys.argv[1:]), []))


if __name__ == "__main__":
    sys.exit(main())
