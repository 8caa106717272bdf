"""MobileSim's sonar against mjxbot's: the robot placed at poses drawn from free space
(``aria_cpp/mobilesim_probe.cpp``), every range of ARIA's sonar table there, and how many
of mjxbot's noise-free ranges at the same poses agree with them.

A probe log is text: ``# mjxbot-mobilesim-probe 2``, ``# robot: NAME sonars: N``,
``# aria: type TYPE subtype SUBTYPE``, ``# columns: ...``, then one line per pose of
whole numbers: x mm, y mm, heading deg and the N ranges. Version 1 logs (the PeopleBot-SH
only) have neither the robot nor the aria line and 24 ranges."""

from __future__ import annotations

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
from mjxbot.world import sonar

FORMAT = "mjxbot-mobilesim-probe"
VERSION_1_SONARS = 24  # the PeopleBot-SH's simulated transducers
MAX_SONARS = 64


class ProbeLog(NamedTuple):
    """A probe log: the robot it names, the poses (N, 3) in mm and degrees, and
    MobileSim's ranges (N, sonars)."""

    robot: str
    subtype: str
    pose: np.ndarray
    ranges: np.ndarray


def poses(m: maps.Map, n: int, seed: int, robot: RobotModel) -> np.ndarray:
    """``n`` poses (whole mm and degrees) drawn from the map's free space."""
    _, scn = world.one_map(m, robot)
    keys = jax.random.split(jax.random.key(seed), n)
    drawn = np.asarray(jax.vmap(lambda k: world.sample_start(scn, k, "free"))(keys))
    return np.stack([np.rint(units.m_to_mm(drawn[:, 0])), np.rint(units.m_to_mm(drawn[:, 1])),
                     np.rint(units.rad_to_deg(drawn[:, 2]))], axis=1).astype(int)


def run(toolchain: tools.Toolchain, loaded: list[maps.Map], n: int, seed: int, logs: Path,
        robot: RobotModel) -> list[tuple[maps.Map, Path]]:
    """MobileSim's ranges at ``n`` free poses of each map (one MobileSim run per map)."""
    exe = tools.build_probe(toolchain, logs / "build")
    specs = []
    for m in loaded:
        pose_file = logs / f"{m.name}-probe-poses.txt"
        files.write_text_atomic(pose_file, "".join(f"{x} {y} {th}\n"
                                                   for x, y, th in poses(m, n, seed, robot)))
        map_file = logs / f"{m.name}-probe.map"
        files.write_text_atomic(map_file, maps.aria_map_text(rosmap.as_aria_map(m)))
        log = logs / f"{m.name}-probe.log"
        specs.append(runner.RunSpec(
            name=f"{m.name}-probe", map_file=map_file, log=log, cycles=n,
            command=(str(exe), "-mjxbotPoses", str(pose_file.resolve()), "-mjxbotLog",
                     str(log.resolve()), "-mjxbotRobot", robot.name),
            robot=robot.name, robot_file=runner.model_file(robot),
            hang_s=runner.PROBE_HANG_S))
    for status in runner.run_all(toolchain, specs):
        if status.error is not None:
            raise InputError(f"the sonar probe failed: {status.error}", status.spec.log)
    return [(m, spec.log) for m, spec in zip(loaded, specs)]


def load(path: str | Path) -> ProbeLog:
    """A probe log (see the module); problems raise `InputError` with the line."""
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except FileNotFoundError:
        raise InputError("no such probe log", path) from None
    except (OSError, UnicodeDecodeError) as err:
        raise InputError(f"cannot read the probe log: {err}", path) from None
    first = lines[0].split() if lines else []
    if first not in (["#", FORMAT, "1"], ["#", FORMAT, "2"]):
        raise InputError(f"not a probe log (the first line must be '# {FORMAT} 2')", path, 1)
    robot, subtype, sonars = "peoplebot-sh", "peoplebot-sh", VERSION_1_SONARS
    rows = []
    for number, line in enumerate(lines[1:], start=2):
        fields = line.split()
        if line.startswith("#"):
            if first[2] == "2" and fields[1:2] == ["robot:"]:
                if len(fields) != 5 or fields[3] != "sonars:" or not fields[4].isdigit():
                    raise InputError("expected '# robot: NAME sonars: N'", path, number)
                robot, sonars = fields[2], int(fields[4])
                if sonars > MAX_SONARS:
                    raise InputError(f"more than {MAX_SONARS} sonars", path, number)
            elif first[2] == "2" and fields[1:2] == ["aria:"] and len(fields) == 6:
                subtype = fields[5]
            continue
        if not fields:
            continue
        if len(fields) != 3 + sonars or not all(f.lstrip("-").isdigit() for f in fields):
            raise InputError(f"expected {3 + sonars} whole numbers (pose and {sonars} "
                             "ranges)", path, number)
        rows.append([int(f) for f in fields])
    if not rows:
        raise InputError("the probe log has no poses", path)
    table = np.array(rows).reshape(len(rows), 3 + sonars)
    return ProbeLog(robot, subtype, table[:, :3], table[:, 3:])


def ranges(loaded: list[maps.Map], map_index: np.ndarray, pose_mm_deg: np.ndarray,
           robot: RobotModel) -> np.ndarray:
    """mjxbot's noise-free ranges (N, sonars) of ARIA's table at the poses (N, 3), pose
    ``k`` on map ``loaded[map_index[k]]`` (one compiled program for all the maps)."""
    w = jax.tree.map(jnp.asarray, world.build(loaded, robot))

    def one(k, p):
        scn = world.scenario(w, k)
        pose = jnp.stack([units.mm_to_m(p[0]), units.mm_to_m(p[1]), units.deg_to_rad(p[2])])
        return sonar.measure(w.field, scn.grid, pose, jax.random.key(0), robot, 0.0)

    return np.asarray(jax.jit(jax.vmap(one))(jnp.asarray(map_index, jnp.int32),
                                             jnp.asarray(pose_mm_deg, jnp.float32)))


def agreement(loaded: list[maps.Map], probes: list[ProbeLog], robot: RobotModel) -> dict:
    """How mjxbot's ranges compare with MobileSim's at the poses of each map's probe."""
    logged = {p.ranges.shape[1] for p in probes}  # a version 1 log: the first 24 only
    if len(logged) != 1 or max(logged) > len(robot.sonar):
        raise InputError(f"the probe logs hold {sorted(logged)} ranges a pose; the "
                         f"{robot.name} robot has {len(robot.sonar)}")
    (logged,) = logged
    pose = np.concatenate([p.pose for p in probes])
    measured = np.concatenate([p.ranges for p in probes])
    index = np.concatenate([np.full(len(p.pose), k) for k, p in enumerate(probes)])
    difference = ranges(loaded, index, pose, robot)[:, :logged] - measured
    cast = [i for i, t in enumerate(robot.ring[:logged]) if t.cast]
    reach = np.array([robot.ring[i].max_mm for i in cast])
    return {"poses": len(pose), "readings": int(difference.size),
            "rays": len(pose) * len(cast), "echoes": int((measured[:, cast] < reach).sum()),
            "within_1_mm": float(np.mean(np.abs(difference) <= 1)),
            "within_2_mm": float(np.mean(np.abs(difference) <= 2)),
            "max_mm": float(np.abs(difference).max())}


def describe(name: str, result: dict, log: Path, simulator: str = "MobileSim") -> str:
    return (f"{name}: {result['readings']} readings at {result['poses']} poses "
            f"({result['rays']} rays, {result['echoes']} echoes): "
            f"{100 * result['within_1_mm']:.1f} % within 1 mm, "
            f"{100 * result['within_2_mm']:.1f} % within 2 mm, largest difference "
            f"{result['max_mm']:.0f} mm ({simulator}'s readings: {log})")
