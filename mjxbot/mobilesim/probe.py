"""MobileSim's sonar against mjxbot's: the robot placed at poses drawn from free space
(``aria_cpp/mobilesim_probe.cpp``), the 24 ranges MobileSim returns there, and how many
of mjxbot's noise-free ranges at the same poses agree with them."""

from __future__ import annotations

from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from mjxbot import files, maps, units, world
from mjxbot.errors import InputError
from mjxbot.maps import rosmap
from mjxbot.mobilesim import runner, tools
from mjxbot.robot.peoplebot import NUM_SIMULATED_SONARS as SONARS
from mjxbot.world import sonar

HEADER = "# mjxbot-mobilesim-probe 1"


def poses(m: maps.Map, n: int, seed: int) -> np.ndarray:
    """``n`` poses (whole mm and degrees) drawn from the map's free space."""
    _, scn = world.one_map(m)
    keys = jax.random.split(jax.random.key(seed), n)
    drawn = np.asarray(jax.vmap(lambda k: world.sample_start(scn, k, "free"))(keys))
    return np.stack([np.rint(units.m_to_mm(drawn[:, 0])), np.rint(units.m_to_mm(drawn[:, 1])),
                     np.rint(units.rad_to_deg(drawn[:, 2]))], axis=1).astype(int)


def run(toolchain: tools.Toolchain, loaded: list[maps.Map], n: int, seed: int, logs: Path
        ) -> list[tuple[maps.Map, Path]]:
    """MobileSim's ranges at ``n`` free poses of each map (one MobileSim run per map)."""
    exe = tools.build_probe(toolchain, logs / "build")
    specs = []
    for m in loaded:
        pose_file = logs / f"{m.name}-probe-poses.txt"
        files.write_text_atomic(pose_file, "".join(f"{x} {y} {th}\n"
                                                   for x, y, th in poses(m, n, seed)))
        map_file = logs / f"{m.name}-probe.map"
        files.write_text_atomic(map_file, maps.aria_map_text(rosmap.as_aria_map(m)))
        log = logs / f"{m.name}-probe.log"
        specs.append(runner.RunSpec(
            name=f"{m.name}-probe", map_file=map_file, log=log, cycles=n,
            command=(str(exe), "-mjxbotPoses", str(pose_file.resolve()), "-mjxbotLog",
                     str(log.resolve()))))
    for status in runner.run_all(toolchain, specs):
        if status.error is not None:
            raise InputError(f"the sonar probe failed: {status.error}", status.spec.log)
    return [(m, spec.log) for m, spec in zip(loaded, specs)]


def load(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """A probe log: poses (N, 3) in mm and degrees, and MobileSim's ranges (N, 24)."""
    path = Path(path)
    lines = path.read_text(encoding="utf-8").splitlines()
    if not lines or lines[0].strip() != HEADER:
        raise InputError(f"not a probe log (the first line must be '{HEADER}')", path, 1)
    rows = []
    for number, line in enumerate(lines[1:], start=2):
        if line.startswith("#") or not line.strip():
            continue
        fields = line.split()
        if len(fields) != 3 + SONARS or not all(f.lstrip("-").isdigit() for f in fields):
            raise InputError(f"expected {3 + SONARS} whole numbers (pose and {SONARS} "
                             "ranges)", path, number)
        rows.append([int(f) for f in fields])
    if not rows:
        raise InputError("the probe log has no poses", path)
    table = np.array(rows)
    return table[:, :3], table[:, 3:]


def ranges(m: maps.Map, pose_mm_deg: np.ndarray) -> np.ndarray:
    """mjxbot's noise-free ranges (N, 24) of the simulated transducers at the poses."""
    w, scn = world.one_map(m)

    def one(p):
        origins, headings = sonar.transducer_poses(units.mm_to_m(p[0]), units.mm_to_m(p[1]),
                                                   units.deg_to_rad(p[2]))
        return sonar.measure(w.field, scn.grid, origins, headings, jax.random.key(0), 0.0)

    out = jax.jit(jax.vmap(one))(jnp.asarray(pose_mm_deg, jnp.float32))
    return np.asarray(out)[:, :SONARS]


def agreement(m: maps.Map, probe: tuple[np.ndarray, np.ndarray]) -> dict:
    """How mjxbot's ranges compare with MobileSim's at the probe's poses."""
    pose, measured = probe
    difference = ranges(m, pose) - measured
    return {"poses": len(pose), "rays": int(difference.size),
            "echoes": int((measured < 5000).sum()),
            "within_1_mm": float(np.mean(np.abs(difference) <= 1)),
            "within_2_mm": float(np.mean(np.abs(difference) <= 2)),
            "max_mm": float(np.abs(difference).max())}


def describe(name: str, result: dict, log: Path, simulator: str = "MobileSim") -> str:
    return (f"{name}: {result['rays']} rays at {result['poses']} poses ({result['echoes']} "
            f"echoes): {100 * result['within_1_mm']:.1f} % within 1 mm, "
            f"{100 * result['within_2_mm']:.1f} % within 2 mm, largest difference "
            f"{result['max_mm']:.0f} mm ({simulator}'s readings: {log})")
