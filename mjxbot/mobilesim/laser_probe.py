"""MobileSim's laser against mjxbot's: the robot placed at poses drawn from free space
(``aria_cpp/mobilesim_laser_probe.cpp``), every reading of its laser there as ARIA holds
it, and how many of mjxbot's readings at the same poses agree with them.

A laser probe log is text, gzipped or not: ``# mjxbot-mobilesim-laser-probe 1``,
``# robot: NAME readings: N``, ``# aria: type TYPE subtype SUBTYPE laser LASER``,
``# laser: max_range MM`` (ARIA's), any ``# KEY: VALUE`` notes (the recording's
``noise: on`` or ``noise: off``), ``# bearings: B0 .. B{N-1}`` (ARIA's label of each
reading, degrees), ``# columns: ...``, then one line per pose of whole numbers: x mm,
y mm, heading deg, 1 where the scan equals the one before it (else 0), and the N ranges
(mm from the laser's centre, ARIA's ``getRange()``).

MobileSim's laser noise is a compile-time switch of its Stage (``ENABLE_LASER_NOISE``):
noise-free scans come from a MobileSim built without it, running the model as it is
(``quiet_build``), or, without such a build, from a copy of each model named
``<model>-nonoise`` whose laser has ``noise 0`` and ``reading_angle_error 0``
(`quiet_models`), in a model file MobileSim reads from ``$HOME/.MobileSim/include``.
"""

from __future__ import annotations

import dataclasses
import functools
import gzip
import re
from pathlib import Path
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from mjxbot import files, maps, units, world
from mjxbot.errors import InputError
from mjxbot.maps import rosmap
from mjxbot.mobilesim import runner, tools
from mjxbot.robot.model import RobotModel
from mjxbot.world import laser

FORMAT = "mjxbot-mobilesim-laser-probe"
VERSION = "1"
MAX_READINGS = 10_000
QUIET_SUFFIX = "-nonoise"
LASER_TYPES = ("laser", "sicklms200", "sicklms100", "sicks300", "sicktim510")


class LaserLog(NamedTuple):
    """A laser probe log: the robot it names, its header's notes, ARIA's bearings (N,)
    in degrees, the poses (P, 3) in mm and degrees, whether each scan equalled the one
    before it (P,), and MobileSim's ranges (P, N) in mm."""

    robot: str
    subtype: str
    notes: dict[str, str]
    bearings_deg: np.ndarray
    pose: np.ndarray
    same: np.ndarray
    ranges: np.ndarray

    @property
    def noise(self) -> bool:
        """Whether MobileSim's laser noise was on (the ``noise`` note; on by default)."""
        return not self.notes.get("noise", "on").startswith("off")


def _lines(path: Path) -> list[str]:
    try:
        data = path.read_bytes()
        if data[:2] == b"\x1f\x8b":
            data = gzip.decompress(data)
        return data.decode("utf-8").splitlines()
    except FileNotFoundError:
        raise InputError("no such laser probe log", path) from None
    except (OSError, EOFError, UnicodeDecodeError, gzip.BadGzipFile) as err:
        raise InputError(f"cannot read the laser probe log: {err}", path) from None


_NUMBER = re.compile(r"-?\d+(\.\d+)?")


def load(path: str | Path) -> LaserLog:
    """A laser probe log (see the module); problems raise `InputError` with the line."""
    path = Path(path)
    lines = _lines(path)
    if not lines or lines[0].split() != ["#", FORMAT, VERSION]:
        raise InputError(f"not a laser probe log (the first line must be '# {FORMAT} "
                         f"{VERSION}')", path, 1)
    robot = subtype = None
    readings, bearings, notes, rows = None, None, {}, []
    for number, line in enumerate(lines[1:], start=2):
        fields = line.split()
        if not fields:
            continue
        if fields[0] == "#":
            key = fields[1] if len(fields) > 1 else ""
            if key == "robot:":
                if (len(fields) != 5 or fields[3] != "readings:" or not fields[4].isdigit()
                        or not 0 < int(fields[4]) <= MAX_READINGS):
                    raise InputError(f"expected '# robot: NAME readings: N' (N from 1 to "
                                     f"{MAX_READINGS})", path, number)
                robot, readings = fields[2], int(fields[4])
            elif key == "aria:" and len(fields) >= 6 and fields[4] == "subtype":
                subtype = fields[5]
            elif key == "bearings:":
                if readings is None or len(fields) != 2 + readings or not all(
                        _NUMBER.fullmatch(f) for f in fields[2:]):
                    raise InputError(f"expected '# bearings:' and {readings} numbers (one "
                                     "per reading, after the robot line)", path, number)
                bearings = np.array([float(f) for f in fields[2:]])
            elif key.endswith(":") and key not in ("columns:", "laser:"):
                notes[key[:-1]] = " ".join(fields[2:])
            continue
        if readings is None or bearings is None:
            raise InputError("a pose before the '# robot:' and '# bearings:' lines", path,
                             number)
        if len(fields) != 4 + readings or not all(f.lstrip("-").isdigit() for f in fields):
            raise InputError(f"expected {4 + readings} whole numbers (pose, same and "
                             f"{readings} ranges)", path, number)
        rows.append([int(f) for f in fields])
    if not rows:
        raise InputError("the laser probe log has no poses", path)
    table = np.array(rows).reshape(len(rows), 4 + readings)
    return LaserLog(robot, subtype or robot, notes, bearings, table[:, :3],
                    table[:, 3] == 1, table[:, 4:])


# --- MobileSim's models with the laser's noise off ------------------------------------

_DEFINE = re.compile(r"^define\s+(\S+)\s+(\S+)\s*\(", re.MULTILINE)


def _defines(text: str) -> dict[str, tuple[str, str]]:
    """The model file's defines: name -> (parent, body between the outer parentheses)."""
    found = {}
    for match in _DEFINE.finditer(text):
        end = _closing(text, match.end())
        found.setdefault(match.group(1), (match.group(2), text[match.end():end]))
    return found


def _closing(text: str, start: int) -> int:
    """Index of the ``)`` that closes the ``(`` just before ``start`` (comments and
    strings skipped)."""
    depth, k = 1, start
    while k < len(text):
        c = text[k]
        if c == "#":
            k = text.find("\n", k)
            if k < 0:
                break
        elif c == '"':
            k = text.index('"', k + 1)
        elif c == "(":
            depth += 1
        elif c == ")":
            depth -= 1
            if depth == 0:
                return k
        k += 1
    raise InputError("unbalanced parentheses in the model file")


def _quiet_laser(body: str, defines: dict[str, tuple[str, str]]) -> str | None:
    """``body`` with its first laser child's noise set to 0, or None if it has none."""
    for match in re.finditer(r"(?<![\w\-\[\].])([A-Za-z][\w\-]*)\s*\(", _uncommented(body)):
        name, kind = match.group(1), match.group(1)
        while kind in defines and kind not in LASER_TYPES:
            kind = defines[kind][0]
        if name in LASER_TYPES or kind in LASER_TYPES:
            end = _closing(body, match.end())
            return f"{body[:end]} noise 0 reading_angle_error 0 {body[end:]}"
    return None


def _uncommented(text: str) -> str:
    """The text with its comments and strings blanked (same length, same offsets)."""
    return re.sub(r'#[^\n]*|"[^"\n]*"', lambda m: " " * len(m.group(0)), text)


def quiet_models(model_file: Path, names: list[str]) -> str:
    """A model file defining ``<name>-nonoise`` for each model ``name`` of MobileSim's
    ``model_file`` (its PioneerRobotModels.world.inc): the model with its first laser's
    noise and angle error 0. The define that holds the laser is copied with the laser
    changed, and the bodies of the defines between it and the model after it, so the
    copy's laser is its first, as the original's."""
    defines = _defines(Path(model_file).read_text(encoding="utf-8", errors="replace"))
    out = []
    for name in names:
        chain, current = [], name
        while current in defines:
            parent, body = defines[current]
            quiet = _quiet_laser(body, defines)
            chain.insert(0, body if quiet is None else quiet)
            if quiet is not None:
                out.append(f"define {name}{QUIET_SUFFIX} {parent} (\n"
                           + "\n".join(chain) + "\n)\n")
                break
            current = parent
        else:
            raise InputError(f"'{name}' has no laser in {model_file}")
    return "\n".join(out)


# --- recording ----------------------------------------------------------------------

def run(toolchain: tools.Toolchain, poses: dict[str, tuple[maps.Map, np.ndarray]],
        robot: RobotModel, logs: Path, noise: bool = True,
        build_dir: Path | None = None, quiet_build: Path | None = None) -> dict[str, Path]:
    """MobileSim's laser at the poses (whole mm and degrees) of each map, one MobileSim
    run per map, all at once: ``noise`` False runs ``quiet_build`` (a MobileSim built
    without Stage's laser noise) where given, else the model's ``-nonoise`` copy
    (`quiet_models`). Returns each map's log (by the map's key in ``poses``)."""
    logs.mkdir(parents=True, exist_ok=True)
    exe = tools.build_laser_probe(toolchain, build_dir or logs / "build")
    tag = "" if noise else QUIET_SUFFIX
    robot_name, robot_file = robot.name, runner.model_file(robot)
    how = "on" if noise else "off"
    if not noise and quiet_build is not None:
        toolchain = dataclasses.replace(toolchain, mobilesim=Path(quiet_build))
        how = f"off (MobileSim built without ENABLE_LASER_NOISE: {Path(quiet_build).name})"
    elif not noise:
        how = "off (the model's copy with noise 0)"
        if robot_file is not None:
            raise InputError("the laser's noise can be switched off for MobileSim's own "
                             "models only", robot_file)
        robot_file = logs / "nonoise.world.inc"
        inc = toolchain.mobilesim_dir / "PioneerRobotModels.world.inc"
        files.write_text_atomic(robot_file, quiet_models(inc, [robot.name]))
        robot_name = robot.name + QUIET_SUFFIX
    specs = []
    for key, (m, table) in poses.items():
        pose_file = logs / f"{key}{tag}-laser-poses.txt"
        files.write_text_atomic(pose_file, "".join(f"{x} {y} {th}\n" for x, y, th in table))
        map_file = logs / f"{key}-laser.map"
        files.write_text_atomic(map_file, maps.aria_map_text(rosmap.as_aria_map(m)))
        log = logs / f"{key}{tag}-laser.log"
        specs.append(runner.RunSpec(
            name=f"{robot.name}/{key}{tag}", map_file=map_file, log=log, cycles=len(table),
            command=(str(exe), "-mjxbotPoses", str(pose_file.resolve()), "-mjxbotLog",
                     str(log.resolve()), "-mjxbotRobot", robot.name, "-mjxbotHeader",
                     f"noise: {how}"),
            robot=robot_name, robot_file=robot_file, hang_s=runner.PROBE_HANG_S))
    for status in runner.run_all(toolchain, specs):
        if status.error is not None:
            raise InputError(f"the laser probe failed: {status.error}", status.spec.log)
    return {key: spec.log for key, spec in zip(poses, specs)}


# --- against mjxbot's laser -----------------------------------------------------------

@functools.cache
def _program(robot: RobotModel):
    """One compiled program per robot (and shapes): readings at poses (mm, deg) on maps
    by index, each pose's beams turned by its bearing error (rad)."""
    readings = laser.aria_scan(robot.laser, robot.subtype).readings

    def one(field, grids, k, p, error):
        pose = jnp.stack([units.mm_to_m(p[0]), units.mm_to_m(p[1]), units.deg_to_rad(p[2])])
        grid = jax.tree.map(lambda a: a[k], grids)
        return laser.readings_mm(field, grid, pose, robot, jnp.full(readings, error))

    return jax.jit(jax.vmap(one, in_axes=(None, None, 0, 0, 0)))


def readings(loaded: list[maps.Map], map_index: np.ndarray, pose_mm_deg: np.ndarray,
             robot: RobotModel, bearing_error_rad: float = 0.0) -> np.ndarray:
    """mjxbot's noise-free readings (P, N) at the poses (P, 3), pose ``k`` on map
    ``loaded[map_index[k]]``, every beam's bearing off by ``bearing_error_rad``."""
    w = world.build(loaded, robot)
    n = len(pose_mm_deg)
    return np.asarray(_program(robot)(
        jnp.asarray(w.field), jax.tree.map(jnp.asarray, w.scenarios.grid),
        jnp.asarray(map_index, jnp.int32), jnp.asarray(pose_mm_deg, jnp.float32),
        jnp.full(n, bearing_error_rad, jnp.float32)))


def agreement(loaded: list[maps.Map], logs: list[LaserLog], robot: RobotModel) -> dict:
    """How mjxbot's noise-free readings compare with MobileSim's at the poses of each
    map's log (``loaded[k]`` is log ``k``'s map): the share of readings equal, within 1
    and 2 mm, the largest difference, and whether the bearings are ARIA's."""
    counts = {log.ranges.shape[1] for log in logs}
    scan = laser.aria_scan(robot.laser) if robot.laser is not None else None
    if scan is None or counts != {scan.readings}:
        raise InputError(f"the logs hold {sorted(counts)} readings a pose; the "
                         f"{robot.name} robot's laser gives "
                         f"{scan.readings if scan else 0}")
    pose = np.concatenate([log.pose for log in logs])
    measured = np.concatenate([log.ranges for log in logs])
    index = np.concatenate([np.full(len(log.pose), k) for k, log in enumerate(logs)])
    difference = readings(loaded, index, pose, robot) - measured
    bearings = laser.bearings_deg(robot)
    miss = laser.miss_mm(robot.laser)
    return {"poses": len(pose), "readings": int(difference.size),
            "misses": int((measured == miss).sum()),
            "exact": float(np.mean(difference == 0)),
            "within_1_mm": float(np.mean(np.abs(difference) <= 1)),
            "within_2_mm": float(np.mean(np.abs(difference) <= 2)),
            "max_mm": float(np.abs(difference).max()),
            "bearings_match": bool(all(np.allclose(bearings, log.bearings_deg, atol=1e-4)
                                       for log in logs))}


def describe(name: str, result: dict, where: Path | str) -> str:
    return (f"{name}: {result['readings']} laser readings at {result['poses']} poses "
            f"({result['misses']} misses): {100 * result['exact']:.2f} % exact, "
            f"{100 * result['within_1_mm']:.2f} % within 1 mm, largest difference "
            f"{result['max_mm']:.0f} mm; bearings "
            f"{'as' if result['bearings_match'] else 'NOT as'} ARIA's (MobileSim's "
            f"readings: {where})")
