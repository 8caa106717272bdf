"""``mjxbot eval``: a batch of robots on several maps, one row per map."""

from __future__ import annotations

import argparse
import dataclasses
import math
import shlex
import sys
import warnings

import numpy as np

from mjxbot import config, files, maps, metrics, provenance, stats, units, world
from mjxbot.cli import common, options, tables
from mjxbot.cli.flags import EXIT_FAILURE, EXIT_OK
from mjxbot.robot import models
from mjxbot.sim import evaluate

EXAMPLES = """example:
  mjxbot eval --maps map1,map2,map3 --gains seed --robots 256 --seconds 600 --json eval.json"""


def add_parser(sub) -> None:
    p = options.command(
        sub, "eval", "many robots on several maps: one row per map",
        "Run a batch of robots (MJX, or C MuJoCo on a CPU) and report each metric's mean "
        "and spread over robots, per map.", EXAMPLES)
    p.add_argument("--maps", default=options.DEFAULT_MAPS,
                   help="comma-separated maps: built-in names or files (default: all three "
                        "built-in maps)")
    options.add_map_loading(p)
    p.add_argument("--robots", type=options.positive_int, default=256,
                   help="robots per map (default 256)")
    p.add_argument("--starts", choices=("free", "map"), default="free",
                   help="draw start poses from free space or the map's start list")
    options.add_simulation(p)
    p.add_argument("--json", metavar="PATH", type=options.output_file,
                   help="write settings and metrics as JSON")


def run(args: argparse.Namespace) -> int:
    chosen, controller, robot = common.resolve_gains(args)
    loaded = world.load_maps(args.maps, args.seed, robot, common.map_options(args))
    cfg = common.sim_config(args, controller, args.starts, robot)
    cycles = config.cycles(args.seconds)
    evaluator = evaluate.Evaluator(loaded, cfg, args.robots, args.engine)
    described = common.describe_gains(chosen.gains, controller)
    print(f"eval: {args.robots} {robot.name} robots x {len(loaded)} map(s), "
          f"{args.seconds:g} s each, {controller} controller with {described}, seed {args.seed}, "
          f"{evaluator.engine_name} engine on {provenance.device_description()}", flush=True)
    with common.cycle_bar(cycles, args.robots * len(loaded),
                          "simulating") as progress:
        per_robot = evaluator.run(evaluate.gain_sets_of([chosen.gains]), args.seconds,
                                  args.seed, progress)
    summaries = summarize(per_robot, loaded)
    print(tables.eval_table(summaries))
    print(tables.eval_intervals_table(summaries))
    robot_cycles = args.robots * len(loaded) * cycles
    print(f"{robot_cycles:.3g} robot-cycles in {evaluator.run_s:.1f} s "
          f"({robot_cycles / evaluator.run_s:.3g} robot-cycles/s; compile "
          f"{evaluator.compile_s:.1f} s)")
    failures = metrics.failure_report(per_robot, [m.name for m in loaded], [described])
    lost = lost_robots(per_robot, loaded, args, chosen.gains, controller,
                       evaluator.engine_name)
    for line, robot_lost in zip(failures, lost):
        sys.stderr.write(f"mjxbot eval: {line}\n    replay it: {robot_lost['replay']}\n")
    overflow = sum(s["overflow_cycles"] for s in summaries.values())
    if overflow:
        warnings.warn(f"{overflow} robot-cycle(s) {common.OVERFLOW}", stacklevel=1)
    if args.json:
        files.write_json_atomic(args.json, {
            **provenance.stamp(), "command": args.command_line,
            "settings": {"robot": models.spec_of(robot), "robots_per_map": args.robots,
                         "seconds": args.seconds,
                         "seed": args.seed, "starts": args.starts, "controller": controller,
                         "gains": chosen.gains,
                         "physics": dataclasses.asdict(cfg.physics),
                         "engine": evaluator.engine_name,
                         "sonar_noise_mm": args.sonar_noise_mm},  # None: the model's
            "maps": summaries,
            "per_robot": {m.name: {k: np.asarray(v[0, i]).tolist()
                                   for k, v in per_robot.items()}
                          for i, m in enumerate(loaded)},
            "failures": failures, "lost_robots": lost,
            "run_s": evaluator.run_s, "compile_s": evaluator.compile_s})
        print(f"wrote {args.json}")
    return EXIT_FAILURE if failures else EXIT_OK


def summarize(per_robot: dict, loaded: list) -> dict:
    """Per map: the metrics' means and spreads, and their intervals (the stuck robots'
    stand-ins taken from every map)."""
    every_map = {k: v[0] for k, v in per_robot.items()}
    summaries = {}
    for i, m in enumerate(loaded):
        summaries[m.name] = metrics.summarize({k: v[0, i] for k, v in per_robot.items()})
        summaries[m.name] |= stats.single_summary({k: v[i] for k, v in every_map.items()},
                                                  every_map)
    return summaries


def lost_robots(per_robot: dict, loaded: list, args: argparse.Namespace, gains: dict,
                controller: str, engine: str) -> list[dict]:
    """Each robot the physics lost (NaN, inside a wall, flung), in `metrics.failure_report`'s
    order: its map, start (mm, deg), gains, failure, and the `mjxbot replay` command that
    runs it again on its own, with its key (``--batch-index``), start and engine."""
    failure = np.asarray(per_robot["failure"])[0]
    out = []
    for m_index, r in zip(*np.nonzero(failure)):
        m = loaded[m_index]
        x, y, th = np.asarray(per_robot["start_pose"][0, m_index, r], np.float64).tolist()
        start = [units.m_to_mm(x), units.m_to_mm(y), units.rad_to_deg(th)]
        when = float(per_robot["failure_time_s"][0, m_index, r])
        out.append({
            "map": m.name, "map_source": m.source, "map_index": int(m_index),
            "robot": int(r), "start_mm_deg": start, "controller": controller,
            "gains": {k: float(v) for k, v in gains.items()},
            "failure": metrics.FAILURES[failure[m_index, r]], "failure_time_s": when,
            "replay": _replay_command(m, int(m_index), int(r), start, when, args,
                                      controller, engine)})
    return out


def _replay_command(m: maps.Map, m_index: int, r: int, start: list[float], when: float,
                    args: argparse.Namespace, controller: str, engine: str) -> str:
    """The `mjxbot replay` command of robot ``r`` on map ``m_index`` of this batch, until
    a second after it failed. A procedural room has no file: the command names one to
    write it to."""
    room = m.source.startswith("random:")
    builtin = m.name in maps.builtin_names() and m.source == f"maps/{m.name}.mjxmap"
    words = ["mjxbot", "replay", "--map",
             f"{m.name}.mjxmap" if room else m.name if builtin else m.source]
    if args.gains:
        words += ["--gains", args.gains]
    words += ["--controller", controller]
    if args.robot:
        words += ["--robot", args.robot]
    words += [f"--start={start[0]!r},{start[1]!r},{start[2]!r}", "--seed", str(args.seed),
              "--batch-index", f"{m_index},{r}",
              "--seconds", f"{min(args.seconds, math.ceil(when) + 1.0):g}", "--engine", engine]
    if args.sonar_noise_mm is not None:
        words += ["--sonar-noise-mm", repr(args.sonar_noise_mm)]
    if args.contact_slots is not None:
        words += ["--contact-slots", str(args.contact_slots)]
    if args.ros_unknown:
        words += ["--ros-unknown", args.ros_unknown]
    note = f"  # {m.name} is procedural room {m.source}: save it as {m.name}.mjxmap"
    return shlex.join(words) + (note if room else "")
