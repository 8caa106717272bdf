"""`mjxbot parity`: every controller with a C++ twin against it on random cycles, and the
check itself: the cycles it draws reach the branches, and a one-character change to a twin
gives a first mismatch."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from toolcheck import program_or_skip

from mjxbot import cli, controllers, parity
from mjxbot.controllers import Observation
from mjxbot.robot import models
from mjxbot.world import laser

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "docs" / "examples" / "p_follower.py"
CYCLES = 400


def run_parity(capsys, twin_builds, *args) -> tuple[int, list[str], str]:
    code = cli.main(["parity", "--build", str(twin_builds), "--cycles", str(CYCLES), *args])
    out, err = capsys.readouterr()
    return code, out.splitlines(), err


@pytest.mark.parametrize("robot", ["peoplebot-sh", "p3dx", "amigo"])
def test_every_observation_field_gets_random_values(robot):
    model = models.get(robot)
    cycles = parity.random_cycles(model, 50, 3)
    fields = set(Observation._fields) - set(parity.LASER_FIELDS)  # a sonar reader's
    assert set(cycles) | set(parity.tables(model)) == fields
    assert cycles["sonar_mm"].shape == (50, len(model.sonar))
    check_exact(cycles)


@pytest.mark.parametrize("robot", ["p3dx-sh-lms200", "amigo-sh-tim3xx"])
def test_a_laser_reader_gets_scans_as_wide_as_its_laser(robot):
    """Every field, the laser's too: a reading per bearing of the robot's laser, within
    its range, walls seen across the side's readings and misses at its maximum."""
    model = models.get(robot)
    cycles = parity.random_cycles(model, 500, 3, reads_laser=True)
    fixed = parity.tables(model, reads_laser=True)
    assert set(cycles) | set(fixed) == set(Observation._fields)
    bearings = laser.bearings_deg(model)
    np.testing.assert_array_equal(fixed["laser_deg"], bearings)
    np.testing.assert_array_equal(fixed["laser_xy_mm"], laser.aria_mount_mm(model.laser))
    scans = cycles["laser_mm"]
    assert scans.shape == (500, len(bearings))
    assert scans.min() >= model.laser.min_mm and scans.max() == laser.miss_mm(model.laser)
    side = scans[:, np.abs(bearings - 90) <= 30]
    assert ((side < 2000).sum(axis=1) >= 5).mean() > 0.1  # enough for a line fit
    check_exact(cycles)


def check_exact(cycles: dict) -> None:
    for name, values in cycles.items():
        assert len(values) == len(cycles["x_mm"]), name
        assert np.all(np.asarray(values, np.float32) == values), f"{name}: not exact in float32"


def test_random_cycles_reach_near_far_sudden_stalled_and_long():
    """Readings near and far, walls that appear from one cycle to the next, readings on
    the landmarks and one off, stalls in bursts, stops and long runs, irregular cycles."""
    robot = models.get("peoplebot-sh")
    marks = parity.landmarks(controllers.ROBUST.twin(), controllers.ROBUST.defaults())
    assert {100, 500, 650, 1000}.issubset(marks[0]) and 1100 in marks[1]
    cycles = parity.random_cycles(robot, 3000, 11, marks)
    sonar = cycles["sonar_mm"]
    assert 0.1 < (sonar < 1000).mean() < 0.5 and (sonar == 5000).mean() > 0.2
    front = sonar[:, np.abs(robot.sonar.th_deg) < 20].min(axis=1)
    assert ((front[:-1] > 2000) & (front[1:] < 1000)).sum() > 20  # sudden walls
    for value in (500, 650, 1000, 1100, 1101):  # the twin's thresholds, and one off
        assert (front == value).sum() >= 3, value
    stalled = cycles["stalled"]
    assert 0.05 < stalled.mean() < 0.4
    assert ((stalled[1:] != stalled[:-1]).sum()) > 40  # bursts, not one long stall
    moved = np.hypot(np.diff(cycles["x_mm"]), np.diff(cycles["y_mm"]))
    assert (moved < 10).mean() > 0.03 and (moved > 100).mean() > 0.1
    steps = np.diff(cycles["time_ms"])
    assert (steps == 100).mean() > 0.8 and ((steps != 100) & (steps < 111)).sum() > 50
    assert (steps > 200).sum() > 5


@pytest.mark.parametrize(("controller", "robot"), [
    ("seed", "peoplebot-sh"), ("fixed", "p3dx"), ("robust", "p3dx"),
    ("laser", "p3dx-sh-lms200"), (str(EXAMPLE), "peoplebot-sh"), (str(EXAMPLE), "amigo")],
    ids=["seed", "fixed-p3dx", "robust-p3dx", "laser-p3dx-lms200", "p_follower",
         "p_follower-amigo"])
def test_controllers_match_their_twins(capsys, twin_builds, controller, robot):
    program_or_skip("g++", "the C++ twin cannot be compiled")
    code, out, _ = run_parity(capsys, twin_builds, "--controller", controller,
                              "--robot", robot, "--seed", "5")
    assert (code, out[-1]) == (0, f"{CYCLES} cycles, no mismatch"), out


def test_the_cycles_reach_every_state_of_the_builtin_controllers(twin_exe, twin_builds):
    for controller in (controllers.SEED, controllers.ROBUST):
        twin_exe(controller)  # compiled here (or skipped without g++), reused by the check
        result = parity.check(controller, models.get("peoplebot-sh"), 1000, 2, twin_builds)
        assert result.mismatch is None
        states = np.bincount(result.jax["state"].astype(int), minlength=6)
        used = 6 if controller is controllers.ROBUST else 5
        assert (states[:used] >= 10).all(), (controller.name, states)


# A one-character change to a twin: (file, text, changed text, controller).
MUTATIONS = [
    ("p_follower.cpp", "FOLLOW_WALL_DISTANCE = 500", "FOLLOW_WALL_DISTANCE = 501", EXAMPLE),
    ("p_follower.cpp", "bool near = side < FIND", "bool near = side > FIND", EXAMPLE),
    ("p_follower.cpp", "blocked = frontSonar <", "blocked = frontSonar >", EXAMPLE),
    ("p_follower.cpp", "pGain = 0.1;", "pGain = 0.2;", EXAMPLE),  # its declared default
    ("seedFsm.cpp", "if (frontSonar < followFrontLimit())",
     "if (frontSonar > followFrontLimit())", "robust"),
    ("seedFsm.h", "OBSTACLE_DISTANCE = 100", "OBSTACLE_DISTANCE = 101", "robust"),
    ("robustFollow.cpp", "ANGLE_RANGE_MM = 2000", "ANGLE_RANGE_MM = 1000", "robust"),
    ("robustFollow.cpp", "mSecSince() > backoffMs", "mSecSince() < backoffMs", "robust"),
    ("wanderAndAvoid.h", "FIND_WALL_DISTANCE 1000", "FIND_WALL_DISTANCE 1001", "seed"),
    ("wanderAndAvoid.cpp", "if (currentDistance > wanderDistance)",
     "if (currentDistance < wanderDistance)", "seed"),
    ("laserFollow.cpp", "FRONT_DEG = 20", "FRONT_DEG = 21", "laser"),
    ("laserFollow.cpp", "if (r < FIT_RANGE_MM)", "if (r > FIT_RANGE_MM)", "laser"),
]
# The robot each controller's changes are checked on: one with the sensor it reads.
MUTATION_ROBOT = {"laser": "p3dx-sh-lms200"}


def copy_twin(folder: Path, into: Path) -> None:
    for path in folder.iterdir():
        if path.suffix in (".cpp", ".h", ".py"):
            shutil.copy(path, into / path.name)


def change_one_character(path: Path, text: str, changed: str) -> None:
    source = path.read_text()
    assert source.count(text) == 1 and len(changed) == len(text)
    assert sum(a != b for a, b in zip(text, changed)) == 1
    path.write_text(source.replace(text, changed))


@pytest.mark.parametrize(("name", "text", "changed", "controller"), MUTATIONS,
                         ids=[f"{m[0]}:{m[2]}" for m in MUTATIONS])
def test_a_one_character_change_to_a_twin_gives_a_first_mismatch(
        tmp_path, twin_exe, twin_builds, name, text, changed, controller):
    original = controllers.get(str(controller))
    twin = original.twin()
    twin_exe(original)
    robot = models.get(MUTATION_ROBOT.get(str(controller), "peoplebot-sh"))
    assert parity.check(original, robot, CYCLES, 5, twin_builds).mismatch is None
    copy_twin(twin.folder, tmp_path)
    change_one_character(tmp_path / name, text, changed)
    copy = controllers.Twin(tuple(tmp_path / s.name for s in twin.sources), twin.cls,
                            twin.define)
    found = parity.check(original, robot, CYCLES, 5, twin_builds, twin=copy).mismatch
    assert found is not None, f"{name}: '{changed}' was not caught"


def test_mjxbot_parity_reports_the_first_mismatch_of_a_changed_twin(
        capsys, tmp_path, twin_builds):
    """The command line on a user's controller file: its twin as it is passes, exit 0;
    with a comparison flipped, the first mismatch (cycle, field, both values), exit 1."""
    program_or_skip("g++", "the C++ twin cannot be compiled")
    spec = str(tmp_path / EXAMPLE.name)
    copy_twin(EXAMPLE.parent, tmp_path)
    code, out, _ = run_parity(capsys, twin_builds, "--controller", spec)
    assert (code, out[-1]) == (0, f"{CYCLES} cycles, no mismatch"), out
    change_one_character(tmp_path / "p_follower.cpp", "bool near = side < FIND",
                         "bool near = side > FIND")
    code, out, _ = run_parity(capsys, twin_builds, "--controller", spec)
    assert code == 1, out
    assert re.fullmatch(r"first mismatch: cycle \d+: \w+: C\+\+ \S+, JAX \S+", out[1]), out
    assert out[2].startswith(f"  inputs of cycle {out[1].split()[3][:-1]}: sonar_mm ["), out


def test_without_gxx_one_line_and_exit_2(capsys, monkeypatch, tmp_path):
    monkeypatch.setenv("MJXBOT_HIDE_TOOLS", "1")
    code = cli.main(["parity", "--controller", "robust", "--build", str(tmp_path)])
    _, err = capsys.readouterr()
    assert code == 2 and len(err.splitlines()) == 1 and "g++ not found" in err, err


def test_a_controller_without_a_twin_is_refused(capsys, tmp_path):
    plain = tmp_path / "plain.py"
    plain.write_text(EXAMPLE.read_text().replace('    cpp_sources = ("p_follower.cpp",)', "")
                     .replace('    cpp_class = "PFollower"\n', ""))
    code = cli.main(["parity", "--controller", str(plain), "--build", str(tmp_path)])
    _, err = capsys.readouterr()
    assert code == 2 and "declares no C++ twin" in err, err
