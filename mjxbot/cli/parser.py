"""The ``mjxbot`` command's parser: its subcommands, flags and help."""

from __future__ import annotations

import argparse
import dataclasses
import sys

from mjxbot import config, metrics, peoplebot
from mjxbot.cli.flags import EXIT_USAGE
from mjxbot.config import CONTROLLER_NAMES, PhysicsConfig
from tuning import objective as scoring
from tuning import settings as tune_settings

PHYSICS = PhysicsConfig()
DEFAULT_MAPS = ",".join(config.DEFAULT_MAPS)

EPILOG_REPLAY = """example:
  mjxbot replay --map map1 --gains seed --seconds 600 --seed 0 --plot map1.png
  mjxbot replay --map my_lab.map --start free --seed 3 --json run.json"""
EPILOG_EVAL = """example:
  mjxbot eval --maps map1,map2,map3 --gains seed --robots 256 --seconds 600 --json eval.json"""
EPILOG_TUNE = """examples:
  mjxbot tune --out gains.json                 # the three built-in maps, sized for this machine
  mjxbot tune --optimizer cmaes --generations 30 --out gains.json
  mjxbot tune --optimizer grid --population 32 --out grid.json   # 32 x 32 P x D heatmap
  mjxbot tune --maps random:64 --scale gpu --out rooms.json       # 64 procedural rooms
  mjxbot tune --resume gains.checkpoint.json   # continue an interrupted tune

Press Ctrl-C to stop: finished generations are kept in the checkpoint."""
EPILOG_EXPORT = """examples:
  mjxbot export --gains gains.json --format aria-header --out tuned_gains.h
  mjxbot export --gains gains.json --format ros2-params --node wall_follower --out pid.yaml"""
EPILOG_BENCH = """examples:
  mjxbot bench --json bench.json --plot bench.png          # sizes chosen by the device
  mjxbot bench --robots 1,64,4096,65536 --variants --json bench.json"""
EPILOG_MAPS = """examples:
  mjxbot maps                    # list the built-in maps
  mjxbot maps --check my_lab.map # validate a map file and describe it
  mjxbot maps --check my_lab.map --plot my_lab.png   # and draw what mjxbot made of it
  mjxbot maps --export map1 map1.map   # write a map as an ARIA .map for MobileSim
  mjxbot maps --check office.yaml --plot office.png   # a ROS map_server map
  mjxbot maps --export office.yaml office.map   # a ROS map as an ARIA map for MobileSim
  mjxbot maps --export map1 map1.yaml  # any map as a map_server pair (map1.yaml, map1.pgm)"""
EPILOG_MOBILESIM = """examples:
  mjxbot mobilesim --maps map1 --seconds 60 --repeats 1     # a quick look
  mjxbot mobilesim --maps map1,map2,map3 --gains results/seed-controller.json \\
      --starts 3 --repeats 2 --seconds 600 --json ms.json --plot ms.png
  mjxbot mobilesim --gains gains.json --logs ms-logs --reuse-logs   # rescore, rerun none
  mjxbot mobilesim --simulator amrisim --mobilesim /opt/amrisim/AMRISim/AMRISim --maps map1

Needs ARIA, MobileSim (or AMRISim), Xvfb and g++ (see the README). Runs are real time and run in
parallel: 600 s takes about 10 minutes however many runs there are. Ctrl-C stops them;
finished logs stay, and --reuse-logs picks them up."""


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors: ``mjxbot eval: error: ... (see --help)``, exit 2."""

    def error(self, message: str):
        sys.stderr.write(f"{self.prog}: error: {message} (see '{self.prog} --help')\n")
        sys.exit(EXIT_USAGE)


def _number(convert, low: float, low_allowed: bool, what: str):
    """An argparse type: a finite number of ``convert``'s kind, at least (or above) low."""

    def parse(text: str):
        try:
            value = convert(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"'{text}' is not {what}") from None
        if value != value or abs(value) == float("inf") or value < low or (
                value == low and not low_allowed):
            bound = f"at least {low:g}" if low_allowed else f"more than {low:g}"
            raise argparse.ArgumentTypeError(f"must be {bound}, got {text}")
        return value

    return parse


positive_int = _number(int, 1, True, "a whole number")
non_negative_int = _number(int, 0, True, "a whole number")
positive_float = _number(float, 0.0, False, "a number")
non_negative_float = _number(float, 0.0, True, "a number")


def add_ros_map_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--ros-unknown", choices=("wall", "free"), default=None,
                   help="what the unknown cells of ROS map_server maps (.yaml) are "
                        "(default wall)")


def add_physics_options(p: argparse.ArgumentParser, defaults: bool = True) -> None:
    physics = p.add_argument_group("physics (advanced)")
    physics.add_argument("--contact-slots", type=positive_int,
                         default=PHYSICS.contact_slots if defaults else None,
                         help="solids near the robot that MuJoCo checks it against each "
                              f"cycle (default {PHYSICS.contact_slots})")


def add_engine_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--engine", choices=("auto", "mjx", "mujoco"), default="auto",
                   help="who computes the contacts: MJX, or C MuJoCo on all cores (default "
                        "auto: mujoco on a CPU, mjx on a GPU or TPU)")


def add_controller_option(p: argparse.ArgumentParser, default: str) -> None:
    p.add_argument("--controller", metavar="NAME|FILE.py", default=None,
                   help=f"{', '.join(CONTROLLER_NAMES)} or a Python file defining "
                        f"CONTROLLER (docs/CONTROLLERS.md); default: {default}")


def add_sim_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--gains", default=None,
                   help="'seed' (P=0.02 I=0 D=2, the report's), 'defaults' (the "
                        "controller's own) or a gains file (default: seed for the seed "
                        "controllers, else defaults)")
    add_controller_option(p, "the gains file's, else seed")
    p.add_argument("--seconds", type=positive_float, default=config.REPORT_SECONDS,
                   help=f"simulated time per robot (default: {config.REPORT_SECONDS:g}, as in "
                        "the report)")
    p.add_argument("--seed", type=non_negative_int, default=0,
                   help="random seed for start poses and the controller's draws")
    p.add_argument("--sonar-noise-mm", type=non_negative_float,
                   default=peoplebot.MOBILESIM_SONAR_NOISE_MM,
                   help="uniform sonar noise, peak to peak (default "
                        f"{peoplebot.MOBILESIM_SONAR_NOISE_MM:g}, MobileSim's)")
    add_physics_options(p)
    add_engine_option(p)


def tune_help() -> dict[str, str]:
    """The help of the tuning settings' flags, with the settings' own defaults."""
    d = {f.name: f.default for f in dataclasses.fields(tune_settings.TuneSettings)}
    scales = tune_settings.SCALES
    target = d["eval_target"]
    return {
        "maps": f"maps to tune on (default {','.join(config.DEFAULT_MAPS)}); random:N "
                "draws N procedural rooms from --seed",
        "robots": "robots per map and candidate",
        "generations": "generations to run",
        "seconds": "simulated seconds per robot in a generation",
        "rungs": "episode lengths by generation instead of --seconds, e.g. 10x10,30x4,60x2: "
                 "10 generations of 10 s, 4 of 30 s, then 60 s (short episodes to explore, "
                 "long ones to decide); --generations defaults to their total",
        "optimizer": "evolution strategy (default), CMA-ES, or P x D grid",
        "population": "candidates per generation (grid: points per axis)",
        "seed": f"random seed (default {d['seed']})",
        "objective": f"wall-follow error to minimise: one of "
                     f"{', '.join(scoring.ERROR_METRICS)} or a sum of them (default "
                     f"{tune_settings.DEFAULT_OBJECTIVE})",
        "relative_error": "count each map's error in percent of the reference's on it (the "
                          "controller's defaults; the seed gains for the seed controller; "
                          "the default), or in mm pooled over maps ('mm')",
        "grid_offsets": "copies of each map shifted within MobileSim's 20 mm grid, so gains "
                        f"cannot exploit one map's cells (default "
                        f"{d['grid_offsets']}: the map as it is)",
        "eval_robots": "robots per map in each chunk of the final comparison",
        "eval_target": "the final comparison adds chunks of robots until the 95 %% interval "
                       "of the objective's ratio is within this fraction of the ratio "
                       f"(default {target:g}: +-{100 * target:g} %%)",
        "eval_time": "wall-time cap of the final comparison in seconds: no chunk is started "
                     f"that would end past it (default: {scales['cpu']['eval_time']:g} on a "
                     f"CPU, {scales['gpu']['eval_time']:g} on a GPU)",
        "eval_seconds": "episode length of the final comparison (default "
                        f"{d['eval_seconds']:g})",
    }


def build_parser() -> Parser:
    parser = Parser(prog="mjxbot",
                    description="Tune the seed PeopleBot wall-follower's PID gains by "
                                "simulating thousands of robots at once in MuJoCo MJX.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    replay = sub.add_parser(
        "replay", help="one robot in plain MuJoCo: metrics, figure, viewer",
        description="Simulate one robot in C MuJoCo with the batch's own controller and "
                    "model; print its metrics.", epilog=EPILOG_REPLAY,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    replay.add_argument("--map", required=True,
                        help="built-in map name (map1, map2, map3) or a .mjxmap / "
                             "ARIA .map / ROS map_server .yaml file")
    add_ros_map_option(replay)
    replay.add_argument("--start", default="0",
                        help="index of the map's start pose (default 0), 'free' for a "
                             "pose drawn from free space, or 'x,y,heading' in mm,mm,deg")
    add_sim_options(replay)
    replay.add_argument("--plot", metavar="PATH.png", help="draw the traversal")
    replay.add_argument("--json", metavar="PATH", help="write the metrics as JSON")
    replay.add_argument("--viewer", action="store_true",
                        help="watch in MuJoCo's viewer (needs a display)")

    ev = sub.add_parser(
        "eval", help="many robots on several maps: one row per map",
        description="Run a batch of robots (MJX, or C MuJoCo on a CPU) and report each "
                    "metric's mean and spread over robots, per map.", epilog=EPILOG_EVAL,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    ev.add_argument("--maps", default=DEFAULT_MAPS,
                    help="comma-separated maps: built-in names or files (default: all "
                         "three built-in maps)")
    add_ros_map_option(ev)
    ev.add_argument("--robots", type=positive_int, default=256,
                    help="robots per map (default 256)")
    ev.add_argument("--starts", choices=("free", "map"), default="free",
                    help="draw start poses from free space or the map's start list")
    add_sim_options(ev)
    ev.add_argument("--json", metavar="PATH", help="write settings and metrics as JSON")

    tune = sub.add_parser(
        "tune", help="search P, I, D and the clamp over many robots; write a gains file",
        description="Tune the controller's gains with an evolution strategy, CMA-ES or a "
                    "grid, each generation one batched rollout; then compare the tuned "
                    "gains with the seed's on fresh seeds and long episodes. Options left "
                    "out take defaults sized for the device (--scale).",
        epilog=EPILOG_TUNE, formatter_class=argparse.RawDescriptionHelpFormatter)
    HELP = tune_help()

    tune.add_argument("--maps", help=HELP["maps"])
    add_ros_map_option(tune)
    tune.add_argument("--robots", type=positive_int, help=HELP["robots"])
    tune.add_argument("--generations", type=positive_int, help=HELP["generations"])
    tune.add_argument("--seconds", type=positive_float, help=HELP["seconds"])
    tune.add_argument("--rungs", metavar="SxG[,SxG]", help=HELP["rungs"])
    tune.add_argument("--optimizer", choices=tune_settings.OPTIMIZERS, help=HELP["optimizer"])
    tune.add_argument("--population", type=positive_int, help=HELP["population"])
    tune.add_argument("--seed", type=non_negative_int, help=HELP["seed"])
    add_controller_option(tune, "seed")
    tune.add_argument("--objective", metavar="METRIC[+METRIC]", help=HELP["objective"])
    tune.add_argument("--error-scale", choices=("relative", "mm"),
                      help=HELP["relative_error"])
    tune.add_argument("--grid-offsets", type=positive_int, help=HELP["grid_offsets"])
    tune.add_argument("--start-gains", metavar="GAINS",
                      help="where the search starts: the controller's defaults (for the seed "
                           "controller 'seed', its gains), 'defaults' or a gains file")
    tune.add_argument("--eval-robots", type=positive_int, help=HELP["eval_robots"])
    tune.add_argument("--eval-seconds", type=positive_float, help=HELP["eval_seconds"])
    tune.add_argument("--eval-target", type=positive_float, metavar="FRACTION",
                      help=HELP["eval_target"])
    tune.add_argument("--eval-time", type=non_negative_float,
                      metavar="SECONDS", help=HELP["eval_time"])
    tune.add_argument("--scale", choices=("auto", "cpu", "gpu"), default="auto",
                      help="default sizes: 'cpu' finishes in minutes on a laptop, 'gpu' "
                           "uses tens of thousands of robots; auto picks by the JAX device")
    tune.add_argument("--out", default="gains.json", help="gains file (default gains.json)")
    tune.add_argument("--checkpoint", help="checkpoint file (default: beside --out)")
    tune.add_argument("--plot", help="learning-curve PNG (default: beside --out)")
    tune.add_argument("--verify", action="store_true",
                      help="after the search, run the tuned and the seed gains in MobileSim "
                           "(--verify-starts x --verify-repeats per map, all at once) and "
                           "write MobileSim's ratios beside mjxbot's into the gains file")
    tune.add_argument("--verify-seconds", type=positive_float, default=config.REPORT_SECONDS,
                      help="robot time per MobileSim run of --verify (default "
                           f"{config.REPORT_SECONDS:g})")
    tune.add_argument("--verify-starts", type=positive_int, default=3,
                      help="starts per map of --verify: the map's first N, then poses "
                           "drawn from free space (default 3, as mjxbot mobilesim)")
    tune.add_argument("--verify-repeats", type=positive_int, default=2,
                      help="runs per start of --verify, each with its own rand() seed "
                           "(default 2, as mjxbot mobilesim)")
    tune.add_argument("--verify-logs", metavar="DIR",
                      help="where --verify's MobileSim logs go (default: beside --out)")
    tune.add_argument("--aria", metavar="DIR",
                      help="ARIA's folder for --verify (default: $ARIA, then /usr/local/Aria)")
    tune.add_argument("--mobilesim", metavar="PATH",
                      help="MobileSim's executable for --verify (default: "
                           "$MOBILESIM/MobileSim, PATH, then /usr/local/MobileSim)")
    tune.add_argument("--resume", metavar="CHECKPOINT",
                      help="continue the run saved in this checkpoint")
    weights = tune.add_argument_group("objective weights (see the README)")
    w = scoring.Weights()
    weights.add_argument("--collision-mm", type=non_negative_float,
                         help=f"penalty per stall, a move a wall blocked (default "
                              f"{w.collision_mm:g})")
    weights.add_argument("--stuck-mm", type=non_negative_float,
                         help=f"penalty per robot that stopped moving for "
                              f"{metrics.STUCK_S:g} s or more (default {w.stuck_mm:g})")
    weights.add_argument("--clearance-mm-per-mm", type=non_negative_float,
                         help=f"penalty per mm closer than "
                              f"{scoring.CLEARANCE_REQUIRED_MM:g} mm to a wall (default "
                              f"{w.clearance_mm_per_mm:g})")
    weights.add_argument("--coverage-mm-per-percent", type=non_negative_float,
                         help="penalty per point of follow fraction under the floor "
                              f"(default {w.coverage_mm_per_percent:g})")
    weights.add_argument("--coverage-floor", type=non_negative_float,
                         help="share of the seed gains' follow fraction kept free of "
                              f"penalty (default {w.coverage_floor:g})")
    weights.add_argument("--oscillation-mm-per-deg-s", type=non_negative_float,
                         help="penalty per deg/s of RMS heading rate (default "
                              f"{w.oscillation_mm_per_deg_s:g})")
    add_physics_options(tune, defaults=False)
    add_engine_option(tune)

    export = sub.add_parser(
        "export", help="write a gains file in another form (ARIA C++ header, ROS 2 params)",
        description="Turn a gains file into a C++ header for the report's ARIA controller, "
                    "or a ROS 2 parameter file.",
        epilog=EPILOG_EXPORT, formatter_class=argparse.RawDescriptionHelpFormatter)
    export.add_argument("--gains", required=True, help="the gains file")
    export.add_argument("--format", choices=("aria-header", "ros2-params"),
                        default="aria-header",
                        help="aria-header (default): a C++ header; ros2-params: a ROS 2 "
                             "parameter YAML '<node>: ros__parameters:' with every tuned "
                             "parameter (control_toolbox's names: p, i, d, i_clamp_max, "
                             "i_clamp_min)")
    export.add_argument("--node", default="wall_follower",
                        help="with ros2-params: the node's name (default wall_follower)")
    export.add_argument("--out", help="output file (default: the gains file's name, .h or "
                                      ".yaml)")

    bench = sub.add_parser(
        "bench", help="throughput against robots, variants, and the C MuJoCo baseline",
        description="Measure the full pipeline (sonar, FSM, motion, contacts, metrics) in "
                    "robot-cycles/s for several batch sizes and each engine, compile time "
                    "apart, beside the baselines: MuJoCo's contact check alone for one "
                    "robot on one core and for the batch on all cores, and one robot "
                    "through the replay.",
        epilog=EPILOG_BENCH, formatter_class=argparse.RawDescriptionHelpFormatter)
    bench.add_argument("--robots", help="comma-separated batch sizes (default: by device)")
    bench.add_argument("--engine", choices=("auto", "mjx", "mujoco", "both"), default="both",
                       help="who computes the contacts (default both, side by side)")
    bench.add_argument("--maps", default=DEFAULT_MAPS,
                       help="maps the robots are spread over (default: the built-in three)")
    add_ros_map_option(bench)
    bench.add_argument("--seconds", type=positive_float, default=10.0,
                       help="simulated seconds per timed run (default 10)")
    bench.add_argument("--repeats", type=positive_int, default=2,
                       help="timed runs per size, best kept (default 2)")
    bench.add_argument("--baseline-seconds", type=non_negative_float, default=60.0,
                       help="simulated seconds of each baseline (0: skip them)")
    bench.add_argument("--variants", action="store_true",
                       help="also measure each setting's variant side by side")
    bench.add_argument("--variant-robots", type=positive_int,
                       help="batch size for the variants (default: 512 CPU, 32768 GPU)")
    bench.add_argument("--mobilesim-robots", default="16,32,64,96,128",
                       help="MobileSim's own throughput, where ARIA and MobileSim are here: "
                            "these counts of robots run at once (one MobileSim each, the "
                            "report's controller), in order, until one loses real time "
                            "(default 16,32,64,96,128; 0: skip)")
    bench.add_argument("--mobilesim-seconds", type=positive_float, default=30.0,
                       help="real seconds each MobileSim batch runs (default 30)")
    bench.add_argument("--aria", metavar="DIR",
                       help="ARIA's folder (default: $ARIA, then /usr/local/Aria)")
    bench.add_argument("--mobilesim", metavar="PATH",
                       help="MobileSim's executable (default: $MOBILESIM/MobileSim, PATH, "
                            "then /usr/local/MobileSim)")
    bench.add_argument("--json", metavar="PATH", help="write all numbers as JSON")
    bench.add_argument("--plot", metavar="PATH.png", help="plot throughput against robots")
    add_physics_options(bench)

    ms = sub.add_parser(
        "mobilesim", help="run the report's controller in the real MobileSim; compare",
        description="Build the report's C++ controller against ARIA with the given gains, "
                    "run it in MobileSim (headless, in parallel, real time) on each map, "
                    "start and repeat, score the logged cycles with mjxbot's metrics, and "
                    "set mjxbot's prediction for the same maps, starts and gains beside "
                    "them.", epilog=EPILOG_MOBILESIM,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    ms.add_argument("--maps", default=DEFAULT_MAPS,
                    help="comma-separated maps (default: the three built-in maps)")
    add_ros_map_option(ms)
    ms.add_argument("--gains", default=None,
                    help="'seed' (the report's), 'defaults' or a gains file (default: seed "
                         "for the seed controller, else defaults)")
    add_controller_option(ms, "the gains file's, else seed")
    ms.add_argument("--baseline", metavar="GAINS",
                    help="also run these gains ('seed' or a gains file) from the same "
                         "starts and repeats, all at once, and give the ratios of --gains "
                         "over them, paired run by run, with 95 %% intervals")
    ms.add_argument("--starts", type=positive_int, default=3,
                    help="start poses per map: the map's first N, then poses drawn from "
                         "free space (default 3)")
    ms.add_argument("--repeats", type=positive_int, default=2,
                    help="runs per start, each with its own rand() seed (default 2)")
    ms.add_argument("--seconds", type=positive_float, default=config.REPORT_SECONDS,
                    help=f"robot time per run (default {config.REPORT_SECONDS:g}, as in the "
                         "report)")
    ms.add_argument("--robots", type=positive_int, default=32,
                    help="mjxbot robots per start for the prediction (default 32)")
    ms.add_argument("--seed", type=non_negative_int, default=0,
                    help="seed of the prediction's random draws and of free starts")
    ms.add_argument("--aria", metavar="DIR",
                    help="ARIA's folder (default: $ARIA, then /usr/local/Aria)")
    ms.add_argument("--mobilesim", metavar="PATH",
                    help="the simulator's executable, MobileSim or AMRISim (default: "
                         "$MOBILESIM/MobileSim, PATH, /usr/local/MobileSim/MobileSim, then "
                         "the same for AMRISim with $AMRISIM)")
    ms.add_argument("--simulator", choices=("auto", "mobilesim", "amrisim"), default="auto",
                    help="which simulator --mobilesim is, and which to look for (default "
                         "auto: told by the executable's name; MobileSim looked for first)")
    ms.add_argument("--logs", metavar="DIR", default="mobilesim-logs",
                    help="where runs' maps, logs and the built controller go (default "
                         "mobilesim-logs)")
    ms.add_argument("--reuse-logs", action="store_true",
                    help="keep complete logs of the same runs instead of running them again")
    ms.add_argument("--runtime-gains", action="store_true",
                    help="pass the gains on the controller's command line instead of "
                         "compiling in the exported ARIA header")
    ms.add_argument("--probe", type=positive_int, metavar="N",
                    help="instead: place the robot at N poses per map and compare "
                         f"MobileSim's {peoplebot.NUM_SIMULATED_SONARS} sonar ranges with "
                         "mjxbot's")
    ms.add_argument("--json", metavar="PATH", help="write runs, metrics and comparison")
    ms.add_argument("--plot", metavar="PATH.png",
                    help="draw MobileSim's true paths beside mjxbot's (C MuJoCo replays)")
    add_physics_options(ms)
    add_engine_option(ms)

    maps_cmd = sub.add_parser(
        "maps", help="list the built-in maps or check a map file",
        description="List the built-in maps, or validate map files and describe them.",
        epilog=EPILOG_MAPS, formatter_class=argparse.RawDescriptionHelpFormatter)
    maps_cmd.add_argument("--check", metavar="MAP", nargs="+",
                          help="map names or files to validate")
    maps_cmd.add_argument("--plot", metavar="PATH.png",
                          help="with --check: draw what the simulation made of the map "
                               "(one figure per map, named after it when there are several)")
    maps_cmd.add_argument("--export", metavar=("MAP", "FILE.map|FILE.yaml"), nargs=2,
                          help="write MAP as an ARIA .map (its starts as RobotHome cairns, "
                               "headings as MobileSim reads them; a ROS map's cells as "
                               "LINES and DATA), or, to a .yaml, as a ROS map_server pair "
                               "(YAML and PGM of its 20 mm grid)")
    add_ros_map_option(maps_cmd)
    return parser
