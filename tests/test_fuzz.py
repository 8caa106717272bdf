"""Every parser fuzzed (`scripts/fuzz.py`): a short hypothesis run of each, and the cases
that once failed, kept. Loaded or refused, never another exception; refused, one line
naming the file (and a line it has), no warning before it, quickly, nothing written; on
the command line, exit 2 and one line ``mjxbot CMD: error: ...``.

The long run is ``python scripts/fuzz.py --cases 10000`` (docs/ROBUSTNESS.md)."""

from __future__ import annotations

import json
import os
import shlex
import struct
import tempfile
import time
import zlib
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from project_scripts import load_script

from mjxbot.errors import InputError

fuzz = load_script("fuzz")
Case = fuzz.Case

# Cases per parser in the suite's short run (the maps cost a world's geometry each).
SHORT_RUN = {"aria": 25, "mjxmap": 25, "ros": 20, "gains": 60, "checkpoint": 50,
             "controller": 40, "robot": 60, "flags": 60}


@pytest.mark.parametrize("name", sorted(fuzz.TARGETS))
def test_a_short_fuzz_of_every_parser_finds_nothing(name, tmp_path):
    target = fuzz.TARGETS[name]

    @settings(max_examples=SHORT_RUN[name], deadline=None, database=None, derandomize=True,
              suppress_health_check=list(HealthCheck))
    @given(case=target.strategy())
    def holds(case):
        fuzz.run_case(target, case, Path(tempfile.mkdtemp(dir=tmp_path)))

    holds()


# --- the cases that once failed ----------------------------------------------------------------

def _json(value) -> bytes:
    return json.dumps(value, indent=1, allow_nan=True).encode()


GAINS = {"schema": "mjxbot-gains", "schema_version": 3, "controller": "seed",
         "robot": "peoplebot-sh", "gains": {"p": 0.02, "i": 0.0, "d": 2.0, "i_min": 0.0,
                                           "i_max": 0.0}}
ROOM = b"""2D-Map
Cairn: RobotHome 2000 2000 0 "" ICON "Home"
LINES
0 0 4000 0
4000 0 4000 4000
4000 4000 0 4000
0 4000 0 0
"""
ROS_YAML = b"image: room.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n"
PGM = fuzz._pgm(fuzz._room_pixels())


def _controller(**changes) -> bytes:
    return fuzz.CONTROLLER_TEMPLATE.format(**{"attributes": "", "controller": "Odd()",
                                              **fuzz.GOOD_METHODS, **changes}).encode()


BROKEN_STEP = _controller(step="raise RuntimeError('broken')")
BROKEN_LINE = BROKEN_STEP.split(b"\n").index(b"        raise RuntimeError('broken')") + 1


def _checkpoint(**changes) -> bytes:
    base = fuzz._checkpoint_bases()[0]
    settings_changes = changes.pop("settings", {})
    return _json({**base, "settings": {**base["settings"], **settings_changes}, **changes})


def _nan_state() -> list:
    """The first checkpoint's optimiser state, its mean NaN."""
    state = fuzz._checkpoint_bases()[0]["state"]
    return [[float("nan")] * len(state[0]), *state[1:]]


def _png_header(width: int, height: int) -> bytes:
    """A PNG that declares ``width`` x ``height`` pixels and holds none."""
    def chunk(kind: bytes, data: bytes) -> bytes:
        return (struct.pack(">I", len(data)) + kind + data
                + struct.pack(">I", zlib.crc32(kind + data)))

    header = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IEND", b"")


def _alias_bomb(levels: int = 9) -> bytes:
    """YAML whose aliases make a value of 9^levels items (a billion laughs)."""
    lines = ['l0: &l0 ["ha", "ha", "ha", "ha", "ha", "ha", "ha", "ha", "ha"]']
    lines += [f"l{k}: &l{k} [{', '.join([f'*l{k - 1}'] * 9)}]" for k in range(1, levels)]
    return ROS_YAML + ("\n".join(lines) + f"\nmode: *l{levels - 1}\n").encode()


# (parser, case, outcome, words of the message): each gave another exception, a message of
# several lines or naming no file, a warning before its error, or took far too long, before
# its fix (docs/ROBUSTNESS.md).
REGRESSIONS = {
    # ARIA .map
    "aria-20000-repeated-lines": ("aria", Case({"m.map": ROOM + b"0 0 4000 0\n" * 20_000},
                                               "m.map"), "loaded", ()),
    "aria-unicode-digit-in-reflect": ("aria", Case({"m.map": ROOM.replace(
        b"LINES", b"MapInfo: SectorType Name=Shiny Sim.LaserReflect=\xc2\xb2\n"
                  b"Cairn: Shiny 1000 3000 0 \"\" ICON \"r\" 1 800 3000 1200 3000\nLINES")},
        "m.map"), "loaded", ()),
    "aria-only-zero-length-lines": ("aria", Case({"m.map": b"2D-Map\nLINES\n5 5 5 5\nDATA\n"},
                                                 "m.map"), "refused",
                                    ("m.map: the map has no walls or points",)),
    "aria-notes-then-a-refusal": ("aria", Case({"m.map": ROOM.replace(b"2000 2000 0",
                                                                      b"100 100 0")}, "m.map"),
                                  "refused", ("overlap a wall",)),
    "aria-100000-cairns-then-an-error": ("aria", Case({"m.map": ROOM.replace(
        b"LINES", b'Cairn: Goal 1000 3000 0 "" ICON "goal"\n' * 100_000 + b"LINES")
        + b"0 0 x 0\n"}, "m.map"), "refused", ("m.map:100008: line: 'x' is not a number",)),
    # ROS map_server
    "ros-yaml-cut-in-a-key": ("ros", Case({"m.yaml": b"image: room.pgm\nresolution: 0.05\no",
                                           "room.pgm": PGM}, "m.yaml"), "refused",
                              ("m.yaml:3: not valid YAML",)),
    "ros-image-a-folder": ("ros", Case({"m.yaml": ROS_YAML.replace(b"room.pgm", b"."),
                                        "room.pgm": PGM}, "m.yaml"), "refused",
                           ("m.yaml:1: image", "is a directory")),
    "ros-image-name-of-5000-digits": ("ros", Case({"m.yaml": ROS_YAML.replace(
        b"room.pgm", b"9" * 5000), "room.pgm": PGM}, "m.yaml"), "refused", ("4300 digits",)),
    "ros-map-of-cells-of-5-m": ("ros", Case({"m.yaml": ROS_YAML.replace(b"0.05", b"5"),
                                             "room.pgm": PGM}, "m.yaml"), "refused",
                                ("m.yaml: spans", "million cells")),
    "ros-pgm-height-of-5000-digits": ("ros", Case({"m.yaml": ROS_YAML, "room.pgm": b"P5\n60 "
                                                   + b"9" * 5000 + b"\n255\n"}, "m.yaml"),
                                      "refused", ("room.pgm:2: bad PGM header: the height",)),
    "ros-yaml-of-a-megabyte": ("ros", Case({"m.yaml": ROS_YAML + b"negate: 0\n" * 100_000,
                                            "room.pgm": PGM}, "m.yaml"), "refused",
                               ("too large for a map YAML file",)),
    "ros-deeply-nested-yaml": ("ros", Case({"m.yaml": ROS_YAML + b"negate: " + b"[" * 2000,
                                            "room.pgm": PGM}, "m.yaml"), "refused",
                               ("m.yaml:4: not valid YAML",)),
    "ros-threshold-of-400-digits": ("ros", Case({"m.yaml": ROS_YAML + b"free_thresh: "
                                                 + b"9" * 400, "room.pgm": PGM}, "m.yaml"),
                                    "refused", ("free_thresh must be finite",)),
    "ros-alias-bomb": ("ros", Case({"m.yaml": _alias_bomb(), "room.pgm": PGM}, "m.yaml"),
                       "refused", ("mode must be one of",)),
    "ros-ascii-pgm-value-of-20-digits": ("ros", Case({
        "m.yaml": ROS_YAML, "room.pgm": b"P2\n2 2\n255\n1 2 3 99999999999999999999\n"},
        "m.yaml"), "refused", ("not a whole number",)),
    "ros-ascii-pgm-negative-value": ("ros", Case({
        "m.yaml": ROS_YAML, "room.pgm": b"P2\n2 2\n255\n1 2 3 -5\n"}, "m.yaml"), "refused",
        ("negative",)),
    "ros-image-in-no-ones-home": ("ros", Case({"m.yaml": ROS_YAML.replace(
        b"room.pgm", b"~nobody-at-all/room.pgm")}, "m.yaml"), "refused", ("no such home",)),
    "ros-image-name-with-nul": ("ros", Case({"m.yaml": ROS_YAML.replace(
        b"room.pgm", b'"room\\0.pgm"')}, "m.yaml"), "refused", ("does not exist",)),
    "ros-png-of-90-million-pixels": ("ros", Case({"m.yaml": ROS_YAML.replace(b".pgm", b".png"),
                                                  "room.png": _png_header(9500, 9500)},
                                                 "m.yaml"), "refused", ("million",)),
    # gains files
    "gains-nested-100000-deep": ("gains", Case({"g.json": b"[" * 100_000 + b"]" * 100_000},
                                               "g.json"), "refused", ("nested too deeply",)),
    "gains-number-of-5000-digits": ("gains", Case({"g.json": _json(GAINS).replace(
        b'"p": 0.02', b'"p": ' + b"9" * 5000)}, "g.json"), "refused", ("4300 digits",)),
    "gains-gain-of-400-digits": ("gains", Case({"g.json": _json(GAINS).replace(
        b'"p": 0.02', b'"p": 1' + b"0" * 400)}, "g.json"), "refused",
        ("gains.p is not finite",)),
    "gains-schema-version-true": ("gains", Case({"g.json": _json({**GAINS,
                                                                  "schema_version": True})},
                                                "g.json"), "refused", ("schema_version",)),
    # checkpoints
    "checkpoint-nested-100000-deep": ("checkpoint", Case({"c.json": b"{\"a\":" * 100_000},
                                                         "c.json"), "refused",
                                      ("nested too deeply",)),
    "checkpoint-robots-as-text": ("checkpoint", Case({"c.json": _checkpoint(
        settings={"robots": "2"})}, "c.json"), "refused", ("settings.robots",)),
    "checkpoint-completed-infinite": ("checkpoint", Case({"c.json": _checkpoint(
        completed=float("inf"))}, "c.json"), "refused", ("'completed'",)),
    "checkpoint-no-commands": ("checkpoint", Case({"c.json": _checkpoint(commands=[])},
                                                  "c.json"), "refused", ("'commands'",)),
    "checkpoint-bad-objective": ("checkpoint", Case({"c.json": _checkpoint(
        settings={"objective": "rmse_mm+-x"})}, "c.json"), "refused",
        ("c.json: damaged checkpoint: settings.objective",)),
    "checkpoint-empty-history-records": ("checkpoint", Case({"c.json": _checkpoint(
        history=[{}, {}])}, "c.json"), "refused", ("history[0]",)),
    "checkpoint-state-nan": ("checkpoint", Case({"c.json": _checkpoint(
        state=_nan_state())}, "c.json"), "refused",
        ("'state'",)),
    "checkpoint-map-name-with-nul": ("checkpoint", Case({"c.json": _checkpoint(
        settings={"maps": ["map1", "\0"]})}, "c.json"), "refused", ("settings.maps",)),
    "checkpoint-map-no-longer-there": ("checkpoint", Case({"c.json": _checkpoint(
        settings={"maps": ["x.inc:x"]})}, "c.json"), "refused",
        ("c.json: the run's maps: x.inc:x: no such map",)),
    # controller files
    "controller-of-100000-lines": ("controller", Case({"c.py": _controller(
        init="x = 1\n" * 100_000 + "        return State(jnp.int32(0))")}, "c.py"),
        "refused", ("too large for a controller file",)),
    "controller-parameters-none": ("controller", Case({"c.py": _controller(
        attributes="    parameters = None\n")}, "c.py"), "refused", ("parameters must be",)),
    "controller-name-a-number": ("controller", Case({"c.py": _controller(
        attributes="    name = 5\n")}, "c.py"), "refused", ("name must be",)),
    "controller-syntax-warning-then-error": ("controller", Case({"c.py": b"x = (1, 2)(3)\n"},
                                                                "c.py"), "refused",
                                             ("c.py:1: cannot load the controller: TypeError",)),
    "controller-syntax-warning-then-a-step-that-fails": ("controller", Case({"c.py": _controller(
        step="x = 1(2)\n        return state")}, "c.py"), "refused", ("cannot run a cycle",)),
    "controller-system-exit": ("controller", Case({"c.py": b"raise SystemExit(3)\n"}, "c.py"),
                               "refused", ("SystemExit",)),
    "controller-step-raises": ("controller", Case({"c.py": BROKEN_STEP}, "c.py"), "refused",
                               (f"c.py:{BROKEN_LINE}: its CONTROLLER cannot run a cycle: "
                                "RuntimeError: broken",)),
    "controller-step-changes-the-state": ("controller", Case({"c.py": _controller(
        step="return State(jnp.zeros(3)), Command(jnp.int32(0), jnp.float32(0)), "
             "read_sectors(obs, self.fsm)")}, "c.py"), "refused", ("a state like init's",)),
    # robot model files
    "robot-warning-then-error": ("robot", Case({"r.inc": b"resolution 0.02\n"
                                                b"define mybot p3dx-sh ( size [0 0.4] )\n"},
                                               "r.inc:mybot"), "refused", ("size",)),
    # flags
    "flags-unknown-argument-of-a-command": ("flags", Case({}, argv=(
        "replay", "--map", "map1", "extra")), "refused",
        ("mjxbot replay: error: unrecognized arguments: extra",)),
    "flags-seconds-1e308": ("flags", Case({}, argv=("replay", "--map", "map1", "--seconds",
                                                    "1e308")), "refused", ("at most",)),
    "flags-seed-2-to-the-63": ("flags", Case({}, argv=("replay", "--map", "map1", "--seed",
                                                       str(2**63))), "refused", ("--seed",)),
    "flags-robots-of-20-digits": ("flags", Case({}, argv=("eval", "--maps", "map1", "--robots",
                                                          "1" + "0" * 20)), "refused",
                                  ("--robots",)),
    "flags-json-a-folder": ("flags", Case({}, argv=("eval", "--maps", "map1", "--json",
                                                    "{}/dir")), "refused", ("is a folder",)),
    "flags-json-under-a-file": ("flags", Case({}, argv=("replay", "--map", "map1", "--json",
                                                        "{}/binary.bin/x.json")), "refused",
                                ("cannot write",)),
    "flags-export-then-a-bad-check": ("flags", Case({}, argv=(
        "maps", "--export", "map1", "{}/out/m.map", "--check", "{}/broken.map")), "refused",
        ("broken.map:3",)),
    "flags-check-random-rooms": ("flags", Case({}, argv=("maps", "--check", "random:2")),
                                 "completed", ()),
    "flags-bench-baseline-seconds": ("flags", Case({}, argv=(
        "bench", "--robots", "2", "--maps", "map1", "--baseline-seconds", "0.05")), "refused",
        ("--baseline-seconds",)),
    "flags-mobilesim-seconds": ("flags", Case({}, argv=("mobilesim", "--maps", "map1",
                                                        "--seconds", "0.05")), "refused",
                                ("--seconds 0.05",)),
    "flags-tune-verify-seconds": ("flags", Case({}, argv=(
        "tune", "--maps", "map1", "--verify", "--verify-seconds", "0.05", "--out",
        "{}/out/g.json")), "refused", ("--verify-seconds",)),
    "flags-plot-where-nothing-can-be-written": ("flags", Case({}, argv=(
        "robots", "p3dx", "--plot", "/proc/mjxbot-fuzz/x")), "refused", ("cannot write",)),
    "flags-tune-grid-offsets": ("flags", Case({}, argv=(
        "tune", "--maps", "map1", "--robots", "2", "--generations", "1", "--grid-offsets", "2",
        "--out", "{}/out/g.json")), "accepted", ()),
    "flags-cache-with-nul": ("flags", Case({}, argv=("--cache", "a\0b", "maps", "--check",
                                                     "{}/broken.map")), "refused",
                             ("broken.map:3",)),
    "flags-cache-in-no-ones-home": ("flags", Case({}, argv=(
        "--cache", "~nobody-at-all/c", "maps", "--check", "{}/broken.map")), "refused",
        ("broken.map:3",)),
    "flags-cache-value-like-a-flag": ("flags", Case({}, argv=("--cache", "-5,3", "maps",
                                                              "--check", "map1")), "refused",
                                      ("mjxbot: error: argument --cache",)),
    "flags-eval-flag-without-its-value": ("flags", Case({}, argv=(
        "--cache", "off", "eval", "--maps", "{}/empty", "--robots", "2", "--seconds",
        "{}/broken.py", "--ros-unknown", "--controller", "fixed")), "refused",
        ("mjxbot eval: error: argument",)),
    "flags-line-break-in-a-value": ("flags", Case({}, argv=("replay", "--map", "a\nb.map")),
                                    "refused", ("a b.map: no such map file",)),
    "flags-gains-a-device": ("flags", Case({}, argv=("export", "--gains", "/dev/zero")),
                             "refused", ("not a regular file",)),
}


@pytest.mark.parametrize("name", sorted(REGRESSIONS))
def test_a_case_that_once_failed(name, tmp_path):
    parser, case, outcome, words = REGRESSIONS[name]
    began = time.perf_counter()
    found, message = fuzz.run_case(fuzz.TARGETS[parser], case, tmp_path)
    assert found == outcome, message
    assert time.perf_counter() - began < 10.0
    for word in words:
        assert word in message, (word, message)


def test_zero_length_lines_and_no_lines_are_the_same_world(tmp_path):
    from mjxbot import maps

    for text in (b"2D-Map\nLINES\nDATA\n", b"2D-Map\nLINES\n5 5 5 5\n5 5 5 5\nDATA\n"):
        (tmp_path / "m.map").write_bytes(text)
        with pytest.raises(InputError) as refused:
            maps.load_map(tmp_path / "m.map")
        assert str(refused.value) == f"{tmp_path / 'm.map'}: the map has no walls or points"


@given(st.text(" \t\r\n\"'\\ab#\0\x0b\xa0", max_size=14))
@settings(max_examples=300, deadline=None, database=None, derandomize=True)
def test_aria_fields_are_split_as_shlex_splits_them(line):
    from mjxbot.maps.ariamap import _split

    try:
        expected = shlex.split(line)
    except ValueError:
        with pytest.raises(InputError):
            _split(line, "m.map", 1)
    else:
        assert _split(line, "m.map", 1) == expected


@pytest.mark.parametrize("text", ["/", "//"])
def test_the_root_folder_is_checked_as_an_output_folder_like_any_other(text):
    import argparse

    from mjxbot.cli import options

    writable = os.access("/", os.W_OK | os.X_OK)
    if writable:
        assert options.output_folder(text) == text
    else:
        with pytest.raises(argparse.ArgumentTypeError, match="cannot write in /"):
            options.output_folder(text)
    with pytest.raises(argparse.ArgumentTypeError, match="is a folder"):
        options.output_file(text)


def _whole_command_line_cases(folder: Path) -> dict[str, tuple[list[str], str]]:
    os.mkfifo(folder / "gains.fifo")
    (folder / "bomb.yaml").write_bytes(_alias_bomb())
    (folder / "room.pgm").write_bytes(PGM)
    (folder / "exits.py").write_bytes(b"import sys\nsys.exit(3)\n")
    return {
        "fifo-gains": (["export", "--gains", "gains.fifo"], "gains.fifo: is not a regular file"),
        "alias-bomb": (["maps", "--check", "bomb.yaml"], "bomb.yaml:"),
        "controller-exits": (["eval", "--maps", "map1", "--controller", "exits.py"],
                             "exits.py:2: cannot load the controller: SystemExit"),
    }


@pytest.mark.parametrize("name", ["fifo-gains", "alias-bomb", "controller-exits"])
def test_the_whole_command_line_refuses_in_one_line_with_exit_2(name, tmp_path):
    """A few cases through a fresh interpreter, as a user runs them: exit 2, one line on
    stderr naming the file, no traceback, within seconds."""
    import subprocess
    import sys

    argv, words = _whole_command_line_cases(tmp_path)[name]
    before = sorted(p.name for p in tmp_path.iterdir())
    began = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "mjxbot.cli", "--cache", "off", *argv],
                          capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr
    lines = done.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"mjxbot {argv[0]}: error: "), lines
    assert words in lines[0], lines
    assert time.perf_counter() - began < 60
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written
