"""Records the real MobileSim's readings of each robot model that the tests compare
mjxbot's models with (``tests/data/mobilesim/robots/``, `tests/test_robot_models.py`).

For each model (MobileSim's ``-r`` name): the sonar probe (every range of ARIA's sonar
table) at 50 poses of each of map1-3 and the held-out office floor, once at least 0.5 m
from any wall and once 0.35-0.8 m from the nearest; and the motion probe's experiments
(``mjxbot.mobilesim.motion_probe``), gzipped. Needs ARIA, MobileSim, Xvfb and g++
(docs/MOBILESIM.md); runs take real time, 20 at once (about 10 minutes for ten models).

usage: python scripts/record_robot_readings.py [MODEL ...] [--out DIR]
"""

from __future__ import annotations

import argparse
import gzip
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np

from mjxbot import maps
from mjxbot.errors import InputError
from mjxbot.maps import rosmap
from mjxbot.mobilesim import motion_probe, probe, runner, tools
from mjxbot.robot import models

OUT = Path(__file__).resolve().parents[1] / "tests" / "data" / "mobilesim" / "robots"
MODELS = ("p3dx", "p3dx-sh", "p3at", "p3at-sh", "amigo", "amigo-sh", "powerbot",
          "patrolbot-sh", "pioneer-lx", "peoplebot-sh")
# Per map: the seed of the poses at least FAR_MM from walls, and of those NEAR_MM from
# them (where a wall-follower lives, and the Pioneer LX's 0.5 m sonar sees anything).
SEEDS = {"map1": (101, 201), "map2": (102, 202), "map3": (103, 203),
         "heldout-office": (104, 204)}
FAR_MM = (500.0, np.inf)
NEAR_MM = (350.0, 800.0)
POSES = 50
CANDIDATES = 4000
AT_ONCE = 20


def wall_distance_mm(m: maps.Map, xy: np.ndarray) -> np.ndarray:
    """Distance (N,) from each point to the nearest wall line or point obstacle."""
    a, b = m.walls_mm[:, :2], m.walls_mm[:, 2:]
    d = b - a
    t = np.clip(((xy[:, None, :] - a) * d).sum(-1) / np.maximum((d * d).sum(-1), 1e-9), 0, 1)
    dist = np.linalg.norm(xy[:, None, :] - (a + t[..., None] * d), axis=-1).min(axis=1)
    if len(m.points_mm):
        dist = np.minimum(dist, np.linalg.norm(xy[:, None] - m.points_mm, axis=-1).min(1))
    return dist


def poses(m: maps.Map, seed: int, band: tuple[float, float]) -> np.ndarray:
    """The first POSES of CANDIDATES free poses (the PeopleBot-SH's free space, the same
    for every model) whose centre lies within ``band`` mm of the nearest wall."""
    drawn = probe.poses(m, CANDIDATES, seed, models.builtin(models.DEFAULT))
    gap = wall_distance_mm(m, drawn[:, :2].astype(float))
    kept = drawn[(gap >= band[0]) & (gap <= band[1])]
    if len(kept) < POSES:
        raise InputError(f"{m.name}: only {len(kept)} poses lie {band[0]:g}-{band[1]:g} mm "
                         "from the walls")
    return kept[:POSES]


def run(toolchain: tools.Toolchain, specs: list[runner.RunSpec]) -> None:
    for start in range(0, len(specs), AT_ONCE):
        for status in runner.run_all(toolchain, specs[start:start + AT_ONCE]):
            if status.error is not None:
                raise InputError(f"{status.spec.name} failed: {status.error}")
            print(f"done {status.spec.name}", flush=True)


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("models", nargs="*", default=list(MODELS))
    parser.add_argument("--out", type=Path, default=OUT)
    args = parser.parse_args(argv)
    toolchain = tools.find()
    with tempfile.TemporaryDirectory(prefix="mjxbot-readings-") as scratch:
        work = Path(scratch)
        exe = tools.build_probe(toolchain, work / "build")
        specs = []
        for name in args.models:
            robot = models.get(name)
            (args.out / name).mkdir(parents=True, exist_ok=True)
            for base, seeds in SEEDS.items():
                m = maps.load_map(base if base in maps.builtin_names()
                                  else args.out / f"{base}.map")
                map_file = work / f"{base}.map"
                map_file.write_text(maps.aria_map_text(rosmap.as_aria_map(m)))
                for kind, seed, band in (("", seeds[0], FAR_MM), ("-near", seeds[1], NEAR_MM)):
                    pose_file = work / f"{base}{kind}-poses.txt"
                    pose_file.write_text("".join(f"{x} {y} {th}\n"
                                                 for x, y, th in poses(m, seed, band)))
                    log = args.out / name / f"{base}{kind}-probe.log"
                    specs.append(runner.RunSpec(
                        name=f"{name}/{base}{kind}", map_file=map_file, log=log,
                        cycles=POSES, robot=robot.name, robot_file=runner.model_file(robot),
                        hang_s=runner.PROBE_HANG_S,
                        command=(str(exe), "-mjxbotPoses", str(pose_file), "-mjxbotLog",
                                 str(log.resolve()), "-mjxbotRobot", robot.name)))
        run(toolchain, specs)
        logs, room = motion_probe.run(toolchain, [models.get(n) for n in args.models],
                                      work / "motion")
        for name, log in logs.items():
            (args.out / name / "motion.log.gz").write_bytes(gzip.compress(log.read_bytes()))
        shutil.copyfile(room, args.out / "motion-room.map")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
