"""What the commands' parsers share: one-line errors, the number types, and the flags
several commands take, each declared once as an argument group."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from mjxbot import config
from mjxbot.cli.flags import EXIT_USAGE
from mjxbot.config import CONTROLLER_NAMES, PhysicsConfig
from mjxbot.errors import InputError, one_line
from mjxbot.robot import models

PHYSICS = PhysicsConfig()
DEFAULT_MAPS = ",".join(config.DEFAULT_MAPS)


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors: ``mjxbot eval: error: ... (see --help)``, exit 2;
    an argument no subcommand knows is its subcommand's error (``commands``: the
    subcommands' parsers by name)."""

    commands: dict[str, argparse.ArgumentParser] | None = None

    def parse_args(self, args=None, namespace=None):
        parsed, extra = self.parse_known_args(args, namespace)
        if extra:
            owner = (self.commands or {}).get(getattr(parsed, "command", None), self)
            owner.error(f"unrecognized arguments: {' '.join(extra)}")
        return parsed

    def error(self, message: str):
        sys.stderr.write(f"{self.prog}: error: {one_line(message)} (see '{self.prog} --help')\n")
        sys.exit(EXIT_USAGE)


def command(sub, name: str, help: str, description: str, epilog: str
            ) -> argparse.ArgumentParser:
    """A subcommand's parser, its examples kept as written."""
    return sub.add_parser(name, help=help, description=description, epilog=epilog,
                          formatter_class=argparse.RawDescriptionHelpFormatter)


MAX_COUNT = 2**24  # robots, runs, generations: more is a typo (and more memory than any)
MAX_SEED = 2**63 - 1  # JAX's keys take 64-bit seeds


def _number(convert, low: float, low_allowed: bool, what: str, high: float | None = None):
    """An argparse type: a finite number of ``convert``'s kind, at least (or above) low
    and at most ``high``."""

    def parse(text: str):
        try:
            value = convert(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"'{text}' is not {what}") from None
        if value != value or abs(value) == float("inf") or value < low or (
                value == low and not low_allowed) or (high is not None and value > high):
            bound = f"at least {low:g}" if low_allowed else f"more than {low:g}"
            if high is not None:
                bound += f" and at most {high:g}"
            raise argparse.ArgumentTypeError(f"must be {bound}, got {text}")
        return value

    return parse


positive_int = _number(int, 1, True, "a whole number", MAX_COUNT)
seed_int = _number(int, 0, True, "a whole number", MAX_SEED)
positive_float = _number(float, 0.0, False, "a number")
non_negative_float = _number(float, 0.0, True, "a number")


def output_file(text: str) -> str:
    """An argparse type: a file to write, checked before any work is done (its folder is
    made if missing)."""
    return _writable(text, folder=False)


def output_folder(text: str) -> str:
    """An argparse type: a folder to write into (made if missing)."""
    return _writable(text, folder=True)


def check_output(path: str | Path, what: str) -> None:
    """`output_file` for a file named otherwise than by a flag's value: `InputError`."""
    try:
        output_file(str(path))
    except argparse.ArgumentTypeError as err:
        raise InputError(f"{what}: {err}") from None


def _writable(text: str, folder: bool) -> str:
    if not text or "\0" in text:
        raise argparse.ArgumentTypeError(f"'{text}' is no file name")
    path = Path(text)
    try:
        if path.exists() and path.is_dir() != folder:
            raise argparse.ArgumentTypeError(f"{text} is a {'file' if folder else 'folder'}")
        # The nearest folder there (for a folder, itself if there): where files are made.
        there = [path.absolute()] if folder else []
        parent = next(p for p in [*there, *path.absolute().parents, Path("/")] if p.exists())
        writable = parent.is_dir() and os.access(parent, os.W_OK | os.X_OK)
    except OSError as err:
        raise argparse.ArgumentTypeError(f"{text}: {err.strerror or err}") from None
    if not writable:
        raise argparse.ArgumentTypeError(f"{text}: cannot write in {parent}")
    return text


def add_map_loading(p: argparse.ArgumentParser) -> None:
    """How map files load where their format leaves a choice."""
    p.add_argument("--ros-unknown", choices=("wall", "free"), default=None,
                   help="what the unknown cells of ROS map_server maps (.yaml) are "
                        "(default wall)")


def add_physics(p: argparse.ArgumentParser, defaults: bool = True) -> None:
    """The physics' settings (advanced); without ``defaults``, left out means unset (a
    resumed tune keeps its own)."""
    physics = p.add_argument_group("physics (advanced)")
    physics.add_argument("--contact-slots", type=positive_int,
                         default=PHYSICS.contact_slots if defaults else None,
                         help="solids near the robot that MuJoCo checks it against each "
                              f"cycle (default {PHYSICS.contact_slots})")


def add_engine(p: argparse.ArgumentParser) -> None:
    p.add_argument("--engine", choices=("auto", "mjx", "mujoco"), default="auto",
                   help="who computes the contacts: MJX, or C MuJoCo on all cores (default "
                        "auto: mujoco on a CPU, mjx on a GPU or TPU)")


def add_controller(p: argparse.ArgumentParser, default: str) -> None:
    p.add_argument("--controller", metavar="NAME|FILE.py", default=None,
                   help=f"{', '.join(CONTROLLER_NAMES)} or a Python file defining "
                        f"CONTROLLER (docs/CONTROLLERS.md); default: {default}")


def add_gains(p: argparse.ArgumentParser) -> None:
    p.add_argument("--gains", default=None,
                   help="'seed' (P=0.02 I=0 D=2, the report's), 'defaults' (the "
                        "controller's own) or a gains file (default: seed for the seed "
                        "controllers, else defaults)")


def add_simulation(p: argparse.ArgumentParser) -> None:
    """What a simulated run takes: robot, gains, controller, time, seed, sensor noise,
    physics and engine."""
    add_robot(p)
    add_gains(p)
    add_controller(p, "the gains file's, else seed")
    p.add_argument("--seconds", type=positive_float, default=config.REPORT_SECONDS,
                   help=f"simulated time per robot (default: {config.REPORT_SECONDS:g}, as "
                        "in the report)")
    p.add_argument("--seed", type=seed_int, default=0,
                   help="random seed for start poses and the controller's draws")
    p.add_argument("--sonar-noise-mm", type=non_negative_float, default=None,
                   help="uniform sonar noise, peak to peak (default: the robot model's, "
                        "as MobileSim's)")
    add_physics(p)
    add_engine(p)


def add_robot(p: argparse.ArgumentParser, default: str = models.DEFAULT) -> None:
    p.add_argument("--robot", metavar="NAME|FILE:NAME", default=None,
                   help="the robot, by MobileSim's -r name ('mjxbot robots' lists them) or "
                        f"model NAME of a MobileSim model file (default: {default})")


def add_toolchain(p: argparse.ArgumentParser, purpose: str = "") -> None:
    """Where ARIA and MobileSim are (``purpose``: what they are for, e.g. 'for --verify')."""
    tools = p.add_argument_group("ARIA and MobileSim" + (f" ({purpose})" if purpose else ""))
    tools.add_argument("--aria", metavar="DIR",
                       help="ARIA's folder (default: $ARIA, then /usr/local/Aria)")
    tools.add_argument("--mobilesim", metavar="PATH",
                       help="the simulator's executable, MobileSim or AMRISim (default: "
                            "$MOBILESIM/MobileSim, PATH, /usr/local/MobileSim/MobileSim, "
                            "then the same for AMRISim with $AMRISIM)")
