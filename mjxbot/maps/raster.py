"""MobileSim's world: a map's lines and points drawn into Stage's 20 mm occupancy grid.

MobileSim (Stage) never tests a sonar ray or the robot's outline against the map's lines:
it draws them into a grid of 20 mm cells and tests cells. This module draws them exactly
as Stage 0.9.8 does (``stg_matrix_lines`` / ``stg_matrix_points``), so the cells that end
up occupied, and with them the sonar's short and exact sides and the steps on angled
walls, are MobileSim's:

- cells are ``[i res, (i + 1) res)`` in the world frame (metres), ``i`` taken from the
  coordinate rounded to 1e-5 m, as Stage compares coordinates;
- a line is walked from its first point to its second, cell by cell; each cell it starts
  in is marked, and the walk stops once less than a cell remains in both x and y, so the
  cell of the second point is usually not marked and a line shorter than a cell marks none;
  axis-aligned lines step 1 mm past a cell's low side, so a line and its reverse differ;
- a point (a ``DATA`` entry) marks the one cell it lies in;
- Stage's grid is a square centred on the world's origin, of 20 mm x 2^k at least twice
  the map's width and height plus 10 m; what lies outside it is dropped (a line stops where
  it leaves it).

`Raster` holds the occupied cells of one map as a boolean array over the cells of its
bounding box, padded by `PAD_M`; `node_levels` gives each cell the size of the node of
Stage's quadtree that holds it, which its ray tracer walks (`mjxbot.world.raytrace`);
`distance_field` gives each cell's Chebyshev distance to the nearest occupied cell;
`FieldGrid` says where one map's grid lies in a batch's flat array of them.

Stage keeps the grid as a region quadtree: its root is the square grid centred on the
origin, and a node is split into four wherever something is drawn below it, down to the
20 mm cells. So free space is a few large nodes, aligned to their size, and every cell
something is drawn in is a leaf.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from mjxbot import units
from mjxbot.errors import InputError
from mjxbot.maps.common import Map

RES_M = 0.02  # Stage's default resolution
PRECISION = 1e5  # Stage compares coordinates rounded to 1e-5 m
PAD_M = 1.5  # free cells around the map's obstacles (a robot may stray this far out)
WORLD_BORDER_M = 10.0  # Stage's margin when it sizes the world to a map
FIELD_CAP = 64  # Chebyshev distances beyond this many cells are stored as this
OCCUPIED = 255  # `node_levels` of a cell a map's line or point occupies
MAX_CELLS = 110_000_000  # cells per map, a byte each: about 210 m x 210 m


def _q(v: float) -> int:
    """Stage's fixed-point view of a coordinate (C ``lrint(v * 1e5)``, half to even)."""
    return round(v * PRECISION)


def cell_index(v: float, res: float = RES_M) -> int:
    """The cell holding coordinate ``v`` (m): ``[i res, (i + 1) res)`` in Stage's rounding."""
    return _q(v) // _q(res)


def world_half_size(bounds_m: tuple[float, float, float, float], res: float = RES_M) -> float:
    """Half the side of Stage's grid for a map with these bounds (x0, y0, x1, y1 in m).

    Stage sizes the world to twice the map's width and height (its models sit at the
    origin, and their extent is counted from it twice) plus a 10 m border, then doubles a
    cell until the grid covers that.
    """
    x0, y0, x1, y1 = bounds_m
    extent = max(2.0 * (x1 - x0), 2.0 * (y1 - y0)) + WORLD_BORDER_M
    size = res
    while size < extent:
        size *= 2.0
    return size / 2.0


def line_cells(x1: float, y1: float, x2: float, y2: float, half: float,
               res: float = RES_M) -> list[tuple[int, int]]:
    """The cells Stage marks for the line from (x1, y1) to (x2, y2) (m), in walk order."""
    cells = []
    theta = math.atan2(y2 - y1, x2 - x1)
    m = math.tan(theta)
    q = _q
    qres = q(res)
    while q(abs(x2 - x1)) >= qres or q(abs(y2 - y1)) >= qres:
        if not (q(-half) <= q(x1) < q(half) and q(-half) <= q(y1) < q(half)):
            break  # left Stage's grid: the rest of the line is dropped
        i, j = q(x1) // qres, q(y1) // qres
        cells.append((i, j))
        xmin, xmax = i * res, (i + 1) * res
        ymin, ymax = j * res, (j + 1) * res
        if q(y1) == q(y2):  # horizontal
            x1 = xmin - 0.001 if q(x1) > q(x2) else xmax
        elif q(x1) == q(x2):  # vertical
            y1 = ymin - 0.001 if q(y1) > q(y2) else ymax
        else:
            c = y1 - m * x1
            if q(theta) > 0:  # going up
                y1 = ymax
                x1 = (y1 - c) / m
                if not (q(x1) >= q(xmin) and q(x1) < q(xmax)):
                    x1 = xmin - 0.00001 if q(theta) > q(math.pi / 2.0) else xmax
                    y1 = m * x1 + c
            else:  # going down
                y1 = ymin - 0.00001
                x1 = (y1 - c) / m
                if not (q(x1) >= q(xmin) and q(x1) < q(xmax)):
                    x1 = xmin - 0.00001 if theta < -math.pi / 2.0 else xmax
                    y1 = m * x1 + c
    return cells


def point_cells(points_m: np.ndarray, half: float, res: float = RES_M) -> np.ndarray:
    """(P, 2) cell indices of points inside Stage's grid (one cell each)."""
    points_m = np.asarray(points_m, np.float64).reshape(-1, 2)
    quantised = np.rint(points_m * PRECISION).astype(np.int64)  # rint: half to even
    inside = np.all((quantised >= _q(-half)) & (quantised < _q(half)), axis=1)
    return quantised[inside] // _q(res)


class Raster(NamedTuple):
    """A map's occupied cells over its padded bounding box."""

    occupied: np.ndarray  # (nx, ny) bool, [i, j] is cell (origin[0] + i, origin[1] + j)
    origin: tuple[int, int]  # cell index of occupied[0, 0]
    half: float  # half side of Stage's grid (m)
    res: float
    line_cells: list[np.ndarray]  # per line, the (n, 2) cells it marked

    @property
    def shape(self) -> tuple[int, int]:
        return self.occupied.shape

    @property
    def nbytes(self) -> int:
        return self.occupied.size  # stored as one byte per cell (`node_levels`)


def rasterize(segments_m: np.ndarray, points_m: np.ndarray,
              bounds_m: tuple[float, float, float, float], res: float = RES_M) -> Raster:
    """Draws a map's lines (W, 4) and points (P, 2), in metres, as Stage does."""
    half = world_half_size(bounds_m, res)
    drawn: dict[tuple[float, ...], np.ndarray] = {}  # a line given again marks the same cells
    per_line = []
    for seg in np.asarray(segments_m, np.float64).reshape(-1, 4).tolist():
        key = tuple(seg)
        if key not in drawn:
            drawn[key] = np.array(line_cells(*seg, half, res), np.int64).reshape(-1, 2)
        per_line.append(drawn[key])
    cells = np.concatenate([*drawn.values(), point_cells(points_m, half, res)])
    x0, y0, x1, y1 = bounds_m
    pad = round(PAD_M / res)
    lo = np.array([cell_index(x0, res), cell_index(y0, res)]) - pad
    hi = np.array([cell_index(x1, res), cell_index(y1, res)]) + pad
    if len(cells):
        lo = np.minimum(lo, cells.min(axis=0) - pad)
        hi = np.maximum(hi, cells.max(axis=0) + pad)
    occupied = np.zeros(tuple(hi - lo + 1), bool)
    if len(cells):
        occupied[cells[:, 0] - lo[0], cells[:, 1] - lo[1]] = True
    return Raster(occupied, (int(lo[0]), int(lo[1])), half, res, per_line)


def rasterize_map(m: Map) -> Raster:
    """`rasterize` of a map (its mm converted), refused in one line if its grid would not
    fit in memory."""
    bounds = tuple(units.mm_to_m(v) for v in m.bounds_mm)
    _check_size(m, bounds)
    return rasterize(units.mm_to_m(m.walls_mm), units.mm_to_m(m.points_mm), bounds)


def _check_size(m: Map, bounds: tuple[float, float, float, float]) -> None:
    """The map's grid fits in memory (one-line error otherwise)."""
    x0, y0, x1, y1 = bounds
    check_span(x1 - x0, y1 - y0, m.source)


def check_span(width_m: float, height_m: float, source: str) -> None:
    """A map of this extent has a grid that fits in memory (one-line error otherwise)."""
    cells = ((width_m + 2 * PAD_M) / RES_M) * ((height_m + 2 * PAD_M) / RES_M)
    if cells > MAX_CELLS:
        raise InputError(f"spans {width_m:.0f} m x {height_m:.0f} m: its "
                         f"{RES_M * 1000:.0f} mm grid would have "
                         f"{cells / 1e6:.0f} million cells, more than "
                         f"{MAX_CELLS / 1e6:.0f} million", source)



def distance_field(occupied: np.ndarray, cap: int = FIELD_CAP) -> np.ndarray:
    """Each cell's Chebyshev distance (in cells) to the nearest occupied cell, capped:
    0 on occupied cells; every cell closer than ``d`` (in both axes) to a cell of value ``d``
    is free. As uint8.

    Grows the occupied set by one cell (a 3 x 3 dilation) ``cap`` times and counts, per
    cell, the rounds it was still free: boolean work only, a fraction of a second for a
    50 m map."""
    reach = np.array(occupied, bool)
    grown = np.empty_like(reach)
    field = np.zeros(reach.shape, np.uint8)
    for _ in range(cap):
        free = ~reach
        if not free.any():
            break
        field += free
        grown[...] = reach
        grown[1:] |= reach[:-1]
        grown[:-1] |= reach[1:]
        reach[...] = grown
        reach[:, 1:] |= grown[:, :-1]
        reach[:, :-1] |= grown[:, 1:]
    return field


def node_levels(grid: Raster) -> np.ndarray:
    """Per cell of the map's grid (nx, ny): the level of the quadtree node that holds it
    (a node of level L is 2^L cells on a side, aligned to 2^L cells from Stage's origin;
    Stage's whole grid, centred on the origin, is split once anything is drawn), or
    `OCCUPIED`. A node is split where a map's occupied cell lies below it; uint8."""
    occupied = np.asarray(grid.occupied, bool)
    nx, ny = occupied.shape
    root = round(math.log2(2.0 * grid.half / grid.res))
    cells_x = grid.origin[0] + np.arange(nx)
    cells_y = grid.origin[1] + np.arange(ny)
    levels = np.zeros((nx, ny), np.uint8)
    blocks, start = occupied, np.array(grid.origin)
    for level in range(1, root):
        # Blocks of this level from those of the one below: pad to whole pairs, then OR.
        head = start % 2
        size = np.array(blocks.shape) + head
        padded = np.zeros(tuple(size + size % 2), bool)
        padded[head[0]:head[0] + blocks.shape[0], head[1]:head[1] + blocks.shape[1]] = blocks
        blocks = padded.reshape(padded.shape[0] // 2, 2, padded.shape[1] // 2, 2).any((1, 3))
        start = start >> 1
        free = ~blocks[(cells_x >> level) - start[0]][:, (cells_y >> level) - start[1]]
        if not free.any():
            break
        levels += free
    levels[occupied] = OCCUPIED
    return levels


class FieldGrid(NamedTuple):
    """Where one map's grid (its `node_levels`) lies in the batch's flat field array."""

    offset: np.ndarray  # int32: index of cell (0, 0)
    shape: np.ndarray  # (2,) int32: cells along x and y
    origin: np.ndarray  # (2,) int32: Stage cell index of cell (0, 0)
    world_half_m: np.ndarray = np.float32(np.inf)  # half the side of Stage's whole grid
