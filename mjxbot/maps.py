"""Maps: the built-in rooms, and a map file read by its format's module.

`load_map` takes a built-in name (``map1``, ``map2``, ``map3``), a path to a ``.mjxmap``
file (mjxbot's own format, `mjxbot.maps_mjx`), an ARIA ``.map`` file
(`mjxbot.maps_aria`) or a ROS map_server ``.yaml`` (`mjxbot.maps_ros`), and returns what
the file says as a `Map` (`mjxbot.mapfile`): the map modules only parse and validate
text; the geometry built on a map (its grid, free space, how far a start is from the
walls) is `mjxbot.world`'s. Every problem is raised as `InputError` naming the file and
line. Lines end at ``\\n`` (``\\r\\n`` too), as editors number them.
"""

from __future__ import annotations

import stat
from importlib import resources
from pathlib import Path

from mjxbot import mapfile
from mjxbot.errors import InputError
from mjxbot.mapfile import MAX_COORD_MM, MAX_FILE_BYTES, MAX_RECORDS, MAX_STARTS, NAME_PATTERN, Map
from mjxbot.maps_aria import ARIA_HEADERS, aria_map_text, parse_aria_map
from mjxbot.maps_mjx import FORMAT_HEADER, FORMAT_VERSION, SUFFIX, parse_mjxmap

__all__ = ["FORMAT_HEADER", "FORMAT_VERSION", "MAX_COORD_MM", "MAX_FILE_BYTES",
           "MAX_RECORDS", "MAX_STARTS", "NAME_PATTERN", "SUFFIX", "Map", "aria_map_text",
           "builtin_names", "load_map", "parse_aria_map", "parse_mjxmap"]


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
    text = mapfile.decode(raw, spec)
    # An ARIA map's header is its first non-blank line: ARIA has no '#' comments.
    first = next((line.strip() for line in mapfile.text_lines(text) if line.strip()), "")
    if first in ARIA_HEADERS or path.suffix.lower() == ".map":
        return parse_aria_map(text, str(path))
    return parse_mjxmap(text, str(path))
