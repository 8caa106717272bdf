"""The ``mjxbot`` command: argument parsing, printing and files; the work is in the library.

Exit codes: 0 success, 1 the run failed (e.g. numerical failure of every robot),
2 bad input (arguments, map, gains or checkpoint file), 130 interrupted (after saving).
"""

from __future__ import annotations

import argparse
import sys
import warnings
from collections.abc import Sequence

from mjxbot.config import PhysicsConfig
from mjxbot.errors import EXIT_INTERRUPTED, EXIT_USAGE, InputError

PHYSICS = PhysicsConfig()

EPILOG_REPLAY = """example:
  mjxbot replay --map map1 --gains seed --seconds 600 --seed 0 --plot map1.png
  mjxbot replay --map my_lab.map --start free --seed 3 --json run.json"""
EPILOG_EVAL = """example:
  mjxbot eval --maps map1,map2,map3 --gains seed --robots 256 --seconds 600 --json eval.json"""
EPILOG_MAPS = """example:
  mjxbot maps                    # list the built-in maps
  mjxbot maps --check my_lab.map # validate a map file and describe it"""


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors: ``mjxbot eval: error: ... (see --help)``, exit 2."""

    def error(self, message: str):
        sys.stderr.write(f"{self.prog}: error: {message} (see '{self.prog} --help')\n")
        sys.exit(EXIT_USAGE)


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a whole number") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def non_negative_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a whole number") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be 0 or more, got {value}")
    return value


def positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a number") from None
    if not 0.0 < value < float("inf"):
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text}")
    return value


def non_negative_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a number") from None
    if not 0.0 <= value < float("inf"):
        raise argparse.ArgumentTypeError(f"must be 0 or more, got {text}")
    return value


def add_sim_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--gains", default="seed",
                   help="'seed' (P=0.02 I=0 D=2, the report's) or a gains file "
                        "(default: seed)")
    p.add_argument("--controller", choices=("seed", "fixed"), default=None,
                   help="controller variant (default: the gains file's, else seed)")
    p.add_argument("--seconds", type=positive_float, default=600.0,
                   help="simulated time per robot (default: 600, as in the report)")
    p.add_argument("--seed", type=non_negative_int, default=0,
                   help="random seed for start poses and the controller's draws")
    p.add_argument("--sonar-noise-mm", type=non_negative_float, default=0.0,
                   help="uniform sonar noise, peak to peak (MobileSim: 0.5; default 0)")
    physics = p.add_argument_group("physics (advanced)")
    physics.add_argument("--timestep", type=positive_float, default=PHYSICS.timestep,
                         help="MuJoCo timestep in s, dividing the 0.1 s cycle "
                              f"(default {PHYSICS.timestep}: {PHYSICS.substeps} per cycle)")
    physics.add_argument("--iterations", type=positive_int, default=PHYSICS.iterations,
                         help=f"solver iterations (default {PHYSICS.iterations})")
    physics.add_argument("--ls-iterations", type=positive_int,
                         default=PHYSICS.ls_iterations,
                         help=f"solver line-search iterations (default "
                              f"{PHYSICS.ls_iterations})")
    physics.add_argument("--contact-walls", type=positive_int,
                         default=PHYSICS.contact_walls,
                         help="walls near the robot the physics collides with (default "
                              f"{PHYSICS.contact_walls})")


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
                             "ARIA .map file")
    replay.add_argument("--start", default="0",
                        help="index of the map's start pose (default 0), 'free' for a "
                             "pose drawn from free space, or 'x,y,heading' in mm,mm,deg")
    add_sim_options(replay)
    replay.add_argument("--plot", metavar="PATH.png", help="draw the traversal")
    replay.add_argument("--json", metavar="PATH", help="write the metrics as JSON")
    replay.add_argument("--viewer", action="store_true",
                        help="watch in MuJoCo's viewer (needs a display)")

    ev = sub.add_parser(
        "eval", help="many robots on several maps in MJX: one row per map",
        description="Run the batch in MJX (CPU or GPU) and report each metric's mean and "
                    "spread over robots, per map.", epilog=EPILOG_EVAL,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    ev.add_argument("--maps", default="map1,map2,map3",
                    help="comma-separated maps: built-in names or files (default: all "
                         "three built-in maps)")
    ev.add_argument("--robots", type=positive_int, default=256,
                    help="robots per map (default 256)")
    ev.add_argument("--starts", choices=("free", "map"), default="free",
                    help="draw start poses from free space or the map's start list")
    add_sim_options(ev)
    ev.add_argument("--json", metavar="PATH", help="write settings and metrics as JSON")

    maps_cmd = sub.add_parser(
        "maps", help="list the built-in maps or check a map file",
        description="List the built-in maps, or validate map files and describe them.",
        epilog=EPILOG_MAPS, formatter_class=argparse.RawDescriptionHelpFormatter)
    maps_cmd.add_argument("--check", metavar="MAP", nargs="+",
                          help="map names or files to validate")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    warnings.showwarning = _print_warning
    try:
        from mjxbot import commands

        return getattr(commands, f"run_{args.command}")(args)
    except InputError as err:
        sys.stderr.write(f"mjxbot {args.command}: error: {err}\n")
        return EXIT_USAGE
    except KeyboardInterrupt:
        sys.stderr.write(f"mjxbot {args.command}: interrupted\n")
        return EXIT_INTERRUPTED


def _print_warning(message, category, filename, lineno, file=None, line=None):
    sys.stderr.write(f"mjxbot: warning: {message}\n")


if __name__ == "__main__":
    sys.exit(main())
