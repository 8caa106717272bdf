"""``mjxbot replay``, ``eval``, ``maps`` and ``export``, given their parsed arguments."""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
import warnings
from pathlib import Path

import numpy as np

from mjxbot import (
    aria_header,
    config,
    controllers,
    engines,
    evaluate,
    files,
    gains,
    maps,
    metrics,
    provenance,
    raster,
    stats,
    tables,
    units,
    world,
)
from mjxbot.cli.common import describe_gains, resolve_gains, sim_config
from mjxbot.cli.flags import EXIT_FAILURE, EXIT_OK, name_flags
from mjxbot.errors import InputError
from mjxbot.map_specs import load_maps

OVERFLOW = (f"had more than {world.NEAREST_SOLIDS} solids within the robot's reach; "
            "the exact contact tests took the nearest of them, so a contact may have "
            "been missed")

# --- replay ---------------------------------------------------------------------------------

def _start_pose(spec: str, m: maps.Map) -> np.ndarray | None:
    """SI start pose from ``--start`` (None: draw from free space)."""
    if spec == "free":
        return None
    if "," not in spec:
        try:
            index = int(spec)
        except ValueError:
            raise InputError(f"--start '{spec}' is not an index, 'free' or 'x,y,heading'"
                             ) from None
        if not 0 <= index < len(m.starts):
            raise InputError(f"--start {index}: map '{m.name}' has {len(m.starts)} start "
                             f"pose(s), 0..{len(m.starts) - 1}")
        x, y, th = m.starts[index]
    else:
        try:
            x, y, th = (float(v) for v in spec.split(","))
        except ValueError:
            raise InputError(f"--start '{spec}' must be x,y,heading in mm,mm,deg") from None
        if not all(np.isfinite([x, y, th])):
            raise InputError(f"--start '{spec}' must be finite numbers")
        x0, y0, x1, y1 = m.bounds_mm
        if not (x0 <= x <= x1 and y0 <= y <= y1):
            raise InputError(f"--start {spec} is outside map '{m.name}'")
        if world.start_clearance_mm(m, x, y, th) <= 0:
            raise InputError(f"--start {spec}: the robot would overlap a wall")
    return np.array([units.mm_to_m(x), units.mm_to_m(y), units.deg_to_rad(th)], np.float32)


def run_replay(args: argparse.Namespace) -> int:
    import jax

    from mjxbot import plots
    from mjxbot import replay as replay_lib

    loaded = load_maps(args.map, args.seed)
    if len(loaded) != 1:
        raise InputError(f"--map takes one map; '{args.map}' gives {len(loaded)}")
    (m,) = loaded
    chosen, controller = resolve_gains(args)
    start = _start_pose(args.start, m)
    cfg = sim_config(args, controller, "free")
    cycles = config.cycles(args.seconds)
    # One robot: C MuJoCo unless MJX is asked for (auto means the C engine here).
    engine = "mujoco" if args.engine == "auto" else engines.resolve(args.engine)
    runner = replay_lib.Replay(cfg, m, chosen.gains, args.seed, start, engine=engine)
    on_cycle = _viewer(runner) if args.viewer else None
    began = time.perf_counter()
    result, trace = runner.run(cycles, on_cycle)
    elapsed = time.perf_counter() - began
    result = {k: np.asarray(v).tolist() for k, v in jax.device_get(result).items()}

    print(f"replay: map {m.name}, {controller} controller with "
          f"{describe_gains(chosen.gains, controller)}, "
          f"{args.seconds:g} s, seed {args.seed} ({runner.engine.name} engine, "
          f"{elapsed:.1f} s wall)")
    for name in metrics.METRIC_NAMES:
        print(f"  {name:18s} {_fmt(result[name], 3 if name.endswith('fraction') else 1)}")
    states = ", ".join(f"{s} {t:.1f}" for s, t in zip(controllers.STATE_NAMES,
                                                        result["time_in_state_s"]))
    print(f"  time in state (s)  {states}")
    if result["overflow_cycles"]:
        warnings.warn(f"{result['overflow_cycles']} cycle(s) {OVERFLOW}", stacklevel=1)
    if args.plot:
        title = (f"{m.name}: {controller} controller, {describe_gains(chosen.gains, controller)}, "
                 f"{args.seconds:g} s, seed {args.seed}\nrmse {_fmt(result['rmse_mm'])} mm, "
                 f"follow {result['follow_fraction']:.2f}, "
                 f"collisions {result['collisions']}")
        plots.traversal(args.plot, m, trace.pose, trace.mode, trace.stalled, title)
        print(f"wrote {args.plot}")
    if args.json:
        files.write_json_atomic(args.json, {
            **provenance.stamp(), "command": provenance.command_line(),
            "map": m.name, "map_source": m.source, "controller": controller,
            "gains": chosen.gains, "seconds": args.seconds, "seed": args.seed,
            "engine": runner.engine.name, "metrics": result})
        print(f"wrote {args.json}")
    if result["failure"]:
        sys.stderr.write(f"mjxbot replay: error: the robot failed at "
                         f"{result['failure_time_s']:.1f} s: "
                         f"{metrics.FAILURES[result['failure']]}\n")
        return EXIT_FAILURE
    return EXIT_OK


def _viewer(runner):
    import os

    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise InputError("--viewer needs a display (DISPLAY is not set)")
    import mujoco.viewer

    viewer = mujoco.viewer.launch_passive(runner.model, runner.data)
    clock = {"next": time.perf_counter()}

    def on_cycle(data):
        if not viewer.is_running():
            raise KeyboardInterrupt
        viewer.sync()
        clock["next"] += config.CONTROL_PERIOD_S
        time.sleep(max(0.0, clock["next"] - time.perf_counter()))

    return on_cycle


def _fmt(value, decimals: int = 1) -> str:
    if value is None or (isinstance(value, float) and not np.isfinite(value)):
        return "n/a"
    return f"{value:.{decimals}f}" if isinstance(value, float) else str(value)


# --- eval -----------------------------------------------------------------------------------

def run_eval(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    loaded = load_maps(args.maps, args.seed)
    chosen, controller = resolve_gains(args)
    cfg = sim_config(args, controller, args.starts)
    cycles = config.cycles(args.seconds)
    evaluator = evaluate.Evaluator(loaded, cfg, args.robots, args.engine)
    n = args.robots * len(loaded)
    print(f"eval: {args.robots} robots x {len(loaded)} map(s), {args.seconds:g} s each, "
          f"{controller} controller with {describe_gains(chosen.gains, controller)}, "
          f"seed {args.seed}, "
          f"{evaluator.engine_name} engine on {provenance.device_description()}", flush=True)
    bar = tqdm(total=cycles, unit="cycle", desc="simulating", file=sys.stderr,
               dynamic_ncols=True)

    def progress(done, total, elapsed):
        bar.set_postfix_str(f"{n * done / elapsed:.3g} robot-cycles/s", refresh=False)
        bar.update(done - bar.n)

    per_robot = evaluator.run(evaluate.gain_sets_of([chosen.gains]), args.seconds,
                              args.seed, progress)
    bar.close()
    elapsed = evaluator.run_s
    summaries = {}
    every_map = {k: v[0] for k, v in per_robot.items()}
    for i, m in enumerate(loaded):
        summaries[m.name] = metrics.summarize({k: v[0, i] for k, v in per_robot.items()})
        summaries[m.name] |= stats.single_summary({k: v[i] for k, v in every_map.items()},
                                                  every_map)
    print(tables.eval_table(summaries))
    print(tables.eval_intervals_table(summaries))
    print(f"{n * cycles:.3g} robot-cycles in {elapsed:.1f} s ({n * cycles / elapsed:.3g} "
          f"robot-cycles/s; compile {evaluator.compile_s:.1f} s)")
    failures = metrics.failure_report(per_robot, [m.name for m in loaded],
                                      [describe_gains(chosen.gains, controller)])
    for line in failures:
        sys.stderr.write(f"mjxbot eval: {line}\n")
    overflow = sum(s["overflow_cycles"] for s in summaries.values())
    if overflow:
        warnings.warn(f"{overflow} robot-cycle(s) {OVERFLOW}", stacklevel=1)
    if args.json:
        files.write_json_atomic(args.json, {
            **provenance.stamp(), "command": provenance.command_line(),
            "settings": {"robots_per_map": args.robots, "seconds": args.seconds,
                         "seed": args.seed, "starts": args.starts, "controller": controller,
                         "gains": chosen.gains,
                         "physics": dataclasses.asdict(cfg.physics),
                         "engine": evaluator.engine_name,
                         "sonar_noise_mm": args.sonar_noise_mm},
            "maps": summaries,
            "per_robot": {m.name: {k: np.asarray(v[0, i]).tolist()
                                   for k, v in per_robot.items()}
                          for i, m in enumerate(loaded)},
            "failures": failures,
            "run_s": elapsed, "compile_s": evaluator.compile_s})
        print(f"wrote {args.json}")
    return EXIT_FAILURE if failures else EXIT_OK


# --- maps -----------------------------------------------------------------------------------

def run_maps(args: argparse.Namespace) -> int:
    if args.export:
        from mjxbot import maps_ros

        spec, out = args.export
        (m,) = load_maps(spec)
        if maps_ros.is_ros_map(out):
            yaml_path, pgm_path = maps_ros.write_ros_map(m, out)
            print(f"wrote {yaml_path} and {pgm_path}: {m.name} as a ROS map_server map "
                  f"(its {units.m_to_mm(raster.RES_M):.0f} mm grid)")
        else:
            aria = maps_ros.as_aria_map(m)
            files.write_atomic(out, maps.aria_map_text(aria).encode())
            print(f"wrote {out}: {m.name} as an ARIA map ({len(aria.walls_mm)} lines, "
                  f"{len(aria.points_mm)} points), {len(m.starts)} start(s) as RobotHome")
        if not args.check:
            return EXIT_OK
    names = args.check or maps.builtin_names()
    for spec in names:
        (m,) = load_maps(spec)
        g = world.geometry(m)
        if not args.check:
            x0, y0, x1, y1 = m.bounds_mm
            print(f"{m.name}: {m.description} ({(x1 - x0) / 1000:.1f} m x "
                  f"{(y1 - y0) / 1000:.1f} m, {len(m.starts)} start(s))")
            continue
        info = world.summary(m, g)
        print(name_flags("\n".join(tables.map_description(m, info))))
        if args.plot:
            from mjxbot import plots

            out = Path(args.plot)
            if len(names) > 1:
                out = out.with_name(f"{out.stem}-{m.name}{out.suffix}")
            plots.map_overview(out, m, g.grid.occupied, g.grid.origin, g.grid.res, g.free_mm,
                               f"{m.name}: {info['lines']} lines, {info['points']} points, "
                               f"{info['occupied_cells']} occupied cells of "
                               f"{info['cell_mm']:.0f} mm")
            print(f"wrote {out}")
    return EXIT_OK


# --- export ---------------------------------------------------------------------------------

def run_export(args: argparse.Namespace) -> int:
    chosen = gains.load(args.gains)
    if args.format == "ros2-params":
        from mjxbot import ros2_params

        out = Path(args.out or Path(args.gains).with_suffix(".yaml"))
        files.write_text_atomic(out, ros2_params.ros2_params_text(
            chosen, args.node, Path(args.gains).name))
        print(f"wrote {out}: ROS 2 parameters of node {args.node}")
        return EXIT_OK
    out = Path(args.out or Path(args.gains).with_suffix(".h"))
    aria_header.write_aria_header(out, chosen, Path(args.gains).name)
    print(f"wrote {out}")
    return EXIT_OK


