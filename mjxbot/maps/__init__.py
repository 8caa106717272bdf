"""Maps: the built-in rooms, mjxbot's own format, ARIA/MobileSim's ``.map``, ROS
``map_server`` maps and procedural rooms, read into a `Map` (and written back out), and
Stage's 20 mm grid of a map (`raster`).

- `common`: the `Map`, its limits, and what the formats share in reading text;
- `mjxmap`, `ariamap`, `rosmap`: one format each, in and out;
- `rooms`: ``random:N`` procedural rooms;
- `raster`: how MobileSim's Stage draws a map's lines and points into its grid;
- `load`: a map by name or file (`load_map`), and the maps a user names (`load_maps`).
"""

from mjxbot.maps.ariamap import aria_map_text, parse_aria_map
from mjxbot.maps.common import (
    MAX_COORD_MM,
    MAX_FILE_BYTES,
    MAX_RECORDS,
    MAX_STARTS,
    NAME_PATTERN,
    Map,
    shifted,
)
from mjxbot.maps.load import LoadOptions, builtin_names, load_map, load_maps
from mjxbot.maps.mjxmap import FORMAT_HEADER, FORMAT_VERSION, SUFFIX, parse_mjxmap

__all__ = ["FORMAT_HEADER", "FORMAT_VERSION", "MAX_COORD_MM", "MAX_FILE_BYTES",
           "MAX_RECORDS", "MAX_STARTS", "NAME_PATTERN", "SUFFIX", "LoadOptions", "Map",
           "aria_map_text", "builtin_names", "load_map", "load_maps", "parse_aria_map",
           "parse_mjxmap", "shifted"]
