"""The robot models MobileSim simulates, and each one against the real MobileSim.

The facts come from MobileSim's model file and ARIA's parameter files
(`mjxbot.robot.catalog`). The readings in ``tests/data/mobilesim/robots/`` are the real
MobileSim 0.9.8's with each model's ``-r`` name (``scripts/record_robot_readings.py``
made them; its README says how), per model:

- ``<map>-probe.log``, ``<map>-near-probe.log``: the robot placed at 50 poses of each of
  map1-3 and a held-out office floor (``heldout-office.map``), the first set at least
  0.5 m from any wall, the second 0.35-0.8 m (where a wall-follower lives, and where the
  Pioneer LX's 0.5 m sonar sees anything): every range of ARIA's sonar table there;
- ``motion.log.gz``: the motion probe's experiments in ``motion-room.map``: top speed,
  ramps, turn rates, and stalls against a wall at six headings forward and backward,
  from its far side and in a corner.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from mjxbot import controllers, maps
from mjxbot.errors import InputError
from mjxbot.mobilesim import motion_probe, probe
from mjxbot.robot import model, models

DATA = Path(__file__).parent / "data" / "mobilesim" / "robots"
CHECKED = ("p3dx", "p3dx-sh", "p3at", "p3at-sh", "amigo", "amigo-sh", "powerbot",
           "patrolbot-sh", "pioneer-lx", "peoplebot-sh")
PROBED_MAPS = ("map1", "map2", "map3", "heldout-office")


def _load_map(name: str) -> maps.Map:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # an ARIA map's RobotHome headings: read as MobileSim
        return maps.load_map(name if name in maps.builtin_names() else DATA / f"{name}.map")


# --- the models as data --------------------------------------------------------------------

def test_the_p3dx_is_mobilesims_octagon_scaled_to_its_size():
    """Stage rescales the polygon, written with x and y swapped, to 511 x 400 mm."""
    robot = models.builtin("p3dx")
    corners = {(round(abs(x), 1), round(abs(y), 1)) for x, y in robot.footprint_mm}
    assert corners == {(255.5, 93.9), (153.3, 200.0)}
    assert (robot.length_mm, robot.width_mm) == (511.0, 400.0)
    assert robot.body_offset_mm == (-44.65, 0.0)  # drawn for others, not in collisions
    assert model.is_convex(np.array(robot.footprint_mm))


@pytest.mark.parametrize("name, simulated, listed, dummies, reach_mm", [
    ("p3dx", 16, 16, 0, 5000), ("p3at", 16, 16, 0, 5000), ("amigo", 8, 8, 0, 5000),
    ("powerbot", 32, 32, 4, 5000), ("pioneer-lx", 4, 4, 0, 500),
    ("peoplebot-sh", 24, 32, 0, 5000), ("seekurjr", 0, 0, 0, None),
    ("amigo-sh-tim3xx", 0, 8, 0, None)])
def test_sonar_rings_differ_by_model(name, simulated, listed, dummies, reach_mm):
    robot = models.builtin(name)
    assert len(robot.ring) == simulated and len(robot.sonar) == listed
    assert sum(not t.cast for t in robot.ring) == dummies
    assert robot.has_sonar == (simulated > 0)
    if reach_mm is not None:
        assert max(t.max_mm for t in robot.ring if t.cast) == reach_mm


def test_limits_are_the_models_after_arias_connect():
    p3at, lx, peoplebot = (models.builtin(n) for n in ("p3at", "pioneer-lx", "peoplebot-sh"))
    assert (p3at.limits.max_speed, p3at.limits.max_rot_speed) == (0.6, 0.75)
    # Only the Pioneer LX's parameter file sends its own ramps.
    assert (lx.limits.accel, lx.limits.decel, lx.limits.max_speed) == (0.5, 0.6, 1.8)
    assert peoplebot.limits.accel == p3at.limits.accel == pytest.approx(0.3)
    assert np.rad2deg(peoplebot.limits.head_rot_speed) == pytest.approx(150.0)


def test_side_and_oblique_sonars_are_found_by_angle():
    p3dx, amigo, lx = (models.builtin(n).sonar for n in ("p3dx", "amigo", "pioneer-lx"))
    assert (p3dx.side(0), p3dx.side(1), p3dx.oblique(0), p3dx.oblique(1)) == (0, 7, 1, 6)
    assert (amigo.side(0), amigo.oblique(0)) == (0, 1)  # 90 and 41 deg
    assert lx.side(0) is None and lx.oblique(1) is None
    # Of two facing alike, the front-most: the P3-DX's rear +-90 sonars are 15 and 8.
    assert p3dx.units[15][2] == 90.0 and p3dx.side(0) == 0


def test_normalising_a_polygon_stretches_its_box_to_the_size():
    square = np.array([(0, 0), (2, 0), (2, 1), (0, 1)], float)
    out = model.normalize_polygon(square, 10.0, 4.0)
    assert np.allclose(out, [(-5, -2), (5, -2), (5, 2), (-5, 2)])
    assert np.allclose(model.counter_clockwise(out[::-1])[0], (5, -2))


def test_an_unknown_robot_lists_the_known_ones_in_one_line():
    with pytest.raises(InputError) as err:
        models.get("p4dx")
    message = str(err.value)
    assert "\n" not in message and "p3dx" in message and "FILE:NAME" in message


def test_a_sonar_controller_cannot_run_a_robot_without_sonar():
    assert controllers.get("seed").unfit(models.builtin("seekurjr")) is not None
    assert controllers.get("robust").unfit(models.builtin("p3dx")) is None


# --- each model against the real MobileSim -------------------------------------------------

@pytest.mark.parametrize("name", CHECKED)
def test_the_sonar_reads_what_mobilesim_read_at_400_poses(name):
    robot = models.builtin(name)
    loaded, logs = [], []
    for base in PROBED_MAPS:
        for kind in ("", "-near"):
            logs.append(probe.load(DATA / name / f"{base}{kind}-probe.log"))
            loaded.append(_load_map(base))
    assert {log.robot for log in logs} == {name}
    assert all(log.ranges.shape[1] == len(robot.sonar) for log in logs)
    result = probe.agreement(loaded, logs, robot)
    print(probe.describe(name, result, DATA / name))
    assert result["poses"] == 400 and result["echoes"] > 0.1 * result["rays"]
    assert result["within_1_mm"] == 1.0


@pytest.mark.parametrize("name", CHECKED)
def test_speed_turn_rates_and_footprint_are_mobilesims(name):
    """Top speed, ramps and turn caps as MobileSim drove them, and at each of 16 stalls
    against walls (6 headings, forward and backward, the wall's far side, a corner) the
    robot where MobileSim stopped it is within one 5 mm step of touching mjxbot's wall."""
    log = motion_probe.load(DATA / name / "motion.log.gz")
    assert log.robot == name
    rows = motion_probe.compare(log, models.builtin(name), _load_map("motion-room"))
    print(motion_probe.describe(rows, models.builtin(name)))
    assert sum(r.quantity.startswith("gap") for r in rows) == 16
    assert all(r.agrees for r in rows), [r for r in rows if not r.agrees]


def test_another_models_footprint_does_not_fit_those_stalls():
    """The footprint check tells models apart: the PeopleBot-SH (1 mm longer, 25 mm wider
    than the P3-DX) does not stop where MobileSim stopped the P3-DX."""
    log = motion_probe.load(DATA / "p3dx" / "motion.log.gz")
    rows = motion_probe.compare(log, models.builtin("peoplebot-sh"), _load_map("motion-room"))
    assert sum(not r.agrees for r in rows if r.quantity.startswith("gap")) >= 6


def test_a_malformed_motion_log_names_its_line(tmp_path):
    path = tmp_path / "bad.log"
    path.write_text("# mjxbot-mobilesim-motion-probe 1\n# experiment 0 x: start 1 2\n")
    with pytest.raises(InputError, match=f"{path}:2: malformed experiment"):
        motion_probe.load(path)
