"""Loading maps: a built-in name or a file by its format (`load_map`), and the maps a
user names, comma-separated, with ``random:N`` rooms among them (`load_maps`).

The map modules only parse and validate text; the geometry built on a map (its grid, free
space, how far a start is from the walls) is `mjxbot.world`'s. Every problem is raised as
`InputError` naming the file and line. How a format's ambiguous content loads (ROS's
unknown cells) is a `LoadOptions`, passed to the loaders, never a process-wide setting.
"""

from __future__ import annotations

import dataclasses
import stat
import warnings
from collections.abc import Callable
from importlib import resources
from pathlib import Path

from mjxbot.errors import InputError, SettingError
from mjxbot.maps import rooms, rosmap
from mjxbot.maps.ariamap import ARIA_HEADERS, parse_aria_map
from mjxbot.maps.common import MAX_FILE_BYTES, Map, decode, text_lines
from mjxbot.maps.mjxmap import SUFFIX, parse_mjxmap
from mjxbot.robot import models


@dataclasses.dataclass(frozen=True)
class LoadOptions:
    """How maps load where their format leaves a choice.

    ``ros_unknown``: what the unknown cells of a ROS map are, ``wall`` or ``free``;
    ``start_radius_m``: the radius a ROS map's start must leave free (the robot's
    turning radius; None: the default robot's)."""

    ros_unknown: str = "wall"
    start_radius_m: float | None = None

    def __post_init__(self):
        if self.ros_unknown not in rosmap.UNKNOWN_CHOICES:
            raise SettingError("ros_unknown",
                               "expected one of " + ", ".join(rosmap.UNKNOWN_CHOICES))


def _builtin_folder():
    """The built-in maps: installed package data, or ``maps/`` of an uninstalled checkout."""
    try:
        return resources.files("mjxbot.builtin_maps")
    except ModuleNotFoundError:
        return Path(__file__).resolve().parents[2] / "maps"


def builtin_names() -> list[str]:
    return sorted(p.name[: -len(SUFFIX)] for p in _builtin_folder().iterdir()
                  if p.name.endswith(SUFFIX))


def load_map(spec: str | Path, options: LoadOptions = LoadOptions()) -> Map:
    """A built-in map by name, or a ``.mjxmap`` / ARIA ``.map`` / ROS ``.yaml`` file by
    path."""
    spec = str(spec)
    if spec in builtin_names():
        resource = _builtin_folder() / f"{spec}{SUFFIX}"
        return parse_mjxmap(resource.read_text(encoding="utf-8"), f"maps/{spec}{SUFFIX}")
    path = Path(spec)
    if rosmap.is_ros_map(path):
        radius = options.start_radius_m
        if radius is None:
            radius = models.builtin(models.DEFAULT).turning_radius_m()
        return rosmap.load_ros_map(path, options.ros_unknown, radius)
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
    text = decode(raw, spec)
    # An ARIA map's header is its first non-blank line: ARIA has no '#' comments.
    first = next((line.strip() for line in text_lines(text) if line.strip()), "")
    if first in ARIA_HEADERS or path.suffix.lower() == ".map":
        return parse_aria_map(text, str(path))
    return parse_mjxmap(text, str(path))


def load_maps(spec: str, seed: int = 0, options: LoadOptions = LoadOptions(),
              accept: Callable[[Map], bool] | None = None) -> list[Map]:
    """Comma-separated built-in names, map files and ``random:N`` (rooms drawn from
    ``seed``; ``accept`` says whether a drawn room will do, else it is drawn again). Each
    map's notes are warnings; a name given twice is refused."""
    names = [s.strip() for s in spec.split(",") if s.strip()]
    if not names:
        raise InputError("no maps given")
    loaded = []
    for name in names:
        loaded += (rooms.rooms(name, seed, accept) if rooms.is_spec(name)
                   else [load_map(name, options)])
    for m in loaded:
        for note in m.notes:
            warnings.warn(note, stacklevel=1)
    seen = set()
    for m in loaded:
        if m.name in seen:
            raise InputError(f"map '{m.name}' is given twice")
        seen.add(m.name)
    return loaded
