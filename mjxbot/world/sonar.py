"""MobileSim's sonar ("ranger") for a robot's ring, cast through Stage's grid.

One ray per transducer along its axis, from its mounting point (the robot's own body is
not seen). The range is the distance along the ray to where it enters the first occupied
20 mm cell (`mjxbot.maps.raster`), as Stage's ray tracer returns it; then, as MobileSim:
at least the transducer's minimum (100 mm for the Pioneers' rings), exactly its maximum
when nothing is hit within it (5000 mm), uniform noise (0.5 mm peak to peak), and ARIA's
rounding to whole mm (``floor(mm + 0.49)``). A transducer whose view Stage gives a field
of 0 (the PowerBot's dummies) reads its maximum without a ray; one that ARIA lists but
MobileSim does not simulate (the PeopleBot's 24-31) keeps ARIA's initial 5000 mm.

A ray from outside the map's grid (a robot that left the map) starts where it enters the
grid, as Stage's empty cells around a map return nothing; one from outside Stage's own
grid (`raster.world_half_size`: Stage finds no cell there) gets no echo at all.

The ray walks the grid cell by cell near obstacles and jumps through free space by the
distance field: from a cell whose Chebyshev distance to the nearest occupied cell is ``d``
it can move ``(d - 1)`` cells' length without entering one, so the cost does not grow with
the map's size or its number of walls. A ray takes a median of 7 steps, but one that grazes
a wall walks cell by cell, 50-250 steps: batched, the rays are therefore marched together
for a few steps and the unfinished ones, gathered from the whole batch, go on in ever
smaller buffers (`cast`), so the batch pays for its typical ray, not its longest; every
ray takes the steps it takes alone (`cast_loop`, the plain loop), and reads the same.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from mjxbot import units
from mjxbot.maps.raster import RES_M, FieldGrid
from mjxbot.robot.model import UNREPORTED_MM, RobotModel

MAX_ITERATIONS = 2048  # a bound no ray reaches: <= 2 steps per cell crossed within 5 m


def robot_points(points_mm, pose):
    """World positions (N, 2) (m) of points given in the robot's frame (mm), for a robot
    at ``pose`` (x m, y m, heading rad)."""
    local = units.mm_to_m(jnp.asarray(np.asarray(points_mm, np.float32).reshape(-1, 2)))
    x, y, th = pose[0], pose[1], pose[2]
    c, s = jnp.cos(th), jnp.sin(th)
    return jnp.stack([x + c * local[:, 0] - s * local[:, 1],
                      y + s * local[:, 0] + c * local[:, 1]], axis=1)


def _cast_ring(robot: RobotModel) -> list[int]:
    """The ring's transducers that cast a ray and that ARIA's table lists."""
    return [i for i, t in enumerate(robot.ring[: len(robot.sonar)]) if t.cast]


def transducer_poses(pose, robot: RobotModel):
    """World position (K, 2) and heading (K,) of the transducers that cast rays (SI)."""
    table = np.array([(robot.ring[i].x_mm, robot.ring[i].y_mm, robot.ring[i].th_deg)
                      for i in _cast_ring(robot)], np.float32).reshape(-1, 3)
    headings = jnp.asarray(table[:, 2])
    return robot_points(table[:, :2], pose), pose[2] + units.deg_to_rad(headings)


class _Rays(NamedTuple):
    """What each ray of a march keeps fixed (one entry per ray)."""

    ox: jnp.ndarray  # origin (m)
    oy: jnp.ndarray
    dx: jnp.ndarray  # direction
    dy: jnp.ndarray
    inv_dx: jnp.ndarray
    inv_dy: jnp.ndarray
    step_x: jnp.ndarray  # int32: +-1, the cell step along x
    step_y: jnp.ndarray
    offset: jnp.ndarray  # int32: its map's grid (`FieldGrid`)
    nx: jnp.ndarray
    ny: jnp.ndarray
    i0: jnp.ndarray
    j0: jnp.ndarray
    world_half_m: jnp.ndarray  # half the side of Stage's whole grid (`FieldGrid`)


class _March(NamedTuple):
    """Where each ray of a march is."""

    t: jnp.ndarray  # distance along the ray (m)
    ix: jnp.ndarray  # int32: the cell it is in (grid indices)
    iy: jnp.ndarray
    hit: jnp.ndarray  # bool: it entered an occupied cell
    done: jnp.ndarray  # bool: it hit, left the grid or went past the range
    n: jnp.ndarray  # int32: steps taken


def _rays(offset, shape, origin, world_half_m, origins, headings) -> _Rays:
    dx, dy = jnp.cos(headings), jnp.sin(headings)
    return _Rays(
        ox=origins[..., 0], oy=origins[..., 1], dx=dx, dy=dy,
        inv_dx=jnp.where(jnp.abs(dx) > 1e-12, 1.0 / dx, jnp.inf),
        inv_dy=jnp.where(jnp.abs(dy) > 1e-12, 1.0 / dy, jnp.inf),
        step_x=jnp.where(dx > 0, 1, -1).astype(jnp.int32),
        step_y=jnp.where(dy > 0, 1, -1).astype(jnp.int32),
        offset=offset, nx=shape[..., 0], ny=shape[..., 1], i0=origin[..., 0],
        j0=origin[..., 1], world_half_m=world_half_m)


def _cell_at(ray: _Rays, t):
    res = jnp.float32(RES_M)
    return (jnp.floor((ray.ox + t * ray.dx) / res).astype(jnp.int32) - ray.i0,
            jnp.floor((ray.oy + t * ray.dy) / res).astype(jnp.int32) - ray.j0)


def _crossing(boundary, o, inv):
    """Where a ray from ``o`` crosses the cell boundary ahead along one axis; never for a
    ray parallel to it (``inv`` infinite: the product would be -inf behind it)."""
    return jnp.where(jnp.isinf(inv), jnp.inf, (boundary - o) * inv)


def _slab(o, inv, lo, hi):
    """Where a ray is within [lo, hi) along one axis: (entry, exit) distances."""
    t0, t1 = (lo - o) * inv, (hi - o) * inv
    within = (o >= lo) & (o < hi)
    flat = jnp.isinf(inv)
    return (jnp.where(flat, jnp.where(within, -jnp.inf, jnp.inf), jnp.minimum(t0, t1)),
            jnp.where(flat, jnp.where(within, jnp.inf, -jnp.inf), jnp.maximum(t0, t1)))


def _start(ray: _Rays, max_range: float) -> _March:
    """Each ray where it is within its grid: at 0 from inside; from outside, where it
    enters (done at once if it never does within ``max_range``, or starts outside
    Stage's grid)."""
    res = jnp.float32(RES_M)
    near_x, far_x = _slab(ray.ox, ray.inv_dx, ray.i0 * res, (ray.i0 + ray.nx) * res)
    near_y, far_y = _slab(ray.oy, ray.inv_dy, ray.j0 * res, (ray.j0 + ray.ny) * res)
    t = jnp.maximum(jnp.maximum(near_x, near_y), 0.0)
    enters = (t < jnp.minimum(far_x, far_y)) & (t < max_range)
    in_stage = (jnp.abs(ray.ox) < ray.world_half_m) & (jnp.abs(ray.oy) < ray.world_half_m)
    t = jnp.where(enters, t, 0.0)
    ix, iy = _cell_at(ray, t)
    ix, iy = jnp.clip(ix, 0, ray.nx - 1), jnp.clip(iy, 0, ray.ny - 1)
    false = jnp.zeros(t.shape, bool)
    return _March(t, ix, iy, false, ~(enters & in_stage), jnp.zeros(t.shape, jnp.int32))


def _live(m: _March):
    return ~m.done & (m.n < MAX_ITERATIONS)


def _step(field, max_range: float, ray: _Rays, m: _March) -> _March:
    """One step of every live ray: into the next cell near an obstacle, else a jump of
    (d - 1) cells' length by the distance field ``d``."""
    res = jnp.float32(RES_M)
    live = _live(m)
    t, ix, iy = m.t, m.ix, m.iy
    inside = (ix >= 0) & (ix < ray.nx) & (iy >= 0) & (iy < ray.ny)
    index = ray.offset + jnp.clip(ix, 0, ray.nx - 1) * ray.ny + jnp.clip(iy, 0, ray.ny - 1)
    d = field[index].astype(jnp.int32)
    occupied = inside & (d == 0)
    hit = m.hit | (live & occupied)
    done = m.done | (live & (occupied | ~inside | (t >= max_range)))
    jump_t = t + (d - 1).astype(jnp.float32) * res
    jx, jy = _cell_at(ray, jump_t)
    bx = ((ix + ray.i0 + (ray.step_x > 0)).astype(jnp.float32)) * res
    by = ((iy + ray.j0 + (ray.step_y > 0)).astype(jnp.float32)) * res
    tx, ty = _crossing(bx, ray.ox, ray.inv_dx), _crossing(by, ray.oy, ray.inv_dy)
    along_x = tx <= ty
    walk_t = jnp.maximum(jnp.minimum(tx, ty), t)
    wx = jnp.where(along_x, ix + ray.step_x, ix)
    wy = jnp.where(along_x, iy, iy + ray.step_y)
    jump = d >= 2
    move = live & ~done
    return _March(jnp.where(move, jnp.where(jump, jump_t, walk_t), t),
                  jnp.where(move, jnp.where(jump, jx, wx), ix),
                  jnp.where(move, jnp.where(jump, jy, wy), iy),
                  hit, done, m.n + live.astype(jnp.int32))


def _result(m: _March, max_range: float):
    return jnp.where(m.hit & (m.t < max_range), m.t, jnp.inf)


# The march over a batch of rays (`cast`): every ray takes FIRST_STEPS steps side by side
# (a ray takes a median of 7; about 30 % are left after 8); then, in each of STAGES (a
# share of the batch, a number of steps), the rays not yet done, gathered from the whole
# batch, take that many more steps in a buffer of that share of the batch's size (those
# that do not fit wait); the rest (TAIL_SHARE of the batch, at least TAIL_MIN rays at a
# time) are marched until done, TAIL_UNROLL steps per loop turn, as small buffers cost
# the loop's overhead more than their steps. A done ray's step changes nothing, so every
# ray takes the steps it takes alone: the ranges are `cast_loop`'s, bit for bit. The
# steps run in loops, not unrolled in Python: 8 unrolled steps took 4x the time of 8
# looped ones on a CPU (XLA's fusion of the chain). docs/BENCHMARKS.md has the figures.
FIRST_STEPS = 8
MARCH_MIN_RAYS = 4096  # smaller batches loop (`_loop`): the same ranges, a quicker compile
STAGES = ((1 / 2, 8), (1 / 8, 16))
TAIL_SHARE = 1 / 64
TAIL_MIN = 32
TAIL_UNROLL = 4


def _in_buffer(ray: _Rays, m: _March, size: int, run) -> _March:
    """``run`` on the first ``size`` live rays, gathered into a buffer; the rest wait."""
    n = m.t.shape[0]
    pick = jnp.nonzero(_live(m), size=size, fill_value=n)[0]
    take = jnp.minimum(pick, n - 1)
    sub = jax.tree.map(lambda a: a[take], m)
    sub = run(jax.tree.map(lambda a: a[take], ray), sub._replace(done=sub.done | (pick >= n)))
    return jax.tree.map(lambda a, b: a.at[pick].set(b, mode="drop"), m, sub)


def _march(field, max_range: float, ray: _Rays, first_steps: int = FIRST_STEPS,
           stages=STAGES, tail_share: float = TAIL_SHARE, tail_min: int = TAIL_MIN,
           unroll: int = TAIL_UNROLL):
    step = functools.partial(_step, field, max_range)
    n = ray.ox.shape[0]

    def steps(count):
        return lambda r, s: jax.lax.fori_loop(0, count, lambda _, s: step(r, s), s)

    m = steps(first_steps)(ray, _start(ray, max_range))

    for share, count in stages:
        size = max(1, math.ceil(n * share))
        m = steps(count)(ray, m) if size >= n else _in_buffer(ray, m, size, steps(count))

    def until_done(r, s):
        def body(s):
            for _ in range(unroll):
                s = step(r, s)
            return s
        return jax.lax.while_loop(lambda s: jnp.any(_live(s)), body, s)

    size = min(n, max(tail_min, math.ceil(n * tail_share)))
    m = jax.lax.while_loop(lambda s: jnp.any(_live(s)),
                           lambda s: _in_buffer(ray, s, size, until_done), m)
    return _result(m, max_range)


def _loop(field, max_range: float, ray: _Rays):
    """Every ray stepped side by side until the last is done: the same steps as
    `_march`, in one loop, which compiles in about half the time."""
    step = functools.partial(_step, field, max_range)
    m = jax.lax.while_loop(lambda s: jnp.any(_live(s)), lambda s: step(ray, s),
                           _start(ray, max_range))
    return _result(m, max_range)


@functools.cache
def _caster(max_range: float):
    """`cast` for rays (R,) with their own grids: batched (vmapped) calls march the rays
    of the whole batch together (`_march`); batches under `MARCH_MIN_RAYS` rays, where
    the march saves less than its compilation costs, take `_loop`."""

    def flat(field, offset, shape, origin, world_half_m, origins, headings):
        ray = _rays(offset, shape, origin, world_half_m, origins, headings)
        if headings.shape[0] < MARCH_MIN_RAYS:
            return _loop(field, max_range, ray)
        return _march(field, max_range, ray)

    @jax.custom_batching.custom_vmap
    def cast_rays(field, offset, shape, origin, world_half_m, origins, headings):
        return flat(field, offset, shape, origin, world_half_m, origins, headings)

    @cast_rays.def_vmap
    def _batched(axis_size, in_batched, field, *per_ray):
        if in_batched[0]:  # one field per batch element: each marched on its own
            axes = [0 if b else None for b in in_batched]
            return jax.vmap(flat, in_axes=axes)(field, *per_ray), True
        rays = per_ray[-1].shape[-1]
        flattened = []
        for a, batched in zip(per_ray, in_batched[1:]):
            if not batched:
                a = jnp.broadcast_to(a, (axis_size, *a.shape))
            flattened.append(a.reshape(axis_size * rays, *a.shape[2:]))
        return cast_rays(field, *flattened).reshape(axis_size, rays), True

    return cast_rays


def cast(field, grid: FieldGrid, origins, headings, max_range: float):
    """Distance (m) along each ray (R,) to the first occupied cell; inf when none is
    entered within ``max_range``, the ray leaves the grid or starts outside Stage's.
    ``field`` is the flat uint8 distance field of all maps. Under `jax.vmap`, the rays of
    the whole batch are marched together (`_march`); the ranges are `cast_loop`'s."""
    rays = headings.shape[0]
    dtypes = (jnp.int32, jnp.int32, jnp.int32, jnp.float32)  # FieldGrid's fields
    per_ray = [jnp.broadcast_to(jnp.asarray(a, dtype), (rays, *jnp.shape(a)))
               for a, dtype in zip(grid, dtypes)]
    return _caster(float(max_range))(field, *per_ray, origins, headings)


def cast_loop(field, grid: FieldGrid, origins, headings, max_range: float):
    """`cast` as one loop of every ray side by side until the longest is done (vmapped:
    the batch's longest): the reference the march is tested and timed against."""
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
        tx, ty = _crossing(bx, ox, inv_dx), _crossing(by, oy, inv_dy)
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
    near_x, far_x = _slab(ox, inv_dx, i0 * res, (i0 + nx) * res)
    near_y, far_y = _slab(oy, inv_dy, j0 * res, (j0 + ny) * res)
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


def measure(field, grid: FieldGrid, pose, key: jax.Array, robot: RobotModel,
            noise_mm: float | None = None) -> jnp.ndarray:
    """Every range of ARIA's sonar table (N,) in whole mm, for a robot at ``pose`` (SI):
    MobileSim's rays for the transducers that cast one (``noise_mm`` replaces their noise
    where given), a Stage field of view of 0 at its maximum, a transducer MobileSim does
    not simulate at ARIA's initial 5000 mm."""
    n = len(robot.sonar)
    casting = _cast_ring(robot)
    fixed = [i for i in range(min(n, len(robot.ring))) if not robot.ring[i].cast]
    parts = []
    if casting:
        ring = [robot.ring[i] for i in casting]
        origins, headings = transducer_poses(pose, robot)
        max_mm = np.array([t.max_mm for t in ring], np.float32)
        hit_m = cast(field, grid, origins, headings, units.mm_to_m(float(max_mm.max())))
        no_echo = ~jnp.isfinite(hit_m)
        if np.ptp(max_mm) > 0:  # a shorter view than the longest: beyond it, no echo
            no_echo = no_echo | (units.m_to_mm(hit_m) >= max_mm)
        ranges = jnp.maximum(units.m_to_mm(jnp.where(no_echo, 0.0, hit_m)),
                             _constant([t.min_mm for t in ring]))
        noise = (np.array([t.noise_mm for t in ring], np.float32) if noise_mm is None
                 else np.full(len(ring), noise_mm, np.float32))
        if noise.any():
            ranges = ranges + _constant(noise) * jax.random.uniform(
                key, ranges.shape, minval=-0.5, maxval=0.5)
        parts.append(jnp.where(no_echo, _constant(max_mm), jnp.floor(ranges + 0.49)))
    if fixed:
        parts.append(jnp.asarray(np.array([robot.ring[i].max_mm for i in fixed], np.float32)))
    parts.append(jnp.full(max(0, n - len(casting) - len(fixed)), UNREPORTED_MM, jnp.float32))
    # Where each of ARIA's readings comes from: a ray, a fixed reading or ARIA's initial.
    source = np.full(n, len(casting) + len(fixed), np.int32)
    source[casting] = np.arange(len(casting))
    source[fixed] = len(casting) + np.arange(len(fixed))
    unreported = [i for i in range(n) if i not in casting and i not in fixed]
    source[unreported] = len(casting) + len(fixed) + np.arange(len(unreported))
    readings = jnp.concatenate(parts).astype(jnp.float32)
    if np.array_equal(source, np.arange(n)):
        return readings
    return readings[jnp.asarray(source)]


def _constant(values) -> jnp.ndarray:
    """Per-transducer values as a float32 constant, a scalar where they all agree."""
    values = np.asarray(values, np.float32)
    if values.size and np.all(values == values[0]):
        return jnp.float32(values[0])
    return jnp.asarray(values)
