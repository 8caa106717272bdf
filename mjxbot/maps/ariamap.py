"""ARIA/MobileSim ``.map`` files: imported as MobileSim 0.9.8 loads them (`parse_aria_map`)
and written for MobileSim (`aria_map_text`)."""

from __future__ import annotations

import dataclasses
import math
import re
import shlex
from pathlib import Path

import numpy as np

from mjxbot.errors import InputError
from mjxbot.maps.common import (
    MAX_RECORDS,
    MAX_STARTS,
    NUMBER_PATTERN,
    Map,
    clip,
    finish,
    numbers,
    text_lines,
)

ARIA_HEADERS = ("2D-Map", "2D-Map-Ex", "2D-Map-Ex2", "2D-Map-Ex3", "2D-Map-Ex4")
ARIA_SECTION = re.compile(r"(?:([A-Za-z0-9]+)_)?(LINES|DATA)")
ARIA_KEY = re.compile(r"[A-Za-z][A-Za-z0-9_.]*:")
ARIA_START_CAIRNS = ("RobotHome", "Dock")  # MobileSim starts at the first RobotHome, else Dock


class _ObjectClass:
    """How MobileSim treats cairns of one type (a MapInfo ``SectorType`` declaration)."""

    def __init__(self, reflector: bool = False, obstacle: bool = False):
        self.reflector, self.obstacle = reflector, obstacle


def _object_class(fields: list[str]) -> tuple[str, _ObjectClass] | None:
    """A ``MapInfo: SectorType Name=... attr...`` line as MobileSim's MapLoader reads it
    (only the last attribute decides, as there: each attribute first resets the flags)."""
    if len(fields) < 2 or fields[0] != "SectorType" or not fields[1].startswith("Name="):
        return None
    name = fields[1][len("Name="):]
    cls = _ObjectClass(reflector=name in ("Sim.Reflector", "Reflector")
                       or name.endswith(".Reflect"))
    for attribute in fields[2:]:
        cls.reflector = False
        if attribute.startswith("Sim.LaserReflect="):
            value = attribute[len("Sim.LaserReflect="):]
            number = int(value) if value.isascii() and value.isdigit() else 0
            cls.reflector = value not in ("no", "false") and number + 1 > 1
        cls.obstacle = attribute.lower() in ("sim.obstacle=yes", "sim.obstacle=true")
    return name, cls


def _box_segments(kind: str, pose: list[float], from_to: list[float]) -> list[list[float]]:
    """The outline MobileSim gives a reflector or box-obstacle cairn (``MapLoader``):
    a reflector is a 20 mm thick box along its line; a box obstacle spans from..to, turned
    (with its position) by the cairn's heading about the map's origin."""
    x1, y1, x2, y2 = from_to
    if kind == "reflector":
        angle = math.atan(abs(y2 - y1) / abs(x2 - x1)) if x2 != x1 else math.pi / 2
        dx, dy = abs(20.0 * math.sin(angle)), abs(20.0 * math.cos(angle))
        corners = [(x1, y1), (x1 + dx, y1 - dy), (x2 + dx, y2 - dy), (x2, y2)]
    else:
        sx, sy = x2 - x1, y2 - y1
        c, s = math.cos(math.radians(pose[2])), math.sin(math.radians(pose[2]))
        cx, cy = x1 + sx / 2.0, y1 + sy / 2.0
        px, py = cx * c - cy * s, cx * s + cy * c
        local = [(-sx / 2, -sy / 2), (sx / 2, -sy / 2), (sx / 2, sy / 2), (-sx / 2, sy / 2)]
        corners = [(px + u * c - v * s, py + u * s + v * c) for u, v in local]
    return [[*corners[k], *corners[(k + 1) % 4]] for k in range(4)]


def parse_aria_map(text: str, source: str) -> Map:
    """Imports an ARIA/MobileSim ``.map`` as MobileSim 0.9.8 loads it.

    - Lines and points of the map's first sensor (the ``Sources:`` list's first, whose
      sections are ``LINES``/``DATA`` when it is unnamed or ``SickLaser`` and
      ``NAME_LINES``/``NAME_DATA`` otherwise); other sensors' sections are read, checked
      and left out, as MobileSim leaves them out.
    - Every line is a wall, in the file's direction (Stage draws lines by direction), even
      if zero-length or repeated; every ``DATA`` point is a point obstacle. A map whose
      only lines have zero length is refused as one with no lines: Stage draws nothing.
    - Start poses: the ``RobotHome`` cairns, else the ``Dock`` cairns, else 0 0 0; the
      first is where MobileSim starts. Their heading is read as radians, as MobileSim
      0.9.8 does.
    - Cairns of a type that ``MapInfo`` declares a reflector (or of type ``Reflector``),
      and of a type declared ``Sim.Obstacle=yes``, with a from/to box, become the boxes
      MobileSim makes of them. Every other cairn (``ForbiddenLine``, ``ForbiddenArea``,
      ``Goal``, ...) is no obstacle in MobileSim and is left out, with a note.
    """
    lines = text_lines(text)
    header_line = next((i for i, line in enumerate(lines, 1) if line.strip()), None)
    if header_line is None:
        raise InputError("empty file: an ARIA map starts with '2D-Map'", source)
    header = lines[header_line - 1].strip()
    if header not in ARIA_HEADERS:
        raise InputError(f"not an ARIA map: the first line is '{clip(header)}', expected "
                         "one of " + ", ".join(ARIA_HEADERS), source, header_line)
    content = _read(lines, header_line, source)
    notes = [f"{source}: {n} record(s) of section {name} left out: MobileSim loads only "
             f"the first sensor's lines and points" for name, n in content.other.items()]
    zero = sum(1 for w in content.walls if w[:2] == w[2:])
    if zero:
        notes.append(f"{source}: {zero} zero-length line(s): Stage draws nothing for them")
    starts, start_lines = _starts(content.cairns, source, notes)
    _add_cairn_obstacles(content, source, notes)
    name = re.sub(r"[^A-Za-z0-9_.+-]", "_", Path(source).stem) or "aria-map"
    description = f"Imported from the ARIA map {Path(source).name}."
    return finish(name, description, content.walls, content.wall_lines, content.points,
                  starts, start_lines, source, tuple(notes))


@dataclasses.dataclass
class _Content:
    """What an ARIA map's records hold, as MobileSim reads them."""

    walls: list[list[float]] = dataclasses.field(default_factory=list)
    wall_lines: list[int] = dataclasses.field(default_factory=list)
    points: list[list[float]] = dataclasses.field(default_factory=list)
    other: dict[str, int] = dataclasses.field(default_factory=dict)  # records not loaded
    cairns: list[tuple[str, list[float], list[float] | None, int]] = dataclasses.field(
        default_factory=list)
    classes: dict[str, _ObjectClass] = dataclasses.field(
        default_factory=lambda: {"Reflector": _ObjectClass(reflector=True)})


def _read(lines: list[str], header_line: int, source: str) -> _Content:
    """The header's keys (cairns, sources, object classes), then the LINES and DATA
    sections' records, each checked."""
    content = _Content()
    section: tuple[str, str] | None = None  # (sensor prefix, LINES or DATA)
    sources: list[str] = []
    records = 0
    for number in range(header_line + 1, len(lines) + 1):
        line = lines[number - 1].strip()
        if not line or line.startswith(";"):
            continue
        found = ARIA_SECTION.fullmatch(line)
        if found:
            section = (found.group(1) or "", found.group(2))
            continue
        if section is None:
            key, sep, value = line.partition(":")
            if not sep:
                raise InputError(f"expected 'Key: value' or a LINES/DATA section, got "
                                 f"'{clip(line)}'", source, number)
            key = key.strip()
            if key == "Cairn":
                content.cairns.append(_parse_cairn(value, source, number))
            elif key == "Sources":
                sources = value.split()
            elif key == "MapInfo":
                declared = _object_class(_split(value, source, number))
                if declared is not None:
                    content.classes[declared[0]] = declared[1]
            continue
        if ARIA_KEY.match(line):
            raise InputError(f"'{clip(line.split(':')[0])}:' after the {section[1]} "
                             "section: ARIA maps keep all 'Key:' lines before LINES and "
                             "DATA", source, number)
        records += 1
        if records > MAX_RECORDS:
            raise InputError(f"too many lines and points (at most {MAX_RECORDS})", source,
                             number)
        fields = line.split()
        prefix, kind = section
        if kind == "LINES":
            values = numbers(fields, 4, "line", source, number, "x1 y1 x2 y2 in mm")
        else:
            values = numbers(fields, 2, "point", source, number, "x y in mm")
        if prefix != _first_sensor_prefix(sources):
            name = f"{prefix}_{kind}" if prefix else kind
            content.other[name] = content.other.get(name, 0) + 1
        elif kind == "LINES":
            content.walls.append(values)
            content.wall_lines.append(number)
        else:
            content.points.append(values)
    return content


def _starts(cairns, source: str, notes: list[str]) -> tuple[list[list[float]], list[int]]:
    """The start poses MobileSim would use: the RobotHome cairns, else the Dock cairns,
    else 0 0 0 (x mm, y mm, heading deg) and their lines (0: none)."""
    for kind in ARIA_START_CAIRNS:
        chosen = [(pose, n) for k, pose, _, n in cairns if k == kind]
        if chosen:
            notes.append(f"{source}: the {kind} heading is read as radians, as MobileSim "
                         "0.9.8 reads it (its -r start ignores the map's degrees)")
            if len(chosen) > MAX_STARTS:
                notes.append(f"{source}: {len(chosen)} {kind} cairns: only the first "
                             f"{MAX_STARTS} are used as start poses")
            chosen = chosen[:MAX_STARTS]
            return ([[x, y, _mobilesim_heading_deg(th)] for (x, y, th), _ in chosen],
                    [n for _, n in chosen])
    notes.append(f"{source}: no RobotHome or Dock cairn: the robot starts at 0 0 0, "
                 "as in MobileSim")
    return [[0.0, 0.0, 0.0]], [0]


def _add_cairn_obstacles(content: _Content, source: str, notes: list[str]) -> None:
    """The walls of the cairns MobileSim makes obstacles of (reflectors, box obstacles);
    the other cairns are counted in a note."""
    left_out: dict[str, int] = {}
    for kind, pose, from_to, number in content.cairns:
        cls = content.classes.get(kind)
        shape = None
        if cls is not None and (kind == "Reflector" or cls.reflector):
            shape = "reflector"
        elif cls is not None and cls.obstacle:
            shape = "box"
        if shape is None or from_to is None:
            if kind not in ARIA_START_CAIRNS:
                left_out[kind] = left_out.get(kind, 0) + 1
            continue
        for wall in _box_segments(shape, pose, from_to):
            content.walls.append(wall)
            content.wall_lines.append(number)
        notes.append(f"{source}:{number}: {kind} cairn: a {shape} obstacle, as MobileSim "
                     "makes it")
    if left_out:
        notes.append(f"{source}: cairn(s) that are no obstacle in MobileSim, left out: "
                     + ", ".join(f"{n} {k}" for k, n in sorted(left_out.items())))


def _first_sensor_prefix(sources: list[str]) -> str:
    """The section prefix of the sensor MobileSim loads (ARIA's default scan)."""
    if not sources or sources[0].lower() == "sicklaser":
        return ""
    return sources[0]


_FIELD = re.compile(r'(?:[^ \t\r\n"]|"[^"]*")+')  # a field, "quoted" parts in it


def _split(value: str, source: str, number: int) -> list[str]:
    """The fields of a line, quoted as by a POSIX shell (as ARIA reads them): shlex's,
    but without shlex where no ' or \\ makes it needed (a hundred times faster, for maps
    of many cairns)."""
    if "'" not in value and "\\" not in value and value.count('"') % 2 == 0:
        return [field.replace('"', "") for field in _FIELD.findall(value)]
    try:
        return shlex.split(value)
    except ValueError as err:
        raise InputError(f"{err}", source, number) from None


def _parse_cairn(value: str, source: str, number: int
                 ) -> tuple[str, list[float], list[float] | None, int]:
    """(type, pose, from/to box or None, line) of a ``Cairn:`` line."""
    fields = _split(value, source, number)
    if len(fields) < 4:
        raise InputError("Cairn needs a type and x y theta", source, number)
    kind = fields[0] if len(fields[0]) <= 40 else clip(fields[0])  # (a message is one line)
    pose = numbers(fields[1:4], 3, f"Cairn {kind}", source, number, "x y theta in mm, mm, deg")
    from_to = None
    if len(fields) >= 11 and all(NUMBER_PATTERN.fullmatch(f) for f in fields[7:11]):
        from_to = numbers(fields[7:11], 4, f"Cairn {kind} box", source, number,
                          "x1 y1 x2 y2 in mm")
    return fields[0], pose, from_to, number


def _mobilesim_heading_deg(value: float) -> float:
    """The start heading (deg, in (-180, 180]) MobileSim 0.9.8 gives a cairn's heading
    ``value``: it copies the number into Stage's pose unconverted, so it is radians."""
    deg = math.degrees(value) % 360.0
    return deg - 360.0 if deg > 180.0 else deg


def aria_map_text(m: Map, starts: np.ndarray | None = None) -> str:
    """The map as an ARIA ``.map`` for MobileSim: walls as LINES (in their direction),
    point obstacles as DATA, each start (x mm, y mm, heading deg; default: the map's) as
    a RobotHome cairn, the first being where MobileSim starts the robot.

    ARIA reads whole millimetres, so coordinates are rounded. The cairns' headings are
    written in radians: MobileSim 0.9.8 reads them so (`parse_aria_map` does too), so
    the robot starts facing the heading given here.
    """
    starts = m.starts if starts is None else np.asarray(starts, float).reshape(-1, 3)
    lines = np.rint(m.walls_mm).astype(np.int64)
    points = np.rint(m.points_mm).astype(np.int64).reshape(-1, 2)
    out = ["2D-Map"]
    if len(points):
        out += [f"MinPos: {points[:, 0].min()} {points[:, 1].min()}",
                f"MaxPos: {points[:, 0].max()} {points[:, 1].max()}",
                f"NumPoints: {len(points)}"]
    if len(lines):
        ends = lines.reshape(-1, 2)
        out += [f"LineMinPos: {ends[:, 0].min()} {ends[:, 1].min()}",
                f"LineMaxPos: {ends[:, 0].max()} {ends[:, 1].max()}",
                f"NumLines: {len(lines)}"]
    for k, (x, y, th) in enumerate(starts):
        heading = math.radians((th + 180.0) % 360.0 - 180.0)
        out.append(f'Cairn: RobotHome {round(x)} {round(y)} {heading:.9f} "" ICON '
                   f'"start{k}"')
    out.append("LINES")
    out += [" ".join(str(v) for v in line) for line in lines]
    out.append("DATA")
    out += [f"{x} {y}" for x, y in points]
    return "\n".join(out) + "\n"
