"""What every map format shares: the `Map` a file becomes, the limits on it, and reading a
map's text (its lines as editors number them, its numbers, messages quoting it).

Each format has its module: mjxbot's own (`mjxbot.maps.mjxmap`), ARIA/MobileSim's ``.map``
(`mjxbot.maps.ariamap`) and ROS map_server's (`mjxbot.maps.rosmap`); `mjxbot.maps.load`
picks one for a file. Every problem is raised as `InputError` naming the file and line.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import math
import re

import numpy as np

from mjxbot.errors import InputError, clip

MAX_STARTS = 16  # the most start poses a scenario carries
MAX_COORD_MM = 1.0e6  # 1 km: anything larger is a typo, not a room
MAX_FILE_BYTES = 64 * 2**20  # about 90 times the largest public ARIA map
MAX_RECORDS = 2_000_000  # lines and points together
NAME_PATTERN = re.compile(r"[A-Za-z0-9_.+-]+")
# Plain decimal numbers only: no 'nan', 'inf', '1_000' or non-ASCII digits.
NUMBER_PATTERN = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?", re.ASCII)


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

    @functools.cached_property
    def digest(self) -> str:
        """A digest of what the simulation builds on: the name, source, walls, points and
        starts (computed once per map)."""
        h = hashlib.sha256()
        for part in (self.name, self.source):
            h.update(part.encode("utf-8", "surrogatepass") + b"\0")
        for array in (self.walls_mm, self.points_mm, self.starts):
            a = np.ascontiguousarray(array, np.float64)
            h.update(str(a.shape).encode() + a.tobytes())
        return h.hexdigest()

    def start_line(self, index: int) -> int | None:
        """The source line of start ``index`` (None for MobileSim's default 0 0 0)."""
        line = self.start_lines[index] if index < len(self.start_lines) else 0
        return line or None


def decode(raw: bytes, source: str) -> str:
    if b"\x00" in raw:
        raise InputError("is a binary file, not a map", source)
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        line = raw[: err.start].count(b"\n") + 1
        raise InputError("is not UTF-8 text", source, line) from None


def text_lines(text: str) -> list[str]:
    """The lines of a file as editors number them: split at ``\\n`` only.

    (`str.splitlines` also splits at form feeds, ``\\x85``, ``\\u2028`` and the like,
    which would put every later line number out of step with the file.)
    """
    return [line.removesuffix("\r") for line in text.split("\n")]


def numbers(fields: list[str], count: int, what: str, source: str, line: int,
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
            raise InputError(f"{what}: '{clip(field)}' {problem}", source, line)
        value = float(field)
        if not abs(value) <= MAX_COORD_MM:  # also catches 1e309, which overflows to inf
            raise InputError(f"{what}: {clip(field)} is out of range (|value| <= "
                             f"{MAX_COORD_MM:.0f} mm)", source, line)
        values.append(value)
    return values


def finish(name, description, walls, wall_lines, points, starts, start_lines, source,
           notes) -> Map:
    # A zero-length line (an ARIA map may hold them) is drawn as nothing: no wall either.
    if not points and all(w[:2] == w[2:] for w in walls):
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


def shifted(m: Map, dx_mm: float, dy_mm: float) -> Map:
    """The map moved by (dx, dy) mm: the same room lying differently on Stage's grid."""
    move = np.array([dx_mm, dy_mm])
    return dataclasses.replace(
        m, name=f"{m.name}@{dx_mm:+.0f}{dy_mm:+.0f}",
        walls_mm=m.walls_mm + np.tile(move, 2), points_mm=m.points_mm + move,
        starts=m.starts + np.array([dx_mm, dy_mm, 0.0]))
