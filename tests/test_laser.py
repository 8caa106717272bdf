"""mjxbot's laser against the real MobileSim's, and as ARIA labels it.

The readings in ``tests/data/mobilesim/lasers/<model>/`` are MobileSim 0.9.8's laser as
ARIA holds it (``scripts/record_laser_readings.py`` made them; its module says how), for
a model of each laser type, at 25 poses of each of map1-3 and the held-out office floor:
``<map>-nonoise-laser.log.gz`` with the laser's noise off (MobileSim 0.9.8 built without
Stage's ``ENABLE_LASER_NOISE``, the model as it is), ``<map>-laser.log.gz`` with
MobileSim's default noise (the release build), at the same poses.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import warnings
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjxbot import controllers, maps, sim, units, world
from mjxbot.errors import InputError
from mjxbot.mobilesim import laser_probe
from mjxbot.robot import models
from mjxbot.world import laser

DATA = Path(__file__).parent / "data" / "mobilesim"
RECORDED = ("p3dx-sh-lms200", "p3dx-sh-lms1xx", "pioneer-lx", "amigo-sh-tim3xx")
MAPS = ("map1", "map2", "map3", "heldout-office")
BRACKET = 9  # bearing errors tried across a laser's angle error, ends included


def _load_map(name: str) -> maps.Map:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # an ARIA map's RobotHome headings: read as MobileSim
        return maps.load_map(name if name in maps.builtin_names()
                             else DATA / "robots" / f"{name}.map")


@functools.cache
def _recorded(name: str):
    """The maps, and the logs with the noise off and on (map by map, the same poses)."""
    quiet = [laser_probe.load(DATA / "lasers" / name / f"{m}-nonoise-laser.log.gz")
             for m in MAPS]
    noisy = [laser_probe.load(DATA / "lasers" / name / f"{m}-laser.log.gz") for m in MAPS]
    for a, b in zip(quiet, noisy):
        assert np.array_equal(a.pose, b.pose)
    return [_load_map(m) for m in MAPS], quiet, noisy


def _poses(logs):
    """Map index (P,) and pose (P, 3) of every pose of the logs, map by map."""
    return (np.concatenate([np.full(len(log.pose), k) for k, log in enumerate(logs)]),
            np.concatenate([log.pose for log in logs]))


@functools.cache
def _ours(name: str) -> np.ndarray:
    """mjxbot's noise-free readings (BRACKET + 1, P, N) at the logs' poses: with no
    bearing error, then with each of BRACKET errors across the laser's angle error (one
    compiled program for them all)."""
    robot = models.builtin(name)
    loaded, quiet, _ = _recorded(name)
    index, pose = _poses(quiet)
    errors = [0.0, *robot.laser.angle_error_rad * np.linspace(-0.5, 0.5, BRACKET)]
    return np.stack([laser_probe.readings(loaded, index, pose, robot, e) for e in errors])


@pytest.mark.parametrize("name", RECORDED)
def test_every_noise_free_reading_is_mobilesims_within_1_mm(name):
    robot = models.builtin(name)
    loaded, quiet, _ = _recorded(name)
    assert all(log.robot == name and not log.noise and log.same.all() for log in quiet)
    _ours(name)  # compiles the program that `agreement` runs
    result = laser_probe.agreement(loaded, quiet, robot)
    print(laser_probe.describe(name, result, DATA / "lasers" / name))
    assert result["poses"] == 100 and result["within_1_mm"] == 1.0
    assert result["exact"] > 0.98  # 1 mm off where a few micrometres decide the mm
    assert result["bearings_match"]


@pytest.mark.parametrize("name", RECORDED)
def test_noisy_readings_lie_within_what_the_noise_allows(name):
    """MobileSim's noisy reading of a beam is the noise-free range of that beam turned
    by a bearing error within +-angle_error / 2, plus a range error within +-noise / 2,
    truncated: within mjxbot's noise-free readings across that bearing bracket (plus the
    largest step between two of its neighbouring bearings, for what lies between them),
    widened by 1 mm (mjxbot's own) and ceil(noise / 2) + 1 (the range error, truncated)."""
    robot = models.builtin(name)
    _, _, noisy = _recorded(name)
    measured = np.concatenate([log.ranges for log in noisy])
    assert all(log.noise for log in noisy)
    bracket = _ours(name)[1:]
    step = np.abs(np.diff(bracket, axis=0)).max(axis=0)
    allow = math.ceil(robot.laser.noise_mm / 2) + 2
    low, high = bracket.min(axis=0) - step - allow, bracket.max(axis=0) + step + allow
    inside = (measured >= low) & (measured <= high)
    flat = (bracket.max(axis=0) - bracket.min(axis=0)) <= 1
    print(f"{name}: {100 * inside.mean():.3f} % within the allowance; where the bearing "
          f"does not matter, MobileSim's noisy minus noise-free ranges are "
          f"{(measured - _ours(name)[0])[flat].std():.2f} mm apart (std)")
    assert inside.all(), np.argwhere(~inside)[:5]


def test_the_range_noise_is_mobilesims():
    """Where the bearing does not matter (the range changes by at most 1 mm across its
    bracket), a noisy reading minus the noise-free one spreads as MobileSim's: uniform
    on +-noise / 2 (2.5 mm for the LMS200), truncated: std sqrt(noise^2 / 12 + 1 / 6)."""
    name = "p3dx-sh-lms200"
    robot = models.builtin(name)
    loaded, quiet, noisy = _recorded(name)
    clean = _ours(name)
    flat = (clean[1:].max(axis=0) - clean[1:].min(axis=0)) <= 1
    theirs = (np.concatenate([log.ranges for log in noisy]) - clean[0])[flat]
    w = jax.tree.map(jnp.asarray, world.build(loaded, robot))
    index, pose = _poses(quiet)

    def one(k, p, key):
        pose_si = jnp.stack([units.mm_to_m(p[0]), units.mm_to_m(p[1]),
                             units.deg_to_rad(p[2])])
        return laser.scan(w.field, world.scenario(w, k).grid, pose_si, key, robot)[0]

    keys = jax.random.split(jax.random.key(7), len(pose))
    ours = np.asarray(jax.jit(jax.vmap(one))(jnp.asarray(index, jnp.int32),
                                             jnp.asarray(pose, jnp.float32), keys))
    ours = (ours - clean[0])[flat]
    expected = math.sqrt(robot.laser.noise_mm ** 2 / 12 + 1 / 6)
    for spread in (theirs, ours):
        assert abs(spread.mean()) < 0.15 and abs(spread.std() / expected - 1) < 0.1
        assert np.abs(spread).max() <= math.ceil(robot.laser.noise_mm / 2) + 1


@pytest.mark.parametrize("name", RECORDED)
def test_bearings_are_arias_labels(name):
    robot = models.builtin(name)
    _, quiet, _ = _recorded(name)
    for log in quiet:
        assert np.allclose(laser.bearings_deg(robot), log.bearings_deg, atol=1e-4)


def test_the_lms200s_beams_and_labels():
    """181 beams 180/181 deg apart from -90 (the last at +89.0055), labelled -90 .. 90."""
    robot = models.builtin("p3dx-sh-lms200")
    scan = laser.aria_scan(robot.laser, robot.subtype)
    assert (scan.readings, scan.start_deg, scan.increment_deg) == (181, -90.0, 1.0)
    labels, offsets = laser.bearings_deg(robot), np.degrees(laser.beam_offsets_rad(robot))
    assert labels[0] == -90.0 and labels[-1] == 90.0 and np.all(np.diff(labels) == 1.0)
    assert offsets[0] == pytest.approx(-90.0) and offsets[-1] == pytest.approx(89.0055, abs=1e-4)
    assert np.allclose(np.diff(offsets), 180.0 / 181.0)


def test_every_laser_of_the_catalog_gets_arias_scan():
    """Each ARIA laser type's readings and labels, as MobileSim counts its beams."""
    expected = {"lms2xx": (181, -90.0, 1.0), "lms1XX": (541, -135.0, 0.5),
                "lms5XX": (191, -95.0, 1.0), "tim5XX": (91, -135.0, 3.0),
                "s3series": (541, -135.0, 0.5)}
    seen = set()
    for name in models.names():
        robot = models.builtin(name)
        if robot.laser is None:
            continue
        scan = laser.aria_scan(robot.laser, robot.subtype)
        got = (scan.readings, scan.start_deg, scan.increment_deg)
        if robot.subtype == "seekurjr":  # its parameter file's -117 .. 117
            assert got == (469, -117.0, 0.5)
        elif robot.laser.aria_type:
            assert got == expected[robot.laser.aria_type], name
        else:  # p2ce: ARIA connects no laser; the model file's own scan
            assert (scan.readings, scan.fov_rad) == (181, math.pi)
        assert not scan.reverse
        assert len(laser.bearings_deg(robot)) == len(laser.beam_offsets_rad(robot))
        seen.add(robot.laser.kind)
    assert seen == {"sicklms200", "sicklms100", "sicks300", "sicktim510"}


def test_reverse_scan_is_undone_by_arias_connect():
    """The Pioneer LX's S300 has reverse_scan in its model file; ARIA's connect sends
    start < end, which turns it off, and MobileSim's readings are in forward order (as
    the noise-free test shows, and reversed they do not fit). A laser ARIA does not
    connect keeps the model file's order."""
    robot = models.builtin("pioneer-lx")
    assert robot.laser.reverse_scan and not laser.aria_scan(robot.laser, robot.subtype).reverse
    _, quiet, _ = _recorded("pioneer-lx")
    measured = np.concatenate([log.ranges for log in quiet])
    assert np.mean(np.abs(_ours("pioneer-lx")[0][:, ::-1] - measured) <= 1) < 0.2
    own = dataclasses.replace(robot, lasers=(dataclasses.replace(robot.laser, aria_type=""),))
    assert laser.aria_scan(own.laser).reverse
    assert laser.beam_offsets_rad(own)[0] > laser.beam_offsets_rad(own)[-1]


def _open_map(tmp_path: Path) -> maps.Map:
    """A wall along x = 0 with two 1.5 m wings, open towards +x."""
    path = tmp_path / "open.mjxmap"
    path.write_text("mjxbot-map 1\nname: open\nstart: 750 0 0\nwall: 0 -3000 0 3000\n"
                    "wall: 0 3000 1500 3000\nwall: 0 -3000 1500 -3000\n")
    return maps.load_map(str(path))


def test_misses_read_the_range_and_near_walls_the_minimum(tmp_path):
    """Facing away from the walls, every LMS200 beam misses: 32767 mm (its 32.767 m,
    truncated); a TiM510 6 m from the wall, facing it, reads its 4 m; one whose centre
    is 20 mm from it reads at least its 50 mm minimum."""
    m = _open_map(tmp_path)
    for name, x_mm, th_deg, check in (
            ("p3dx-sh-lms200", 2000.0, 0.0, lambda r: np.all(r == 32767)),
            ("amigo-sh-tim3xx", 6000.0, 180.0, lambda r: np.all(r == 4000)),
            ("amigo-sh-tim3xx", 20.0 + 105.0, 180.0, lambda r: r.min() == 50)):
        robot = models.builtin(name)
        w, scn = world.one_map(m, robot)
        pose = jnp.array([units.mm_to_m(x_mm), 0.0, units.deg_to_rad(th_deg)], jnp.float32)
        ranges = jax.jit(laser.readings_mm, static_argnums=3)(w.field, scn.grid, pose, robot)
        assert check(np.asarray(ranges)), (name, x_mm)
        assert laser.miss_mm(robot.laser) == {"p3dx-sh-lms200": 32767,
                                              "amigo-sh-tim3xx": 4000}[name]


def test_a_vmapped_batch_reads_what_single_calls_read():
    """32 robots (5792 beams: walked in stages) and each alone (its 181 beams in one
    loop), noise on, the same keys: the same readings, bit for bit."""
    robot = models.builtin("p3dx-sh-lms200")
    w, scn = world.one_map(maps.load_map("map1"), robot)
    keys = jax.random.split(jax.random.key(3), 32)
    poses = jax.vmap(lambda k: world.sample_start(scn, k, "free"))(keys)

    def one(p, k):
        return laser.scan(w.field, scn.grid, p, k, robot)[0]

    batch = np.asarray(jax.jit(jax.vmap(one))(poses, keys))
    single = jax.jit(one)
    alone = np.stack([np.asarray(single(p, k)) for p, k in zip(poses, keys)])
    assert batch.tobytes() == alone.tobytes()


def test_a_malformed_laser_log_names_its_line(tmp_path):
    path = tmp_path / "bad.log"
    path.write_text("# mjxbot-mobilesim-laser-probe 1\n# robot: p3dx readings: 2\n"
                    "# bearings: -90.0 90.0\n1000 1000 0 1 500\n")
    with pytest.raises(InputError, match=f"{path}:4: expected 6 whole numbers"):
        laser_probe.load(path)
    path.write_text("# mjxbot-mobilesim-probe 2\n")
    with pytest.raises(InputError, match=f"{path}:1: not a laser probe log"):
        laser_probe.load(path)


PROBE_CONTROLLER = '''
import jax.numpy as jnp
from mjxbot.controllers import LASER, Readings

class LaserEcho(type(LASER)):
    """The laser controller, its sector readings replaced by what it was given."""
    name = "laser-echo"

    def step(self, params, state, obs):
        new, command, _ = super().step(params, state, obs)
        return new, command, Readings(obs.laser_mm[0], obs.laser_mm[90], obs.laser_deg[0])

CONTROLLER = LaserEcho()
'''


def test_a_laser_controller_sees_the_scan_of_the_last_cycle(tmp_path):
    """A cycle of a controller that reads the laser gets the scan of the pose the cycle
    before it sensed from (ARIA handles MobileSim's laser packets a cycle after the
    sonar's; noise off: `laser.scan`'s readings there) and ARIA's bearings, in whole mm;
    the first cycle gets the start's."""
    path = tmp_path / "echo.py"
    path.write_text(PROBE_CONTROLLER)
    robot = models.builtin("p3dx-sh-lms200")
    cfg = sim.SimConfig(controller=str(path), robot=robot, laser_noise=False)
    w, scn = world.one_map(maps.load_map("map2"), robot)
    ctl = controllers.get(str(path))
    gains = {k: jnp.float32(v) for k, v in ctl.defaults().items()}
    carry, touched = sim.init(cfg, w, scn, jax.random.key(4))
    step = jax.jit(lambda c, t: sim.cycle(cfg, w, scn, gains, c, t))
    scan = jax.jit(lambda p: laser.scan(w.field, scn.grid, p, jax.random.key(0), robot,
                                        noise=False)[0])
    sensed = [carry.move.start]
    for _ in range(4):
        carry, _, info = step(carry, touched)
        touched = jnp.bool_(False)
        expected = np.asarray(scan(sensed[-1]))
        assert float(info.readings.left) == expected[0]
        assert float(info.readings.right) == expected[90]
        assert float(info.readings.front) == -90.0
        assert np.all(expected == np.floor(expected)) and expected.min() > 0
        sensed.append(info.pose)
    assert not np.array_equal(np.asarray(sensed[0]), np.asarray(sensed[-1]))  # it moved
