"""Scenarios: maps turned into padded arrays (SI) that a jitted rollout takes as input.

Every map in a batch is padded to the same number of walls, so mixing or changing maps
never recompiles. A scenario also carries the map's start poses and a sample of the free
space reachable from them, from which start poses are drawn.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from mjxbot import geometry, units
from mjxbot import peoplebot as pb
from mjxbot.errors import InputError
from mjxbot.maps import MAX_STARTS, MAX_WALLS, Map

WALL_HALF_THICKNESS_M = 0.010  # MobileSim rasterises lines into 20 mm cells
FREE_CELL_M = 0.1  # free-space grid cell; coarser for maps over 40 m across
MAX_FREE_GRID = 400  # cells along the longer side at most
MAX_FREE_POINTS = 1024
MIN_PADDED_WALLS = 16
START_MODES = ("free", "map")


class Scenario(NamedTuple):
    """One map as arrays (leading axes added when maps are stacked)."""

    walls: geometry.Walls  # (W, 4) m and (W,) mask
    starts: jnp.ndarray  # (S, 3) x m, y m, heading rad
    n_starts: jnp.ndarray  # int32
    free_points: jnp.ndarray  # (P, 2) m
    n_free: jnp.ndarray  # int32
    free_cell: jnp.ndarray  # size of a free-space cell, m
    bounds: jnp.ndarray  # (4,) x_min, y_min, x_max, y_max of the walls, m


def footprint_m() -> np.ndarray:
    """The robot's physical outline: the two collision boxes' corners, (2, 4, 2) in m.

    Against a straight wall the pair behaves exactly like the PeopleBot's octagon (their
    convex hull); only a convex corner, such as a wall's end, can reach up to 76 mm into
    one of the octagon's chamfers before it touches.
    """
    boxes = []
    for hx, hy in pb.collision_boxes_mm():
        corners = np.array([(hx, -hy), (hx, hy), (-hx, hy), (-hx, -hy)])  # ccw
        boxes.append(units.mm_to_m(corners + np.array([pb.BODY_OFFSET_X_MM, 0.0])))
    return np.stack(boxes)


def turning_radius_m() -> float:
    """Distance from the rotation centre to the farthest point of the robot."""
    return float(np.linalg.norm(footprint_m(), axis=-1).max())


def padded_wall_count(n: int) -> int:
    """The padded size for ``n`` walls: a power of two, so few shapes are ever compiled."""
    size = MIN_PADDED_WALLS
    while size < n:
        size *= 2
    if size > MAX_WALLS:
        raise InputError(f"{n} walls exceed the padded size limit of {MAX_WALLS}")
    return size


def padded_walls(walls_mm: np.ndarray) -> geometry.Walls:
    """A map's walls (mm) as padded, masked arrays (m)."""
    n = len(walls_mm)
    segments = np.zeros((padded_wall_count(n), 4), np.float32)
    segments[:n] = units.mm_to_m(walls_mm)
    return geometry.Walls(segments, np.arange(len(segments)) < n)


@jax.jit
def _start_clearance(walls: geometry.Walls, pose):
    outline = geometry.transform(jnp.asarray(footprint_m(), jnp.float32), *pose)
    return jnp.min(geometry.footprint_clearances(outline, walls, WALL_HALF_THICKNESS_M))


def start_clearance_mm(m: Map, x_mm: float, y_mm: float, th_deg: float) -> float:
    """Gap between the robot placed at a pose and the nearest wall (negative: overlap)."""
    pose = jnp.array([units.mm_to_m(x_mm), units.mm_to_m(y_mm), units.deg_to_rad(th_deg)],
                     jnp.float32)
    return float(units.m_to_mm(_start_clearance(padded_walls(m.walls_mm), pose)))


def _wall_distance_grid(walls_m: np.ndarray, points: np.ndarray) -> np.ndarray:
    best = np.full(len(points), np.inf)
    for start in range(0, len(walls_m), 64):
        w = walls_m[start:start + 64]
        a, b = w[None, :, :2], w[None, :, 2:]
        ab = b - a
        p = points[:, None, :]
        t = np.clip(((p - a) * ab).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-12), 0, 1)
        dist = np.linalg.norm(p - (a + t[..., None] * ab), axis=-1).min(axis=1)
        best = np.minimum(best, dist)
    return best - WALL_HALF_THICKNESS_M


def free_cell_m(m: Map) -> float:
    x0, y0, x1, y1 = m.bounds_mm
    return max(FREE_CELL_M, units.mm_to_m(max(x1 - x0, y1 - y0)) / MAX_FREE_GRID)


def free_space_mm(m: Map) -> np.ndarray:
    """Centres (P, 2) of the grid cells the robot can reach from the map's starts (mm).

    A cell is free when its centre is clear of every wall by the robot's turning radius
    plus three quarters of a cell, so any heading anywhere in the cell is clear.
    """
    cell = free_cell_m(m)
    walls = units.mm_to_m(m.walls_mm)
    x0, y0, x1, y1 = (units.mm_to_m(v) for v in m.bounds_mm)
    xs = np.arange(x0 + cell / 2, x1, cell)
    ys = np.arange(y0 + cell / 2, y1, cell)
    if len(xs) == 0 or len(ys) == 0:
        raise InputError("the map has no free space (its walls span no area)", m.source)
    grid = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1)
    clear = _wall_distance_grid(walls, grid.reshape(-1, 2)).reshape(grid.shape[:2])
    free = clear > turning_radius_m() + 0.75 * cell
    starts = units.mm_to_m(m.starts[:, :2])
    near = np.zeros_like(free)
    for sx, sy in starts:
        near |= np.hypot(grid[..., 0] - sx, grid[..., 1] - sy) <= 0.5
    reached = free & near
    if not reached.any():
        raise InputError("the map has no free space around its start poses: no room to "
                         "turn within 0.5 m of any start", m.source)
    while True:
        grown = reached.copy()
        grown[1:] |= reached[:-1]
        grown[:-1] |= reached[1:]
        grown[:, 1:] |= reached[:, :-1]
        grown[:, :-1] |= reached[:, 1:]
        grown &= free
        if (grown == reached).all():
            break
        reached = grown
    return units.m_to_mm(grid[reached])


def scenario(m: Map, n_walls: int) -> Scenario:
    """A map padded to ``n_walls`` walls, as NumPy arrays (SI)."""
    if len(m.walls_mm) > n_walls:
        raise InputError(f"the map has {len(m.walls_mm)} walls, more than the padded size "
                         f"{n_walls}", m.source)
    segments = np.zeros((n_walls, 4), np.float32)
    segments[: len(m.walls_mm)] = units.mm_to_m(m.walls_mm)
    mask = np.arange(n_walls) < len(m.walls_mm)
    starts = np.zeros((MAX_STARTS, 3), np.float32)
    chosen = m.starts[:MAX_STARTS]
    starts[: len(chosen), :2] = units.mm_to_m(chosen[:, :2])
    starts[: len(chosen), 2] = units.deg_to_rad(chosen[:, 2])
    free = units.mm_to_m(m.free_mm)
    if len(free) > MAX_FREE_POINTS:
        pick = np.random.default_rng(0).choice(len(free), MAX_FREE_POINTS, replace=False)
        free = free[np.sort(pick)]
    points = np.zeros((MAX_FREE_POINTS, 2), np.float32)
    points[: len(free)] = free
    x0, y0, x1, y1 = (units.mm_to_m(v) for v in m.bounds_mm)
    return Scenario(
        walls=geometry.Walls(segments, mask),
        starts=starts, n_starts=np.int32(len(chosen)),
        free_points=points, n_free=np.int32(len(free)),
        free_cell=np.float32(free_cell_m(m)),
        bounds=np.array([x0, y0, x1, y1], np.float32),
    )


def stack(maps: list[Map]) -> Scenario:
    """Maps as one scenario with a leading map axis, padded to a common wall count."""
    n_walls = padded_wall_count(max(len(m.walls_mm) for m in maps))
    parts = [scenario(m, n_walls) for m in maps]
    return jax.tree.map(lambda *xs: np.stack(xs), *parts)


def sample_start(scn: Scenario, key: jax.Array, mode: str = "free") -> jnp.ndarray:
    """A start pose (x m, y m, heading rad): one of the map's starts, or free space."""
    k_index, k_jitter, k_heading = jax.random.split(key, 3)
    if mode == "map":
        index = jax.random.randint(k_index, (), 0, scn.n_starts)
        return scn.starts[index]
    index = jax.random.randint(k_index, (), 0, scn.n_free)
    jitter = scn.free_cell * jax.random.uniform(k_jitter, (2,), minval=-0.5, maxval=0.5)
    heading = jax.random.uniform(k_heading, (), minval=-jnp.pi, maxval=jnp.pi)
    xy = scn.free_points[index] + jitter
    return jnp.concatenate([xy, heading[None]])
