"""Maps: mjxbot's own text format, ARIA/MobileSim ``.map`` import, and the built-in rooms.

mjxbot's format (``.mjxmap``) is one record per line, ``key: values``, units mm and
degrees, ``#`` starting a comment (except in description text, which runs to the end of
its line)::

    mjxbot-map 1
    name: corridor
    description: A 6 m corridor, 2 m wide.
    start: 500 1000 0          # x y heading (mm, mm, deg); one or more
    wall: 0 0 6000 0           # x1 y1 x2 y2 (mm); one line segment per wall
    wall: 0 2000 6000 2000
    point: 3000 1000           # x y (mm): a point obstacle, as an ARIA map's DATA

`load_map` takes a built-in name (``map1``, ``map2``, ``map3``), a path to a ``.mjxmap``
file or a path to an ARIA ``.map`` file, and returns what the file says: this module only
parses and validates text; the geometry built on a map (its grid, free space, how far a
start is from the walls) is `mjxbot.world`'s. Every problem is raised as `InputError`
naming the file and line. Lines end at ``\\n`` (``\\r\\n`` too), as editors number them.
"""

from __future__ import annotations

import dataclasses
import math
import re
import shlex
import stat
from importlib import resources
from pathlib import Path

import numpy as np

from mjxbot.errors import InputError

FORMAT_HEADER = "mjxbot-map"
FORMAT_VERSION = 1
SUFFIX = ".mjxmap"
MAX_STARTS = 16  # the most start poses a scenario carries
MAX_COORD_MM = 1.0e6  # 1 km: anything larger is a typo, not a room
MAX_FILE_BYTES = 64 * 2**20  # about 90 times the largest public ARIA map
MAX_RECORDS = 2_000_000  # lines and points together
NAME_PATTERN = re.compile(r"[A-Za-z0-9_.+-]+")
# Plain decimal numbers only: no 'nan', 'inf', '1_000' or non-ASCII digits.
NUMBER_PATTERN = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?", re.ASCII)
ARIA_HEADERS = ("2D-Map", "2D-Map-Ex", "2D-Map-Ex2", "2D-Map-Ex3", "2D-Map-Ex4")
ARIA_SECTION = re.compile(r"(?:([A-Za-z0-9]+)_)?(LINES|DATA)")
ARIA_KEY = re.compile(r"[A-Za-z][A-Za-z0-9_.]*:")
ARIA_START_CAIRNS = ("RobotHome", "Dock")  # MobileSim starts at the first RobotHome, else Dock


@dataclasses.dataclass(frozen=True)
class Map:
    """A validated map: walls, point obstacles and start poses in mm and degrees."""

    name: str
    description: str
    walls_mm: np.ndarray  # (W, 4) x1, y1, x2, y2, in the order the file gives them
    points_mm: np.ndarray  # (P, 2) point obstacles
    starts: np.ndarray  # (S, 3) x mm, y mm, heading deg
    source: str
    notes: tuple[str, ...] = ()  # what an import changed or left out, one line each
    wall_lines: tuple[int, ...] = ()  # source line of each wall (0 where none)
    start_lines: tuple[int, ...] = ()

    @property
    def bounds_mm(self) -> tuple[float, float, float, float]:
        """The box around the walls and points (x0, y0, x1, y1)."""
        pts = np.concatenate([self.walls_mm.reshape(-1, 2), self.points_mm.reshape(-1, 2)])
        return (float(pts[:, 0].min()), float(pts[:, 1].min()),
                float(pts[:, 0].max()), float(pts[:, 1].max()))

    def start_line(self, index: int) -> int | None:
        """The source line of start ``index`` (None for MobileSim's default 0 0 0)."""
        line = self.start_lines[index] if index < len(self.start_lines) else 0
        return line or None


def _builtin_folder():
    """The built-in maps: installed package data, or ``maps/`` of an uninstalled checkout."""
    try:
        return resources.files("mjxbot.builtin_maps")
    except ModuleNotFoundError:
        return Path(__file__).resolve().parent.parent / "maps"


def builtin_names() -> list[str]:
    return sorted(p.name[: -len(SUFFIX)] for p in _builtin_folder().iterdir()
                  if p.name.endswith(SUFFIX))


def load_map(spec: str | Path) -> Map:
    """A built-in map by name, or a ``.mjxmap`` / ARIA ``.map`` / ROS ``.yaml`` file by
    path (the last read by `mjxbot.maps_ros`)."""
    spec = str(spec)
    if spec in builtin_names():
        resource = _builtin_folder() / f"{spec}{SUFFIX}"
        return parse_mjxmap(resource.read_text(encoding="utf-8"), f"maps/{spec}{SUFFIX}")
    path = Path(spec)
    if path.suffix.lower() in (".yaml", ".yml"):  # a ROS map_server map
        from mjxbot import maps_ros

        return maps_ros.load_ros_map(path)
    try:
        info = path.stat()
    except (FileNotFoundError, NotADirectoryError):
        hint = ", ".join(builtin_names())
        raise InputError(f"no such map file or built-in map (built-in: {hint})",
                         spec) from None
    except (OSError, ValueError) as err:  # ValueError: a NUL in the path
        raise InputError(f"cannot read: {getattr(err, 'strerror', None) or err}",
                         spec) from None
    if stat.S_ISDIR(info.st_mode):
        raise InputError("is a directory, not a map file", spec)
    if not stat.S_ISREG(info.st_mode):
        raise InputError("is not a regular file (a device, pipe or socket?)", spec)
    if info.st_size > MAX_FILE_BYTES:
        raise InputError(f"is {info.st_size} bytes, too large for a map (at most "
                         f"{MAX_FILE_BYTES // 2**20} MiB)", spec)
    try:
        raw = path.read_bytes()
    except OSError as err:
        raise InputError(f"cannot read: {err.strerror or err}", spec) from None
    text = _decode(raw, spec)
    # An ARIA map's header is its first non-blank line: ARIA has no '#' comments.
    first = next((line.strip() for line in _lines(text) if line.strip()), "")
    if first in ARIA_HEADERS or path.suffix.lower() == ".map":
        return parse_aria_map(text, str(path))
    return parse_mjxmap(text, str(path))


def _decode(raw: bytes, source: str) -> str:
    if b"\x00" in raw:
        raise InputError("is a binary file, not a map", source)
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        line = raw[: err.start].count(b"\n") + 1
        raise InputError("is not UTF-8 text", source, line) from None


def _lines(text: str) -> list[str]:
    """The lines of a file as editors number them: split at ``\\n`` only.

    (`str.splitlines` also splits at form feeds, ``\\x85``, ``\\u2028`` and the like,
    which would put every later line number out of step with the file.)
    """
    return [line.removesuffix("\r") for line in text.split("\n")]


def _numbers(fields: list[str], count: int, what: str, source: str, line: int,
             names: str) -> list[float]:
    if len(fields) != count:
        raise InputError(f"{what} needs {count} numbers ({names}), got {len(fields)}",
                         source, line)
    values = []
    for field in fields:
        if not NUMBER_PATTERN.fullmatch(field):
            try:
                special = not math.isfinite(float(field))
            except ValueError:
                special = False
            problem = "is not a finite number" if special else "is not a number"
            raise InputError(f"{what}: '{_clip(field)}' {problem}", source, line)
        value = float(field)
        if not abs(value) <= MAX_COORD_MM:  # also catches 1e309, which overflows to inf
            raise InputError(f"{what}: {_clip(field)} is out of range (|value| <= "
                             f"{MAX_COORD_MM:.0f} mm)", source, line)
        values.append(value)
    return values


def _wall_key(wall: list[float]) -> tuple[float, ...]:
    a, b = tuple(wall[:2]), tuple(wall[2:])
    return a + b if a <= b else b + a


def _uncomment(text: str) -> str:
    return text.split("#", 1)[0].strip()


def _wall_key(wall: list[float]) -> tuple[float, ...]:
    a, b = tuple(wall[:2]), tuple(wall[2:])
    return a + b if a <= b else b + a


def _uncomment(text: str) -> str:
    return text.split("#", 1)[0].strip()


def parse_mjxmap(text: str, source: str) -> Map:
    """Parses and validates mjxbot's own map format."""
    name = None
    name_line = 0
    description: list[str] = []
    walls: list[list[float]] = []
    wall_lines: list[int] = []
    points: list[list[float]] = []
    starts: list[list[float]] = []
    start_lines: list[int] = []
    seen_walls: dict[tuple[float, ...], int] = {}
    header_seen = False
    for number, raw_line in enumerate(_lines(text), start=1):
        line = raw_line.strip()
        if not line or line.startswith("#"):
            continue
        if not header_seen:
            parts = _uncomment(line).split()
            if parts[0] != FORMAT_HEADER:
                raise InputError(f"not an mjxbot map: the first line must be "
                                 f"'{FORMAT_HEADER} {FORMAT_VERSION}'", source, number)
            if not parts[1:]:
                raise InputError(f"the header has no format version: expected "
                                 f"'{FORMAT_HEADER} {FORMAT_VERSION}'", source, number)
            if parts[1:] != [str(FORMAT_VERSION)]:
                raise InputError(f"unsupported map format version "
                                 f"'{_clip(' '.join(parts[1:]))}' (this mjxbot reads "
                                 f"version {FORMAT_VERSION})", source, number)
            header_seen = True
            continue
        key, sep, value = line.partition(":")
        key = key.strip()
        if not sep:
            raise InputError(f"expected 'key: value', got '{_clip(line)}'", source, number)
        if key in ("wall", "start", "point"):
            fields = _uncomment(value).split()
            if len(walls) + len(points) == MAX_RECORDS:
                raise InputError(f"too many walls and points (at most {MAX_RECORDS})",
                                 source, number)
            if key == "wall":
                wall = _numbers(fields, 4, "wall", source, number, "x1 y1 x2 y2 in mm")
                if wall[:2] == wall[2:]:
                    raise InputError("wall has zero length (both ends at "
                                     f"{wall[0]:g} {wall[1]:g}; a point obstacle is "
                                     "'point: x y')", source, number)
                duplicate = seen_walls.get(_wall_key(wall))
                if duplicate is not None:
                    raise InputError(f"duplicate wall: same as line {duplicate}",
                                     source, number)
                seen_walls[_wall_key(wall)] = number
                walls.append(wall)
                wall_lines.append(number)
            elif key == "point":
                points.append(_numbers(fields, 2, "point", source, number, "x y in mm"))
            else:
                start = _numbers(fields, 3, "start", source, number,
                                 "x y heading in mm, mm, deg")
                if len(starts) == MAX_STARTS:
                    raise InputError(f"too many start poses: mjxbot uses at most "
                                     f"{MAX_STARTS} per map", source, number)
                starts.append(start)
                start_lines.append(number)
        elif key == "name":
            if name is not None:
                raise InputError(f"name given twice (first on line {name_line})",
                                 source, number)
            name, name_line = _uncomment(value), number
            if not name:
                raise InputError("name is empty", source, number)
            if not NAME_PATTERN.fullmatch(name):
                raise InputError(f"name '{_clip(name)}' must be letters, digits and "
                                 "'_.+-' only", source, number)
        elif key == "description":
            description.append(value.strip())
        else:
            raise InputError(f"unknown key '{_clip(key)}' (known: name, description, "
                             "start, wall, point)", source, number)
    if not header_seen:
        raise InputError(f"empty map file: expected '{FORMAT_HEADER} {FORMAT_VERSION}' and "
                         "walls", source)
    if name is None:
        raise InputError("the map has no 'name:' line", source)
    if not starts:
        raise InputError("the map has no 'start:' line (x y heading in mm, mm, deg)",
                         source)
    return _finish(name, " ".join(description), walls, wall_lines, points, starts,
                   start_lines, source, notes=())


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
            cls.reflector = value not in ("no", "false") and (int(value) if value.isdigit()
                                                             else 0) + 1 > 1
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
      if zero-length or repeated; every ``DATA`` point is a point obstacle.
    - Start poses: the ``RobotHome`` cairns, else the ``Dock`` cairns, else 0 0 0; the
      first is where MobileSim starts. Their heading is read as radians, as MobileSim
      0.9.8 does.
    - Cairns of a type that ``MapInfo`` declares a reflector (or of type ``Reflector``),
      and of a type declared ``Sim.Obstacle=yes``, with a from/to box, become the boxes
      MobileSim makes of them. Every other cairn (``ForbiddenLine``, ``ForbiddenArea``,
      ``Goal``, ...) is no obstacle in MobileSim and is left out, with a note.
    """
    lines = _lines(text)
    header_line = next((i for i, line in enumerate(lines, 1) if line.strip()), None)
    if header_line is None:
        raise InputError("empty file: an ARIA map starts with '2D-Map'", source)
    header = lines[header_line - 1].strip()
    if header not in ARIA_HEADERS:
        raise InputError(f"not an ARIA map: the first line is '{_clip(header)}', expected "
                         "one of " + ", ".join(ARIA_HEADERS), source, header_line)
    section: tuple[str, str] | None = None  # (sensor prefix, LINES or DATA)
    sources: list[str] = []
    walls: list[list[float]] = []
    wall_lines: list[int] = []
    points: list[list[float]] = []
    other: dict[str, int] = {}  # records of sections MobileSim does not load
    cairns: list[tuple[str, list[float], list[float] | None, int]] = []
    classes: dict[str, _ObjectClass] = {"Reflector": _ObjectClass(reflector=True)}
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
                                 f"'{_clip(line)}'", source, number)
            key = key.strip()
            if key == "Cairn":
                cairns.append(_parse_cairn(value, source, number))
            elif key == "Sources":
                sources = value.split()
            elif key == "MapInfo":
                declared = _object_class(_split(value, source, number))
                if declared is not None:
                    classes[declared[0]] = declared[1]
            continue
        if ARIA_KEY.match(line):
            raise InputError(f"'{_clip(line.split(':')[0])}:' after the {section[1]} "
                             "section: ARIA maps keep all 'Key:' lines before LINES and "
                             "DATA", source, number)
        records += 1
        if records > MAX_RECORDS:
            raise InputError(f"too many lines and points (at most {MAX_RECORDS})", source,
                             number)
        fields = line.split()
        prefix, kind = section
        if kind == "LINES":
            values = _numbers(fields, 4, "line", source, number, "x1 y1 x2 y2 in mm")
        else:
            values = _numbers(fields, 2, "point", source, number, "x y in mm")
        if prefix != _first_sensor_prefix(sources):
            name = f"{prefix}_{kind}" if prefix else kind
            other[name] = other.get(name, 0) + 1
        elif kind == "LINES":
            walls.append(values)
            wall_lines.append(number)
        else:
            points.append(values)
    notes = [f"{source}: {n} record(s) of section {name} left out: MobileSim loads only "
             f"the first sensor's lines and points" for name, n in other.items()]
    zero = sum(1 for w in walls if w[:2] == w[2:])
    if zero:
        notes.append(f"{source}: {zero} zero-length line(s): Stage draws nothing for them")
    starts, start_lines = [], []
    for kind in ARIA_START_CAIRNS:
        chosen = [(pose, n) for k, pose, _, n in cairns if k == kind]
        if chosen:
            notes.append(f"{source}: the {kind} heading is read as radians, as MobileSim "
                         "0.9.8 reads it (its -r start ignores the map's degrees)")
            if len(chosen) > MAX_STARTS:
                notes.append(f"{source}: {len(chosen)} {kind} cairns: only the first "
                             f"{MAX_STARTS} are used as start poses")
            for (x, y, th), n in chosen[:MAX_STARTS]:
                starts.append([x, y, _mobilesim_heading_deg(th)])
                start_lines.append(n)
            break
    if not starts:
        starts, start_lines = [[0.0, 0.0, 0.0]], [0]
        notes.append(f"{source}: no RobotHome or Dock cairn: the robot starts at 0 0 0, "
                     "as in MobileSim")
    left_out: dict[str, int] = {}
    for kind, pose, from_to, number in cairns:
        cls = classes.get(kind)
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
            walls.append(wall)
            wall_lines.append(number)
        notes.append(f"{source}:{number}: {kind} cairn: a {shape} obstacle, as MobileSim "
                     "makes it")
    if left_out:
        notes.append(f"{source}: cairn(s) that are no obstacle in MobileSim, left out: "
                     + ", ".join(f"{n} {k}" for k, n in sorted(left_out.items())))
    name = re.sub(r"[^A-Za-z0-9_.+-]", "_", Path(source).stem) or "aria-map"
    description = f"Imported from the ARIA map {Path(source).name}."
    return _finish(name, description, walls, wall_lines, points, starts, start_lines,
                   source, tuple(notes))


def _first_sensor_prefix(sources: list[str]) -> str:
    """The section prefix of the sensor MobileSim loads (ARIA's default scan)."""
    if not sources or sources[0].lower() == "sicklaser":
        return ""
    return sources[0]


def _split(value: str, source: str, number: int) -> list[str]:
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
    pose = _numbers(fields[1:4], 3, f"Cairn {_clip(fields[0])}", source, number,
                    "x y theta in mm, mm, deg")
    from_to = None
    if len(fields) >= 11 and all(NUMBER_PATTERN.fullmatch(f) for f in fields[7:11]):
        from_to = _numbers(fields[7:11], 4, f"Cairn {_clip(fields[0])} box", source, number,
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


def _finish(name, description, walls, wall_lines, points, starts, start_lines, source,
            notes) -> Map:
    if not walls and not points:
        raise InputError("the map has no walls or points", source)
    result = Map(name=name, description=description,
                 walls_mm=np.array(walls, dtype=np.float64).reshape(-1, 4),
                 points_mm=np.array(points, dtype=np.float64).reshape(-1, 2),
                 starts=np.array(starts, dtype=np.float64), source=source, notes=notes,
                 wall_lines=tuple(wall_lines), start_lines=tuple(start_lines))
    x0, y0, x1, y1 = result.bounds_mm
    for k, (x, y, _) in enumerate(result.starts):
        line = result.start_line(k)
        # Only an ARIA map without cairns has a start from no line.
        why = "" if line else " (no RobotHome or Dock cairn: MobileSim starts at 0 0 0)"
        if not (x0 <= x <= x1 and y0 <= y <= y1):
            raise InputError(f"start {x:g} {y:g} is outside the map (walls span x "
                             f"{x0:g}..{x1:g}, y {y0:g}..{y1:g} mm){why}", source, line)
    return result

def _clip(text: str, limit: int = 40) -> str:
    """Text quoted in a message: one line, printable, at most ``limit`` characters."""
    text = "".join(c if c.isprintable() else " " if c.isspace() else "?"
                   for c in text)
    return text if len(text) <= limit else text[: limit - 3] + "..."
