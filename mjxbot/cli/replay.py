"""``mjxbot replay``: one robot in C MuJoCo with the batch's own controller and model."""

from __future__ import annotations

import argparse
import os
import sys
import textwrap
import time
import warnings

import numpy as np

from mjxbot import config, controllers, files, maps, metrics, provenance, units, world
from mjxbot.cli import common, options, plots
from mjxbot.cli.flags import EXIT_FAILURE, EXIT_OK
from mjxbot.errors import InputError
from mjxbot.metrics import registry
from mjxbot.robot import models
from mjxbot.robot.model import RobotModel
from mjxbot.sim import engines
from mjxbot.sim import replay as replay_lib

EXAMPLES = """example:
  mjxbot replay --map map1 --gains seed --seconds 600 --seed 0 --plot map1.png
  mjxbot replay --map my_lab.map --start free --seed 3 --json run.json"""


def add_parser(sub) -> None:
    p = options.command(
        sub, "replay", "one robot in plain MuJoCo: metrics, figure, viewer",
        "Simulate one robot in C MuJoCo with the batch's own controller and model; print "
        "its metrics.", EXAMPLES)
    p.add_argument("--map", required=True,
                   help="built-in map name (map1, map2, map3) or a .mjxmap / ARIA .map / "
                        "ROS map_server .yaml file")
    options.add_map_loading(p)
    p.add_argument("--start", default="0",
                   help="index of the map's start pose (default 0), 'free' for a pose "
                        "drawn from free space, or 'x,y,heading' in mm,mm,deg")
    options.add_simulation(p)
    p.add_argument("--batch-index", metavar="MAP,ROBOT", type=batch_index, default=(0, 0),
                   help="draw the robot's random numbers (sonar noise, rand() seed, a "
                        "free start) as robot ROBOT on map MAP (both counted from 0) of a "
                        "batch with this --seed, as mjxbot eval's report of a lost robot "
                        "gives (default 0,0)")
    p.add_argument("--plot", metavar="PATH.png", type=options.output_file,
                   help="draw the traversal")
    p.add_argument("--json", metavar="PATH", type=options.output_file,
                   help="write the metrics as JSON")
    p.add_argument("--viewer", action="store_true",
                   help="watch in MuJoCo's viewer (needs a display)")


def batch_index(text: str) -> tuple[int, int]:
    """``MAP,ROBOT``: two indices from 0."""
    try:
        m_index, robot_index = (int(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not MAP,ROBOT (two whole numbers)"
                                         ) from None
    if m_index < 0 or robot_index < 0:
        raise argparse.ArgumentTypeError(f"'{text}': the indices count from 0")
    return m_index, robot_index


def start_pose(spec: str, m: maps.Map, robot: RobotModel) -> np.ndarray | None:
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
        if world.start_clearance_mm(m, robot, x, y, th) <= 0:
            raise InputError(f"--start {spec}: the robot would overlap a wall")
    return np.array([units.mm_to_m(x), units.mm_to_m(y), units.deg_to_rad(th)], np.float32)


def run(args: argparse.Namespace) -> int:
    import jax

    chosen, controller, robot = common.resolve_gains(args)
    loaded = world.load_maps(args.map, args.seed, robot, common.map_options(args))
    if len(loaded) != 1:
        raise InputError(f"--map takes one map; '{args.map}' gives {len(loaded)}")
    (m,) = loaded
    start = start_pose(args.start, m, robot)
    cfg = common.sim_config(args, controller, "free", robot)
    cycles = config.cycles(args.seconds)
    # One robot: C MuJoCo unless MJX is asked for (auto means the C engine here).
    engine = "mujoco" if args.engine == "auto" else engines.resolve(args.engine)
    runner = replay_lib.Replay(cfg, m, chosen.gains, args.seed, start, *args.batch_index,
                               engine=engine)
    on_cycle = _viewer(runner) if args.viewer else None
    began = time.perf_counter()
    result, trace = runner.run(cycles, on_cycle)
    elapsed = time.perf_counter() - began
    result = {k: np.asarray(v).tolist() for k, v in jax.device_get(result).items()}
    described = common.describe_gains(chosen.gains, controller)
    print(f"replay: {robot.name} on map {m.name}, {controller} controller with {described}, "
          f"{args.seconds:g} s, seed {args.seed} ({runner.engine.name} engine, "
          f"{elapsed:.1f} s wall)")
    for name in registry.SUMMARIZED:
        print(f"  {name:18s} {_fmt(result[name], 3 if name.endswith('fraction') else 1)}")
    states = ", ".join(f"{s} {t:.1f}" for s, t in zip(controllers.STATE_NAMES,
                                                        result["time_in_state_s"]))
    print(f"  time in state (s)  {states}")
    if result["overflow_cycles"]:
        warnings.warn(f"{result['overflow_cycles']} cycle(s) {common.OVERFLOW}", stacklevel=1)
    if args.plot:
        title = "\n".join([
            f"{robot.name} on {m.name}: {controller} controller, {args.seconds:g} s, "
            f"seed {args.seed}",
            textwrap.fill(described, 90),
            f"rmse {_fmt(result['rmse_mm'])} mm, follow {result['follow_fraction']:.2f}, "
            f"stalls {result['collisions']}"])
        plots.traversal(args.plot, m, trace.pose, trace.mode, trace.stalled, title)
        print(f"wrote {args.plot}")
    if args.json:
        files.write_json_atomic(args.json, {
            **provenance.stamp(), "command": args.command_line,
            "robot": models.spec_of(robot), "map": m.name, "map_source": m.source,
            "controller": controller,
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
