"""ROS ``map_server`` occupancy maps (a YAML file and a PGM or PNG image), both ways.

Reading (`load_ros_map`): the YAML's keys are read as ROS's ``map_server`` reads them:

- ``image``: the image file, relative to the YAML's folder unless absolute (required);
- ``resolution``: metres per pixel (required, positive);
- ``origin``: ``[x, y, yaw]`` of the image's lower-left pixel's lower-left corner, in
  metres and radians (default ``[0, 0, 0]``); a yaw other than 0 is noted and left out,
  as ROS's costmaps leave it out;
- ``negate`` (default 0): 0 means black is occupied, 1 that white is;
- ``occupied_thresh`` (default 0.65), ``free_thresh`` (default 0.196), the values
  ``map_saver`` writes: a pixel's occupancy is ``1 - value / max`` (``value / max`` when
  negated); above ``occupied_thresh`` the cell is occupied, below ``free_thresh`` free;
- ``mode`` (default ``trinary``): ``trinary``, in between is unknown; ``scale``, in between
  is a known probability below the occupied threshold, so free, and a pixel that is not
  fully opaque is unknown; ``raw``, the value itself is the occupancy in percent (0-100:
  above ``100 x occupied_thresh`` occupied, else free), anything above 100 unknown.

Images: PGM, binary (P5) or ASCII (P2), ``#`` comments anywhere in the header, 8 or 16
bit; PNG, grey (with or without alpha, 8 or 16 bit), palette, RGB or RGBA (an RGB pixel's
value is the mean of its three channels, as ``map_server`` takes it; alpha only counts in
``scale`` mode). Row 0 of the image is its top.

Unknown cells are walls by default (a robot cannot drive into what nobody has seen);
``unknown_as="free"`` makes them free. Outside the image
is always a wall, so no robot leaves the map.

The cells are resampled onto Stage's 20 mm grid (`mjxbot.raster`): every 20 mm cell that a
source cell's area overlaps is occupied, so no occupied source cell is lost (a wall grows by
under one 20 mm cell on each side). Only the occupied cells within reach of a non-occupied
one are kept, as ``DATA``-like points at the cells' centres: what the sonar's rays and the
robot's outline meet coming from free space is the same, and a 200 m floor costs its walls'
surface, not its area. The start pose is the place nearest the image's centre where the
robot has room to turn (a replay given its start pose chooses another); batches draw their
starts from the free space reachable from it.

Writing (`write_ros_map`): a map's 20 mm Stage grid as an 8-bit binary PGM (occupied 0,
free 254) and its YAML beside it.
"""

from __future__ import annotations

import dataclasses
import io
import math
import re
import reprlib
import warnings
from pathlib import Path

import numpy as np

from mjxbot import files, units
from mjxbot.errors import InputError, clip
from mjxbot.maps import raster
from mjxbot.maps.common import Map

YAML_SUFFIXES = (".yaml", ".yml")
MODES = ("trinary", "scale", "raw")
UNKNOWN_CHOICES = ("wall", "free")
DEFAULTS = {"origin": [0.0, 0.0, 0.0], "negate": 0, "occupied_thresh": 0.65,
            "free_thresh": 0.196, "mode": "trinary"}
KNOWN_KEYS = ("image", "resolution", *DEFAULTS)
MAX_PIXELS = 64_000_000  # 8000 x 8000
MAX_IMAGE_BYTES = 512 * 2**20
MAX_YAML_BYTES = 64 * 2**10  # a map_server YAML is a few lines
MAX_POINTS = 4_000_000  # occupied 20 mm cells kept (a wall's surface, not its area)
MIN_RESOLUTION_M = 1e-3
MAX_RESOLUTION_M = 10.0
FINE_M = raster.RES_M
PGM_FREE, PGM_OCCUPIED = 254, 0  # what `write_ros_map` writes (map_saver's values)
_EPS = 1e-6  # in 20 mm cells: an overlap thinner than this is no overlap


def is_ros_map(spec: str | Path) -> bool:
    return Path(str(spec)).suffix.lower() in YAML_SUFFIXES


@dataclasses.dataclass(frozen=True)
class RosMapInfo:
    """The YAML's settings, checked."""

    image: Path
    resolution: float
    origin: tuple[float, float, float]
    negate: bool
    occupied_thresh: float
    free_thresh: float
    mode: str
    defaulted: tuple[str, ...]  # keys left out, whose default was used


# --- the YAML -------------------------------------------------------------------------------

def _key_line(text: str, key: str) -> int | None:
    for number, line in enumerate(text.split("\n"), start=1):
        if re.match(rf"\s*['\"]?{re.escape(key)}['\"]?\s*:", line):
            return number
    return None


def _shown(value) -> str:
    """A YAML value quoted in a message: short, whatever its size or aliases."""
    return clip(reprlib.repr(value), 40)


def _number(value, key: str, source: str, line: int | None) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InputError(f"{key} must be a number, got {_shown(value)}", source, line)
    try:
        number = float(value)
    except OverflowError:  # an integer of hundreds of digits
        number = math.inf
    if not math.isfinite(number):
        raise InputError(f"{key} must be finite, got {_shown(value)}", source, line)
    return number


def read_yaml(path: str | Path) -> RosMapInfo:
    """The settings of a ``map_server`` YAML, checked (one-line `InputError` otherwise)."""
    import yaml

    path = Path(path)
    source = str(path)
    raw = files.read_bytes(path, "map YAML file", MAX_YAML_BYTES)
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise InputError("is not UTF-8 text", source, raw[: err.start].count(b"\n") + 1
                         ) from None
    try:
        doc = yaml.load(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        problem = getattr(err, "problem", None) or "not valid YAML"
        # libyaml marks the end of a file without a final line break a line past it.
        lines = len(re.findall("\r\n|[\r\n\x85\u2028\u2029]", text)) + 1
        raise InputError(f"not valid YAML: {problem}", source,
                         None if mark is None else min(mark.line + 1, lines)) from None
    except RecursionError:
        raise InputError("not valid YAML: nested too deeply", source) from None
    except ValueError:  # the one other: an integer of more digits than Python converts
        raise InputError("not valid YAML: a number of more than 4300 digits", source) from None
    if not isinstance(doc, dict):
        raise InputError("a ROS map YAML is a mapping of keys (image, resolution, origin, "
                         "...)", source)

    def line(key):
        return _key_line(text, key)

    if "resolution" not in doc:
        raise InputError("no 'resolution' (metres per pixel)", source)
    resolution = _number(doc["resolution"], "resolution", source, line("resolution"))
    if resolution <= 0:
        raise InputError(f"resolution must be positive, got {doc['resolution']}", source,
                         line("resolution"))
    if not MIN_RESOLUTION_M <= resolution <= MAX_RESOLUTION_M:
        raise InputError(f"resolution {resolution:g} m per pixel is out of range "
                         f"({MIN_RESOLUTION_M:g}..{MAX_RESOLUTION_M:g})", source,
                         line("resolution"))
    if "image" not in doc:
        raise InputError("no 'image' (the PGM or PNG file of the map)", source)
    image = doc["image"]
    if not isinstance(image, str) or not image.strip():
        raise InputError("image must be a file name", source, line("image"))
    try:
        image_path = Path(image.strip()).expanduser()
    except RuntimeError:  # ~user of no such user
        raise InputError(f"image {_shown(image)}: no such home folder", source,
                         line("image")) from None
    if not image_path.is_absolute():
        image_path = path.parent / image_path
    defaulted = tuple(k for k in DEFAULTS if k not in doc)
    values = {**DEFAULTS, **{k: doc[k] for k in DEFAULTS if k in doc}}
    origin = values["origin"]
    if not isinstance(origin, list | tuple) or len(origin) != 3:
        raise InputError("origin must be [x, y, yaw] (metres, metres, radians)", source,
                         line("origin"))
    origin = tuple(_number(v, "origin", source, line("origin")) for v in origin)
    if max(abs(origin[0]), abs(origin[1])) > 1e3:
        raise InputError(f"origin {origin[0]:g}, {origin[1]:g} is more than 1 km away",
                         source, line("origin"))
    negate = values["negate"]
    if isinstance(negate, bool) or negate not in (0, 1):
        raise InputError(f"negate must be 0 or 1, got {_shown(negate)}", source,
                         line("negate"))
    occ = _number(values["occupied_thresh"], "occupied_thresh", source,
                  line("occupied_thresh"))
    free = _number(values["free_thresh"], "free_thresh", source, line("free_thresh"))
    for key, v in (("occupied_thresh", occ), ("free_thresh", free)):
        if not 0.0 <= v <= 1.0:
            raise InputError(f"{key} must lie in [0, 1], got {v:g}", source, line(key))
    if not free < occ:
        raise InputError(f"free_thresh {free:g} must be below occupied_thresh {occ:g}",
                         source, line("free_thresh"))
    mode = values["mode"]
    if mode not in MODES:
        raise InputError(f"mode must be one of {', '.join(MODES)}, got {_shown(mode)}",
                         source, line("mode"))
    return RosMapInfo(image_path, resolution, origin, bool(negate), occ, free, mode,
                      defaulted)


# --- images ---------------------------------------------------------------------------------

class Image:
    """Pixel values as float in [0, 1] (row 0 the top), and alpha (or None)."""

    def __init__(self, value: np.ndarray, alpha: np.ndarray | None, raw: np.ndarray,
                 kind: str):
        self.value, self.alpha, self.raw, self.kind = value, alpha, raw, kind


_PNM_TOKEN = re.compile(rb"\s*(?:#[^\n]*\n\s*)*")


def _pgm_header(data: bytes, source: str) -> tuple[str, int, int, int, int]:
    """(magic, width, height, maxval, offset of the pixels) of a PGM."""
    magic = data[:2]
    if magic not in (b"P5", b"P2"):
        raise InputError(f"not a PGM or PNG image: it starts with {data[:8]!r}", source)
    fields, pos = [], 2
    while len(fields) < 3:
        pos = _PNM_TOKEN.match(data, pos).end()
        found = re.compile(rb"\d+").match(data, pos)
        line = data[:pos].count(b"\n") + 1
        what = ("width", "height", "maximum value")[len(fields)]
        if found is None:
            raise InputError(f"bad PGM header: expected the {what}, got "
                             f"{data[pos:pos + 10]!r}", source, line)
        if len(found.group()) > 18:  # (Python converts no more than 4300 digits)
            raise InputError(f"bad PGM header: the {what} has {len(found.group())} digits",
                             source, line)
        fields.append(int(found.group()))
        pos = found.end()
    if pos >= len(data) or not data[pos:pos + 1].isspace():
        raise InputError("bad PGM header: no whitespace after the maximum value", source,
                         data[:pos].count(b"\n") + 1)
    width, height, maxval = fields
    if width == 0 or height == 0:
        raise InputError(f"bad PGM header: the image is {width} x {height} pixels", source)
    if not 0 < maxval < 65536:
        raise InputError(f"bad PGM header: maximum value {maxval} (1..65535)", source)
    return magic.decode(), width, height, maxval, pos + 1


def read_pgm(data: bytes, source: str) -> Image:
    magic, width, height, maxval, offset = _pgm_header(data, source)
    if width * height > MAX_PIXELS:
        raise InputError(f"the image has {width} x {height} pixels, more than "
                         f"{MAX_PIXELS / 1e6:.0f} million", source)
    if magic == "P5":
        dtype = np.dtype(">u2") if maxval > 255 else np.dtype(np.uint8)
        need = width * height * dtype.itemsize
        if len(data) - offset < need:
            raise InputError(f"the PGM is cut short: {width} x {height} pixels of "
                             f"{dtype.itemsize} byte(s) need {need} bytes, it has "
                             f"{len(data) - offset}", source)
        raw = np.frombuffer(data, dtype, width * height, offset).reshape(height, width)
    else:
        body = re.sub(rb"#[^\n]*", b" ", data[offset:])
        tokens = body.split()
        if len(tokens) < width * height:
            raise InputError(f"the PGM is cut short: {width * height} values expected, "
                             f"{len(tokens)} found", source)
        try:
            raw = np.array(tokens[: width * height], dtype=np.int64).reshape(height, width)
        except (ValueError, OverflowError):
            raise InputError("the ASCII PGM holds a value that is not a whole number",
                             source) from None
        if raw.min(initial=0) < 0:
            raise InputError("the ASCII PGM holds a negative value", source)
    if raw.max(initial=0) > maxval:
        raise InputError(f"a pixel is above the header's maximum value {maxval}", source)
    return Image(raw.astype(np.float32) / maxval, None, raw, "pgm")


def read_png(data: bytes, source: str) -> Image:
    from PIL import Image as PilImage

    try:
        with warnings.catch_warnings():  # the size is checked here, against MAX_PIXELS
            warnings.simplefilter("ignore", PilImage.DecompressionBombWarning)
            img = PilImage.open(io.BytesIO(data))
        width, height = img.size
        if width * height > MAX_PIXELS:
            raise InputError(f"the image has {width} x {height} pixels, more than "
                             f"{MAX_PIXELS / 1e6:.0f} million", source)
        img.load()
    except InputError:
        raise
    except Exception as err:  # Pillow raises many kinds for a broken file
        raise InputError(f"cannot read the PNG: {err}", source) from None
    alpha = None
    if img.mode == "P":
        img = img.convert("RGBA" if "transparency" in img.info else "RGB")
    if img.mode in ("I;16", "I;16B", "I;16L", "I"):
        raw = np.asarray(img, dtype=np.int64)  # a PNG's only wide mode: 16-bit grey
        value = raw / 65535.0
    elif img.mode in ("L", "LA", "1"):
        arr = np.asarray(img.convert("LA") if img.mode == "1" else img)
        raw = arr if arr.ndim == 2 else arr[..., 0]
        value = raw / 255.0
        if arr.ndim == 3:
            alpha = arr[..., 1] / 255.0
    elif img.mode in ("RGB", "RGBA"):
        arr = np.asarray(img)
        raw = np.rint(arr[..., :3].astype(np.float32).mean(axis=-1)).astype(np.int64)
        value = arr[..., :3].astype(np.float32).mean(axis=-1) / 255.0
        if img.mode == "RGBA":
            alpha = arr[..., 3] / 255.0
    else:
        raise InputError(f"PNG colour mode {img.mode} is not supported (grey, palette, RGB "
                         "or RGBA)", source)
    return Image(np.asarray(value, np.float32), alpha, np.asarray(raw), "png")


def read_image(path: Path, source_yaml: str, line: int | None) -> Image:
    try:
        there = path.exists()
    except (OSError, ValueError):  # ValueError: a NUL in the name
        there = False
    if not there:
        raise InputError(f"image {path} does not exist", source_yaml, line)
    try:
        data = files.read_bytes(path, "map image", MAX_IMAGE_BYTES)
    except InputError as err:  # not an image at all: the YAML's line that names it is wrong
        raise InputError(f"image {path}: {err.message}", source_yaml, line) from None
    if data[:8] == b"\x89PNG\r\n\x1a\n":
        return read_png(data, str(path))
    return read_pgm(data, str(path))


def classify(img: Image, info: RosMapInfo) -> tuple[np.ndarray, np.ndarray]:
    """(occupied, unknown) boolean arrays, row 0 the image's top, as map_server reads it."""
    if info.mode == "raw":
        percent = img.raw
        unknown = percent > 100
        occupied = ~unknown & (percent > 100.0 * info.occupied_thresh)
        return occupied, unknown
    occ = img.value if info.negate else 1.0 - img.value
    occupied = occ > info.occupied_thresh
    free = occ < info.free_thresh
    if info.mode == "trinary":
        return occupied, ~occupied & ~free
    unknown = np.zeros_like(occupied)
    if img.alpha is not None:
        unknown = img.alpha < 1.0
    return occupied & ~unknown, unknown


# --- onto Stage's grid ------------------------------------------------------------------------

def _dilate(mask: np.ndarray, rounds: int) -> np.ndarray:
    """Grows a boolean mask by ``rounds`` cells in Chebyshev distance."""
    out = mask.copy()
    for _ in range(rounds):
        grown = out.copy()
        grown[1:] |= out[:-1]
        grown[:-1] |= out[1:]
        out = grown.copy()
        out[:, 1:] |= grown[:, :-1]
        out[:, :-1] |= grown[:, 1:]
    return out


def _fine_ranges(start_m: float, count: int, res: float) -> tuple[np.ndarray, np.ndarray]:
    """For each of ``count`` source cells from ``start_m``, the first and last 20 mm cell
    it overlaps."""
    edges = (start_m + np.arange(count + 1) * res) / FINE_M
    return (np.floor(edges[:-1] + _EPS).astype(np.int64),
            np.ceil(edges[1:] - _EPS).astype(np.int64) - 1)


def _draw(fine: np.ndarray, base: np.ndarray, ci: np.ndarray, cj: np.ndarray,
          ranges: tuple[np.ndarray, ...]) -> None:
    """Marks in ``fine`` (20 mm cells from ``base``) every cell that source cells
    (ci, cj) overlap."""
    ilo, ihi, jlo, jhi = ranges
    for di in range(int((ihi - ilo).max()) + 1):
        for dj in range(int((jhi - jlo).max()) + 1):
            ok = (ilo[ci] + di <= ihi[ci]) & (jlo[cj] + dj <= jhi[cj])
            fine[ilo[ci[ok]] + di - base[0], jlo[cj[ok]] + dj - base[1]] = True


def surface_cells(blocked: np.ndarray, origin_xy: tuple[float, float], res: float
                  ) -> np.ndarray:
    """The 20 mm cells (n, 2) that the blocked source cells occupy and that touch (in the
    8-neighbourhood) a 20 mm cell they leave free.

    ``blocked`` is (nx, ny), [i, j] the source cell i along x, j along y from
    ``origin_xy`` (m); outside the array counts as blocked. A 20 mm cell is occupied if a
    blocked source cell overlaps it, free otherwise; one beside a free one, or a free one
    itself, can only meet source cells within ``ceil(20 mm / res)`` cells of the other
    kind, so only those are drawn onto the 20 mm grid. The deeper cells change nothing
    the robot meets coming from free space: a ray or an outline meets a kept cell first."""
    reach = max(1, math.ceil(FINE_M / res - _EPS))
    padded = np.pad(blocked, reach, constant_values=True)
    occ_i, occ_j = np.nonzero(padded & _dilate(~padded, reach))  # padded indices
    free_i, free_j = np.nonzero(~padded & _dilate(padded, reach))
    if len(occ_i) == 0:
        return np.zeros((0, 2), np.int64)
    nx, ny = padded.shape
    ranges = (*_fine_ranges(origin_xy[0] - reach * res, nx, res),
              *_fine_ranges(origin_xy[1] - reach * res, ny, res))
    ilo, ihi, jlo, jhi = ranges
    ci, cj = np.concatenate([occ_i, free_i]), np.concatenate([occ_j, free_j])
    base = np.array([ilo[ci].min() - 1, jlo[cj].min() - 1])
    shape = (int(ihi[ci].max() - base[0]) + 2, int(jhi[cj].max() - base[1]) + 2)
    occupied = np.zeros(shape, bool)
    _draw(occupied, base, occ_i, occ_j, ranges)
    free = np.zeros(shape, bool)
    _draw(free, base, free_i, free_j, ranges)
    free &= ~occupied  # overlapped by a free source cell and by no blocked one
    return np.argwhere(occupied & _dilate(free, 1)) + base


def _start(blocked: np.ndarray, origin_xy: tuple[float, float], res: float,
           turning_radius_m: float, source: str) -> tuple[float, float]:
    """The place (m) nearest the image's centre where the robot can turn, clear of every
    blocked cell by a 20 mm cell more than it needs: the centre of a block of source
    cells (one cell, or a few a side on fine maps) with that clearance all round."""
    radius = turning_radius_m + 2 * FINE_M
    rounds = math.ceil(radius / res) + 1
    # Coarsen first where the robot spans many cells: the search needs no finer step.
    step = max(1, rounds // 8)
    nx, ny = blocked.shape
    mx, my = -(-nx // step) * step, -(-ny // step) * step
    coarse = np.pad(blocked, ((0, mx - nx), (0, my - ny)), constant_values=True)
    coarse = coarse.reshape(mx // step, step, my // step, step).any(axis=(1, 3))
    room = ~_dilate(np.pad(coarse, 1, constant_values=True), -(-rounds // step))[1:-1, 1:-1]
    if not room.any():
        raise InputError("the map has no free place where the robot (radius "
                         f"{turning_radius_m:.2f} m) can turn", source)
    ii, jj = np.nonzero(room)
    centres = np.stack([origin_xy[0] + (ii + 0.5) * step * res,
                        origin_xy[1] + (jj + 0.5) * step * res], axis=1)
    middle = np.array([origin_xy[0] + nx * res / 2, origin_xy[1] + ny * res / 2])
    best = int(np.argmin(np.hypot(*(centres - middle).T)))
    return float(centres[best, 0]), float(centres[best, 1])


def load_ros_map(path: str | Path, unknown_as: str, turning_radius_m: float) -> Map:
    """A ``map_server`` map (YAML + image) as an mjxbot `Map` of 20 mm point cells, its
    unknown cells ``unknown_as`` (``wall`` or ``free``), its start clear of the walls by a
    robot's ``turning_radius_m``."""
    path = Path(path)
    source = str(path)
    info = read_yaml(path)
    img = read_image(info.image, source, _key_line(path.read_text("utf-8-sig"), "image"))
    occupied, unknown = classify(img, info)
    blocked = occupied | unknown if unknown_as == "wall" else occupied
    # Image rows run top to bottom; [i, j] = x, y from the lower-left corner.
    blocked_xy = np.ascontiguousarray(blocked[::-1].T)
    height, width = occupied.shape
    notes = []
    if info.defaulted:
        notes.append(f"{source}: no " + ", ".join(info.defaulted) + ": ROS's defaults used ("
                     + ", ".join(f"{k} {DEFAULTS[k]}" for k in info.defaulted) + ")")
    if info.origin[2] != 0.0:
        notes.append(f"{source}: origin yaw {info.origin[2]:g} rad left out (the map is "
                     "not turned), as ROS's costmaps leave it out")
    n_unknown = int(np.count_nonzero(unknown))
    if n_unknown:
        notes.append(f"{source}: {n_unknown} unknown cell(s) "
                     + ("are walls (`ros_unknown` free makes them free)" if unknown_as == "wall"
                        else "are free (`ros_unknown` free)"))
    origin_xy = (info.origin[0], info.origin[1])
    if blocked_xy.all():
        raise InputError("the map has no free cell"
                         + (" (unknown cells are walls: try `ros_unknown` free)"
                            if n_unknown else ""), source)
    # The walls lie around the free cells: refused before a grid too large is drawn.
    free_i, free_j = np.nonzero(~blocked_xy)
    raster.check_span((np.ptp(free_i) + 1) * info.resolution,
                      (np.ptp(free_j) + 1) * info.resolution, source)
    cells = surface_cells(blocked_xy, origin_xy, info.resolution)
    if len(cells) > MAX_POINTS:
        raise InputError(f"the map's walls have {len(cells)} cells of 20 mm on their "
                         f"surfaces, more than {MAX_POINTS}", source)
    sx, sy = _start(blocked_xy, origin_xy, info.resolution, turning_radius_m, source)
    points_mm = (cells + 0.5) * units.m_to_mm(FINE_M)
    name = re.sub(r"[^A-Za-z0-9_.+-]", "_", path.stem) or "ros-map"
    description = (f"Imported from the ROS map {path.name}: {info.image.name}, {width} x "
                   f"{height} cells of {units.m_to_mm(info.resolution):g} mm "
                   f"({int(np.count_nonzero(occupied))} occupied, {info.mode}), drawn onto "
                   f"{units.m_to_mm(FINE_M):g} mm cells, the image's edge a wall; the "
                   "cells of walls' surfaces kept.")
    return Map(name=name, description=description, walls_mm=np.zeros((0, 4)),
               points_mm=points_mm.astype(np.float64),
               starts=np.array([[units.m_to_mm(sx), units.m_to_mm(sy), 0.0]]),
               source=source, notes=tuple(notes), wall_lines=(), start_lines=(0,))


# --- writing ----------------------------------------------------------------------------------

def ros_map_files(yaml_path: str | Path) -> tuple[Path, Path]:
    yaml_path = Path(yaml_path)
    return yaml_path, yaml_path.with_suffix(".pgm")


def write_ros_map(m: Map, yaml_path: str | Path) -> tuple[Path, Path]:
    """Writes the map's 20 mm Stage grid as a ``map_server`` pair: an 8-bit binary PGM
    (occupied 0, free 254) beside the YAML, which names it. Both written atomically."""
    yaml_path, pgm_path = ros_map_files(yaml_path)
    grid = raster.rasterize_map(m)
    occupied = grid.occupied  # [i, j]: x, y
    image = np.where(occupied.T[::-1], PGM_OCCUPIED, PGM_FREE).astype(np.uint8)
    height, width = image.shape
    header = f"P5\n# {m.name}: Stage's 20 mm grid, written by mjxbot\n{width} {height}\n255\n"
    files.write_atomic(pgm_path, header.encode() + image.tobytes())
    x0, y0 = grid.origin[0] * grid.res, grid.origin[1] * grid.res
    text = (f"image: {pgm_path.name}\n"
            f"resolution: {grid.res:g}\n"
            f"origin: [{x0:.6f}, {y0:.6f}, 0.0]\n"
            "negate: 0\n"
            f"occupied_thresh: {DEFAULTS['occupied_thresh']}\n"
            f"free_thresh: {DEFAULTS['free_thresh']}\n"
            "mode: trinary\n")
    files.write_text_atomic(yaml_path, text)
    return yaml_path, pgm_path


def aria_lines_and_points(m: Map, min_run: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """A point-cell map's cells as ARIA lines (mm, (W, 4)) and points (mm, (P, 2)): runs of
    ``min_run`` or more cells along x, then along y, as lines that Stage draws into exactly
    those cells (from the first cell's centre to the centre past the last, left to right
    or bottom to top: its walk marks each cell it starts in and stops a cell short of the
    end); the cells left as ``DATA`` points at their centres."""
    cell_mm = units.m_to_mm(FINE_M)
    cells = np.unique(np.floor(m.points_mm / cell_mm).astype(np.int64), axis=0)
    lines = []
    rest = cells
    for along in (0, 1):
        if len(rest) == 0:
            break
        across = 1 - along
        order = np.lexsort((rest[:, along], rest[:, across]))
        c = rest[order]
        new = np.ones(len(c), bool)
        new[1:] = (c[1:, across] != c[:-1, across]) | (c[1:, along] != c[:-1, along] + 1)
        first = np.flatnonzero(new)
        length = np.diff(np.append(first, len(c)))
        long = length >= min_run
        run_id = np.cumsum(new) - 1
        in_line = long[run_id]
        a = c[first[long]].astype(np.float64)
        b = a.copy()
        b[:, along] += length[long]
        lines.append(np.concatenate([(a + 0.5) * cell_mm, (b + 0.5) * cell_mm], axis=1))
        rest = c[~in_line]
    walls = np.concatenate(lines) if lines else np.zeros((0, 4))
    return np.rint(walls), (rest + 0.5) * cell_mm


def as_aria_map(m: Map) -> Map:
    """The map with its point cells merged into lines where Stage draws them exactly
    (for an ARIA ``.map``; `mjxbot.maps.aria_map_text` writes it). Only for maps read
    from a ROS map: any other map is returned as it is."""
    if len(m.walls_mm) or not is_ros_map(m.source):
        return m
    walls, points = aria_lines_and_points(m)
    return dataclasses.replace(m, walls_mm=walls, points_mm=points,
                               wall_lines=(0,) * len(walls))
