"""``mjxbot bench``: the sweep over batch sizes and engines, the baselines and the variants
(`mjxbot.bench`), printed as they are measured; the JSON and the figure."""

from __future__ import annotations

import argparse
import dataclasses

import jax

from mjxbot import bench, config, engines, files, provenance, sim
from mjxbot.cli.common import physics_config
from mjxbot.cli.flags import EXIT_OK, describe
from mjxbot.errors import InputError
from mjxbot.map_specs import load_maps


def _int_list(text: str, flag: str) -> list[int]:
    try:
        values = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise InputError(f"{flag} '{text}' must be whole numbers separated by commas"
                         ) from None
    if not values or min(values) < 1:
        raise InputError(f"{flag} '{text}' must list robot counts of at least 1")
    return values


def _line(label: str, row: dict) -> str:
    if "robot_cycles_per_s" not in row:
        return f"  {label:<34} failed: {row.get('error')}"
    note = (f"  ({row['failed_robots']} of {row['robots']} robots failed)"
            if row.get("failed_robots") else "")
    return f"  {label:<34}{row['robot_cycles_per_s']:>14.3g} robot-cycles/s{note}"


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


def run(args: argparse.Namespace) -> int:
    """``mjxbot bench``: the sweep, the baselines, the variants; JSON and a figure."""
    from mjxbot import plots

    backend = "cpu" if jax.default_backend() == "cpu" else "gpu"
    sizes = _int_list(args.robots or bench.ROBOTS[backend], "--robots")
    engine_names = ["mjx", "mujoco"] if args.engine == "both" else [
        engines.resolve(args.engine)]
    loaded = load_maps(args.maps)
    cfg = sim.SimConfig(physics=physics_config(args))
    cycles = config.cycles(args.seconds)
    result = {**provenance.stamp(), "command": provenance.command_line(),
              "settings": {"maps": [m.name for m in loaded], "seconds_per_run": args.seconds,
                           "repeats": args.repeats, "engines": engine_names,
                           "physics": dataclasses.asdict(cfg.physics)}}
    slots = cfg.physics.contact_slots
    print(f"bench: full pipeline on {result['device']}, {args.seconds:g} s per run, best "
          f"of {args.repeats}, {slots} contact slot{'s' * (slots != 1)}", flush=True)
    print(f"{'engine':>8}{'robots':>8}{'robot-cycles/s':>16}{'sim s/s':>12}"
          f"{'compile s':>11}{'KiB/robot':>11}", flush=True)
    sweep = []
    for name in engine_names:
        for n in sizes:
            try:
                row = bench.measure(loaded, n, cfg, cycles, args.repeats, name)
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
    result["sweep"] = sweep
    if args.baseline_seconds:
        base_cycles = config.cycles(args.baseline_seconds, "baseline_seconds")
        largest = max(sizes)
        result["baselines"] = baselines = [
            bench.on_one_core("physics_one_core", base_cycles),
            bench.physics_batch(largest, max(1, base_cycles // 10)),
            bench.on_one_core("replay_one_robot", args.maps, base_cycles)]
        print("baselines (same run):", flush=True)
        for row in baselines:
            print(_line(f"{row['baseline']} ({row['robots']})", row), flush=True)
    if args.variants:
        n = args.variant_robots or bench.VARIANT_ROBOTS[backend]
        engine = engine_names[0]
        print(f"variants at {n} robots, {engine} engine (ratio to default, this run):",
              flush=True)
        result["variants"] = rows = []
        for row in bench.variants(loaded, [s.strip() for s in args.maps.split(",")], n, cfg,
                                  cycles, args.repeats, engine):
            rows.append(row)
            if "ratio" in row:
                print(f"{_line(row['variant'], row)}  {row['ratio']:>5.2f}x  "
                      f"(expected: {row['expected']})", flush=True)
            else:
                print(_line(row["variant"], row), flush=True)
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
