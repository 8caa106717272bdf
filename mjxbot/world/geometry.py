"""What the simulation derives from one map (NumPy, built once per map).

- Stage's 20 mm grid of the map (`mjxbot.maps.raster`) as its quadtree's node levels,
  which the sonar and the laser cast their rays through;
- *solids*: the occupied cells merged into axis-aligned boxes (each line's cells in runs
  along its main direction, then the remaining point cells in runs along x). They are
  what the robot can bump into: its clearance is measured to them and the nearest ones
  become the physics' wall slots. They are exactly the cells Stage tests collisions with;
- *surfaces*: the map's lines and points themselves, to which the metrics measure true
  distances (the walls as the map draws them, not their cells);
- an index over a coarse grid (`INDEX_CELL_M`): for each coarse cell, the solids and the
  surfaces within reach of a robot anywhere in it, so a cycle looks at a few of them
  whatever the map's size;
- the free space a start pose may be drawn from: cells where the robot can turn, reachable
  from the map's starts.

`map_geometry` builds it, kept in a cache keyed by the map's digest (least recently used
maps leave it first, by memory); `load_maps` loads the maps a user names and checks each:
its starts clear of the walls, with free space around them.
"""

from __future__ import annotations

import collections
import dataclasses
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from mjxbot import maps, units
from mjxbot.errors import InputError, warnings_held
from mjxbot.maps import Map, raster
from mjxbot.robot.model import RobotModel
from mjxbot.world import planar

INDEX_CELL_M = 0.5  # coarse cells of the solid/surface index
# A solid can be touched within a cycle if it is within the footprint's reach: the robot
# moves at most 75 mm and its farthest corner sweeps 55 mm in one update.
REACH_M = 0.15
SURFACE_REACH_M = 1.35  # true distances matter up to twice the setpoint + offsets
MAX_INDEXED = 1024  # the most solids or surfaces listed for one coarse cell
FREE_CELL_M = 0.1  # free-space cell; coarser for large maps
MAX_FREE_CELLS = 1_000_000  # free-space cells per map at most
MAX_FREE_POINTS = 4096

class Solids(NamedTuple):
    """Axis-aligned boxes (lower and upper corners, m)."""

    lo: np.ndarray  # (N, 2)
    hi: np.ndarray  # (N, 2)


class Surfaces(NamedTuple):
    """What true distances are measured to: segments thickened by a radius (m). The
    map's lines have radius 0; its points are the cells they occupy, in runs of whole
    cells, each the run's centre line with half a cell around it (a run's distance within
    4 mm of its cells' at the corners, exact elsewhere)."""

    a: np.ndarray  # (N, 2)
    b: np.ndarray  # (N, 2)
    radius: np.ndarray  # (N,)


class Index(NamedTuple):
    """Per coarse cell, the solids and surfaces within reach (-1: none)."""

    origin: np.ndarray  # (2,) m, lower-left corner of cell (0, 0)
    shape: tuple[int, int]
    solids: np.ndarray  # (cells, Ks) int32, indices into the map's solids
    surfaces: np.ndarray  # (cells, Kf) int32


class MapGeometry(NamedTuple):
    """Everything the simulation derives from one map (NumPy)."""

    grid: raster.Raster
    field: np.ndarray  # (nx, ny) uint8 node levels (`raster.node_levels`)
    solids: Solids
    surfaces: Surfaces
    index: Index
    free_mm: np.ndarray  # (P, 2) centres of free cells reachable from the starts
    free_cell_m: float
    overfull_cells: int  # coarse cells that listed more than MAX_INDEXED items

    @property
    def nbytes(self) -> int:
        """Memory of the arrays a batch holds for this map."""
        arrays = (self.field, *self.solids, *self.surfaces, self.index.solids,
                  self.index.surfaces)
        return int(sum(a.nbytes for a in arrays))


def summary(m: Map, g: MapGeometry) -> dict:
    """What the world made of a map: sizes, counts and memory (for ``mjxbot maps``)."""
    x0, y0, x1, y1 = m.bounds_mm
    nx, ny = g.grid.shape
    return {
        "size_m": [units.mm_to_m(x1 - x0), units.mm_to_m(y1 - y0)],
        "lines": len(m.walls_mm), "points": len(m.points_mm), "starts": len(m.starts),
        "grid_cells": [nx, ny], "occupied_cells": int(np.count_nonzero(g.grid.occupied)),
        "cell_mm": units.m_to_mm(g.grid.res), "stage_world_m": 2 * g.grid.half,
        "solids": len(g.solids.lo), "surfaces": len(g.surfaces.a),
        "index_cells": list(g.index.shape), "index_cell_m": INDEX_CELL_M,
        "solids_per_cell": int(g.index.solids.shape[1]),
        "surfaces_per_cell": int(g.index.surfaces.shape[1]),
        "overfull_cells": g.overfull_cells,
        "free_cells": len(g.free_mm), "free_cell_m": g.free_cell_m,
        "bytes": g.nbytes, "field_bytes": int(g.field.nbytes),
        "index_bytes": int(g.index.solids.nbytes + g.index.surfaces.nbytes),
    }

def _runs(cells: np.ndarray, along: int) -> np.ndarray:
    """Cells (n, 2) merged into runs of consecutive cells along axis ``along``:
    (runs, 4) first_i, first_j, last_i, last_j."""
    if len(cells) == 0:
        return np.zeros((0, 4), np.int64)
    across = 1 - along
    order = np.lexsort((cells[:, along], cells[:, across]))
    c = cells[order]
    new = np.ones(len(c), bool)
    new[1:] = (c[1:, across] != c[:-1, across]) | (c[1:, along] != c[:-1, along] + 1)
    starts = np.flatnonzero(new)
    ends = np.append(starts[1:], len(c)) - 1
    return np.concatenate([c[starts], c[ends]], axis=1)


def _keys(cells: np.ndarray) -> np.ndarray:
    return cells[:, 0] * (1 << 32) + cells[:, 1]


def _unkeys(keys: np.ndarray) -> np.ndarray:
    i = (keys + (1 << 31)) >> 32
    return np.stack([i, keys - (i << 32)], axis=1)


def _rectangles(cells: np.ndarray) -> np.ndarray:
    """Cells (n, 2) as disjoint rectangles (runs along x, then equal runs of consecutive
    rows stacked): (rectangles, 4) first_i, first_j, last_i, last_j."""
    runs = _runs(cells, 0)
    if len(runs) == 0:
        return runs
    order = np.lexsort((runs[:, 1], runs[:, 2], runs[:, 0]))
    r = runs[order]
    new = np.ones(len(r), bool)
    new[1:] = ((r[1:, 0] != r[:-1, 0]) | (r[1:, 2] != r[:-1, 2])
               | (r[1:, 1] != r[:-1, 1] + 1))
    starts = np.flatnonzero(new)
    ends = np.append(starts[1:], len(r)) - 1
    return np.concatenate([r[starts, :2], r[ends, 2:]], axis=1)


def _point_runs(cells: np.ndarray) -> np.ndarray:
    """Cells (n, 2) in runs along x, and those left alone in runs along y."""
    along_x = _runs(cells, 0)
    single = along_x[:, 0] == along_x[:, 2]
    return np.concatenate([along_x[~single], _runs(along_x[single][:, :2], 1)])


def solids_and_surfaces(grid: raster.Raster, segments_m: np.ndarray
                        ) -> tuple[Solids, Surfaces]:
    """The occupied cells as disjoint boxes, and the surfaces true distances go to.

    Solids: each line's cells (those no earlier line took) in runs along its main
    direction, then the cells no line marked (points) as rectangles. Surfaces: the lines,
    then the point cells more than a cell away from a line's cells in runs (`Surfaces`):
    points along a line, as scanned walls have them, are that line's surface."""
    runs, parts, seen, done = [], [np.zeros(0, np.int64)], set(), set()
    for seg, cells in zip(np.asarray(segments_m).reshape(-1, 4), grid.line_cells):
        if id(cells) in done:  # a line given again (`raster.rasterize`): no cells of its own
            continue
        done.add(id(cells))
        cells = np.unique(cells, axis=0)
        keys = _keys(cells)
        # A set, not the cells taken so far searched again for each line: linear in them.
        new = np.fromiter((k not in seen for k in keys.tolist()), bool, len(keys))
        cells, keys = cells[new], keys[new]
        seen.update(keys.tolist())
        parts.append(keys)
        along = 0 if abs(seg[2] - seg[0]) >= abs(seg[3] - seg[1]) else 1
        runs.append(_runs(cells, along))
    taken = np.concatenate(parts)
    occupied = np.argwhere(grid.occupied) + np.array(grid.origin)
    points = occupied[~np.isin(_keys(occupied), taken)]
    runs.append(_rectangles(points))
    runs = np.concatenate(runs).reshape(-1, 4)
    res = grid.res
    solids = Solids(lo=(runs[:, :2] * res).astype(np.float32),
                    hi=((runs[:, 2:] + 1) * res).astype(np.float32))
    near_line = np.unique(np.concatenate(
        [_keys(_unkeys(taken) + np.array([di, dj])) for di in (-1, 0, 1) for dj in (-1, 0, 1)]))
    point_runs = _point_runs(points[~np.isin(_keys(points), near_line)]).reshape(-1, 4)
    segments = np.asarray(segments_m, np.float64).reshape(-1, 4)
    segments = segments[np.sort(np.unique(segments, axis=0, return_index=True)[1])]  # once each
    surfaces = Surfaces(
        a=np.concatenate([segments[:, :2], (point_runs[:, :2] + 0.5) * res]).astype(np.float32),
        b=np.concatenate([segments[:, 2:], (point_runs[:, 2:] + 0.5) * res]).astype(np.float32),
        radius=np.concatenate([np.zeros(len(segments)),
                               np.full(len(point_runs), res / 2)]).astype(np.float32))
    return solids, surfaces


def _box_distance(lo, hi, cell_lo, cell_hi):
    """Distance between axis-aligned boxes (..., 2) (0 where they overlap)."""
    gap = np.maximum(0.0, np.maximum(lo - cell_hi, cell_lo - hi))
    return np.hypot(gap[..., 0], gap[..., 1])


def _index(origin: np.ndarray, shape: tuple[int, int], lo: np.ndarray, hi: np.ndarray,
           reach: float) -> tuple[np.ndarray, int]:
    """Per coarse cell (row-major over ``shape``), the boxes within ``reach`` of it,
    nearest its centre first, at most MAX_INDEXED (-1 pads); and how many cells had more."""
    cell = INDEX_CELL_M
    nx, ny = shape
    first = np.clip(np.floor((lo - reach - origin) / cell).astype(np.int64), 0, [nx - 1, ny - 1])
    last = np.clip(np.floor((hi + reach - origin) / cell).astype(np.int64), 0, [nx - 1, ny - 1])
    span = last - first + 1
    count = span[:, 0] * span[:, 1]
    box = np.repeat(np.arange(len(lo)), count)
    step = np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count)
    i = first[box, 0] + step // span[box, 1]
    j = first[box, 1] + step % span[box, 1]
    cell_lo = origin + np.stack([i, j], axis=1) * cell
    keep = _box_distance(lo[box], hi[box], cell_lo, cell_lo + cell) <= reach
    box, row, cell_lo = box[keep], (i * ny + j)[keep], cell_lo[keep]
    centre = cell_lo + cell / 2
    near = np.hypot(*(np.clip(centre, lo[box], hi[box]) - centre).T)
    order = np.lexsort((box, near, row))
    box, row = box[order], row[order]
    per_row = np.bincount(row, minlength=nx * ny)
    rank = np.arange(len(row)) - np.repeat(np.cumsum(per_row) - per_row, per_row)
    width = max(8, min(MAX_INDEXED, int(per_row.max(initial=0))))
    table = np.full((nx * ny, width), -1, np.int32)
    kept = rank < width
    table[row[kept], rank[kept]] = box[kept]
    return table, int(np.count_nonzero(per_row > MAX_INDEXED))


def _free_space(m: Map, field: np.ndarray, grid: raster.Raster, turning_radius_m: float
                ) -> tuple[np.ndarray, float]:
    """Centres (P, 2) of the cells from which the robot can turn in place, reachable from
    the map's starts (mm), on a grid of at most MAX_FREE_CELLS cells; ``field`` is the
    grid's `raster.distance_field`."""
    x0, y0, x1, y1 = (units.mm_to_m(v) for v in m.bounds_mm)
    cell = max(FREE_CELL_M, float(np.sqrt((x1 - x0) * (y1 - y0) / MAX_FREE_CELLS)))
    xs, ys = np.arange(x0 + cell / 2, x1, cell), np.arange(y0 + cell / 2, y1, cell)
    if len(xs) == 0 or len(ys) == 0:
        raise InputError("the map has no free space (its walls span no area)", m.source)
    # Free: every raster cell within the turning radius (and 3/4 of a free cell, for
    # anywhere in it) of the centre is free, in Chebyshev distance (a square holds a disc).
    need = int(np.ceil((turning_radius_m + 0.75 * cell) / grid.res)) + 1
    ii = np.floor(xs / grid.res).astype(int) - grid.origin[0]
    jj = np.floor(ys / grid.res).astype(int) - grid.origin[1]
    free = field[np.ix_(ii, jj)] >= min(need, raster.FIELD_CAP)
    centres = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1)
    starts = units.mm_to_m(m.starts[:, :2])
    near = np.zeros_like(free)
    for sx, sy in starts:
        near |= np.hypot(centres[..., 0] - sx, centres[..., 1] - sy) <= 0.5
    reached = free & near
    if not reached.any():
        raise InputError("the map has no free space around its start poses: no room to "
                         "turn within 0.5 m of any start", m.source, m.start_line(0))
    queue = collections.deque(zip(*np.nonzero(reached)))
    while queue:
        i, j = queue.popleft()
        for a, b in ((i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)):
            if 0 <= a < len(xs) and 0 <= b < len(ys) and free[a, b] and not reached[a, b]:
                reached[a, b] = True
                queue.append((a, b))
    return units.m_to_mm(centres[reached]), cell


def _geometry(m: Map, robot: RobotModel) -> MapGeometry:
    segments = units.mm_to_m(m.walls_mm)
    bounds = tuple(units.mm_to_m(v) for v in m.bounds_mm)
    grid = raster.rasterize_map(m)
    field = raster.node_levels(grid)
    distance = raster.distance_field(grid.occupied)  # for the free space only
    solids, surfaces = solids_and_surfaces(grid, segments)
    origin = np.array(bounds[:2]) - raster.PAD_M
    shape = tuple(int(v) for v in np.ceil((np.array(bounds[2:]) + raster.PAD_M - origin)
                                          / INDEX_CELL_M))
    solid_table, over_solids = _index(origin, shape, solids.lo, solids.hi,
                                      robot.turning_radius_m() + REACH_M)
    surface_table, over_surfaces = _index(
        origin, shape, np.minimum(surfaces.a, surfaces.b),
        np.maximum(surfaces.a, surfaces.b), SURFACE_REACH_M)
    index = Index(origin.astype(np.float32), shape, solid_table, surface_table)
    _check_starts(m, solids, robot)
    free, cell = _free_space(m, distance, grid, robot.turning_radius_m())
    return MapGeometry(grid, field, solids, surfaces, index, free, cell,
                       over_solids + over_surfaces)



class _Cache:
    """Map geometries by map digest and robot footprint, the least recently used leaving
    first once they hold more than ``budget_bytes`` (the newest always stays)."""

    def __init__(self, budget_bytes: int):
        self.budget = budget_bytes
        self.entries: collections.OrderedDict[tuple, MapGeometry] = collections.OrderedDict()

    def get(self, m: Map, robot: RobotModel) -> MapGeometry:
        key = (m.digest, robot.footprint_mm)
        if key in self.entries:
            self.entries.move_to_end(key)
            return self.entries[key]
        g = _geometry(m, robot)
        self.entries[key] = g
        while len(self.entries) > 1 and sum(e.nbytes for e in self.entries.values()) > self.budget:
            self.entries.popitem(last=False)
        return g


_CACHE = _Cache(budget_bytes=2 * 2**30)


def map_geometry(m: Map, robot: RobotModel) -> MapGeometry:
    """The map's grid, solids, surfaces, index and free space for ``robot`` (whose
    footprint sets the index's reach and the free space), cached."""
    return _CACHE.get(m, robot)


def _check_starts(m: Map, solids: Solids, robot: RobotModel) -> None:
    """Every start of the map leaves the robot clear of the solids (one-line error)."""
    for k, (x, y, th) in enumerate(m.starts):
        clearance = _clearance_mm(solids, robot, x, y, th)
        if clearance <= 0.0:
            line = m.start_line(k)
            why = "" if line else " (no RobotHome or Dock cairn: MobileSim starts at 0 0 0)"
            raise InputError(f"start {x:g} {y:g} {th:g}: the robot would overlap a wall "
                             f"(by {-clearance:.0f} mm){why}", m.source, line)


def _clearance_mm(solids: Solids, robot: RobotModel, x_mm: float, y_mm: float,
                  th_deg: float) -> float:
    pose = np.array([units.mm_to_m(x_mm), units.mm_to_m(y_mm), units.deg_to_rad(th_deg)])
    if len(solids.lo) == 0:
        return np.inf
    distance = _box_distance(solids.lo, solids.hi, pose[:2], pose[:2])
    nearest = np.resize(np.argsort(distance)[:64], 64)  # one shape: compiled once
    gap = _footprint_gap(jnp.asarray(robot.footprint_m(), jnp.float32),
                         jnp.asarray(pose, jnp.float32), jnp.asarray(solids.lo[nearest]),
                         jnp.asarray(solids.hi[nearest]))
    return float(units.m_to_mm(gap))


@jax.jit
def _footprint_gap(footprint, pose, lo, hi):
    """The smallest gap between the robot at ``pose`` and the boxes [lo, hi]: one
    compiled program, not an eager dispatch (and compile) of each of its operations."""
    outline = planar.transform(footprint, pose[0], pose[1], pose[2])
    return jnp.min(planar.footprint_box_gaps(outline, lo, hi))


def start_clearance_mm(m: Map, robot: RobotModel, x_mm: float, y_mm: float,
                       th_deg: float) -> float:
    """Gap between the robot placed at a pose and the nearest solid (negative: overlap)."""
    return _clearance_mm(map_geometry(m, robot).solids, robot, x_mm, y_mm, th_deg)



def load_maps(spec: str, seed: int, robot: RobotModel,
              options: maps.LoadOptions | None = None) -> list[Map]:
    """The maps of a comma-separated spec (`mjxbot.maps.load_maps`), each checked for
    ``robot``: its starts clear of the walls, with room to turn around them. A ROS map's
    start leaves room for the robot's turn (unless ``options`` give a radius)."""
    options = options or maps.LoadOptions()
    if options.start_radius_m is None:
        options = dataclasses.replace(options, start_radius_m=robot.turning_radius_m())

    def acceptable(m: Map) -> bool:  # a drawn room the robot can start in
        try:
            map_geometry(m, robot)
        except InputError:
            return False
        return True

    with warnings_held():  # a map's notes are shown once every map is known good
        loaded = maps.load_maps(spec, seed, options, accept=acceptable)
        for m in loaded:
            map_geometry(m, robot)
    return loaded
