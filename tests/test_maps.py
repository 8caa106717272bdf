"""Map loading: built-in maps, the .mjxmap format, ARIA .map import, and fuzzed files.

Every problem with a user's map must be an `InputError` whose text is
``file:line: what is wrong``; anything else escaping `load_map` is a bug.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from mjxbot import maps, world
from mjxbot.errors import InputError, one_line
from mjxbot.maps import ariamap, mjxmap
from mjxbot.robot import models

PEOPLEBOT = models.builtin(models.DEFAULT)

DATA = Path(__file__).parent / "data" / "maps"

# A 4 m x 3 m room; the line numbers below are those of this text.
ROOM = """\
# test room
mjxbot-map 1
name: room
description: A 4 m x 3 m room.
start: 2000 1500 0
wall: 0 0 4000 0
wall: 4000 0 4000 3000
wall: 4000 3000 0 3000
wall: 0 3000 0 0
"""


def write(tmp_path: Path, text: str | bytes, name: str = "test.mjxmap") -> Path:
    path = tmp_path / name
    path.write_bytes(text.encode("utf-8") if isinstance(text, str) else text)
    return path


def edit(text: str, line: int, new: str | None) -> str:
    """``text`` with its line ``line`` (1-based) replaced by ``new`` (None: deleted)."""
    lines = text.rstrip("\n").split("\n")
    lines[line - 1: line] = [] if new is None else [new]
    return "\n".join(lines) + "\n"


def load(path: Path | str) -> maps.Map:
    """A map as the commands load it: parsed, then its world built and its starts checked."""
    m = maps.load_map(str(path))
    world.map_geometry(m, PEOPLEBOT)
    return m


def expect_error(path: Path | str, line: int | None, *words: str) -> str:
    """Loads ``path``, which must fail at ``line`` with a message containing ``words``."""
    with pytest.raises(InputError) as info:
        load(path)
    message = str(info.value)
    where = one_line(f"{path}:{line}: " if line is not None else f"{path}: ")
    assert message.startswith(where), message
    assert info.value.line == line, message
    assert len(message.splitlines()) == 1, message
    for word in words:
        assert word.lower() in message.lower(), (word, message)
    return message


# --- built-in maps ------------------------------------------------------------------


@pytest.mark.parametrize("name", ["map1", "map2", "map3"])
def test_builtin_maps_load(name):
    m = maps.load_map(name)
    assert name in maps.builtin_names()
    assert m.name == name
    assert m.walls_mm.shape[1] == 4 and len(m.walls_mm) >= 8
    assert m.starts.shape[1] == 3 and len(m.starts) >= 1
    assert len(m.wall_lines) == len(m.walls_mm) and all(m.wall_lines)
    assert len(m.start_lines) == len(m.starts) and all(m.start_lines)
    assert m.points_mm.shape == (0, 2)
    assert len(world.map_geometry(m, PEOPLEBOT).free_mm) > 100
    assert re.search(r"\b10 m x 8 m\b", m.description), m.description
    assert m.notes == ()


# --- the .mjxmap format -------------------------------------------------------------


def test_fixture_room_comments_blank_lines_several_starts():
    m = maps.load_map(str(DATA / "room.mjxmap"))
    assert m.name == "room"
    assert m.description == "A 5 m x 4 m test room with a 1 m square block in its middle."
    np.testing.assert_array_equal(m.starts, [[1000, 1000, 0], [4000, 3000, 180],
                                             [1000, 3000, -90.5]])
    assert m.start_lines == (7, 8, 9)
    assert len(m.walls_mm) == 8
    np.testing.assert_array_equal(m.walls_mm[1], [5000, 0, 5000, 4000])
    assert m.wall_lines == (12, 13, 14, 15, 17, 18, 19, 20)
    assert m.bounds_mm == (0.0, 0.0, 5000.0, 4000.0)
    # free space all around the block, none inside it
    free = world.map_geometry(m, PEOPLEBOT).free_mm
    assert len(free) > 100
    inside = (free[:, 0] > 2000) & (free[:, 0] < 3000) & (free[:, 1] > 1500) & (
        free[:, 1] < 2500)
    assert not inside.any()


def test_room_text_loads(tmp_path):
    m = maps.load_map(str(write(tmp_path, ROOM)))
    assert m.name == "room" and m.description == "A 4 m x 3 m room."
    assert m.source == str(tmp_path / "test.mjxmap")
    assert m.start_lines == (5,) and m.wall_lines == (6, 7, 8, 9)


def test_crlf_and_bom(tmp_path):
    plain = maps.load_map(str(write(tmp_path, ROOM, "plain.mjxmap")))
    raw = b"\xef\xbb\xbf" + ROOM.replace("\n", "\r\n").encode()
    m = maps.load_map(str(write(tmp_path, raw, "dos.mjxmap")))
    np.testing.assert_array_equal(m.walls_mm, plain.walls_mm)
    np.testing.assert_array_equal(m.starts, plain.starts)
    assert m.name == "room" and m.description == plain.description
    assert m.wall_lines == plain.wall_lines
    # and the line numbers of errors stay right
    bad = b"\xef\xbb\xbf" + edit(ROOM, 7, "wall: 4000 0 4000").replace("\n", "\r\n").encode()
    expect_error(write(tmp_path, bad, "bad.mjxmap"), 7, "needs 4 numbers", "got 3")


def test_trailing_comments_and_odd_but_valid_numbers(tmp_path):
    text = ROOM.replace("mjxbot-map 1", "mjxbot-map 1  # version one")
    text = text.replace("name: room", "name: room   # the name")
    text = text.replace("start: 2000 1500 0", "start: +2000 1.5e3 -0  # centre")
    text = text.replace("wall: 0 0 4000 0", "wall:0 0 4000. 0#bottom")
    m = maps.load_map(str(write(tmp_path, text)))
    assert m.name == "room"
    np.testing.assert_array_equal(m.starts, [[2000, 1500, 0]])
    np.testing.assert_array_equal(m.walls_mm[0], [0, 0, 4000, 0])


def test_description_keeps_hash(tmp_path):
    text = ROOM.replace("A 4 m x 3 m room.", "Room #3, 4 m x 3 m.")
    assert maps.load_map(str(write(tmp_path, text))).description == "Room #3, 4 m x 3 m."


def test_line_numbers_count_newlines_only(tmp_path):
    # A form feed, NEL or line separator inside a line is not a line break to an editor.
    for odd in ("\x0c", "\x85", "\u2028", "\x1e"):
        text = edit(ROOM, 4, f"description: A 4 m{odd}x 3 m room.")
        expect_error(write(tmp_path, edit(text, 6, "wall: 0 0 4000")), 6, "needs 4")


def test_one_line_messages_for_control_characters(tmp_path):
    for odd in ("\x0c", "\x85", "\u2028", "\x1b[31m", "\x0b"):
        expect_error(write(tmp_path, edit(ROOM, 4, f"col{odd}our: red")), 4, "unknown key")
        expect_error(write(tmp_path, edit(ROOM, 6, f"wall: 0 0 4{odd}1 0")), 6, "wall")


def _rooms_with_errors():
    cases = [
        # (line, replacement (None: delete), error line, words in the message)
        (2, "mjxbot-map", 2, ["no format version"]),
        (2, "mjxbot-map 2", 2, ["unsupported", "version '2'"]),
        (2, "mjxbot-map 1 2", 2, ["unsupported", "version '1 2'"]),
        (2, "mjxbotmap 1", 2, ["not an mjxbot map"]),
        (2, "2D-Map", 2, ["not an mjxbot map"]),
        (2, None, 2, ["not an mjxbot map"]),  # name: is then the first line
        (4, "colour: red", 4, ["unknown key 'colour'"]),
        (4, "Wall: 0 0 1 1", 4, ["unknown key 'Wall'"]),
        (6, "wall 0 0 4000 0", 6, ["expected 'key: value'"]),
        (6, "wall: 0 0 4000 x", 6, ["'x' is not a number"]),
        (6, "wall: 0 0 4,000 0", 6, ["'4,000' is not a number"]),
        (6, "wall: 0 0 4_000 0", 6, ["'4_000' is not a number"]),
        (6, "wall: 0 0 ٤٠٠٠ 0", 6, ["is not a number"]),
        (6, "wall: 0 0 0x10 0", 6, ["'0x10' is not a number"]),
        (6, "wall: 0 0 4000", 6, ["needs 4 numbers", "got 3"]),
        (6, "wall:", 6, ["needs 4 numbers", "got 0"]),
        (6, "wall: 0 0 4000 0 0", 6, ["needs 4 numbers", "got 5"]),
        (5, "start: 2000 1500", 5, ["needs 3 numbers", "got 2"]),
        (5, "start: 2000 1500 0 0", 5, ["needs 3 numbers", "got 4"]),
        (6, "wall: 0 0 nan 0", 6, ["'nan' is not a finite number"]),
        (6, "wall: 0 0 NaN 0", 6, ["'NaN' is not a finite number"]),
        (6, "wall: 0 0 inf 0", 6, ["'inf' is not a finite number"]),
        (5, "start: 2000 1500 -Infinity", 5, ["is not a finite number"]),
        (6, "wall: 0 0 1e309 0", 6, ["1e309 is out of range"]),
        (6, "wall: 0 0 2e6 0", 6, ["out of range"]),
        (6, "wall: -1000001 0 4000 0", 6, ["out of range"]),
        (5, "start: 2000 1500 1e7", 5, ["out of range"]),
        (6, "wall: 100 100 100 100", 6, ["zero length"]),
        (6, "wall: 0 0 -0 0", 6, ["zero length"]),
        (3, None, None, ["no 'name:' line"]),
        (3, "name: my room", 3, ["name 'my room'", "letters"]),
        (3, "name: café", 3, ["letters"]),
        (3, "name:", 3, ["name is empty"]),
        (3, "name: # nothing", 3, ["name is empty"]),
        (5, None, None, ["no 'start:' line"]),
        (5, "start: 5000 1500 0", 5, ["outside the map"]),
        (5, "start: 2000 -1 0", 5, ["outside the map"]),
        (5, "start: 0 1500 0", 5, ["overlap a wall"]),  # on a wall
        (5, "start: 200 1500 0", 5, ["overlap a wall"]),  # its back through the wall
        (5, "start: 1500 200 90", 5, ["overlap a wall"]),
    ]
    for line, new, error_line, words in cases:
        yield pytest.param(edit(ROOM, line, new), error_line, words,
                           id=f"{line}:{new}")
    room = ROOM.rstrip("\n").split("\n")
    yield pytest.param("\n".join([*room, "wall: 0 0 4000 0"]) + "\n", 10,
                       ["duplicate wall", "line 6"], id="duplicate")
    yield pytest.param("\n".join([*room, "wall: 4000 0 0 0"]) + "\n", 10,
                       ["duplicate wall", "line 6"], id="duplicate-reversed")
    yield pytest.param("\n".join([*room, "name: again"]) + "\n", 10,
                       ["name given twice", "line 3"], id="name-twice")
    yield pytest.param("\n".join([*room, "wall: 1500 1500 2500 1500"]) + "\n", 5,
                       ["overlap a wall"], id="wall-through-start")
    yield pytest.param("\n".join(room[:5]) + "\n", None, ["no walls"], id="no-walls")


@pytest.mark.parametrize(("text", "line", "words"), list(_rooms_with_errors()))
def test_mjxmap_errors(tmp_path, text, line, words):
    expect_error(write(tmp_path, text), line, *words)


def test_no_free_space(tmp_path):
    # The robot fits in a 700 x 500 mm box, but cannot turn round in it.
    text = """\
mjxbot-map 1
name: box
start: 350 250 0
wall: 0 0 700 0
wall: 700 0 700 500
wall: 700 500 0 500
wall: 0 500 0 0
"""
    expect_error(write(tmp_path, text), 3, "no free space")


def test_too_many_records(tmp_path, monkeypatch):
    monkeypatch.setattr(mjxmap, "MAX_RECORDS", 5)
    text = ROOM + "point: 1000 1000\npoint: 1200 1000\n"
    expect_error(write(tmp_path, text), 11, "too many walls and points", "at most 5")


def test_points_in_mjxbot_maps(tmp_path):
    m = load(write(tmp_path, ROOM + "point: 1000 1000  # a post\npoint: 3000 2500\n"))
    np.testing.assert_array_equal(m.points_mm, [[1000, 1000], [3000, 2500]])
    expect_error(write(tmp_path, ROOM + "wall: 1 1 1 1\n"), 10, "zero length", "point:")


def test_too_many_starts(tmp_path):
    starts = [f"start: {1000 + 100 * i} 1500 0" for i in range(maps.MAX_STARTS + 1)]
    text = edit(ROOM, 5, "\n".join(starts))
    expect_error(write(tmp_path, text), 5 + maps.MAX_STARTS, "too many start poses")


def test_empty_and_comment_only_files(tmp_path):
    expect_error(write(tmp_path, ""), None, "empty")
    expect_error(write(tmp_path, "\n\n  \n# nothing\n\r\n"), None, "empty")
    expect_error(write(tmp_path, b"\xef\xbb\xbf"), None, "empty")


def test_binary_and_non_utf8_files(tmp_path):
    expect_error(write(tmp_path, b"\x7fELF\x02\x01\x01\x00\x00\x00"), None, "binary")
    latin1 = edit(ROOM, 4, "description: caf\xe9").encode("latin-1")
    expect_error(write(tmp_path, latin1), 4, "not utf-8")
    utf16 = ROOM.encode("utf-16")
    expect_error(write(tmp_path, utf16), None, "binary")


def test_directory_missing_path_and_odd_paths(tmp_path):
    expect_error(tmp_path, None, "is a directory")
    message = expect_error(tmp_path / "nope.mjxmap", None, "no such map file")
    assert "map1, map2, map3" in message
    expect_error(tmp_path / "nope" / "deeper.map", None, "no such map file")
    expect_error("map4", None, "no such map", "map1, map2, map3")
    expect_error(tmp_path / ("x" * 300), None, "cannot read")
    expect_error("bad\x00name", None, "cannot read")
    expect_error("/dev/null", None, "not a regular file")


def test_file_too_large(tmp_path):
    path = tmp_path / "huge.mjxmap"
    with path.open("wb") as out:
        out.truncate(maps.MAX_FILE_BYTES + 1)  # sparse: costs no disk
    expect_error(path, None, "too large")


# --- ARIA import --------------------------------------------------------------------


def test_aria_fixture():
    """Every line is a wall, as the file gives it (Stage draws a line and its reverse
    differently, and a zero-length one not at all); every DATA point is an obstacle."""
    path = DATA / "lab.map"
    m = load(path)
    assert m.name == "lab" and "lab.map" in m.description
    np.testing.assert_array_equal(m.walls_mm, [[0, 0, 6000, 0], [6000, 0, 6000, 4000],
                                               [6000, 4000, 0, 4000], [0, 4000, 0, 0],
                                               [3000, 3000, 3000, 3000], [6000, 0, 0, 0]])
    np.testing.assert_array_equal(m.points_mm, [[10, 2000], [3000, 40], [3000, 1000]])
    assert m.wall_lines == (14, 15, 16, 17, 18, 19)
    # RobotHome is the start, its heading read as MobileSim reads it (90 rad); the Dock and
    # the Goal are not starts.
    assert m.starts[0, :2].tolist() == [1500, 2000]
    assert m.starts[0, 2] == pytest.approx(np.rad2deg(90.0) % 360.0 - 360.0 * (
        np.rad2deg(90.0) % 360.0 > 180.0))
    assert m.start_lines == (9,)
    notes = "\n".join(m.notes)
    assert "1 zero-length line(s)" in notes
    assert "read as radians" in notes
    assert "no obstacle in MobileSim, left out: 1 Goal" in notes


def test_aria_dock_when_no_robot_home(tmp_path):
    text = (DATA / "lab.map").read_text().replace("Cairn: RobotHome", "Cairn: Goal")
    m = maps.load_map(str(write(tmp_path, text, "dock.map")))
    np.testing.assert_array_equal(m.starts, [[4500, 2000, 0]])
    assert m.start_lines == (10,)


def test_aria_no_cairn_starts_at_origin(tmp_path):
    text = """\
2D-Map
LINES
-2000 -2000 2000 -2000
2000 -2000 2000 2000
2000 2000 -2000 2000
-2000 2000 -2000 -2000
DATA
"""
    path = write(tmp_path, text, "origin.map")
    m = maps.load_map(str(path))
    np.testing.assert_array_equal(m.starts, [[0, 0, 0]])
    assert m.start_lines == (0,)
    assert any("no RobotHome or Dock" in note and "0 0 0" in note for note in m.notes)
    # where 0 0 is in a wall, the message says why the robot is there
    corner = text.replace("-2000", "0")
    expect_error(write(tmp_path, corner, "corner.map"), None, "overlap", "no RobotHome")


def test_aria_ex_headers_and_sensor_sections(tmp_path):
    """MobileSim loads its first sensor's lines and points (here SickLaser, unprefixed)."""
    m = load(DATA / "lab_ex2.map")
    assert len(m.walls_mm) == 4 and m.points_mm.tolist() == [[3000, 1500]]
    # headings are in radians here, as MobileSim reads them: 3.141592654 rad is half a turn
    np.testing.assert_allclose(m.starts[:, :2], [[1500, 1000], [4500, 3000]])
    np.testing.assert_allclose(np.cos(np.radians(m.starts[:, 2])), [1, -1], atol=1e-9)
    notes = "\n".join(m.notes)
    assert "1 record(s) of section URG_LINES left out" in notes
    assert "1 record(s) of section URG_DATA left out" in notes
    text = (DATA / "lab_ex2.map").read_text()
    for header in ("2D-Map-Ex", "2D-Map-Ex3", "2D-Map-Ex4"):
        other = load(write(tmp_path, text.replace("2D-Map-Ex2", header), "ex.map"))
        np.testing.assert_array_equal(other.walls_mm, m.walls_mm)
    # With URG first, its sections are the map (the start then lies outside it).
    urg_first = text.replace("Sources: SickLaser URG", "Sources: URG SickLaser")
    expect_error(write(tmp_path, urg_first, "urg.map"), 7, "outside the map")


def test_aria_cairn_obstacles_as_mobilesim_makes_them(tmp_path):
    """A MapInfo type declared Sim.Obstacle=yes and a Reflector become boxes; a
    ForbiddenArea is no obstacle for MobileSim and is left out."""
    text = (DATA / "lab.map").read_text().replace("VendorThing: anything at all 1 2 3", (
        'MapInfo: SectorType Name=Sim.BoxObstacle "Label=Box" "Sim.Obstacle=yes"\n'
        'Cairn: Sim.BoxObstacle 0 0 0 "" ICON "box" 1000 1000 1400 1200\n'
        'Cairn: Reflector 0 0 0 "" ICON "r" 5000 3000 5500 3000\n'
        'Cairn: ForbiddenArea 0 0 0 "" ICON "no" 2000 2000 2500 2500'))
    m = load(write(tmp_path, text, "objects.map"))
    box = m.walls_mm[6:10]
    assert box[:, [0, 2]].min() == 1000 and box[:, [0, 2]].max() == 1400
    assert box[:, [1, 3]].min() == 1000 and box[:, [1, 3]].max() == 1200
    reflector = m.walls_mm[10:14]
    assert reflector[:, [1, 3]].min() == pytest.approx(2980) and len(m.walls_mm) == 14
    assert "1 ForbiddenArea" in "\n".join(m.notes)


def test_export_round_trip(tmp_path):
    """A map written as an ARIA .map and read back: the same walls, points and starts
    (whole mm; headings as MobileSim reads them)."""
    room = load(write(tmp_path, ROOM.replace("start: 2000 1500 0", "start: 2000 1500 0\n"
                                             "start: 1200 900 -135.5")
                      + "point: 3000 2500\n"))
    path = write(tmp_path, maps.aria_map_text(room), "room.map")
    back = load(path)
    np.testing.assert_array_equal(back.walls_mm, room.walls_mm)
    np.testing.assert_array_equal(back.points_mm, room.points_mm)
    np.testing.assert_allclose(back.starts, room.starts, atol=1e-6)
    assert "RobotHome 2000 1500 0.000000000" in path.read_text()


def test_aria_header_detected_without_map_suffix(tmp_path):
    m = maps.load_map(str(write(tmp_path, (DATA / "lab.map").read_bytes(), "lab.txt")))
    assert len(m.walls_mm) == 6 and len(m.points_mm) == 3


def test_aria_crlf(tmp_path):
    plain = maps.load_map(str(DATA / "lab.map"))
    raw = (DATA / "lab.map").read_bytes().replace(b"\n", b"\r\n")
    m = maps.load_map(str(write(tmp_path, raw, "lab.map")))
    np.testing.assert_array_equal(m.walls_mm, plain.walls_mm)
    np.testing.assert_array_equal(m.starts, plain.starts)
    assert m.wall_lines == plain.wall_lines
    assert [n.replace(str(tmp_path), "") for n in m.notes] == [
        n.replace(str(DATA), "") for n in plain.notes]


def test_aria_many_robot_homes(tmp_path):
    homes = "\n".join(f'Cairn: RobotHome {1000 + 200 * i} 2000 0 "" ICON "h{i}"'
                      for i in range(maps.MAX_STARTS + 2))
    text = (DATA / "lab.map").read_text().replace("VendorThing:", homes + "\nVendorThing:")
    m = maps.load_map(str(write(tmp_path, text, "homes.map")))
    assert len(m.starts) == maps.MAX_STARTS
    assert any(f"only the first {maps.MAX_STARTS}" in note for note in m.notes)


def _aria_errors():
    lab = (DATA / "lab.map").read_text()
    cases = [
        (1, "2D-Mop", 1, ["not an ARIA map", "2D-Map"]),
        (1, "mjxbot-map 1", 1, ["not an ARIA map"]),
        (2, "MinPos 10 40", 2, ["expected 'Key: value'"]),
        (9, 'Cairn: RobotHome 1500 2000 "" ICON "Home"', 9, ["not a number"]),
        (9, "Cairn: RobotHome 1500", 9, ["Cairn needs a type and x y theta"]),
        (9, 'Cairn: RobotHome 1500 2000 90 "" ICON "Home', 9, ["Cairn", "quotation"]),
        (9, "Cairn: RobotHome 1500 2000 nan", 9, ["not a finite number"]),
        (9, "Cairn: RobotHome 1500 2000000 0", 9, ["out of range"]),
        (9, "Cairn: RobotHome 200 2000 0", 9, ["overlap a wall"]),
        (9, "Cairn: RobotHome 7000 2000 0", 9, ["outside the map"]),
        (15, "6000 0 6000 four", 15, ["'four' is not a number"]),
        (15, "6000 0 6000", 15, ["needs 4 numbers"]),
        (15, "6000 0 6000 4000 1", 15, ["needs 4 numbers"]),
        (15, "6000 0 6000 inf", 15, ["not a finite number"]),
        (15, "Cairn: RobotHome 1500 2000 90", 15, ["'Cairn:' after the LINES section"]),
        (15, "Line_Min: 0 0", 15, ["'Line_Min:' after the LINES section"]),
        (22, "3000", 22, ["point needs 2 numbers"]),
        (22, "NumPoints: 3", 22, ["'NumPoints:' after the DATA section"]),
        (22, "1e309 40", 22, ["out of range"]),
    ]
    for line, new, error_line, words in cases:
        yield pytest.param(edit(lab, line, new), error_line, words, id=f"{line}:{new}")
    yield pytest.param("2D-Map\nLINES\nDATA\n", None, ["no walls"], id="no-walls")
    # Only zero-length lines: Stage draws nothing, the same world as no lines at all.
    dot = "2D-Map\nLINES\n3000 3000 3000 3000\nDATA\n"
    yield pytest.param(dot, None, ["the map has no walls or points"], id="one-dot")
    yield pytest.param("", None, ["empty"], id="empty")
    yield pytest.param("\n\n", None, ["empty"], id="blank")


@pytest.mark.parametrize(("text", "line", "words"), list(_aria_errors()))
def test_aria_errors(tmp_path, text, line, words):
    expect_error(write(tmp_path, text, "lab.map"), line, *words)


def test_aria_too_many_records(tmp_path, monkeypatch):
    monkeypatch.setattr(ariamap, "MAX_RECORDS", 8)
    expect_error(DATA / "lab.map", 23, "too many lines and points", "at most 8")


def test_aria_large_scans_load_each_record_once(tmp_path, monkeypatch):
    """A 90 m scan: 4 lines and 18,000 DATA points along them, each record's numbers read
    once (no pass over what came before per record), all kept in the file's order."""
    head = "2D-Map\nCairn: RobotHome 1000 1000 0 \"\" ICON \"\"\nLINES\n"
    walls = "0 0 90000 0\n90000 0 90000 90000\n90000 90000 0 90000\n0 90000 0 0\n"
    xs = np.arange(0, 90000, 20)
    points = "\n".join(f"{x} 0\n{x} 90000\n0 {x}\n90000 {x}" for x in xs)
    text = head + walls + "DATA\n" + points + "\n"
    read = []
    real = ariamap.numbers

    def counted(fields, *args):
        read.append(len(fields))
        return real(fields, *args)

    monkeypatch.setattr(ariamap, "numbers", counted)
    m = maps.load_map(str(write(tmp_path, text, "scan.map")))
    assert read == [3] + [4] * 4 + [2] * (4 * len(xs))  # the cairn, the lines, the points
    np.testing.assert_array_equal(m.walls_mm, [[0, 0, 90000, 0], [90000, 0, 90000, 90000],
                                               [90000, 90000, 0, 90000], [0, 90000, 0, 0]])
    expected = np.stack([np.stack([xs, 0 * xs], 1), np.stack([xs, 0 * xs + 90000], 1),
                         np.stack([0 * xs, xs], 1), np.stack([0 * xs + 90000, xs], 1)], 1)
    np.testing.assert_array_equal(m.points_mm, expected.reshape(-1, 2))


# --- fuzz ---------------------------------------------------------------------------

FUZZ_PER_FORMAT = 320
NUMBER_TOKEN = re.compile(rb"-?\d+(?:\.\d+)?")
ODD_NUMBERS = [b"1e7", b"999999", b"-999999", b"1000001", b"nan", b"NaN", b"inf", b"-inf",
               b"-0", b"1e309", b"-1e309", b"", b"0x10", b"1_000", b"+5", b".", b"-",
               b"1e-400", b"00000000000000000000000000000001", b"\xd9\xa4"]
ODD_BYTES = [b"#", b":", b"\n", b"\r", b"\r\n", b'"', b";", b" ", b"\t", b"\x00", b"\xff",
             b"\xc3", b"\xef\xbb\xbf", b"-", b"e", b"9", b"_", b"\x0c", b"\xe2\x80\xa8"]


def _mutate(base: bytes, rng: np.random.Generator) -> bytes:
    data = base
    for _ in range(int(rng.integers(1, 4))):
        kind = int(rng.integers(0, 8))
        if kind == 0:  # truncate
            data = data[: int(rng.integers(0, len(data) + 1))]
        elif kind == 1:  # flip bytes
            buf = bytearray(data)
            for _ in range(int(rng.integers(1, 4))):
                if buf:  # mostly printable ASCII, so not every flip breaks the UTF-8
                    high = 256 if rng.random() < 0.2 else 127
                    buf[int(rng.integers(0, len(buf)))] = int(rng.integers(9, high))
            data = bytes(buf)
        elif kind == 2:  # insert
            at = int(rng.integers(0, len(data) + 1))
            piece = (ODD_BYTES[int(rng.integers(0, len(ODD_BYTES)))] if rng.random() < 0.7
                     else rng.integers(0, 256, int(rng.integers(1, 6))).astype(np.uint8)
                     .tobytes())
            data = data[:at] + piece + data[at:]
        elif kind == 3:  # delete
            at = int(rng.integers(0, len(data) + 1))
            data = data[:at] + data[at + int(rng.integers(1, 20)):]
        elif kind == 4:  # replace a number
            numbers = list(NUMBER_TOKEN.finditer(data))
            if numbers:
                match = numbers[int(rng.integers(0, len(numbers)))]
                value = ODD_NUMBERS[int(rng.integers(0, len(ODD_NUMBERS)))]
                data = data[: match.start()] + value + data[match.end():]
        elif kind == 5:  # duplicate a line
            lines = data.split(b"\n")
            i = int(rng.integers(0, len(lines)))
            lines.insert(int(rng.integers(0, len(lines) + 1)), lines[i])
            data = b"\n".join(lines)
        elif kind == 6:  # shuffle some lines
            lines = data.split(b"\n")
            if rng.random() < 0.3:
                rng.shuffle(lines)
            else:
                i, j = rng.integers(0, len(lines), 2)
                lines[i], lines[j] = lines[j], lines[i]
            data = b"\n".join(lines)
        else:  # empty a field
            lines = data.split(b"\n")
            i = int(rng.integers(0, len(lines)))
            fields = lines[i].split(b" ")
            fields[int(rng.integers(0, len(fields)))] = b""
            lines[i] = b" ".join(fields)
            data = b"\n".join(lines)
    return data


def _check_loaded(m: maps.Map, path: Path) -> None:
    assert 1 <= len(m.walls_mm) + len(m.points_mm) <= maps.MAX_RECORDS
    assert 1 <= len(m.starts) <= maps.MAX_STARTS
    assert np.isfinite(m.walls_mm).all() and np.isfinite(m.starts).all()
    assert np.abs(m.walls_mm).max(initial=0) <= maps.MAX_COORD_MM
    assert len(m.wall_lines) == len(m.walls_mm)
    assert len(m.start_lines) == len(m.starts)
    assert len(world.map_geometry(m, PEOPLEBOT).free_mm) > 0
    assert maps.NAME_PATTERN.fullmatch(m.name)
    assert m.source == str(path)


@pytest.mark.parametrize(("base", "suffix", "seed"), [
    (DATA / "room.mjxmap", ".mjxmap", 1234),
    (DATA / "lab.map", ".map", 4321),
])
def test_fuzz(tmp_path, base, suffix, seed):
    rng = np.random.default_rng(seed)
    original = base.read_bytes()
    outcomes = {"map": 0, "error": 0}
    problems = []
    for i in range(FUZZ_PER_FORMAT):
        data = _mutate(original, rng)
        path = tmp_path / f"fuzz{i:03d}{suffix}"
        path.write_bytes(data)
        try:
            m = load(path)
        except InputError as err:
            message = str(err)
            if not message.startswith(f"{path}:"):
                problems.append(f"{path.name}: message without the path: {message!r}")
            elif len(message.splitlines()) != 1:
                problems.append(f"{path.name}: message on several lines: {message!r}")
            outcomes["error"] += 1
        except Exception as err:  # any other exception is the bug sought
            problems.append(f"{path.name}: {type(err).__name__}: {err} (input {data!r})")
        else:
            _check_loaded(m, path)
            outcomes["map"] += 1
    assert not problems, "\n".join(problems)
    # the mutations should neither all break the map nor all leave it valid
    assert outcomes["map"] >= 20 and outcomes["error"] >= 100, outcomes
