#!/usr/bin/env python3
"""Fuzz every parser of mjxbot's input with hypothesis: maps (ARIA ``.map``, ``.mjxmap``,
ROS YAML with its PGM or PNG), gains files (every schema version), tuning checkpoints,
controller files, robot model files and every command's flags.

Each case is the files of one input: a valid file mutated (truncated, bytes flipped,
inserted or deleted, numbers made huge, NaN or inf, values of the wrong type, another
encoding, lines repeated to enormous sizes) or a file generated whole. The property: the
input loads, or it is refused with an `InputError` whose message is one line naming the
file (and a line of it, where one is named, that the file has); never another exception,
no warning before the error (the error is the user's one line), refused within
``--limit`` seconds (a valid file may take up to a minute: a large map), nothing written.
For flags the command line runs in-process and, refused, exits 2 with one line ``mjxbot
CMD: error: ...`` on stderr; a command line that would start a simulation is stopped
where it would start (`accepted`).

    python scripts/fuzz.py --cases 10000                 # every parser
    python scripts/fuzz.py --cases 300 --parser gains --seed 7 --save failed/

Cases come from hypothesis, seeded (``--seed``): the same command gives the same cases.
``--save DIR`` keeps each failing case's files. ``tests/test_fuzz.py`` runs a few cases of
each parser and keeps the cases that once failed.
"""

from __future__ import annotations

import argparse
import contextlib
import copy
import dataclasses
import io
import json
import math
import os
import re
import shutil
import signal
import sys
import tempfile
import time
import traceback
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path
from unittest import mock

import jax
import numpy as np
from hypothesis import HealthCheck, Phase, given, seed, settings
from hypothesis import strategies as st

from mjxbot import cli, controllers, files, gains, maps, world
from mjxbot.errors import InputError
from mjxbot.robot import models

ROOT = Path(__file__).resolve().parent.parent
LIMIT_S = 10.0  # the most a refused case may take
LOADED_LIMIT_S = 60.0  # the most one that loads may take (a valid map of 60 x 40 m cells)

# --- cases ------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Case:
    """The files of one input (name -> bytes, written into a fresh folder) and what is
    loaded: the file named ``main`` (``spec`` after ``:`` for a robot's model), or, for
    flags, the command line ``argv`` (``{}`` in it: the folder)."""

    files: dict[str, bytes]
    main: str = ""
    argv: tuple[str, ...] = ()


class Failure(AssertionError):
    """The property does not hold for a case."""


class Hang(BaseException):
    """A case ran past its time (a BaseException: the code under test catches Exception)."""


class Started(BaseException):
    """A command line got as far as starting a simulation: its flags were accepted."""


# --- mutations ------------------------------------------------------------------------------

NUMBER = re.compile(rb"-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")
WORD = re.compile(rb"[A-Za-z_][A-Za-z0-9_.\[\]-]*|\S")
ODD_NUMBERS = [b"nan", b"NaN", b"-nan", b"inf", b"-inf", b"Infinity", b"1e309", b"-1e309",
               b"1e308", b"1e-400", b"0", b"-0", b"-1", b"0.0000001", b"999999", b"1000001",
               b"-999999", b"1e7", b"1e18", b"18446744073709551616", b"9" * 400, b"9" * 5000,
               b"0x10", b"1_000", b"+5", b".", b"-", b"", b"1e", b"1.2.3", b"\xd9\xa4",
               b"\xef\xbc\x91", b"00000000000000000000000000001"]
ODD_BYTES = [b"#", b":", b"\n", b"\r", b"\r\n", b'"', b"'", b";", b" ", b"\t", b"\x00",
             b"\xff", b"\xc3", b"\xef\xbb\xbf", b"-", b"e", b"9", b"_", b"\x0c", b"\x85",
             b"\xe2\x80\xa8", b"[", b"]", b"{", b"}", b"(", b")", b",", b"\\", b"\x1b[2J",
             b"\xed\xa0\x80"]
ENCODINGS = ["utf-16", "utf-16-be", "utf-32", "latin-1", "cp1252", "utf-8-sig", "utf-7"]


def _at(data: bytes, position: int) -> int:
    return position % (len(data) + 1)


def _lines_edit(data: bytes, edit) -> bytes:
    lines = data.split(b"\n")
    kind, i, j = edit[0], edit[1] % len(lines), edit[2] % len(lines)
    if kind == "duplicate":
        lines.insert(j, lines[i])
    elif kind == "swap":
        lines[i], lines[j] = lines[j], lines[i]
    elif kind == "drop":
        del lines[i]
    else:  # empty a field
        fields = lines[i].split(b" ")
        fields[j % len(fields)] = b""
        lines[i] = b" ".join(fields)
    return b"\n".join(lines)


def apply(data: bytes, edits, words: tuple[bytes, ...] = ()) -> bytes:
    """``data`` with each edit (a tuple drawn by `edit_strategy`) applied in turn."""
    for edit in edits:
        kind = edit[0]
        if kind == "truncate":
            data = data[: _at(data, edit[1])]
        elif kind == "flip":
            if data:
                k = edit[1] % len(data)
                data = data[:k] + bytes([edit[2]]) + data[k + 1:]
        elif kind == "insert":
            k = _at(data, edit[1])
            data = data[:k] + edit[2] + data[k:]
        elif kind == "delete":
            k = _at(data, edit[1])
            data = data[:k] + data[k + edit[2]:]
        elif kind in ("number", "word"):
            found = list((NUMBER if kind == "number" else WORD).finditer(data))
            if found:
                match = found[edit[1] % len(found)]
                value = edit[2] if kind == "number" else words[edit[2] % len(words)]
                data = data[: match.start()] + value + data[match.end():]
        elif kind == "repeat":  # a line many times over: an enormous file (up to 64 MiB)
            lines = data.split(b"\n")
            i = edit[1] % len(lines)
            lines[i: i + 1] = [lines[i]] * min(edit[2], 2**26 // (len(lines[i]) + 1) + 1)
            data = b"\n".join(lines)
        elif kind == "encode":
            with contextlib.suppress(UnicodeError):
                data = data.decode("utf-8").encode(edit[1])
        elif kind == "line ends":
            data = data.replace(b"\n", edit[1])
        else:
            data = _lines_edit(data, edit)
    return data


def edit_strategy(words: tuple[bytes, ...] = (), numbers: list[bytes] = ODD_NUMBERS,
                  inserts: list[bytes] = ODD_BYTES):
    """One edit of a file's bytes (see `apply`)."""
    at = st.integers(0, 2**31)
    options = [
        st.tuples(st.just("truncate"), at),
        st.tuples(st.just("flip"), at, st.integers(0, 255)),
        st.tuples(st.just("insert"), at, st.sampled_from(inserts) | st.binary(min_size=1,
                                                                             max_size=8)),
        st.tuples(st.just("delete"), at, st.integers(1, 40)),
        st.tuples(st.just("number"), at, st.sampled_from(numbers)),
        st.tuples(st.sampled_from(["duplicate", "swap", "drop", "field"]), at, at),
        st.tuples(st.just("repeat"), at, st.sampled_from([2, 10, 1000, 100_000])),
        st.tuples(st.just("encode"), st.sampled_from(ENCODINGS)),
        st.tuples(st.just("line ends"), st.sampled_from([b"\r\n", b"\r", b"\n\r", b"\x0c",
                                                         b"\x85", b"\n\n"])),
    ]
    if words:
        options.append(st.tuples(st.just("word"), at, st.integers(0, 2**31)))
    return st.one_of(options)


def mutated(bases: list[bytes], words: tuple[bytes, ...] = (), **kwargs):
    """A base file with one to four edits."""
    return st.builds(lambda base, edits: apply(base, edits, words), st.sampled_from(bases),
                     st.lists(edit_strategy(words, **kwargs), min_size=1, max_size=4))


# --- JSON and YAML documents ----------------------------------------------------------------

_RAW = "\x00raw{}\x00"  # a placeholder for text json.dumps cannot make
RAW_JSON = ["9" * 5000, "1e999999", "-0.0e-99999", "[" * 100_000 + "]" * 100_000,
            "{\"a\":" * 50_000 + "1" + "}" * 50_000, "\"\\ud800\"", "\"\\u0000\""]
ODD_JSON = [None, True, False, 0, -1, 1, 2, 3, 4, 0.5, -0.0, 1e-320, 1e308, 10**30, 10**400,
            float("nan"), float("inf"), -float("inf"), "", "x", "seed", "robust", "1", "nan",
            "map1", "p3dx", "es", "grid", "x.py", "x.inc:x", "\u2028", "\x00", [], [1],
            [None], ["map1"], [1, 2, 3], {}, {"p": 1}, {"": None}, "a" * 100_000,
            *[_RAW.format(k) for k in range(len(RAW_JSON))]]


def _paths(value, prefix=()) -> list[tuple]:
    """Every path into a JSON value (keys and indices), the value's own first."""
    found = [prefix]
    if isinstance(value, dict):
        for k, v in value.items():
            found += _paths(v, (*prefix, k))
    elif isinstance(value, list):
        for k, v in enumerate(value[:8]):
            found += _paths(v, (*prefix, k))
    return found


def _edit_json(doc, edit):
    """One structural edit: a value replaced, a key removed or added, a list emptied."""
    kind, where, value = edit
    value = copy.deepcopy(value)  # (hypothesis may draw one list twice: never a cycle)
    paths = _paths(doc)
    path = paths[where % len(paths)]
    if not path:
        return value if kind == "set" else doc
    parent = doc
    for key in path[:-1]:
        parent = parent[key]
    key = path[-1]
    if kind == "set":
        parent[key] = value
    elif kind == "delete":
        del parent[key]
    elif isinstance(parent, dict):
        parent[f"extra{where % 3}"] = value
    else:
        parent.append(value)
    return doc


def json_text(doc) -> bytes:
    text = json.dumps(doc, allow_nan=True, indent=1)
    for k, raw in enumerate(RAW_JSON):
        text = text.replace(json.dumps(_RAW.format(k)), raw)
    return text.encode("utf-8", "surrogatepass")


def json_scalars():
    return (st.none() | st.booleans() | st.integers() | st.floats(allow_nan=True)
            | st.text(max_size=20) | st.sampled_from(ODD_JSON))


def json_values():
    return st.recursive(json_scalars(), lambda children: st.lists(children, max_size=4)
                        | st.dictionaries(st.text(max_size=10), children, max_size=4),
                        max_leaves=20)


def json_documents(bases: list[dict], keys: tuple[str, ...]):
    """Base documents with structural edits (then, at times, byte edits too), and
    documents generated whole: any JSON, or the format's keys with any values."""
    edit = st.tuples(st.sampled_from(["set", "set", "delete", "add"]),
                     st.integers(0, 2**31), st.sampled_from(ODD_JSON) | json_values())

    def build(base, edits, byte_edits):
        doc = json.loads(json.dumps(base))
        for e in edits:
            doc = _edit_json(doc, e)
        return apply(json_text(doc), byte_edits)

    edited = st.builds(build, st.sampled_from(bases), st.lists(edit, min_size=1, max_size=4),
                       st.lists(edit_strategy(), max_size=1) | st.just([]))
    generated = (json_values().map(json_text)
                 | st.fixed_dictionaries({}, optional={k: json_values() for k in keys})
                 .map(json_text))
    return st.one_of(edited, edited, edited, mutated([json_text(b) for b in bases]),
                     generated)


# --- the property ----------------------------------------------------------------------------

@contextlib.contextmanager
def time_limit(seconds: float) -> Iterator[None]:
    """Raises `Hang` in the main thread once ``seconds`` have passed."""
    def stop(signum, frame):
        raise Hang

    previous = signal.signal(signal.SIGALRM, stop)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def _snapshot(folder: Path) -> dict[str, tuple[int, int]]:
    return {str(p.relative_to(folder)): (p.stat().st_size, p.stat().st_mtime_ns)
            for p in folder.rglob("*") if p.is_file() or p.is_symlink()}


def _line_count(path: Path) -> int | None:
    """The lines of a file: Python and Stage end a line at a lone CR too, YAML also at
    NEL and the Unicode line and paragraph separators."""
    try:
        data = path.read_bytes()
    except OSError:
        return None
    if path.suffix in (".py", ".inc"):
        return len(re.findall(rb"\r\n|\r|\n", data)) + 1
    if path.suffix == ".yaml":
        text = data.decode("utf-8", "replace")
        return len(re.findall("\r\n|[\r\n\x85\u2028\u2029]", text)) + 1
    return data.count(b"\n") + 1


def check_message(message: str, folder: Path, case: Case) -> None:
    """One line, naming one of the case's files (and a line that file has)."""
    if "\n" in message or "\r" in message:
        raise Failure(f"a message of several lines: {message!r}")
    if not message.strip():
        raise Failure("an empty message")
    named = [name for name in case.files if message.startswith(f"{folder / name}:")]
    if not named:
        raise Failure(f"the message names none of the case's files: {message!r}")
    name = max(named, key=len)
    rest = message[len(str(folder / name)) + 1:]
    line = re.match(r"(\d+):", rest)
    if line:
        count = _line_count(folder / name)
        if count is not None and not 1 <= int(line.group(1)) <= count:
            raise Failure(f"the message names line {line.group(1)} of a file of {count} "
                          f"lines: {message!r}")


def _where(err: BaseException) -> str:
    frames = traceback.extract_tb(err.__traceback__)
    return " < ".join(f"{Path(f.filename).name}:{f.lineno}" for f in frames[::-1][:4])


def run_case(target: Target, case: Case, folder: Path, limit_s: float = LIMIT_S
             ) -> tuple[str, str]:
    """Runs one case in ``folder`` (empty, the case's files written into it): its outcome
    (``loaded``, ``refused`` or, for flags, ``accepted``/``completed``) and the message
    of a refusal; or `Failure`."""
    for name, data in case.files.items():
        (folder / name).parent.mkdir(parents=True, exist_ok=True)
        (folder / name).write_bytes(data)
    before = _snapshot(folder)
    began = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            with time_limit(max(limit_s, LOADED_LIMIT_S)):
                outcome, message = target.load(folder, case), ""
                if isinstance(outcome, tuple):  # flags: with the line on stderr
                    outcome, message = outcome
        except Hang:
            raise Failure(f"no answer within {max(limit_s, LOADED_LIMIT_S):g} s") from None
        except InputError as err:
            if target.name == "flags":
                raise Failure(f"InputError escaped the command line: {err}") from None
            check_message(str(err), folder, case)
            if caught:
                raise Failure(f"warning(s) before the error, so more than one line: "
                              f"{[str(w.message) for w in caught]} then {err}") from None
            outcome, message = "refused", str(err)
        except Failure:
            raise
        except Exception as err:
            raise Failure(f"{type(err).__name__}: {str(err)[:300]} at {_where(err)}"
                          ) from None
    if outcome == "refused" and target.name != "flags" and _snapshot(folder) != before:
        raise Failure(f"files written though the input was refused: "
                      f"{sorted(set(_snapshot(folder)) - set(before))}")
    if outcome == "refused" and time.perf_counter() - began > limit_s:
        raise Failure(f"{outcome} after {time.perf_counter() - began:.1f} s, more than "
                      f"{limit_s:g} s")
    return outcome, message


@dataclasses.dataclass(frozen=True)
class Target:
    """A parser: the cases hypothesis draws for it and how one is loaded."""

    name: str
    strategy: Callable[[], st.SearchStrategy]
    load: Callable[[Path, Case], str | tuple[str, str]]
    about: str


# --- maps -------------------------------------------------------------------------------------

ROBOT = models.DEFAULT
ARIA_BASE = b"""2D-Map-Ex4
Sources: SickLaser URG
MinPos: 3000 1500
MaxPos: 3000 1500
NumPoints: 1
LineMinPos: 0 0
LineMaxPos: 6000 4000
NumLines: 5
MapInfo: SectorType Name=Box "Sim.Obstacle=yes"
MapInfo: SectorType Name=Shiny Sim.LaserReflect=2
Cairn: RobotHome 1500 1000 0.5 "" ICON "Home"
Cairn: Dock 4500 3000 3.141592654 "" ICON "Dock"
Cairn: Box 4000 1000 0 "" ICON "box" 1 3800 800 4200 1200
Cairn: Shiny 5000 3500 0 "" ICON "r" 1 4800 3900 5200 3900
Cairn: ForbiddenLine 0 0 0 "" ICON "f" 1 100 100 900 900
Cairn: Goal 1000 3000 0 "" ICON "goal"
LINES
0 0 6000 0
6000 0 6000 4000
6000 4000 0 4000
0 4000 0 0
2500 2000 2500 2000
DATA
3000 1500
URG_LINES
3000 2500 3500 2500
URG_DATA
5000 1000
"""
ARIA_WORDS = (b"2D-Map", b"LINES", b"DATA", b"URG_LINES", b"Cairn:", b"RobotHome", b"Dock",
              b"MapInfo:", b"Sources:", b"SectorType", b"Name=Box", b"Sim.Obstacle=no",
              b"Sim.LaserReflect=0", b'"', b"ICON", b"Key:", b"1e400", b"nan", b"-", b";")
MJXMAP_WORDS = (b"mjxbot-map", b"name:", b"wall:", b"start:", b"point:", b"description:",
                b"#", b"1e400", b"nan", b"2", b"x", b"name", b"wall", b":", b"+1")


def _read(path: Path) -> bytes:
    return path.read_bytes() if path.exists() else b""


def _map_bases(suffix: str) -> list[bytes]:
    if suffix == ".map":
        found = [ARIA_BASE, _read(ROOT / "tests/data/maps/lab.map"),
                 _read(ROOT / "tests/data/maps/lab_ex2.map"),
                 maps.aria_map_text(maps.load_map("map3")).encode()]
    else:
        found = [_read(ROOT / "tests/data/maps/room.mjxmap"),
                 _read(ROOT / "tests/data/pillars.mjxmap"),
                 *(_read(ROOT / f"maps/{name}.mjxmap") for name in ("map1", "map2"))]
    return [b for b in found if b]


def _generated_map(suffix: str):
    """A map written line by line from the format's records with any fields."""
    number = st.sampled_from([b"0", b"1000", b"4000", b"-5", b"2500.5", *ODD_NUMBERS[:12]])
    fields = st.lists(number, min_size=0, max_size=5).map(b" ".join)
    if suffix == ".map":
        head = st.sampled_from([b"2D-Map", b"2D-Map-Ex2", b"2D-Map-Ex4", b"", b"3D-Map"])
        record = st.one_of(
            st.just(b"LINES"), st.just(b"DATA"), st.just(b"URG_LINES"), fields,
            st.builds(lambda kind, f: b"Cairn: " + kind + b" " + f,
                      st.sampled_from([b"RobotHome", b"Dock", b"Box", b"Goal"]), fields),
            st.sampled_from([b"Sources: URG", b"Sources:", b"MapInfo: SectorType Name=Box "
                             b"Sim.Obstacle=yes", b"NumLines: 2", b"Key without colon"]))
    else:
        head = st.sampled_from([b"mjxbot-map 1", b"mjxbot-map", b"mjxbot-map 2", b""])
        record = st.builds(lambda key, f: key + b" " + f,
                           st.sampled_from([b"wall:", b"start:", b"point:", b"name:",
                                            b"description:", b"other:", b"wall"]), fields)
    return st.builds(lambda h, rs: b"\n".join([h, *rs]) + b"\n", head,
                     st.lists(record, max_size=12))


def _map_strategy(suffix: str, words: tuple[bytes, ...]):
    def strategy():
        bases = _map_bases(suffix)
        files = st.one_of(mutated(bases, words), mutated(bases, words),
                          _generated_map(suffix))
        return files.map(lambda data: Case({f"fuzz{suffix}": data}, f"fuzz{suffix}"))
    return strategy


def load_map_files(folder: Path, case: Case) -> str:
    """Loads a case's map as every command does: parsed, then checked for the robot."""
    robot = models.get(ROBOT)
    loaded = world.load_maps(str(folder / case.main), 0, robot)
    for m in loaded:
        if not (np.isfinite(m.walls_mm).all() and np.isfinite(m.points_mm).all()
                and np.isfinite(m.starts).all()):
            raise Failure(f"map {m.name} loaded with numbers that are not finite")
        if not 1 <= len(m.starts) <= maps.MAX_STARTS:
            raise Failure(f"map {m.name} loaded with {len(m.starts)} starts")
    return "loaded"


# --- ROS map_server maps ----------------------------------------------------------------------

def _room_pixels(width: int = 60, height: int = 40) -> np.ndarray:
    """A room's occupancy image: 0 occupied (its walls), 254 free, 205 unknown outside."""
    img = np.full((height, width), 254, np.uint8)
    img[[2, -3], 2:-2] = 0
    img[2:-2, [2, -3]] = 0
    img[:2], img[-2:], img[:, :2], img[:, -2:] = 205, 205, 205, 205
    img[15:20, 25:30] = 0
    return img


def _png(array: np.ndarray, mode: str) -> bytes:
    from PIL import Image

    img = Image.fromarray(array)
    if mode == "I;16":
        img = Image.fromarray(array.astype(np.uint16) * 257)
    elif mode != "L":
        img = img.convert(mode)
    out = io.BytesIO()
    img.save(out, format="PNG")
    return out.getvalue()


def _pgm(array: np.ndarray, ascii_pgm: bool = False) -> bytes:
    height, width = array.shape
    if ascii_pgm:
        body = "\n".join(" ".join(str(v) for v in row) for row in array)
        return f"P2\n# a room\n{width} {height}\n255\n{body}\n".encode()
    return f"P5\n# a room\n{width} {height}\n255\n".encode() + array.tobytes()


ROS_YAML = ("image: {image}\nresolution: 0.05\norigin: [-1.0, -0.5, 0.0]\nnegate: 0\n"
            "occupied_thresh: 0.65\nfree_thresh: 0.196\nmode: {mode}\n")
ODD_YAML = [".nan", ".inf", "-.inf", "1e400", "-1", "0", "0.0", "1", "2", "1e-9", "100",
            "0x10", "0o17", "1_000", "'0.05'", "yes", "no", "~", "null", "[]", "[1, 2]",
            "[.nan, 0, 0]", "[1e400, 0, 0]", "[0, 0]", "[0, 0, 0, 0]", "[a, b, c]", "{}",
            "{a: 1}", "&a [*a]", "!!binary aGVsbG8=", "!!python/object:os.system ls",
            "'\\x00'", "trinary", "scale", "raw", "other", "room.pgm", "missing.png", "/",
            ".", "''", "\"\"", "|\n  room.pgm", "9" * 5000, "[" * 5000, "*x", "!!set {a}",
            "2001-12-14", "- a", ": :", "room.png", "~/room.pgm", "/dev/zero", "fifo"]
ROS_KEYS = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh", "mode")
ROS_WORDS = (*(v.encode() for v in ODD_YAML[:30]), b"image:", b"resolution:", b"-", b"---",
             b"...", b"&a", b"*a", b"!!")


def _ros_bases() -> list[tuple[str, str, bytes]]:
    """(image name, mode, image bytes) of valid maps."""
    room = _room_pixels()
    return [("room.pgm", "trinary", _pgm(room)), ("room.pgm", "scale", _pgm(room, True)),
            ("room.png", "trinary", _png(room, "L")), ("room.png", "scale", _png(room, "LA")),
            ("room.png", "trinary", _png(room, "RGB")),
            ("room.png", "scale", _png(room, "RGBA")),
            ("room.png", "raw", _png(np.where(room == 0, 100, 0).astype(np.uint8), "L")),
            ("room.png", "trinary", _png(room, "I;16")),
            ("room.png", "trinary", _png(room, "P"))]


def _ros_case(base, yaml_edits, yaml_bytes, image_edits, image_swap) -> Case:
    image, mode, data = base
    lines = ROS_YAML.format(image=image, mode=mode).splitlines()
    for kind, key, value in yaml_edits:
        k = ROS_KEYS.index(key)
        lines[k] = f"{key}: {value}" if kind == "set" else ""
    text = apply("\n".join(lines).encode() + b"\n", yaml_bytes, ROS_WORDS)
    files = {"fuzz.yaml": text, image: apply(data, image_edits)}
    if image_swap is not None:  # the image replaced by another file of another kind
        files[image] = image_swap
    return Case(files, "fuzz.yaml")


def _ros_strategy():
    bases = _ros_bases()
    yaml_edit = st.tuples(st.sampled_from(["set", "set", "drop"]), st.sampled_from(ROS_KEYS),
                          st.sampled_from(ODD_YAML))
    header = st.builds(lambda w, h, m, d: f"P5 {w} {h} {m}\n".encode() + d,
                       st.sampled_from([0, 1, 3, 60, 10**5, 8001, 10**12, 2**64]),
                       st.sampled_from([0, 1, 40, 10**5, 2**64]),
                       st.sampled_from([0, 1, 255, 256, 65535, 65536, 10**30]),
                       st.binary(max_size=64))
    swap = st.none() | st.sampled_from([b"", b"P5", b"P2\n2 2\n255\n1 2 3 x\n", b"GIF89a",
                                        b"\x89PNG\r\n\x1a\n", b"\x89PNG\r\n\x1a\n" + b"\0" * 40,
                                        b"\xff\xd8\xff\xe0 JFIF", b"P6\n2 2\n255\n"]) | header
    return st.builds(_ros_case, st.sampled_from(bases), st.lists(yaml_edit, max_size=3),
                     st.lists(edit_strategy(ROS_WORDS), max_size=2),
                     st.lists(edit_strategy(), max_size=3),
                     st.none() | st.none() | swap)


# --- gains files -----------------------------------------------------------------------------

def _gains_bases() -> list[dict]:
    seed = controllers.get("seed").defaults()
    robust = controllers.get("robust").defaults()
    v1 = {"schema": gains.SCHEMA, "schema_version": 1, "controller": "seed", "gains": seed}
    v2 = {"schema": gains.SCHEMA, "schema_version": 2, "controller": "fixed",
          "gains": {**seed, "p": 0.1, "i_max": 5.0, "i_min": -5.0},
          "units": {k: "deg" for k in seed}, "setpoint_mm": 500, "control_period_ms": 100,
          "fsm": {"full_speed_mm_s": 500}, "tuning": {"method": "es"}, "evaluation": None,
          "software": {"mjxbot": "0.1.0"}, "device": "cpu", "created": "2025-01-01",
          "command": "mjxbot tune", "resumed_with": []}
    v3 = {**v2, "schema_version": 3, "controller": "robust", "robot": "p3dx", "gains": robust,
          "verification": {"verified": False, "how": "not verified"}}
    mine = {**v1, "schema_version": 3, "robot": "peoplebot-sh"}
    return [v1, v2, v3, mine]


def _gains_strategy():
    docs = json_documents(_gains_bases(), gains.FIELDS)
    return docs.map(lambda data: Case({"gains.json": data}, "gains.json"))


def load_gains_file(folder: Path, case: Case) -> str:
    chosen = gains.load(folder / case.main)
    controller = controllers.get(chosen.controller)
    if set(chosen.gains) != set(controller.names):
        raise Failure(f"loaded gains {sorted(chosen.gains)} for {controller.names}")
    if not all(math.isfinite(v) for v in chosen.gains.values()):
        raise Failure(f"loaded gains that are not finite: {chosen.gains}")
    return "loaded"


# --- checkpoints -----------------------------------------------------------------------------

def _checkpoint_bases() -> list[dict]:
    from mjxbot.tuning import settings as tune_settings
    from mjxbot.tuning import space
    from mjxbot.tuning.tune import CHECKPOINT_SCHEMA, CHECKPOINT_VERSION, make_optimizer

    found = []
    for optimizer, controller, done in (("es", "seed", 2), ("cmaes", "robust", 1),
                                        ("grid", "seed", 1), ("es", "fixed", 0)):
        s = tune_settings.from_given({"maps": ("map1",), "optimizer": optimizer,
                                      "controller": controller, "generations": 3,
                                      "robots": 2, "population": 4, "seconds": 2.0,
                                      "eval_robots": 2, "eval_seconds": 2.0}, "cpu")
        ctl = controllers.get(controller)
        opt = make_optimizer(s, space.Space(ctl))
        state = opt.dump(opt.init(space.Space(ctl).encode(s.start_values)))
        history = [{"generation": g, "seed": 1000 + g, "seconds": 2.0, "best": 10.0,
                    "mean": 12.0, "median": 11.0, "failed_candidates": 0, "estimate": 11.0,
                    "reference": 12.0, "reference_error": 300.0, "best_rmse_mm": 50.0,
                    "best_follow_fraction": 0.5, "estimate_follow_fraction": 0.5,
                    "reference_follow_fraction": 0.4, "collisions": 0, "stuck_robots": 0,
                    "estimate_gains": ctl.defaults(), "robot_cycles_per_s": 1000.0,
                    "compile_s": 1.0, "wall_s": 2.0} for g in range(done)]
        landscape = ({"p": [0.0, 1.0], "d": [0.0, 1.0], "objective": [[1.0, 2.0], [3.0, 4.0]]}
                     if optimizer == "grid" and done else None)
        found.append({"schema": CHECKPOINT_SCHEMA, "schema_version": CHECKPOINT_VERSION,
                      "settings": s.to_json(), "completed": done, "state": state,
                      "history": history, "landscape": landscape,
                      "outputs": {"out": "gains.json", "plot": "gains.png"},
                      "commands": ["mjxbot tune --maps map1"]})
    return found


def _checkpoint_strategy():
    keys = ("schema", "schema_version", "settings", "completed", "state", "history",
            "landscape", "outputs", "commands")
    docs = json_documents(_checkpoint_bases(), keys)
    return docs.map(lambda data: Case({"run.checkpoint.json": data}, "run.checkpoint.json"))


def load_checkpoint_file(folder: Path, case: Case) -> str:
    """Reads a checkpoint as ``mjxbot tune --resume`` does, up to the tuner it makes."""
    from mjxbot.tuning import settings as tune_settings
    from mjxbot.tuning.tune import Tuner, read_checkpoint

    from mjxbot.cli import tune as cli_tune

    path = folder / case.main
    data = read_checkpoint(path)
    s = tune_settings.resume(tune_settings.TuneSettings.from_json(data["settings"]), {},
                             int(data["completed"]))
    loaded = cli_tune.resumed_maps(path, s)
    with mock.patch("mjxbot.sim.evaluate.Evaluator"):  # no simulation
        tuner = Tuner.resumed(data, s, loaded, path, "mjxbot tune --resume", "auto")
        if tuner.history and tuner.optimizer.averages:
            tuner.tuned_gains()
        tuner.answer()
    return "loaded"


# --- controller files ------------------------------------------------------------------------

MINIMAL_CONTROLLER = b'''"""The least a controller is."""
from typing import NamedTuple

import jax.numpy as jnp

from mjxbot.controllers import WANDER, Command, Controller, Parameter
from mjxbot.controllers.base import read_sectors


class State(NamedTuple):
    mode: jnp.ndarray


class Still(Controller):
    name = "still"
    parameters = (Parameter("speed", 100.0, (0.0, 500.0), (10.0, 400.0), "linear"),)

    def init(self, srand, dtype=jnp.float32):
        return State(jnp.int32(WANDER))

    def step(self, params, state, obs):
        readings = read_sectors(obs, self.fsm)
        speed = params["speed"].astype(jnp.int32)
        return state, Command(speed, jnp.float32(0.0)), readings


CONTROLLER = Still()
'''
PY_WORDS = (b"None", b"1e400", b"-1", b"0", b"CONTROLLER", b"Controller", b"raise", b"(", b")",
            b":", b"=", b"import", b"yield", b"lambda", b"return", b"self", b"nan", b"''",
            b"\t", b"[]", b"()", b"{}", b"jnp", b"pass", b"float('nan')", b"del", b"not",
            b"Parameter", b"params", b"state", b"obs", b"step", b"init")
PY_INSERTS = [b for b in ODD_BYTES if b"*" not in b] + [b"\n    ", b"\nimport nowhere\n",
                                                       b"\nraise SystemExit(3)\n",
                                                       b"\nimport sys; sys.exit()\n"]
CONTROLLER_VALUES = [
    "None", "1", "'seed'", "object()", "Controller()", "Odd()", "Odd", "[Odd()]",
    "type('X', (Controller,), {'name': 'x'})()", "Odd().__class__()",
]
ODD_ATTRIBUTES = {
    "name": ["''", "5", "None", "'a b'", "'x' * 1000", "'seed'"],
    "parameters": ["None", "5", "'abc'", "(1, 2)", "(Parameter('p', 1.0, (0, 2)),) * 2",
                   "[Parameter('p', 1.0, (0.0, 2.0))]", "(Parameter('', 1.0, (0, 2)),)",
                   "(Parameter('p', float('nan'), (0, 2)),)", "()"],
    "fsm": ["None", "5", "FsmParams(full_speed_mm_s=-1)", "FsmParams(left_sector=(1, 2, 3))"],
    "sensor": ["'laser'", "'x'", "None"],
    "cpp_sources": ["'x.cpp'", "5", "('nowhere.cpp',)"],
}
ODD_METHODS = {
    "init": ["return None", "return 5", "raise ValueError('no')", "return (jnp.zeros(3),)",
             "return State(jnp.int32(0))", "return State(jnp.zeros(4))",
             "return {'mode': jnp.int32(0)}"],
    "step": ["return None", "return state", "return state, None, None",
             "raise RuntimeError('broken')", "return undefined_name",
             "return state, Command(jnp.int32(0), jnp.float32(0)), read_sectors(obs, self.fsm)",
             "return State(jnp.zeros(3)), Command(jnp.int32(0), jnp.float32(0)), "
             "read_sectors(obs, self.fsm)",
             "return state, Command(jnp.zeros(5), jnp.float32(0)), read_sectors(obs, self.fsm)",
             "return state, Command(params['nope'], 0.0), read_sectors(obs, self.fsm)",
             "return state, (1, 2), read_sectors(obs, self.fsm)",
             "return state, Command('a', 'b'), read_sectors(obs, self.fsm)",
             "return state, Command(jnp.int32(0), jnp.float32(0)), (1, 2, 3)",
             "return state, Command(obs.sonar_mm[0] * 2, 0.0), read_sectors(obs, self.fsm)",
             "return state, Command(jnp.int32(0), jnp.float32(0)), read_sectors(obs, 5)",
             "if obs.stalled:\n            pass\n        return None"],
    "mode": ["return None", "return 7", "return state", "raise KeyError('m')",
             "return jnp.zeros(3)", "return state.mode"],
}
GOOD_METHODS = {
    "init": "return State(jnp.int32(0))",
    "step": "return state, Command(jnp.int32(0), jnp.float32(0)), read_sectors(obs, self.fsm)",
    "mode": "return state.mode",
}
CONTROLLER_TEMPLATE = '''from typing import NamedTuple

import jax.numpy as jnp

from mjxbot.controllers import Command, Controller, FsmParams, Parameter
from mjxbot.controllers.base import read_sectors


class State(NamedTuple):
    mode: jnp.ndarray


class Odd(Controller):
    name = "odd"
    parameters = (Parameter("p", 1.0, (0.0, 2.0), (0.1, 1.0)),)
{attributes}
    def init(self, srand, dtype=jnp.float32):
        {init}

    def step(self, params, state, obs):
        {step}

    def mode(self, state):
        {mode}


CONTROLLER = {controller}
'''


def _generated_controller(attributes, init, step, mode, controller) -> bytes:
    lines = "".join(f"    {k} = {v}\n" for k, v in attributes.items())
    return CONTROLLER_TEMPLATE.format(attributes=lines, init=init, step=step, mode=mode,
                                      controller=controller).encode()


def _controller_strategy():
    bases = [_read(ROOT / "docs/examples/p_follower.py"), MINIMAL_CONTROLLER]
    bases = [b for b in bases if b]
    methods = {k: st.sampled_from([GOOD_METHODS[k]] * 3 + v) for k, v in ODD_METHODS.items()}
    generated = st.builds(
        _generated_controller,
        st.dictionaries(st.sampled_from(list(ODD_ATTRIBUTES)), st.just(None), max_size=2)
        .flatmap(lambda keys: st.fixed_dictionaries(
            {k: st.sampled_from(ODD_ATTRIBUTES[k]) for k in keys})),
        methods["init"], methods["step"], methods["mode"],
        st.sampled_from(["Odd()", "Odd()", *CONTROLLER_VALUES]))
    files = st.one_of(mutated(bases, PY_WORDS, inserts=PY_INSERTS),
                      mutated(bases, PY_WORDS, inserts=PY_INSERTS), generated,
                      st.binary(max_size=200))
    return files.map(lambda data: Case({"mine.py": data}, "mine.py"))


def load_controller_file(folder: Path, case: Case) -> str:
    """Loads a controller file as ``--controller FILE.py`` does, with the gains the
    commands give it by default."""
    chosen = gains.resolve("defaults", str(folder / case.main))
    gains.check_controller(chosen, str(folder / case.main), "defaults")
    return "loaded"


# --- robot model files ------------------------------------------------------------------------

SQUARE = """size [0.5 0.4] polygons 1 polygon[0].points 4
  polygon[0].point[0] [0 0] polygon[0].point[1] [1 0]
  polygon[0].point[2] [1 1] polygon[0].point[3] [0 1]"""
ROBOT_BASES = [
    f"""define ring pioneerSonar ( sview [0.2 4.0 25] )
define mybot pioneer ( {SQUARE}
  pioneer_robot_subtype "p3dx-sh" max_speed [0.4 0 1.0]
  ring ( scount 2 spose[0] [0.1 0 0] spose[1] [0 0.1 90] )
  sicklms200 ( pose [0.1 0 0] ) )
""",
    """# a P3-DX of one's own, in mm
unit_length "mm"
define mybot p3dx-sh ( max_speed [400 0 1.5] accel [200 0 1] odom_error [0.01 0.01 1]
  localization "odom" )
""",
    'include "parts.inc"\ndefine mybot pioneer ( ' + SQUARE + ' pioneer_robot_subtype '
    '"p3at-sh"\n  front ( ) rear ( ) )\n',
    """define mybot amigo-sh ( sicklms100 ( pose [0.05 0 0] samples 91 fov 180 )
  pioneer_robot_subtype "amigo" )
""",
]
PARTS = """define front frontP3Sonar ( )
define rear ranger ( scount 1 spose[0] [-0.2 0 180] sview [0 5 30] )
"""
STAGE_WORDS = (b"define", b"mybot", b"other", b"p3dx-sh", b"pioneer", b"position", b"(",
               b")", b"[", b"]", b"0.5", b"-1", b"3", b"1e400", b"nan", b"inf", b'"diff"',
               b'"omni"', b'"x"', b"\n", b"# c\n", b"max_speed", b"size", b"scount",
               b"spose[0]", b"pioneerSonar", b"sicklms200", b"polygons", b"polygon[0].points",
               b"polygon[0].point[0]", b"include", b'"parts.inc"', b'"robot.inc"',
               b"unit_length", b'"mm"', b"\t", b"{", b"laser", b"ranger", b"model",
               b"samples", b"fov", b"range_max", b"pioneer_robot_subtype", b"100000")


def _robot_case(base: bytes, parts: bytes) -> Case:
    return Case({"robot.inc": base, "parts.inc": parts}, "robot.inc:mybot")


def _robot_strategy():
    bases = [b.encode() for b in ROBOT_BASES]
    parts = st.just(PARTS.encode()) | mutated([PARTS.encode()], STAGE_WORDS)
    tokens = st.lists(st.sampled_from(STAGE_WORDS) | st.sampled_from([b" ", b"  "]),
                      max_size=60).map(b" ".join)
    files = st.one_of(mutated(bases, STAGE_WORDS), mutated(bases, STAGE_WORDS), tokens,
                      st.builds(lambda a, b: a + b, st.sampled_from(bases), tokens))
    return st.builds(_robot_case, files, parts)


def load_robot_file(folder: Path, case: Case) -> str:
    path, _, name = case.main.rpartition(":")
    robot = models.get(f"{folder / path}:{name}")
    if not (math.isfinite(robot.turning_radius_m()) and robot.turning_radius_m() > 0):
        raise Failure(f"a robot loaded with turning radius {robot.turning_radius_m()}")
    return "loaded"


# --- flags ------------------------------------------------------------------------------------

# What a file-taking flag may be given: files of the folder ({} is it) or odd paths.
ODD_PATHS = ["{}/missing.json", "{}", "{}/dir", "{}/binary.bin", "{}/empty", "{}/broken.json",
             "{}/broken.map", "{}/broken.mjxmap", "{}/broken.yaml", "{}/broken.py",
             "{}/broken.inc", "{}/good.json", "/dev/null", "/dev/zero", "{}/fifo", "",
             "{}/binary.bin/x", "\x00", "a\x00b", "{}/dir/", "~nobody/x", "-", "x" * 5000,
             "{}/broken.inc:mybot", "{}/good.inc:mybot", "{}/good.inc:", ":mybot",
             "{}/good.inc:nobody", "{}/dir:mybot", "{}/missing.inc:mybot"]
ODD_VALUES = ["nan", "NaN", "inf", "-inf", "-1", "0", "-0", "1e400", "1e-400", "", " ",
              "abc", "1.5", "0.05", "2.5e-1", "1e3", "99999999999999999999999", "0x10",
              "1_0", "+3", "\u0663", "--", "-h5", "1,2", "1,,2", ",", "x,y", "1e309",
              "18446744073709551617", "\x00", "10x10", "0x5", "5x0", "nanx3", "1x1,", "map1",
              "map1,map1", "random:0", "random:99999", "random:x", "random:1", "seed",
              "defaults", "robust", "es", "grid", "cmaes", "p3dx", "mybot", "rmse_mm",
              "rmse_mm+", "+", "rmse_mm+nothing", "1,2,3", "0,1", "-5,3"]
FLAG_BASES = {
    "replay": ["--map", "map1", "--seconds", "1"],
    "eval": ["--maps", "map1", "--robots", "2", "--seconds", "1"],
    "tune": ["--maps", "map1", "--robots", "2", "--generations", "1", "--seconds", "1",
             "--out", "{}/out/gains.json"],
    "export": ["--gains", "{}/good.json", "--out", "{}/out/x.h"],
    "bench": ["--robots", "2", "--seconds", "1", "--maps", "map1"],
    "mobilesim": ["--maps", "map1", "--seconds", "1"],
    "maps": ["--check", "map1"],
    "robots": ["p3dx"],
}
OUTPUT_FLAGS = {"--out", "--json", "--plot", "--checkpoint", "--logs", "--verify-logs",
                "--export"}


MAP_VALUES = ["map1", "map2,map3", "random:2", "{}/broken.map", "{}/broken.mjxmap",
              "{}/broken.yaml", "{}/binary.bin", "{}/empty", "{}/dir", "{}/missing.map",
              "map1,", ",", "map1,map1", "random:0", "random:x", "map1,{}/broken.map"]
GAINS_VALUES = ["seed", "defaults", "{}/good.json", "{}/broken.json", "{}/missing.json",
                "{}/binary.bin", "{}/dir", "/dev/zero", "{}/fifo", "{}/empty", "{}/good.inc"]
VALUES_BY_FLAG = {
    "--maps": MAP_VALUES, "--map": MAP_VALUES, "--check": MAP_VALUES,
    "--gains": GAINS_VALUES, "--start-gains": GAINS_VALUES, "--baseline": GAINS_VALUES,
    "--resume": GAINS_VALUES,
    "--controller": ["seed", "fixed", "robust", "{}/broken.py", "{}/missing.py", "{}/good.json",
                     "x", "{}/dir/x.py", "/dev/null.py"],
    "--robot": ["p3dx", "amigo-sh", "{}/good.inc:mybot", "{}/broken.inc:mybot", "{}/good.inc:",
                ":mybot", "{}/missing.inc:mybot", "{}/dir:mybot", "{}/good.inc:nobody"],
    "--start": ["0", "1", "free", "500,500,0", "1e9,0,0", "nan,0,0", "0,0", "-1", "99"],
    "--rungs": ["10x2", "1x1,2x1", "0x5", "10x0", "x", "1e400x1", "nanx2", "1.05x1", "10x10,"],
    "--objective": ["rmse_mm", "rmse_mm+settled_rmse_mm", "rmse_mm+", "nothing", ""],
    "--node": ["wall_follower", "/robot1/x", "/**", "", "a b", "1x", "-"],
}
OUTPUT_VALUES = ["{}/out/a.json", "{}/out/a.png", "{}", "{}/dir", "{}/binary.bin/x",
                 "{}/binary.bin", "", "/proc/mjxbot/x"]


def _flags_of(command: str) -> list[tuple[str, list[str] | None]]:
    """(flag, the values it is given: None for a switch) of a subcommand."""
    parser = cli.build_parser()
    found = []
    for action in parser.commands[command]._actions:
        for option in action.option_strings:
            if option in ("-h", "--help"):
                continue
            if action.nargs == 0:
                values = None
            elif option in OUTPUT_FLAGS:
                values = OUTPUT_VALUES
            elif action.choices:
                values = [*action.choices, "", "x"]
            elif option in VALUES_BY_FLAG:
                values = VALUES_BY_FLAG[option]
            elif getattr(action.type, "__name__", "") == "parse" or action.type in (int, float):
                values = ["1", "2", "0.5", "10", "0.1", "1e3", "3"]
            else:
                values = ["1", "x", "map1", "seed"]
            found.append((option, values))
    return found


def _flag_fixtures(folder: Path) -> None:
    """The files that ODD_PATHS name."""
    (folder / "dir").mkdir(exist_ok=True)
    (folder / "binary.bin").write_bytes(bytes(range(256)) * 4)
    (folder / "empty").write_bytes(b"")
    (folder / "broken.json").write_bytes(b'{"schema": "mjxbot-gains", "schema_version": 3,')
    (folder / "broken.map").write_bytes(b"2D-Map\nLINES\n0 0 nan 0\n")
    (folder / "broken.mjxmap").write_bytes(b"mjxbot-map 1\nname: x\nwall: 0 0 1 \n")
    (folder / "broken.yaml").write_bytes(b"image: nowhere.pgm\nresolution: -1\n")
    (folder / "broken.py").write_bytes(b"CONTROLLER = (\n")
    (folder / "broken.inc").write_bytes(b"define mybot p3dx-sh ( size [0.5 \n")
    (folder / "good.inc").write_bytes(b"define mybot p3dx-sh ( max_speed [0.5] )\n")
    (folder / "good.json").write_bytes(json_text(_gains_bases()[0]))
    if not (folder / "fifo").exists():
        os.mkfifo(folder / "fifo")


CACHE_VALUES = ["off", "OFF", "{}/cache", "{}/binary.bin/cache", "{}/binary.bin", "/proc/x",
                "~nobody-at-all/cache", "", "a\x00b", "/dev/null"]


def _argv(command: str, edits, odd_values) -> tuple[str, ...]:
    """The command's base line edited; the compilation cache ``off`` unless an edit
    gives ``--cache`` (before the command) another value."""
    argv = [command, *FLAG_BASES[command]]
    cache = "off"
    flags = _flags_of(command)
    for (kind, k, v), odd in zip(edits, odd_values):
        if kind == "cache":
            cache = odd if v % 3 == 0 else CACHE_VALUES[v % len(CACHE_VALUES)]
            continue
        flag, values = flags[k % len(flags)]
        value = odd if values is None or v % 3 == 0 else values[v % len(values)]
        if kind == "set" and values is not None:
            if flag in argv[:-1]:
                argv[argv.index(flag) + 1] = value
            else:
                argv += [flag, value]
        elif kind in ("set", "bare"):  # a switch, or a flag left without its value
            argv.append(flag)
        elif kind == "unknown":
            argv += [f"--{odd.strip('-')[:20]}" if odd.strip("-") else "--what", "1"]
        elif kind == "positional":
            argv.append(odd)
        elif kind == "drop" and len(argv) > 1:
            del argv[1 + v % (len(argv) - 1)]
    return ("--cache", cache, *argv)


def _flags_strategy():
    odd = st.sampled_from(ODD_VALUES) | st.sampled_from(ODD_PATHS) | st.text(max_size=12)
    edit = st.tuples(st.sampled_from(["set"] * 6 + ["bare", "unknown", "positional", "drop",
                                                    "cache"]),
                     st.integers(0, 2**31), st.integers(0, 2**31))
    commands = st.sampled_from([*sorted(FLAG_BASES) * 6, "", "nope", "-x", "--robots"])
    return st.builds(
        lambda command, edits, values: Case({}, argv=(
            _argv(command, edits, values) if command in FLAG_BASES else (command, *values))),
        commands, st.lists(edit, min_size=1, max_size=4),
        st.lists(odd, min_size=4, max_size=4))


@contextlib.contextmanager
def no_simulation() -> Iterator[None]:
    """Every place where a command would start simulating (or MobileSim) raises
    `Started` instead; a figure is written undrawn (drawing is the slow part)."""
    def started(*args, **kwargs):
        raise Started

    def undrawn(fig, path) -> None:
        from matplotlib import pyplot

        pyplot.close(fig)
        files.write_atomic(path, b"\x89PNG\r\n\x1a\n")

    with contextlib.ExitStack() as stack:
        for target in ("mjxbot.sim.evaluate.Evaluator", "mjxbot.sim.replay.Replay",
                       "mjxbot.mobilesim.tools.find", "mjxbot.bench.measure",
                       "mjxbot.bench.on_one_core", "mjxbot.cli.tune.Tuner.run"):
            stack.enter_context(mock.patch(target, started))
        stack.enter_context(mock.patch("mjxbot.cli.plots.save", undrawn))
        yield


def load_flags(folder: Path, case: Case) -> str:
    """Runs the command line in-process in ``folder``: refused in one line with exit 2,
    or accepted (it got as far as simulating), or done (exit 0)."""
    _flag_fixtures(folder)
    argv = [a.replace("{}", str(folder)) for a in case.argv]
    before = _snapshot(folder)
    err, out = io.StringIO(), io.StringIO()
    cwd = os.getcwd()
    os.chdir(folder)
    cache = jax.config.jax_compilation_cache_dir  # --cache sets it for the process
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out), \
                no_simulation():
            code = cli.main(argv)
    except SystemExit as stop:
        code = stop.code
    except Started:
        return "accepted"
    finally:
        os.chdir(cwd)
        jax.config.update("jax_compilation_cache_dir", cache)
    # A --cache that cannot be written is said first, in a warning of its own.
    lines = [line for line in err.getvalue().splitlines()
             if not line.startswith("mjxbot: warning: the compilation cache ")]
    if code == 0:
        return "completed"
    if code != 2:
        raise Failure(f"exit {code} for {argv}: {err.getvalue()[-500:]!r}")
    if "Traceback" in err.getvalue() or len(lines) != 1:
        raise Failure(f"{len(lines)} lines on stderr for {argv}: {err.getvalue()[-800:]!r}")
    line = argv[2:] if argv[:1] == ["--cache"] else argv
    command = next((a for a in line if a in cli.COMMANDS), None)
    prefix = f"mjxbot {command}: error: " if command and line[0] == command else "mjxbot"
    # The top-level parser's own refusals (of --cache, say) are "mjxbot: error: ...".
    if not lines[0].startswith((prefix, "mjxbot: error: ")) or ": error: " not in lines[0]:
        raise Failure(f"stderr is not '{prefix}...': {lines[0]!r}")
    if _snapshot(folder) != before:
        raise Failure(f"files written though the command line was refused ({argv}): "
                      f"{sorted(set(_snapshot(folder)) ^ set(before))}")
    return "refused", lines[0]


# --- every parser --------------------------------------------------------------------------------

TARGETS = {t.name: t for t in (
    Target("aria", _map_strategy(".map", ARIA_WORDS), load_map_files,
           "ARIA/MobileSim .map, loaded and checked for the default robot"),
    Target("mjxmap", _map_strategy(".mjxmap", MJXMAP_WORDS), load_map_files,
           ".mjxmap, loaded and checked for the default robot"),
    Target("ros", _ros_strategy, load_map_files,
           "ROS map_server YAML with its PGM or PNG image"),
    Target("gains", _gains_strategy, load_gains_file, "gains files, schema versions 1-3"),
    Target("checkpoint", _checkpoint_strategy, load_checkpoint_file,
           "tuning checkpoints, read as mjxbot tune --resume reads them"),
    Target("controller", _controller_strategy, load_controller_file,
           "controller files (--controller FILE.py)"),
    Target("robot", _robot_strategy, load_robot_file,
           "robot model files (--robot FILE:NAME), with an included file"),
    Target("flags", _flags_strategy, load_flags,
           "every command's flags, in-process; stopped where a simulation would start"),
)}


@dataclasses.dataclass
class Tally:
    cases: int = 0
    outcomes: dict[str, int] = dataclasses.field(default_factory=dict)
    failures: list[tuple[Case, str]] = dataclasses.field(default_factory=list)
    slowest_s: float = 0.0
    slowest: Case | None = None
    seconds: float = 0.0


def fuzz(target: Target, cases: int, fuzz_seed: int, limit_s: float = LIMIT_S,
         keep: Path | None = None) -> Tally:
    """Runs ``cases`` cases of ``target`` drawn by hypothesis from ``fuzz_seed``."""
    tally = Tally()
    base = Path(tempfile.mkdtemp(prefix=f"mjxbot-fuzz-{target.name}-"))
    began = time.perf_counter()

    @settings(max_examples=cases, database=None, deadline=None, phases=[Phase.generate],
              suppress_health_check=list(HealthCheck))
    @seed(fuzz_seed)
    @given(case=target.strategy())
    def one(case: Case) -> None:
        folder = base / f"case{tally.cases}"
        folder.mkdir()
        case_began = time.perf_counter()
        try:
            outcome, _ = run_case(target, case, folder, limit_s)
        except Failure as failed:
            outcome = "FAILED"
            tally.failures.append((case, str(failed)))
            if keep is not None:
                saved = keep / target.name / f"case{tally.cases}"
                shutil.copytree(folder, saved, dirs_exist_ok=True, ignore=lambda d, names: [
                    n for n in names if not (Path(d, n).is_file() or Path(d, n).is_dir())])
                (saved / "FAILURE.txt").write_text(f"{failed}\nargv: {case.argv!r}\n")
        finally:
            shutil.rmtree(folder, ignore_errors=True)
        if time.perf_counter() - case_began > tally.slowest_s:
            tally.slowest_s, tally.slowest = time.perf_counter() - case_began, case
        tally.outcomes[outcome] = tally.outcomes.get(outcome, 0) + 1
        tally.cases += 1

    try:
        one()
    finally:
        shutil.rmtree(base, ignore_errors=True)
    tally.seconds = time.perf_counter() - began
    return tally


def _shown(case: Case) -> str:
    return repr(case.argv or {k: v[:300] for k, v in case.files.items()})


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--cases", type=int, default=1000, help="cases per parser")
    parser.add_argument("--parser", choices=sorted(TARGETS), action="append",
                        help="fuzz only this parser (may be given again; default: all)")
    parser.add_argument("--seed", type=int, default=0, help="hypothesis's seed (default 0)")
    parser.add_argument("--limit", type=float, default=LIMIT_S,
                        help=f"seconds a case may take (default {LIMIT_S:g})")
    parser.add_argument("--save", type=Path, help="keep the files of failing cases here")
    parser.add_argument("--verbose", action="store_true", help="show each parser's slowest case")
    args = parser.parse_args(argv)
    config_line = (f"fuzz: {args.cases} cases per parser, seed {args.seed}, limit "
                   f"{args.limit:g} s per case")
    print(config_line, flush=True)
    print(f"{'parser':<12}{'cases':>8}{'failures':>10}{'time s':>9}{'slowest s':>11}  outcomes",
          flush=True)
    failed = 0
    for name in args.parser or list(TARGETS):
        tally = fuzz(TARGETS[name], args.cases, args.seed, args.limit, args.save)
        outcomes = ", ".join(f"{k} {v}" for k, v in sorted(tally.outcomes.items()))
        print(f"{name:<12}{tally.cases:>8}{len(tally.failures):>10}{tally.seconds:>9.0f}"
              f"{tally.slowest_s:>11.2f}  {outcomes}", flush=True)
        if args.verbose and tally.slowest is not None:
            print(f"  slowest: {_shown(tally.slowest)}", flush=True)
        for case, why in tally.failures[:20]:
            print(f"  FAILED: {why}\n    case: {_shown(case)}", flush=True)
        failed += len(tally.failures)
    return 1 if failed else 0


if __name__ == "__main__":
    warnings.filterwarnings("ignore", category=DeprecationWarning)
    sys.exit(main())
