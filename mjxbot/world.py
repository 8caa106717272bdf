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
from mjxbot.maps import MAX_WALLS, Map

WALL_HALF_THICKNESS_M = 0.010  # MobileSim rasterises lines into 20 mm cells
FREE_CELL_M = 0.1
# A free cell's centre is this far beyond the robot's turning radius from every wall, so
# that any heading at any point of the cell is clear.
FREE_MARGIN_M = 0.08
MAX_FREE_POINTS = 1024
MAX_STARTS = 16
MIN_PADDED_WALLS = 16
START_MODES = ("free", "map")


class Scenario(NamedTuple):
    """One map as arrays (leading axes added when maps are stacked)."""

    walls: geometry.Walls  # (W, 4) m and (W,) mask
    starts: jnp.ndarray  # (S, 3) x m, y m, heading rad
    n_starts: jnp.ndarray  # int32
    free_points: jnp.ndarray  # (P, 2) m
    n_free: jnp.ndarray  # int32
    bounds: jnp.ndarray  # (4,) x_min, y_min, x_max, y_max of the walls, m


def footprint_m() -> np.ndarray:
    return units.mm_to_m(pb.footprint_polygon_mm())


def turning_radius_m() -> float:
    """Distance from the rotation centre to the farthest footprint vertex."""
    return float(np.linalg.norm(footprint_m(), axis=1).max())


def padded_wall_count(n: int) -> int:
    """The padded size for ``n`` walls: a power of two, so few shapes are ever compiled."""
    size = MIN_PADDED_WALLS
    while size < n:
        size *= 2
    if size > MAX_WALLS:
        raise InputError(f"{n} walls exceed the padded size limit of {MAX_WALLS}")
    return size


def start_clearance_mm(m: Map, x_mm: float, y_mm: float, th_deg: float) -> float:
    """Gap between the robot placed at a pose and the nearest wall (negative: overlap)."""
    walls = geometry.Walls(jnp.asarray(units.mm_to_m(m.walls_mm)),
                           jnp.ones(len(m.walls_mm), bool))
    polygon = geometry.transform(jnp.asarray(footprint_m()), units.mm_to_m(x_mm),
                                 units.mm_to_m(y_mm), units.deg_to_rad(th_deg))
    gaps = geometry.footprint_clearances(polygon, walls, WALL_HALF_THICKNESS_M)
    return float(units.m_to_mm(jnp.min(gaps)))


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


def free_space(m: Map) -> np.ndarray:
    """Centres (P, 2) of the grid cells the robot can reach from the map's starts (m)."""
    walls = units.mm_to_m(m.walls_mm)
    x0, y0, x1, y1 = (units.mm_to_m(v) for v in m.bounds_mm)
    xs = np.arange(x0 + FREE_CELL_M / 2, x1, FREE_CELL_M)
    ys = np.arange(y0 + FREE_CELL_M / 2, y1, FREE_CELL_M)
    if len(xs) == 0 or len(ys) == 0:
        raise InputError("the map has no free space (its walls span no area)", m.source)
    grid = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1)
    clear = _wall_distance_grid(walls, grid.reshape(-1, 2)).reshape(grid.shape[:2])
    free = clear > turning_radius_m() + FREE_MARGIN_M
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
    return grid[reached]


def scenario(m: Map, n_walls: int) -> Scenario:
    """A map padded to ``n_walls`` walls, as NumPy arrays (SI)."""
    walls = units.mm_to_m(m.walls_mm)
    if len(walls) > n_walls:
        raise InputError(f"the map has {len(walls)} walls, more than the padded size "
                         f"{n_walls}", m.source)
    segments = np.zeros((n_walls, 4), np.float32)
    segments[: len(walls)] = walls
    mask = np.arange(n_walls) < len(walls)
    starts = np.zeros((MAX_STARTS, 3), np.float32)
    chosen = m.starts[:MAX_STARTS]
    starts[: len(chosen), :2] = units.mm_to_m(chosen[:, :2])
    starts[: len(chosen), 2] = units.deg_to_rad(chosen[:, 2])
    free = free_space(m)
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
    jitter = jax.random.uniform(k_jitter, (2,), minval=-FREE_CELL_M / 2,
                                maxval=FREE_CELL_M / 2)
    heading = jax.random.uniform(k_heading, (), minval=-jnp.pi, maxval=jnp.pi)
    xy = scn.free_points[index] + jitter
    return jnp.concatenate([xy, heading[None]])
