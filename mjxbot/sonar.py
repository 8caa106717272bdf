"""MobileSim's sonar ("ranger") for the PeopleBot ring, cast through Stage's grid.

One ray per transducer along its axis, from its mounting point (the robot's own body is
not seen). The range is the distance along the ray to where it enters the first occupied
20 mm cell (`mjxbot.raster`), as Stage's ray tracer returns it; then, as MobileSim: at
least 100 mm, exactly 5000 mm when nothing is hit within 5 m, uniform noise of 0.5 mm
peak to peak, and ARIA's rounding to whole mm (``floor(mm + 0.49)``). Transducers 24-31,
listed by ARIA but not simulated by MobileSim, read 5000 mm.

A ray from outside the map's grid (a robot that left the map) starts where it enters the
grid, as Stage's empty cells around a map return nothing; one from outside Stage's own
grid (`raster.world_half_size`: Stage finds no cell there) gets no echo at all.

The ray walks the grid cell by cell near obstacles and jumps through free space by the
distance field: from a cell whose Chebyshev distance to the nearest occupied cell is ``d``
it can move ``(d - 1)`` cells' length without entering one, so the cost does not grow with
the map's size or its number of walls.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from mjxbot import peoplebot as pb
from mjxbot import units
from mjxbot.raster import RES_M

MAX_ITERATIONS = 2048  # a bound no ray reaches: <= 2 steps per cell crossed within 5 m


class Grid(NamedTuple):
    """Where one map's distance field lies in the batch's flat field array."""

    offset: jnp.ndarray  # int32: index of cell (0, 0)
    shape: jnp.ndarray  # (2,) int32: cells along x and y
    origin: jnp.ndarray  # (2,) int32: Stage cell index of cell (0, 0)
    world_half_m: jnp.ndarray = np.float32(np.inf)  # half the side of Stage's whole grid


def transducer_poses(x, y, th):
    """World position (N, 2) and heading (N,) of the simulated transducers (SI)."""
    table = jnp.asarray(pb.SONAR_TABLE[: pb.NUM_SIMULATED_SONARS], jnp.float32)
    c, s = jnp.cos(th), jnp.sin(th)
    local = units.mm_to_m(table[:, :2])
    positions = jnp.stack([x + c * local[:, 0] - s * local[:, 1],
                           y + s * local[:, 0] + c * local[:, 1]], axis=1)
    return positions, th + units.deg_to_rad(table[:, 2])


def cast(field, grid: Grid, origins, headings, max_range: float):
    """Distance (m) along each ray (R,) to the first occupied cell; inf when none is
    entered within ``max_range``, the ray leaves the grid or starts outside Stage's.
    ``field`` is the flat uint8 distance field of all maps."""
    res = jnp.float32(RES_M)
    dx, dy = jnp.cos(headings), jnp.sin(headings)
    ox, oy = origins[:, 0], origins[:, 1]
    nx, ny = grid.shape[0], grid.shape[1]
    i0, j0 = grid.origin[0], grid.origin[1]

    def cell_at(t):
        return (jnp.floor((ox + t * dx) / res).astype(jnp.int32) - i0,
                jnp.floor((oy + t * dy) / res).astype(jnp.int32) - j0)

    step_x = jnp.where(dx > 0, 1, -1).astype(jnp.int32)
    step_y = jnp.where(dy > 0, 1, -1).astype(jnp.int32)
    inv_dx = jnp.where(jnp.abs(dx) > 1e-12, 1.0 / dx, jnp.inf)
    inv_dy = jnp.where(jnp.abs(dy) > 1e-12, 1.0 / dy, jnp.inf)

    def look(ix, iy):
        inside = (ix >= 0) & (ix < nx) & (iy >= 0) & (iy < ny)
        index = grid.offset + jnp.clip(ix, 0, nx - 1) * ny + jnp.clip(iy, 0, ny - 1)
        return inside, field[index].astype(jnp.int32)

    def cond(state):
        _, _, _, _, done, n = state
        return (n < MAX_ITERATIONS) & ~jnp.all(done)

    def body(state):
        t, ix, iy, hit, done, n = state
        inside, d = look(ix, iy)
        occupied = inside & (d == 0)
        hit = hit | (~done & occupied)
        done = done | occupied | ~inside | (t >= max_range)
        # Free space: jump (d - 1) cells' length; next to an obstacle: to the next cell.
        jump_t = t + (d - 1).astype(jnp.float32) * res
        jx, jy = cell_at(jump_t)
        bx = ((ix + i0 + (step_x > 0)).astype(jnp.float32)) * res
        by = ((iy + j0 + (step_y > 0)).astype(jnp.float32)) * res
        tx, ty = (bx - ox) * inv_dx, (by - oy) * inv_dy
        along_x = tx <= ty
        walk_t = jnp.maximum(jnp.minimum(tx, ty), t)
        wx = jnp.where(along_x, ix + step_x, ix)
        wy = jnp.where(along_x, iy, iy + step_y)
        jump = d >= 2
        t_next = jnp.where(jump, jump_t, walk_t)
        ix_next = jnp.where(jump, jx, wx)
        iy_next = jnp.where(jump, jy, wy)
        return (jnp.where(done, t, t_next), jnp.where(done, ix, ix_next),
                jnp.where(done, iy, iy_next), hit, done, n + 1)

    # Where the ray is within the grid's box: 0 from inside; from outside, where it enters.
    def slab(o, inv, lo, hi):
        t0, t1 = (lo - o) * inv, (hi - o) * inv
        within = (o >= lo) & (o < hi)
        flat = jnp.isinf(inv)
        return (jnp.where(flat, jnp.where(within, -jnp.inf, jnp.inf), jnp.minimum(t0, t1)),
                jnp.where(flat, jnp.where(within, jnp.inf, -jnp.inf), jnp.maximum(t0, t1)))

    near_x, far_x = slab(ox, inv_dx, i0 * res, (i0 + nx) * res)
    near_y, far_y = slab(oy, inv_dy, j0 * res, (j0 + ny) * res)
    t0 = jnp.maximum(jnp.maximum(near_x, near_y), 0.0)
    enters = (t0 < jnp.minimum(far_x, far_y)) & (t0 < max_range)
    in_stage = (jnp.abs(ox) < grid.world_half_m) & (jnp.abs(oy) < grid.world_half_m)
    t0 = jnp.where(enters, t0, 0.0)
    ix, iy = cell_at(t0)
    ix, iy = jnp.clip(ix, 0, nx - 1), jnp.clip(iy, 0, ny - 1)
    false = jnp.zeros(ox.shape, bool)
    t, _, _, hit, _, _ = jax.lax.while_loop(
        cond, body, (t0, ix, iy, false, ~(enters & in_stage), jnp.int32(0)))
    return jnp.where(hit & (t < max_range), t, jnp.inf)


def measure(field, grid: Grid, origins, headings, key: jax.Array,
            noise_mm: float = pb.MOBILESIM_SONAR_NOISE_MM) -> jnp.ndarray:
    """All 32 sonar ranges in whole mm, from the transducers' world poses (SI)."""
    hit_m = cast(field, grid, origins, headings, units.mm_to_m(pb.SONAR_MAX_RANGE_MM))
    no_echo = ~jnp.isfinite(hit_m)
    ranges = jnp.maximum(units.m_to_mm(jnp.where(no_echo, 0.0, hit_m)),
                         pb.SONAR_MIN_RANGE_MM)
    if noise_mm:
        ranges = ranges + noise_mm * jax.random.uniform(key, ranges.shape, minval=-0.5,
                                                        maxval=0.5)
    ranges = jnp.where(no_echo, pb.SONAR_MAX_RANGE_MM, jnp.floor(ranges + 0.49))
    unsimulated = jnp.full(pb.NUM_SONARS - pb.NUM_SIMULATED_SONARS, pb.SONAR_MAX_RANGE_MM)
    return jnp.concatenate([ranges, unsimulated]).astype(jnp.float32)
