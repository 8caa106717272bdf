"""``mjxbot bench``: throughput against robots for each engine, beside the baselines,
the settings' variants and MobileSim's own throughput; JSON and a figure."""

from __future__ import annotations

import argparse
import dataclasses

from mjxbot import bench, config, files, provenance, sim, world
from mjxbot.cli import common, options, plots
from mjxbot.cli.flags import EXIT_OK, describe
from mjxbot.errors import InputError
from mjxbot.robot import models
from mjxbot.sim import engines

EXAMPLES = """examples:
  mjxbot bench --json bench.json --plot bench.png          # sizes chosen by the device
  mjxbot bench --robots 1,64,4096,65536 --variants --json bench.json"""


def add_parser(sub) -> None:
    p = options.command(
        sub, "bench", "throughput against robots, variants, and the C MuJoCo baseline",
        "Measure the full pipeline (sonar, FSM, motion, contacts, metrics) in "
        "robot-cycles/s for several batch sizes and each engine, compile time apart, "
        "beside the baselines: MuJoCo's contact check alone for one robot on one core and "
        "for the batch on all cores, and one robot through the replay.", EXAMPLES)
    p.add_argument("--robots", help="comma-separated batch sizes (default: by device)")
    p.add_argument("--engine", choices=("auto", "mjx", "mujoco", "both"), default="both",
                   help="who computes the contacts (default both, side by side)")
    p.add_argument("--maps", default=options.DEFAULT_MAPS,
                   help="maps the robots are spread over (default: the built-in three)")
    options.add_map_loading(p)
    options.add_robot(p)
    p.add_argument("--seconds", type=options.positive_float, default=10.0,
                   help="simulated seconds per timed run (default 10)")
    p.add_argument("--repeats", type=options.positive_int, default=2,
                   help="timed runs per size, best kept (default 2)")
    p.add_argument("--baseline-seconds", type=options.non_negative_float, default=60.0,
                   help="simulated seconds of each baseline (0: skip them)")
    p.add_argument("--variants", action="store_true",
                   help="also measure each setting's variant side by side")
    p.add_argument("--variant-robots", type=options.positive_int,
                   help="batch size for the variants (default: 512 CPU, 32768 GPU)")
    p.add_argument("--mobilesim-robots", default="16,32,64,96,128",
                   help="MobileSim's own throughput, where ARIA and MobileSim are here: "
                        "these counts of robots run at once (one MobileSim each, the "
                        "report's controller), in order, until one loses real time "
                        "(default 16,32,64,96,128; 0: skip)")
    p.add_argument("--mobilesim-seconds", type=options.positive_float, default=30.0,
                   help="real seconds each MobileSim batch runs (default 30)")
    options.add_toolchain(p, "for the MobileSim baseline")
    p.add_argument("--json", metavar="PATH", type=options.output_file,
                   help="write all numbers as JSON")
    p.add_argument("--plot", metavar="PATH.png", type=options.output_file,
                   help="plot throughput against robots")
    options.add_physics(p)


def _int_list(text: str, flag: str) -> list[int]:
    try:
        values = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise InputError(f"{flag} '{text}' must be whole numbers separated by commas"
                         ) from None
    if not values or min(values) < 1 or max(values) > options.MAX_COUNT:
        raise InputError(f"{flag} '{text}' must list robot counts of 1 to {options.MAX_COUNT}")
    return values


def _line(label: str, row: dict) -> str:
    if "robot_cycles_per_s" not in row:
        return f"  {label:<34} failed: {row.get('error')}"
    note = (f"  ({row['failed_robots']} of {row['robots']} robots failed)"
            if row.get("failed_robots") else "")
    return f"  {label:<34}{row['robot_cycles_per_s']:>14.3g} robot-cycles/s{note}"


def run(args: argparse.Namespace) -> int:
    import jax

    backend = "cpu" if jax.default_backend() == "cpu" else "gpu"
    sizes = _int_list(args.robots or bench.ROBOTS[backend], "--robots")
    engine_names = ["mjx", "mujoco"] if args.engine == "both" else [
        engines.resolve(args.engine)]
    robot = common.robot(args)
    loaded = world.load_maps(args.maps, 0, robot, common.map_options(args))
    cfg = sim.SimConfig(physics=common.physics_config(args), robot=robot)
    cycles = config.cycles(args.seconds)
    if args.baseline_seconds:  # every flag checked before the first measurement
        config.cycles(args.baseline_seconds, "baseline_seconds")
    if args.mobilesim_robots.strip() != "0":
        _int_list(args.mobilesim_robots, "--mobilesim-robots")
    result = {**provenance.stamp(), "command": args.command_line,
              "settings": {"robot": models.spec_of(robot), "maps": [m.name for m in loaded],
                           "seconds_per_run": args.seconds, "repeats": args.repeats,
                           "engines": engine_names,
                           "physics": dataclasses.asdict(cfg.physics)}}
    slots = cfg.physics.contact_slots
    print(f"bench: full pipeline, {robot.name}, on {result['device']}, {args.seconds:g} s "
          f"per run, best of {args.repeats}, {slots} contact slot{'s' * (slots != 1)}", flush=True)
    result["sweep"] = sweep = _sweep(loaded, sizes, engine_names, cfg, cycles, args.repeats)
    if args.baseline_seconds:
        result["baselines"] = _baselines(args, max(sizes))
    if args.variants:
        n = args.variant_robots or bench.VARIANT_ROBOTS[backend]
        result["variants"] = _variants(args, loaded, n, cfg, cycles, engine_names[0])
    if args.mobilesim_robots.strip() != "0":
        result["mobilesim"] = _mobilesim_baseline(args, sweep)
    if args.json:
        files.write_json_atomic(args.json, result)
        print(f"wrote {args.json}")
    if args.plot:
        plots.throughput(args.plot, sweep, result.get("baselines", []),
                         f"mjxbot full pipeline on {result['device']}")
        print(f"wrote {args.plot}")
    return EXIT_OK


def _sweep(loaded, sizes, engine_names, cfg, cycles, repeats) -> list[dict]:
    """Each engine at each batch size, until one runs out of memory."""
    print(f"{'engine':>8}{'robots':>8}{'robot-cycles/s':>16}{'sim s/s':>12}"
          f"{'compile s':>11}{'KiB/robot':>11}", flush=True)
    sweep = []
    for name in engine_names:
        for n in sizes:
            try:
                row = bench.measure(loaded, n, cfg, cycles, repeats, name)
            except Exception as err:  # out of device memory ends the sweep, reported
                if "RESOURCE_EXHAUSTED" not in str(err) and "out of memory" not in str(err):
                    raise
                sweep.append({"engine": name, "robots": n, "error": "out of memory"})
                print(f"{name:>8}{n:>8}  out of memory: the largest batch is below this",
                      flush=True)
                break
            sweep.append(row)
            kib = row.get("bytes_per_robot", float("nan")) / 1024
            print(f"{name:>8}{n:>8}{row['robot_cycles_per_s']:>16.3g}"
                  f"{row['sim_seconds_per_s']:>12.3g}{row['compile_s']:>11.1f}{kib:>11.1f}",
                  flush=True)
    return sweep


def _baselines(args: argparse.Namespace, largest: int) -> list[dict]:
    """MuJoCo's contact check alone (one robot on one core; the batch on all cores) and
    one robot through the replay, in the same run."""
    base_cycles = config.cycles(args.baseline_seconds, "baseline_seconds")
    robot = args.robot or models.DEFAULT
    baselines = [bench.on_one_core("physics_one_core", base_cycles, robot),
                 bench.physics_batch(largest, max(1, base_cycles // 10), robot),
                 bench.on_one_core("replay_one_robot", args.maps, base_cycles, robot)]
    print("baselines (same run):", flush=True)
    for row in baselines:
        print(_line(f"{row['baseline']} ({row['robots']})", row), flush=True)
    return baselines


def _variants(args, loaded, n, cfg, cycles, engine) -> list[dict]:
    """Each setting's variant beside the default, side by side."""
    print(f"variants at {n} robots, {engine} engine (ratio to default, this run):",
          flush=True)
    rows = []
    for row in bench.variants(loaded, [s.strip() for s in args.maps.split(",")], n, cfg,
                              cycles, args.repeats, engine):
        rows.append(row)
        if "ratio" in row:
            print(f"{_line(row['variant'], row)}  {row['ratio']:>5.2f}x  "
                  f"(expected: {row['expected']})", flush=True)
        else:
            print(_line(row["variant"], row), flush=True)
    return rows


def _mobilesim_baseline(args: argparse.Namespace, sweep: list[dict]) -> dict:
    """MobileSim's own throughput here (`mjxbot.mobilesim.throughput`), printed beside
    the best of the sweep; where ARIA or MobileSim is missing, one line says so."""
    from mjxbot.mobilesim import throughput, tools

    counts = _int_list(args.mobilesim_robots, "--mobilesim-robots")
    try:
        toolchain = tools.find(args.aria, args.mobilesim)
    except InputError as err:  # no ARIA or MobileSim here: the rest of the bench stands
        print(f"MobileSim baseline: not measured ({describe(err, args)})", flush=True)
        return {"measured": False, "why": describe(err, args)}
    print(f"MobileSim baseline: {', '.join(map(str, counts))} robots at once, "
          f"{args.mobilesim_seconds:g} s each, until real time is lost:", flush=True)
    out = throughput.sweep(toolchain, counts, args.mobilesim_seconds)
    for row in out["rows"]:
        print(f"  {row['robots']:>4} robots: slowest at {100 * row['pace_min']:.1f} % of real "
              f"time, {row['robot_cycles_per_s']:.3g} robot-cycles/s"
              + ("" if row["real_time"] else "  (real time lost)")
              + (f", {row['failed_runs']} run(s) failed" if row["failed_runs"] else ""),
              flush=True)
    best = max((row for row in sweep if "robot_cycles_per_s" in row),
               key=lambda row: row["robot_cycles_per_s"], default=None)
    if out["real_time_robots"] and best is not None:
        out["mjxbot_ratio"] = best["robot_cycles_per_s"] / out["robot_cycles_per_s"]
        print(f"  MobileSim keeps {out['real_time_robots']} robots in real time here"
              + (" (the largest count tried)" if out["limited"] else "")
              + f": {out['robot_cycles_per_s']:.3g} robot-cycles/s; mjxbot's best above "
              f"({best['engine']}, {best['robots']} robots) is {out['mjxbot_ratio']:.0f} x "
              "MobileSim on the same machine", flush=True)
    return {"measured": True, **out}
