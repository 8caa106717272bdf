"""The laser controller in JAX against its C++ twin, cycle by cycle.

``mjxbot/aria_cpp/laserFollow.cpp`` (with robustFollow.cpp and seedFsm.cpp, the code
`mjxbot mobilesim --controller laser` builds against the real ARIA) is compiled against
the ARIA stand-in with `mjxbot parity`'s harness (the stand-in's ArLaser holds the scan
the harness reads); the same cycles go through `mjxbot.controllers.LASER.step` in one
jitted `jax.lax.scan` (`mjxbot.parity`). The scans are cast in a random scene around the
robot that changes every few seconds: a wall on each side at 0.1-2.5 m and up to 45 deg
to the heading (or none), a wall ahead at 0.05-5 m (or none) and now and then a short
obstacle, the walls drifting from cycle to cycle, ranges in whole mm; odometry, time and
bursts of stalls are the robust test's.
"""

from __future__ import annotations

import dataclasses
from collections import Counter

import numpy as np
import pytest
from test_robust_faithful import OTHER, compare, observations, with_stalls
from test_seed_faithful import random_batch

from mjxbot.controllers import FOLLOW_WALL_LEFT, FOLLOW_WALL_RIGHT, LASER, RECOVER, STATE_NAMES
from mjxbot.robot import models
from mjxbot.robot.model import SonarTable
from mjxbot.world import laser

SEQUENCES, CYCLES = 8, 2500


@pytest.fixture(scope="module")
def harness(twin_exe):
    return twin_exe(LASER)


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
    """The Observation's fields of ``count`` sequences: the robust test's odometry, time
    and stalls, every sonar reading 5 m, and scans of the scene (`scene_scans`)."""
    base = with_stalls(random_batch(seed=seed), seed)
    rng = np.random.default_rng(seed)
    seqs = {k: np.concatenate([v, v])[:count, :cycles] for k, v in base.items()
            if k in ("x", "y", "th", "time", "stalled")}
    seqs["sonar"] = np.full((count, cycles, len(robot.sonar)), 5000)
    inputs = observations(seqs)
    inputs["laser_mm"] = np.stack([scene_scans(rng, cycles, robot) for _ in range(count)])
    return inputs


@pytest.mark.parametrize("params", [LASER.defaults(), OTHER], ids=["defaults", "other"])
def test_laser_matches_its_cpp_twin_cycle_by_cycle(harness, params):
    robot = models.builtin("p3dx-sh-lms200")
    ours = compare(harness, LASER, sequences(robot, 31), params, np.arange(SEQUENCES) + 5,
                   robot)
    assert ours["state"].size == SEQUENCES * CYCLES == 20_000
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
    ours = compare(harness, LASER, sequences(robot, 7, 3, 1500), OTHER, np.arange(3) + 2,
                   robot)
    following = np.isin(ours["state"], [FOLLOW_WALL_LEFT, FOLLOW_WALL_RIGHT])
    assert following.sum() > 200
