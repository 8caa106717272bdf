"""mjxbot's own map format (``.mjxmap``): one record per line, ``key: values``, units mm
and degrees, ``#`` starting a comment (except in description text, which runs to the end
of its line)::

    mjxbot-map 1
    name: corridor
    description: A 6 m corridor, 2 m wide.
    start: 500 1000 0          # x y heading (mm, mm, deg); one or more
    wall: 0 0 6000 0           # x1 y1 x2 y2 (mm); one line segment per wall
    wall: 0 2000 6000 2000
    point: 3000 1000           # x y (mm): a point obstacle, as an ARIA map's DATA
"""

from __future__ import annotations

from mjxbot.errors import InputError
from mjxbot.maps.common import (
    MAX_RECORDS,
    MAX_STARTS,
    NAME_PATTERN,
    Map,
    clip,
    finish,
    numbers,
    text_lines,
)

FORMAT_HEADER = "mjxbot-map"
FORMAT_VERSION = 1
SUFFIX = ".mjxmap"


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
    for number, raw_line in enumerate(text_lines(text), start=1):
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
                                 f"'{clip(' '.join(parts[1:]))}' (this mjxbot reads "
                                 f"version {FORMAT_VERSION})", source, number)
            header_seen = True
            continue
        key, sep, value = line.partition(":")
        key = key.strip()
        if not sep:
            raise InputError(f"expected 'key: value', got '{clip(line)}'", source, number)
        if key in ("wall", "start", "point"):
            fields = _uncomment(value).split()
            if len(walls) + len(points) == MAX_RECORDS:
                raise InputError(f"too many walls and points (at most {MAX_RECORDS})",
                                 source, number)
            if key == "wall":
                wall = numbers(fields, 4, "wall", source, number, "x1 y1 x2 y2 in mm")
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
                points.append(numbers(fields, 2, "point", source, number, "x y in mm"))
            else:
                start = numbers(fields, 3, "start", source, number,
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
                raise InputError(f"name '{clip(name)}' must be letters, digits and "
                                 "'_.+-' only", source, number)
        elif key == "description":
            description.append(value.strip())
        else:
            raise InputError(f"unknown key '{clip(key)}' (known: name, description, "
                             "start, wall, point)", source, number)
    if not header_seen:
        raise InputError(f"empty map file: expected '{FORMAT_HEADER} {FORMAT_VERSION}' and "
                         "walls", source)
    if name is None:
        raise InputError("the map has no 'name:' line", source)
    if not starts:
        raise InputError("the map has no 'start:' line (x y heading in mm, mm, deg)",
                         source)
    return finish(name, " ".join(description), walls, wall_lines, points, starts,
                  start_lines, source, notes=())
