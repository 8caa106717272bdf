"""Maps: mjxbot's own text format, ARIA/MobileSim ``.map`` import, and the built-in rooms.

mjxbot's format (``.mjxmap``) is one record per line, ``key: values``, units mm and
degrees, ``#`` starting a comment::

    mjxbot-map 1
    name: corridor
    description: A 6 m corridor, 2 m wide.
    start: 500 1000 0          # x y heading (mm, mm, deg); one or more
    wall: 0 0 6000 0           # x1 y1 x2 y2 (mm); one line segment per wall
    wall: 0 2000 6000 2000

`load_map` takes a built-in name (``map1``, ``map2``, ``map3``), a path to a ``.mjxmap``
file or a path to an ARIA ``.map`` file. Every problem is raised as `InputError` naming
the file and line.
"""

from __future__ import annotations

import dataclasses
import math
import re
import shlex
from importlib import resources
from pathlib import Path

import numpy as np

from mjxbot.errors import InputError

FORMAT_HEADER = "mjxbot-map"
FORMAT_VERSION = 1
SUFFIX = ".mjxmap"
MAX_WALLS = 1024  # the largest padded wall count a batch supports
MAX_COORD_MM = 1.0e6  # 1 km: anything larger is a typo, not a room
NAME_PATTERN = re.compile(r"^[A-Za-z0-9_.+-]+$")
ARIA_HEADERS = ("2D-Map", "2D-Map-Ex", "2D-Map-Ex2", "2D-Map-Ex3", "2D-Map-Ex4")
# DATA points nearer a LINES segment than this are already covered by that wall.
POINT_COVERED_MM = 50.0


@dataclasses.dataclass(frozen=True)
class Map:
    """A validated map: wall segments and start poses in mm and degrees."""

    name: str
    description: str
    walls_mm: np.ndarray  # (W, 4) x1, y1, x2, y2
    starts: np.ndarray  # (S, 3) x mm, y mm, heading deg
    source: str
    notes: tuple[str, ...] = ()  # what an import changed or dropped, one line each
    wall_lines: tuple[int, ...] = ()  # source line of each wall (0 where none)
    start_lines: tuple[int, ...] = ()

    @property
    def bounds_mm(self) -> tuple[float, float, float, float]:
        pts = self.walls_mm.reshape(-1, 2)
        return (float(pts[:, 0].min()), float(pts[:, 1].min()),
                float(pts[:, 0].max()), float(pts[:, 1].max()))


def builtin_names() -> list[str]:
    folder = resources.files("mjxbot.builtin_maps")
    return sorted(p.name[: -len(SUFFIX)] for p in folder.iterdir()
                  if p.name.endswith(SUFFIX))


def load_map(spec: str) -> Map:
    """A built-in map by name, or a ``.mjxmap`` / ARIA ``.map`` file by path."""
    if spec in builtin_names():
        resource = resources.files("mjxbot.builtin_maps") / f"{spec}{SUFFIX}"
        return parse_mjxmap(resource.read_text(encoding="utf-8"), f"maps/{spec}{SUFFIX}")
    path = Path(spec)
    if not path.exists():
        hint = ", ".join(builtin_names())
        raise InputError(f"no such map file or built-in map (built-in: {hint})", spec)
    if path.is_dir():
        raise InputError("is a directory, not a map file", spec)
    try:
        raw = path.read_bytes()
    except OSError as err:
        raise InputError(f"cannot read: {err.strerror}", spec) from None
    text = _decode(raw, spec)
    first = _first_content_line(text)
    if first.strip() in ARIA_HEADERS or path.suffix.lower() == ".map":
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


def _first_content_line(text: str) -> str:
    for line in text.splitlines():
        if line.strip() and not line.lstrip().startswith("#"):
            return line
    return ""


def _numbers(fields: list[str], count: int, what: str, source: str, line: int,
             names: str) -> list[float]:
    if len(fields) != count:
        raise InputError(f"{what} needs {count} numbers ({names}), got {len(fields)}",
                         source, line)
    values = []
    for field in fields:
        try:
            value = float(field)
        except ValueError:
            raise InputError(f"{what}: '{field}' is not a number", source, line) from None
        if not math.isfinite(value):
            raise InputError(f"{what}: '{field}' is not a finite number", source, line)
        if abs(value) > MAX_COORD_MM:
            raise InputError(f"{what}: {field} is out of range (|value| <= "
                             f"{MAX_COORD_MM:.0f} mm)", source, line)
        values.append(value)
    return values


def _wall_key(wall: list[float]) -> tuple[float, ...]:
    a, b = tuple(wall[:2]), tuple(wall[2:])
    return a + b if a <= b else b + a


def parse_mjxmap(text: str, source: str) -> Map:
    """Parses and validates mjxbot's own map format."""
    name = None
    description: list[str] = []
    walls: list[list[float]] = []
    wall_lines: list[int] = []
    starts: list[list[float]] = []
    start_lines: list[int] = []
    seen_walls: dict[tuple[float, ...], int] = {}
    header_seen = False
    for number, raw_line in enumerate(text.splitlines(), start=1):
        line = raw_line.strip()
        if not line or line.startswith("#"):
            continue
        if not header_seen:
            parts = line.split()
            if parts[0] != FORMAT_HEADER:
                raise InputError(f"not an mjxbot map: the first line must be "
                                 f"'{FORMAT_HEADER} {FORMAT_VERSION}'", source, number)
            if parts[1:] != [str(FORMAT_VERSION)]:
                raise InputError(f"unsupported map format version "
                                 f"'{' '.join(parts[1:])}' (this mjxbot reads "
                                 f"version {FORMAT_VERSION})", source, number)
            header_seen = True
            continue
        key, sep, value = line.partition(":")
        key = key.strip()
        if not sep:
            raise InputError(f"expected 'key: value', got '{_clip(line)}'", source, number)
        if key in ("wall", "start"):
            fields = value.split("#", 1)[0].split()
            if key == "wall":
                wall = _numbers(fields, 4, "wall", source, number, "x1 y1 x2 y2 in mm")
                if wall[:2] == wall[2:]:
                    raise InputError("wall has zero length (both ends at "
                                     f"{wall[0]:g} {wall[1]:g})", source, number)
                duplicate = seen_walls.get(_wall_key(wall))
                if duplicate is not None:
                    raise InputError(f"duplicate wall: same as line {duplicate}",
                                     source, number)
                seen_walls[_wall_key(wall)] = number
                walls.append(wall)
                wall_lines.append(number)
            else:
                starts.append(_numbers(fields, 3, "start", source, number,
                                       "x y heading in mm, mm, deg"))
                start_lines.append(number)
        elif key == "name":
            if name is not None:
                raise InputError("name given twice", source, number)
            name = value.strip()
            if not NAME_PATTERN.match(name):
                raise InputError(f"name '{_clip(name)}' must be letters, digits and "
                                 "'_.+-' only", source, number)
        elif key == "description":
            description.append(value.strip())
        else:
            raise InputError(f"unknown key '{_clip(key)}' (known: name, description, "
                             "start, wall)", source, number)
    if not header_seen:
        raise InputError(f"empty map file: expected '{FORMAT_HEADER} {FORMAT_VERSION}' and "
                         "walls", source)
    if name is None:
        raise InputError("the map has no 'name:' line", source)
    if not starts:
        raise InputError("the map has no 'start:' line (x y heading in mm, mm, deg)",
                         source)
    return _finish(name, " ".join(description), walls, wall_lines, starts, start_lines,
                   source, notes=())


def parse_aria_map(text: str, source: str) -> Map:
    """Imports an ARIA/MobileSim ``.map``: LINES as walls, RobotHome/Dock cairns as starts.

    DATA points within 50 mm of a line are covered by that wall and dropped; the others
    become point obstacles (20 mm squares), as MobileSim treats them. Zero-length and
    duplicate lines are skipped with a note.
    """
    lines = text.splitlines()
    header_line = next((i for i, line in enumerate(lines, 1) if line.strip()), None)
    if header_line is None:
        raise InputError("empty file: an ARIA map starts with '2D-Map'", source)
    header = lines[header_line - 1].strip()
    if header not in ARIA_HEADERS:
        raise InputError(f"not an ARIA map: the first line is '{_clip(header)}', expected "
                         "one of " + ", ".join(ARIA_HEADERS), source, header_line)
    section = None
    walls: list[list[float]] = []
    wall_lines: list[int] = []
    points: list[list[float]] = []
    homes: list[tuple[list[float], int]] = []
    docks: list[tuple[list[float], int]] = []
    notes: list[str] = []
    seen_walls: dict[tuple[float, ...], int] = {}
    for number in range(header_line + 1, len(lines) + 1):
        line = lines[number - 1].strip()
        if not line or line.startswith(";"):
            continue
        if re.fullmatch(r"([A-Za-z0-9]+_)?(LINES|DATA)", line):
            section = line.rsplit("_", 1)[-1]
            continue
        if section is None:
            key, sep, value = line.partition(":")
            if not sep:
                raise InputError(f"expected 'Key: value' or a LINES/DATA section, got "
                                 f"'{_clip(line)}'", source, number)
            if key.strip() == "Cairn":
                kind, pose = _parse_cairn(value, source, number)
                if kind == "RobotHome":
                    homes.append((pose, number))
                elif kind == "Dock":
                    docks.append((pose, number))
            continue
        if re.match(r"^[A-Za-z][A-Za-z0-9]*:", line):
            raise InputError(f"'{_clip(line.split(':')[0])}:' after the {section} section: "
                             "ARIA maps keep all 'Key:' lines before LINES and DATA",
                             source, number)
        fields = line.split()
        if section == "LINES":
            wall = _numbers(fields, 4, "line", source, number, "x1 y1 x2 y2 in mm")
            if wall[:2] == wall[2:]:
                points.append(wall[:2])
                notes.append(f"{source}:{number}: zero-length line kept as a point obstacle")
                continue
            duplicate = seen_walls.get(_wall_key(wall))
            if duplicate is not None:
                notes.append(f"{source}:{number}: duplicate of line {duplicate}, skipped")
                continue
            seen_walls[_wall_key(wall)] = number
            walls.append(wall)
            wall_lines.append(number)
        else:
            points.append(_numbers(fields, 2, "point", source, number, "x y in mm"))
    if points:
        covered = _points_near_walls(np.array(points), np.array(walls).reshape(-1, 4))
        kept = [p for p, c in zip(points, covered) if not c]
        if covered.any():
            notes.append(f"{source}: {int(covered.sum())} DATA point(s) within "
                         f"{POINT_COVERED_MM:.0f} mm of a line are covered by that wall")
        if kept:
            notes.append(f"{source}: {len(kept)} DATA point(s) away from the lines became "
                         "20 mm point obstacles, as MobileSim treats them")
        for x, y in kept:
            walls.append([x, y, x, y])
            wall_lines.append(0)
    cairns = homes or docks
    if cairns:
        starts = [pose for pose, _ in cairns]
        start_lines = [number for _, number in cairns]
    else:
        starts, start_lines = [[0.0, 0.0, 0.0]], [0]
        notes.append(f"{source}: no RobotHome or Dock cairn: the robot starts at 0 0 0, "
                     "as in MobileSim")
    name = re.sub(r"[^A-Za-z0-9_.+-]", "_", Path(source).stem) or "aria-map"
    description = f"Imported from the ARIA map {Path(source).name}."
    return _finish(name, description, walls, wall_lines, starts, start_lines, source,
                   tuple(notes))


def _parse_cairn(value: str, source: str, number: int) -> tuple[str, list[float]]:
    try:
        fields = shlex.split(value)
    except ValueError as err:
        raise InputError(f"Cairn: {err}", source, number) from None
    if len(fields) < 4:
        raise InputError("Cairn needs a type and x y theta", source, number)
    pose = _numbers(fields[1:4], 3, f"Cairn {fields[0]}", source, number,
                    "x y theta in mm, mm, deg")
    return fields[0], pose


def _points_near_walls(points: np.ndarray, walls: np.ndarray) -> np.ndarray:
    if len(walls) == 0:
        return np.zeros(len(points), bool)
    a, b = walls[None, :, :2], walls[None, :, 2:]
    p = points[:, None, :]
    ab = b - a
    t = np.clip(((p - a) * ab).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-9), 0.0, 1.0)
    dist = np.linalg.norm(p - (a + t[..., None] * ab), axis=-1)
    return dist.min(axis=1) <= POINT_COVERED_MM


def _finish(name, description, walls, wall_lines, starts, start_lines, source,
            notes) -> Map:
    if not walls:
        raise InputError("the map has no walls", source)
    if len(walls) > MAX_WALLS:
        raise InputError(f"the map has {len(walls)} walls; mjxbot supports at most "
                         f"{MAX_WALLS} per map", source)
    result = Map(name=name, description=description,
                 walls_mm=np.array(walls, dtype=np.float64),
                 starts=np.array(starts, dtype=np.float64), source=source, notes=notes,
                 wall_lines=tuple(wall_lines), start_lines=tuple(start_lines))
    _check_starts(result)
    return result


def _check_starts(m: Map) -> None:
    # Imported here: the geometry is JAX code, and parsing should not need it otherwise.
    from mjxbot import world

    x0, y0, x1, y1 = m.bounds_mm
    for (x, y, th), number in zip(m.starts, m.start_lines or [None] * len(m.starts)):
        line = number or None
        if not (x0 <= x <= x1 and y0 <= y <= y1):
            raise InputError(f"start {x:g} {y:g} is outside the map (walls span x "
                             f"{x0:g}..{x1:g}, y {y0:g}..{y1:g} mm)", m.source, line)
        clearance = world.start_clearance_mm(m, x, y, th)
        if clearance <= 0.0:
            raise InputError(f"start {x:g} {y:g} {th:g}: the robot would overlap a wall "
                             f"(by {-clearance:.0f} mm)", m.source, line)


def _clip(text: str, limit: int = 40) -> str:
    text = text.replace("\t", " ")
    return text if len(text) <= limit else text[: limit - 3] + "..."
