"""Records the real MobileSim's laser readings that `tests/test_laser.py` compares mjxbot's
laser with (``tests/data/mobilesim/lasers/``).

For each model (MobileSim's ``-r`` name; one of each laser type by default): the laser
probe (``aria_cpp/mobilesim_laser_probe.cpp``: every reading ARIA holds) at 25 poses of
each of map1-3 and the held-out office floor, at least 0.4 m from any wall (the same
poses for every model), once with MobileSim's default laser noise and once with it off:
``--nonoise-build`` names a MobileSim built without Stage's ``ENABLE_LASER_NOISE`` (the
committed readings' way), else the model's ``-nonoise`` copy in
``$HOME/.MobileSim/include`` runs (`mjxbot.mobilesim.laser_probe.quiet_models`);
gzipped. Needs ARIA, MobileSim, Xvfb and g++ (docs/MOBILESIM.md); the runs take real
time, four at once (about 4 minutes).

usage: python scripts/record_laser_readings.py [MODEL ...] [--out DIR]
           [--nonoise-build MOBILESIM] [--noise on|off|both]
"""

from __future__ import annotations

import argparse
import gzip
import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np
from record_robot_readings import wall_distance_mm  # scripts/, beside this one

from mjxbot import maps
from mjxbot.errors import InputError
from mjxbot.mobilesim import laser_probe, probe, tools
from mjxbot.robot import models

DATA = Path(__file__).resolve().parents[1] / "tests" / "data" / "mobilesim"
OUT = DATA / "lasers"
MODELS = ("p3dx-sh-lms200", "p3dx-sh-lms1xx", "pioneer-lx", "amigo-sh-tim3xx")
SEEDS = {"map1": 301, "map2": 302, "map3": 303, "heldout-office": 304}
POSES = 25
CLEAR_MM = 400.0  # from the walls: the largest of the robots (the Pioneer LX) fits
CANDIDATES = 2000


def load_map(name: str) -> maps.Map:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # an ARIA map's RobotHome headings: read as MobileSim
        if name in maps.builtin_names():
            return maps.load_map(name)
        return maps.load_map(DATA / "robots" / f"{name}.map")


def poses(m: maps.Map, seed: int) -> np.ndarray:
    """The first POSES of CANDIDATES free poses (the PeopleBot-SH's free space) at least
    CLEAR_MM from the walls."""
    drawn = probe.poses(m, CANDIDATES, seed, models.builtin(models.DEFAULT))
    kept = drawn[wall_distance_mm(m, drawn[:, :2].astype(float)) >= CLEAR_MM]
    if len(kept) < POSES:
        raise InputError(f"{m.name}: only {len(kept)} poses lie {CLEAR_MM:g} mm from the walls")
    return kept[:POSES]


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("models", nargs="*", default=list(MODELS))
    parser.add_argument("--out", type=Path, default=OUT)
    parser.add_argument("--nonoise-build", type=Path, default=None,
                        help="a MobileSim built without ENABLE_LASER_NOISE, for the "
                             "noise-free scans")
    parser.add_argument("--noise", choices=("on", "off", "both"), default="both",
                        help="which recordings to make (default both)")
    args = parser.parse_args(argv)
    if args.nonoise_build is not None and not args.nonoise_build.is_file():
        raise InputError("no such MobileSim", args.nonoise_build)
    settings = {"on": (True,), "off": (False,), "both": (True, False)}[args.noise]
    toolchain = tools.find()
    chosen = {name: (load_map(name), poses(load_map(name), seed))
              for name, seed in SEEDS.items()}
    with tempfile.TemporaryDirectory(prefix="mjxbot-laser-readings-") as scratch:
        work = Path(scratch)
        for name in args.models:
            robot = models.get(name)
            (args.out / name).mkdir(parents=True, exist_ok=True)
            for noise in settings:
                logs = laser_probe.run(toolchain, chosen, robot, work / name, noise,
                                       build_dir=work / "build",
                                       quiet_build=args.nonoise_build)
                for key, log in logs.items():
                    tag = "" if noise else laser_probe.QUIET_SUFFIX
                    out = args.out / name / f"{key}{tag}-laser.log.gz"
                    out.write_bytes(gzip.compress(log.read_bytes(), mtime=0))
                print(f"done {name} (noise {'on' if noise else 'off'})", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
