"""``mjxbot parity``: a controller against its C++ twin on the same random cycles, compiled
against the ARIA stand-in (`mjxbot.parity`); the first mismatch, or none."""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from mjxbot import controllers, parity
from mjxbot.cli import common, options
from mjxbot.cli.flags import EXIT_FAILURE, EXIT_OK

EXAMPLES = """examples:
  mjxbot parity --controller robust                      # 5000 cycles, seed 1
  mjxbot parity --controller docs/examples/p_follower.py --cycles 5000 --seed 7
  mjxbot parity --controller seed --robot p3dx           # the P3-DX's 16 sonars
  mjxbot parity --controller laser --robot p3dx-sh-lms200  # its LMS200's 181 readings"""


def add_parser(sub) -> None:
    p = options.command(
        sub, "parity", "check a controller against its C++ twin, cycle by cycle",
        "Compile the controller's C++ twin (the files its Python declares) against mjxbot's "
        "ARIA stand-in, drive both with the same random cycles (readings, odometry, "
        "stalls and time) and print the first cycle where they differ. Exit 0: no "
        "mismatch; 1: a mismatch; 2: bad input or no g++.", EXAMPLES)
    p.add_argument("--controller", metavar="NAME|FILE.py", required=True,
                   help=f"{', '.join(controllers.names())} or a Python file defining "
                        "CONTROLLER with a C++ twin (docs/CONTROLLERS.md)")
    options.add_robot(p)
    p.add_argument("--cycles", type=options.positive_int, default=5000,
                   help="random cycles to compare (default 5000)")
    p.add_argument("--seed", type=options.seed_int, default=1,
                   help="seed of the random cycles and of both sides' srand (default 1)")
    p.add_argument("--build", metavar="DIR", default=None,
                   help="where the compiled twin is kept for the next run (default: a "
                        "temporary folder)")


def run(args: argparse.Namespace) -> int:
    controller = controllers.get(args.controller)
    robot = common.robot(args)
    twin = controller.twin()
    where = _shown(twin.sources[-1]) if twin else "none"
    print(f"parity: the {controller.name} controller and its C++ twin ({where}) on the "
          f"{robot.name} robot, {args.cycles} random cycles, seed {args.seed}", flush=True)
    with tempfile.TemporaryDirectory(prefix="mjxbot-parity-") as scratch:
        build = Path(args.build) if args.build else Path(scratch)
        result = parity.check(controller, robot, args.cycles, args.seed, build)
    found = result.mismatch
    if found is None:
        print(f"{result.cycles} cycles, no mismatch")
        return EXIT_OK
    print(f"first mismatch: {found}")
    if found.cycle >= 0:
        print(f"  inputs of cycle {found.cycle}: "
              f"{parity.describe_inputs(result.inputs, found.cycle)}")
    return EXIT_FAILURE


def _shown(path: Path) -> str:
    """``path`` relative to the working folder where it is inside it."""
    try:
        return str(path.relative_to(Path.cwd()))
    except ValueError:
        return str(path)
