"""The laser controller in JAX against its C++ twin, cycle by cycle.

``mjxbot/aria_cpp/laserFollow.cpp`` (with robustFollow.cpp and seedFsm.cpp, the code
`mjxbot mobilesim --controller laser` builds against the real ARIA) is compiled against
the ARIA stand-in of ``tests/seed_cpp`` (its ArLaser holds the scan the harness reads)
with ``twin_harness.cpp -DMJXBOT_LASER``; the same cycles go through
`mjxbot.controllers.LASER.step` in one jitted `jax.lax.scan`. The scans are cast in a
random scene around the robot that changes every few seconds: a wall on each side at
0.1-2.5 m and up to 45 deg to the heading (or none), a wall ahead at 0.05-5 m (or none)
and now and then a short obstacle, the walls drifting from cycle to cycle, ranges in
whole mm; odometry, time and bursts of stalls are the robust test's.
"""

from __future__ import annotations

import dataclasses
import functools
import subprocess
from collections import Counter

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from test_robust_faithful import CPP_DIR, OTHER, SOURCE_DIR, with_stalls
from test_seed_faithful import random_batch, sonar_table_line
from toolcheck import program_or_skip

from mjxbot.controllers import (
    FOLLOW_WALL_LEFT,
    FOLLOW_WALL_RIGHT,
    LASER,
    RECOVER,
    STATE_NAMES,
    Observation,
)
from mjxbot.robot import models
from mjxbot.robot.model import SonarTable
from mjxbot.world import laser

OUTPUTS = ("state", "speed", "delta_heading", "filtered_left", "filtered_right",
           "i_left", "i_right", "stall_count", "obstacle_left", "recover_left", "start_x",
           "start_y", "wander_distance", "left", "right", "front")
# float32 against double: the line fit, the filter and the output carry rounding.
TOLERANCE = {"delta_heading": 1e-2, "filtered_left": 1e-2, "filtered_right": 1e-2,
             "left": 1e-2, "right": 1e-2, "i_left": 1e-1, "i_right": 1e-1}
SEQUENCES, CYCLES = 8, 2500


@pytest.fixture(scope="module")
def harness(tmp_path_factory):
    gxx = program_or_skip("g++", "the C++ twin cannot be compiled to compare the JAX "
                          "controller with it")
    exe = tmp_path_factory.mktemp("laser") / "laser_harness"
    proc = subprocess.run(
        [gxx, "-std=c++17", "-O1", "-Wall", "-Wextra", "-DMJXBOT_LASER", "-I", str(CPP_DIR),
         "-I", str(SOURCE_DIR), "-o", str(exe), str(CPP_DIR / "twin_harness.cpp")],
        capture_output=True, text=True, check=False)
    assert proc.returncode == 0, f"compiling the laser harness failed:\n{proc.stderr}"
    assert "warning" not in proc.stderr, proc.stderr
    return exe


def _ray_segment(o, bearing, a, b):
    """Distance along rays from ``o`` (2,) at ``bearing`` (N,) rad to the segments a-b
    (T, 2) each (inf where missed)."""
    u = np.stack([np.cos(bearing), np.sin(bearing)], -1)[None]  # (1, N, 2)
    v = (b - a)[:, None, :]
    w = (a[:, None, :] - o)
    cross = u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]
    flat = np.abs(cross) < 1e-9
    cross = np.where(flat, 1.0, cross)
    t = (w[..., 0] * v[..., 1] - w[..., 1] * v[..., 0]) / cross
    s = (w[..., 0] * u[..., 1] - w[..., 1] * u[..., 0]) / cross
    return np.where(~flat & (t > 0) & (s >= 0) & (s <= 1), t, np.inf)


def _regimes(rng, n: int, draw) -> np.ndarray:
    """Per cycle, a value drawn anew every 10-80 cycles (``draw(rng)``)."""
    out = np.empty(n)
    t = 0
    while t < n:
        span = int(rng.integers(10, 80))
        out[t:t + span] = draw(rng)
        t += span
    return out


def scene_scans(rng, n: int, robot) -> np.ndarray:
    """``n`` scans (n, N) of the robot's laser (whole mm; a miss reads the maximum) in
    the random scene of the module."""
    bearing = np.deg2rad(laser.bearings_deg(robot).astype(np.float64))
    mount = np.array([robot.laser.aria_x_mm, robot.laser.aria_y_mm])
    far = 20_000.0
    ranges = np.full((n, len(bearing)), np.inf)
    for side in (1.0, -1.0):
        present = _regimes(rng, n, lambda r: r.random() < 0.8) > 0.5
        dist = _regimes(rng, n, lambda r: r.uniform(100, 2500)) + np.cumsum(
            rng.normal(0, 3, n))
        dist = np.clip(dist, 60, 4000)
        angle = np.deg2rad(_regimes(rng, n, lambda r: r.uniform(-45, 45)))
        centre = np.stack([np.zeros(n), side * dist], -1)
        d = np.stack([np.cos(angle), side * np.sin(angle)], -1) * far
        hit = _ray_segment(mount, bearing, centre - d, centre + d)
        ranges = np.minimum(ranges, np.where(present[:, None], hit, np.inf))
    present = _regimes(rng, n, lambda r: r.random() < 0.7) > 0.5
    ahead = np.clip(_regimes(rng, n, lambda r: r.uniform(50, 5000)), 30, 8000)
    tilt = np.deg2rad(_regimes(rng, n, lambda r: r.uniform(-40, 40)))
    centre = np.stack([ahead, np.zeros(n)], -1)
    d = np.stack([-np.sin(tilt), np.cos(tilt)], -1) * far
    ranges = np.minimum(ranges, np.where(present[:, None], _ray_segment(
        mount, bearing, centre - d, centre + d), np.inf))
    clutter = _regimes(rng, n, lambda r: r.random() < 0.25) > 0.5
    spot = np.stack([_regimes(rng, n, lambda r: r.uniform(100, 1500)),
                     _regimes(rng, n, lambda r: r.uniform(-1500, 1500))], -1)
    half = np.stack([np.full(n, 150.0), np.full(n, 80.0)], -1)
    ranges = np.minimum(ranges, np.where(clutter[:, None], _ray_segment(
        mount, bearing, spot - half, spot + half), np.inf))
    miss = laser.miss_mm(robot.laser)
    mm = np.floor(ranges)
    return np.where(np.isfinite(mm) & (mm < miss), np.maximum(mm, robot.laser.min_mm),
                    miss).astype(np.int64)


def sequences(robot, seed: int, count: int = SEQUENCES, cycles: int = CYCLES) -> dict:
    base = with_stalls(random_batch(seed=seed), seed)
    rng = np.random.default_rng(seed)
    seqs = {k: np.concatenate([v, v])[:count, :cycles] if v.ndim > 1 else v
            for k, v in base.items() if k in ("x", "y", "th", "time", "stalled")}
    seqs["laser"] = np.stack([scene_scans(rng, cycles, robot) for _ in range(count)])
    return seqs


def run_cpp(harness, seq: dict, srand: int, params: dict | None, robot) -> dict:
    sonars = len(robot.sonar)
    bearings = laser.bearings_deg(robot)
    mount = laser.aria_mount_mm(robot.laser)
    lines = [sonar_table_line(robot.sonar),
             " ".join([str(len(bearings)), f"{mount[0]:g}", f"{mount[1]:g}",
                       *(f"{b:.9g}" for b in bearings)])]
    sonar = " ".join(["5000"] * sonars)
    for k in range(len(seq["x"])):
        lines.append(" ".join([sonar, " ".join(map(str, seq["laser"][k].tolist())),
                               f"{float(seq['x'][k])!r} {float(seq['y'][k])!r}",
                               f"{seq['th'][k]:.3f}",
                               str(seq["time"][k]), str(int(seq["stalled"][k]))]).strip())
    args = [str(harness), str(srand), *(f"{k}={v!r}" for k, v in (params or {}).items())]
    proc = subprocess.run(args, input="\n".join(lines) + "\n", capture_output=True,
                          text=True, check=False)
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout.splitlines()
    rows = np.array(" ".join(r[2:] for r in out[1:]).split(), np.float64)
    rows = rows.reshape(len(seq["x"]), len(OUTPUTS))
    return {name: rows[:, k] for k, name in enumerate(OUTPUTS)}


@functools.partial(jax.jit, static_argnames="robot")
def run_ours(params, srands, scans, x, y, th, time_ms, stalled, robot):
    bearings = jnp.asarray(laser.bearings_deg(robot))
    mount = jnp.asarray(laser.aria_mount_mm(robot.laser))
    sonar = jnp.full(len(robot.sonar), 5000.0, jnp.float32)

    def one(srand, *xs):
        def body(state, cycle):
            scan, xx, yy, tt, ms, st = cycle
            obs = Observation(sonar, robot.sonar, xx, yy, tt, ms, st, scan, bearings, mount)
            new, cmd, rd = LASER.step(params, state, obs)
            return new, (new.mode, cmd.speed_mm_s, cmd.delta_heading_deg,
                         new.pid.filtered[0], new.pid.filtered[1], new.pid.i_state[0],
                         new.pid.i_state[1], new.stall_count, new.obstacle_left,
                         new.recover_left, new.start_wander_x_mm, new.start_wander_y_mm,
                         new.wander_distance_mm, rd.left, rd.right, rd.front)

        return jax.lax.scan(body, LASER.init(srand), xs)[1]

    return jax.vmap(one)(srands, scans, x, y, th, time_ms, stalled)


def compare(harness, seqs: dict, params: dict, srands, robot) -> dict:
    f32 = {k: jnp.float32(v) for k, v in params.items()}
    ours = run_ours(f32, jnp.asarray(srands, jnp.uint32),
                    *(jnp.asarray(seqs[k], dtype) for k, dtype in (
                        ("laser", jnp.float32), ("x", jnp.float32), ("y", jnp.float32),
                        ("th", jnp.float32), ("time", jnp.int32), ("stalled", bool))),
                    robot=robot)
    ours = {name: np.asarray(v, np.float64) for name, v in zip(OUTPUTS, ours)}
    given = None if params == LASER.defaults() else params
    runs = [run_cpp(harness, {k: v[b] for k, v in seqs.items()}, int(srands[b]), given, robot)
            for b in range(len(srands))]
    cpp = {name: np.stack([r[name] for r in runs]) for name in OUTPUTS}
    mismatches = {}
    for name in OUTPUTS:
        a, b = ours[name], cpp[name]
        same = (a == b) | (np.abs(a - b) <= TOLERANCE.get(name, 0.0))
        mismatches[name] = int((~same).sum())
    assert sum(mismatches.values()) == 0, mismatches
    return ours


@pytest.mark.parametrize("params", [LASER.defaults(), OTHER], ids=["defaults", "other"])
def test_laser_matches_its_cpp_twin_cycle_by_cycle(harness, params):
    robot = models.builtin("p3dx-sh-lms200")
    ours = compare(harness, sequences(robot, 31), params, np.arange(SEQUENCES) + 5, robot)
    counts = Counter(ours["state"].astype(int).ravel().tolist())
    assert all(counts[s] >= 100 for s in range(len(STATE_NAMES))), counts
    following = np.isin(ours["state"], [FOLLOW_WALL_LEFT, FOLLOW_WALL_RIGHT])
    # Following on fitted lines (within the fit's reach), and on the nearest reading.
    assert (following & (ours["left"] < 900)).sum() > 300
    assert (ours["state"] == RECOVER).sum() > 100


def test_without_a_side_sonar_the_distance_is_from_the_centre(harness):
    """The Amigo's TiM510 (91 readings, 3 deg apart) on the Amigo with an empty sonar
    table: the side's distance is measured from the robot's centre; the twin and the
    JAX controller agree there too, and follow walls."""
    robot = dataclasses.replace(models.builtin("amigo-sh-tim3xx"), sonar=SonarTable(()))
    assert robot.sonar.side(0) is None
    ours = compare(harness, sequences(robot, 7, 3, 1500), OTHER, np.arange(3) + 2, robot)
    following = np.isin(ours["state"], [FOLLOW_WALL_LEFT, FOLLOW_WALL_RIGHT])
    assert following.sum() > 200
