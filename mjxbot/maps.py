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

`load_map` takes a built-in name (``map1``, ``map2``, ``map3``), a path to a ``.mjxmap``
file or a path to an ARIA ``.map`` file. Every problem is raised as `InputError` naming
the file and line. Lines end at ``\\n`` (``\\r\\n`` too), as editors number them.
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
MAX_WALLS = 1024  # the largest padded wall count a batch supports
MAX_STARTS = 16  # the most start poses a scenario carries
MAX_COORD_MM = 1.0e6  # 1 km: anything larger is a typo, not a room
MAX_FILE_BYTES = 16 * 2**20  # 20 times the largest public ARIA map
MAX_DATA_POINTS = 200_000  # ARIA DATA points checked against the lines (a few s)
NAME_PATTERN = re.compile(r"[A-Za-z0-9_.+-]+")
# Plain decimal numbers only: no 'nan', 'inf', '1_000' or non-ASCII digits.
NUMBER_PATTERN = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?", re.ASCII)
ARIA_HEADERS = ("2D-Map", "2D-Map-Ex", "2D-Map-Ex2", "2D-Map-Ex3", "2D-Map-Ex4")
ARIA_SECTION = re.compile(r"([A-Za-z0-9]+_)?(LINES|DATA)")
ARIA_KEY = re.compile(r"[A-Za-z][A-Za-z0-9_.]*:")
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
    free_mm: np.ndarray | None = None  # (P, 2) reachable free-space cell centres

    @property
    def bounds_mm(self) -> tuple[float, float, float, float]:
        pts = self.walls_mm.reshape(-1, 2)
        return (float(pts[:, 0].min()), float(pts[:, 1].min()),
                float(pts[:, 0].max()), float(pts[:, 1].max()))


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
    """A built-in map by name, or a ``.mjxmap`` / ARIA ``.map`` file by path."""
    spec = str(spec)
    if spec in builtin_names():
        resource = _builtin_folder() / f"{spec}{SUFFIX}"
        return parse_mjxmap(resource.read_text(encoding="utf-8"), f"maps/{spec}{SUFFIX}")
    path = Path(spec)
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


def parse_mjxmap(text: str, source: str) -> Map:
    """Parses and validates mjxbot's own map format."""
    name = None
    name_line = 0
    description: list[str] = []
    walls: list[list[float]] = []
    wall_lines: list[int] = []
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
        if key in ("wall", "start"):
            fields = _uncomment(value).split()
            if key == "wall":
                wall = _numbers(fields, 4, "wall", source, number, "x1 y1 x2 y2 in mm")
                if wall[:2] == wall[2:]:
                    raise InputError("wall has zero length (both ends at "
                                     f"{wall[0]:g} {wall[1]:g})", source, number)
                duplicate = seen_walls.get(_wall_key(wall))
                if duplicate is not None:
                    raise InputError(f"duplicate wall: same as line {duplicate}",
                                     source, number)
                if len(walls) == MAX_WALLS:
                    raise InputError(f"too many walls: mjxbot supports at most {MAX_WALLS} "
                                     "per map", source, number)
                seen_walls[_wall_key(wall)] = number
                walls.append(wall)
                wall_lines.append(number)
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
    lines = _lines(text)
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
    point_lines: list[int] = []
    homes: list[tuple[list[float], int]] = []
    docks: list[tuple[list[float], int]] = []
    notes: list[str] = []
    seen_walls: dict[tuple[float, ...], int] = {}
    for number in range(header_line + 1, len(lines) + 1):
        line = lines[number - 1].strip()
        if not line or line.startswith(";"):
            continue
        if ARIA_SECTION.fullmatch(line):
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
        if ARIA_KEY.match(line):
            raise InputError(f"'{_clip(line.split(':')[0])}:' after the {section} section: "
                             "ARIA maps keep all 'Key:' lines before LINES and DATA",
                             source, number)
        fields = line.split()
        if section == "LINES":
            wall = _numbers(fields, 4, "line", source, number, "x1 y1 x2 y2 in mm")
            if wall[:2] == wall[2:]:
                notes.append(f"{source}:{number}: zero-length line skipped")
                continue
            duplicate = seen_walls.get(_wall_key(wall))
            if duplicate is not None:
                notes.append(f"{source}:{number}: duplicate of line {duplicate}, skipped")
                continue
            if len(walls) == MAX_WALLS:
                raise InputError(f"too many lines: mjxbot supports at most {MAX_WALLS} "
                                 "walls per map", source, number)
            seen_walls[_wall_key(wall)] = number
            walls.append(wall)
            wall_lines.append(number)
        else:
            if len(points) == MAX_DATA_POINTS:
                raise InputError(f"too many DATA points: mjxbot imports at most "
                                 f"{MAX_DATA_POINTS}", source, number)
            points.append(_numbers(fields, 2, "point", source, number, "x y in mm"))
            point_lines.append(number)
    if points:
        covered = _points_near_walls(np.array(points), np.array(walls).reshape(-1, 4))
        kept = [(p, n) for p, n, c in zip(points, point_lines, covered) if not c]
        if covered.any():
            notes.append(f"{source}: {int(covered.sum())} DATA point(s) within "
                         f"{POINT_COVERED_MM:.0f} mm of a line are covered by that wall")
        if kept:
            notes.append(f"{source}: {len(kept)} DATA point(s) away from the lines became "
                         "20 mm point obstacles, as MobileSim treats them")
        if len(walls) + len(kept) > MAX_WALLS:
            raise InputError(f"too many obstacles: {len(walls)} lines and {len(kept)} DATA "
                             f"points away from them; mjxbot supports at most {MAX_WALLS} "
                             "walls per map", source, kept[MAX_WALLS - len(walls)][1])
        for (x, y), number in kept:
            walls.append([x, y, x, y])
            wall_lines.append(number)
    cairns = homes or docks
    if len(cairns) > MAX_STARTS:
        notes.append(f"{source}: {len(cairns)} {'RobotHome' if homes else 'Dock'} cairns: "
                     f"only the first {MAX_STARTS} are used as start poses")
        cairns = cairns[:MAX_STARTS]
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
    pose = _numbers(fields[1:4], 3, f"Cairn {_clip(fields[0])}", source, number,
                    "x y theta in mm, mm, deg")
    return fields[0], pose


def _points_near_walls(points: np.ndarray, walls: np.ndarray) -> np.ndarray:
    """Whether each point (P, 2) is within `POINT_COVERED_MM` of a wall (W, 4)."""
    covered = np.zeros(len(points), bool)
    if len(walls) == 0:
        return covered
    a, ab = walls[:, :2], walls[:, 2:] - walls[:, :2]
    length2 = np.maximum((ab * ab).sum(-1), 1e-9)
    step = max(1, 2**20 // len(walls))  # about 1M point-wall pairs (~8 MB) at a time
    for first in range(0, len(points), step):
        p = points[first:first + step]
        dx = p[:, 0, None] - a[:, 0]
        dy = p[:, 1, None] - a[:, 1]
        t = np.clip((dx * ab[:, 0] + dy * ab[:, 1]) / length2, 0.0, 1.0)
        dx -= t * ab[:, 0]
        dy -= t * ab[:, 1]
        covered[first:first + step] = (dx * dx + dy * dy <= POINT_COVERED_MM**2).any(1)
    return covered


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
    # Imported here: world builds on this module.
    from mjxbot import world

    try:
        free = world.free_space_mm(result)
    except InputError as err:
        # The free space is grown from the starts: point at the first of them.
        first_start = next((n for n in result.start_lines if n), None)
        if err.line is not None or first_start is None:
            raise
        raise InputError(err.message, err.path, first_start) from None
    return dataclasses.replace(result, free_mm=free)


def _check_starts(m: Map) -> None:
    from mjxbot import world

    x0, y0, x1, y1 = m.bounds_mm
    for (x, y, th), number in zip(m.starts, m.start_lines or [None] * len(m.starts)):
        line = number or None
        # Only an ARIA map without cairns has a start from no line.
        why = "" if line else " (no RobotHome or Dock cairn: MobileSim starts at 0 0 0)"
        if not (x0 <= x <= x1 and y0 <= y <= y1):
            raise InputError(f"start {x:g} {y:g} is outside the map (walls span x "
                             f"{x0:g}..{x1:g}, y {y0:g}..{y1:g} mm){why}", m.source, line)
        clearance = world.start_clearance_mm(m, x, y, th)
        if clearance <= 0.0:
            raise InputError(f"start {x:g} {y:g} {th:g}: the robot would overlap a wall "
                             f"(by {-clearance:.0f} mm){why}", m.source, line)


def _clip(text: str, limit: int = 40) -> str:
    """Text quoted in a message: one line, printable, at most ``limit`` characters."""
    text = "".join(c if c.isprintable() else " " if c.isspace() else "?"
                   for c in text)
    return text if len(text) <= limit else text[: limit - 3] + "..."
