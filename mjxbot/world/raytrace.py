"""Stage's ray tracer, as MobileSim's sonar and laser cast their rays: from node to node
of the grid's quadtree (`raster.node_levels`) to where the ray enters the first occupied
cell, the distance it returns being the length of the walk (JAX).

Stage's walk, node by node: a ray leaves its node through the top edge (a ray going up)
or the bottom edge where its line meets that edge within the node, else through the side
it is heading to; an exit through a left edge lands 1e-5 m past it, and one through a
bottom edge lands 1e-5 m below it, which moves the rest of the ray 1e-5 m down. Every
comparison of coordinates rounds them to 1e-5 m. So a long ray going down ends up to a
few tenths of a mm below the line it started on, by as much as the bottom edges it
crossed: its range, and now and then the cell it ends in (where it passes that close to
a cell's corner), depend on the nodes it crossed. The walk here crosses the same nodes
with the same rounding; the robot's own body, which Stage also draws into the grid (it
splits the nodes around the robot, but is not seen), is not drawn here.

A ray from outside the map's grid (a robot that left the map) starts where it enters the
grid; one from outside Stage's own grid (`raster.world_half_size`) gets no echo at all.

Coordinates are float32 cells from the ray's own cell, so a range is Stage's to within a
few micrometres. A ray crosses 7 to 10 nodes on average in the built-in maps, rarely over
40; batched, the rays are walked together for a few steps, then those not done, gathered
from the whole batch, go on in ever smaller buffers (`Schedule`), so the batch pays for
its typical ray, not its longest; every ray takes the steps it takes alone (`cast_loop`,
the plain loop), and reads the same.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import jax
import jax.numpy as jnp

from mjxbot.maps.raster import OCCUPIED, PRECISION, RES_M, FieldGrid

NUDGE_CELLS = 1e-5 / RES_M  # Stage's step past a node's left or bottom edge
ROUNDING_CELLS = 0.5 / PRECISION / RES_M  # Stage rounds coordinates to 1e-5 m
MAX_STEPS = 4096  # a bound no ray reaches
ENTRY_CELLS = 1e-3  # how far a ray from outside the map's grid starts inside it
WALK_MIN_RAYS = 4096  # smaller batches loop (`_loop`): the same ranges, a quicker compile


class Schedule(NamedTuple):
    """How a batch of rays is walked: every ray takes ``first_steps`` steps side by side;
    then, in each of ``stages`` (a share of the batch, a number of steps), the rays not
    yet done, gathered from the whole batch, take that many more in a buffer of that
    share of the batch's size (those that do not fit wait); the rest are walked until
    done, ``tail_share`` of the batch (at least ``tail_min``) at a time, ``unroll`` steps
    per loop turn. A done ray's step changes nothing, so the ranges do not depend on it.
    The steps run in loops, not unrolled in Python (XLA's fusion of an unrolled chain
    costs more than the loop)."""

    first_steps: int
    stages: tuple[tuple[float, int], ...]
    tail_share: float
    tail_min: int = 32
    unroll: int = 4


class _Rays(NamedTuple):
    """What each ray of a walk keeps fixed (one entry per ray)."""

    oi: jnp.ndarray  # int32: the ray's first cell (Stage's cell indices)
    oj: jnp.ndarray
    fx: jnp.ndarray  # its origin in that cell (cells, 0 to 1)
    fy: jnp.ndarray
    cos: jnp.ndarray  # direction
    sin: jnp.ndarray
    tan: jnp.ndarray  # slope (inf or nan along an axis is fine: that exit is not taken)
    cot: jnp.ndarray
    offset: jnp.ndarray  # int32: its map's grid (`FieldGrid`)
    nx: jnp.ndarray
    ny: jnp.ndarray
    i0: jnp.ndarray
    j0: jnp.ndarray


class _Walk(NamedTuple):
    """Where each ray of a walk is: its point (its cell is the one Stage finds there)."""

    px: jnp.ndarray  # from the corner of the ray's first cell (cells)
    py: jnp.ndarray
    shift: jnp.ndarray  # how far Stage's bottom exits moved it down (cells)
    done: jnp.ndarray  # bool: it entered an occupied cell or left the grid


def _rays(offset, shape, origin, xy, cos, sin) -> _Rays:
    """The rays from ``xy`` (m) along the directions (cos, sin)."""
    cx, cy = xy[..., 0] / RES_M, xy[..., 1] / RES_M
    oi, oj = _cell(cx), _cell(cy)
    return _Rays(oi=oi, oj=oj, fx=cx - oi, fy=cy - oj, cos=cos, sin=sin, tan=sin / cos,
                 cot=cos / sin, offset=offset, nx=shape[..., 0], ny=shape[..., 1],
                 i0=origin[..., 0], j0=origin[..., 1])


def _along(r: _Rays, px, py):
    """Distance (cells) of a point from the ray's origin along the ray."""
    return (px - r.fx) * r.cos + (py - r.fy) * r.sin


def _cell(v):
    """The cell Stage finds a coordinate (cells) in: it rounds to 1e-5 m first."""
    return jnp.floor(v + ROUNDING_CELLS).astype(jnp.int32)


def _start(r: _Rays, xy, world_half_m, max_cells) -> _Walk:
    """Each ray at its origin; one from outside the map's grid where it enters it (done
    at once if it never does within the range, or starts outside Stage's grid)."""
    lo_x, lo_y = (r.i0 - r.oi).astype(jnp.float32), (r.j0 - r.oj).astype(jnp.float32)
    hi_x, hi_y = lo_x + r.nx, lo_y + r.ny
    t0 = jnp.zeros_like(r.fx)
    far = jnp.full_like(r.fx, jnp.inf)
    for o, d, lo, hi in ((r.fx, r.cos, lo_x, hi_x), (r.fy, r.sin, lo_y, hi_y)):
        flat = jnp.abs(d) < 1e-12
        inv = 1.0 / jnp.where(flat, 1.0, d)
        ta, tb = (lo - o) * inv, (hi - o) * inv
        within = (o >= lo) & (o < hi)
        t0 = jnp.maximum(t0, jnp.where(flat, jnp.where(within, 0.0, jnp.inf),
                                       jnp.minimum(ta, tb)))
        far = jnp.minimum(far, jnp.where(flat, jnp.where(within, jnp.inf, -jnp.inf),
                                         jnp.maximum(ta, tb)))
    in_stage = (jnp.abs(xy[..., 0]) < world_half_m) & (jnp.abs(xy[..., 1]) < world_half_m)
    enters = (t0 < far) & (t0 < max_cells) & in_stage
    t0 = jnp.where(enters & (t0 > 0), t0 + ENTRY_CELLS, 0.0)
    return _Walk(r.fx + t0 * r.cos, r.fy + t0 * r.sin, jnp.zeros_like(t0), ~enters)


def _look(field, r: _Rays, px, py):
    """The cell (Stage's indices) at each point, whether it lies in the map's grid, and
    its node's level."""
    gi, gj = r.oi + _cell(px), r.oj + _cell(py)
    li, lj = gi - r.i0, gj - r.j0
    inside = ((li.astype(jnp.uint32) < r.nx.astype(jnp.uint32))
              & (lj.astype(jnp.uint32) < r.ny.astype(jnp.uint32)))
    level = field[jnp.where(inside, r.offset + li * r.ny + lj, r.offset)].astype(jnp.int32)
    return gi, gj, inside, level


def _step(field, r: _Rays, w: _Walk) -> _Walk:
    """One node of every ray not done: the node holding its cell, and where the ray
    leaves it, as Stage's tracer does (see the module). A ray in an occupied cell or
    outside the map's grid stays there, done."""
    gi, gj, inside, level = _look(field, r, w.px, w.py)
    done = w.done | ~inside | (level == OCCUPIED)
    # The node: 2^level cells, aligned; its edges from the ray's first cell (cells).
    size = jnp.left_shift(1, level)
    x0 = (jnp.left_shift(jnp.right_shift(gi, level), level) - r.oi).astype(jnp.float32)
    y0 = (jnp.left_shift(jnp.right_shift(gj, level), level) - r.oj).astype(jnp.float32)
    x1, y1 = x0 + size, y0 + size
    # Out through the top (up) or bottom: where the ray's line (moved down by the shift)
    # meets that edge, if within the node's x range as Stage rounds it.
    up = r.sin > 0
    edge_y = jnp.where(up, y1, y0)
    cross_x = r.fx + (edge_y - r.fy + w.shift) * r.cot
    through = (cross_x >= x0 - ROUNDING_CELLS) & (cross_x < x1 - ROUNDING_CELLS)
    # Else out through a side: the left one lands a nudge past it.
    side_x = jnp.where(r.cos < 0, x0 - NUDGE_CELLS, x1)
    side_y = r.fy - w.shift + r.tan * (side_x - r.fx)
    px = jnp.where(through, cross_x, side_x)
    # Out through the bottom: a nudge below, and the rest of the ray with it.
    py = jnp.where(through, jnp.where(up, y1, y0 - NUDGE_CELLS), side_y)
    shift = jnp.where(through & ~up, w.shift + NUDGE_CELLS, w.shift)
    return _Walk(jnp.where(done, w.px, px), jnp.where(done, w.py, py),
                 jnp.where(done, w.shift, shift), done)


def _live(r: _Rays, w: _Walk, max_cells):
    """Rays still walking: not done, and short of the range (Stage stops there; a ray that
    walks on past it reads nothing all the same, see `_result`)."""
    return ~w.done & (_along(r, w.px, w.py) < max_cells - ROUNDING_CELLS)


def _result(field, r: _Rays, w: _Walk, max_cells):
    """Each ray's range (cells): the distance along it to where it entered the occupied
    cell (Stage's sum of its steps, to within 1e-10 m), if that is short of the range;
    inf where it entered none."""
    _, _, inside, level = _look(field, r, w.px, w.py)
    along = _along(r, w.px, w.py)
    hit = inside & (level == OCCUPIED) & (along < max_cells - ROUNDING_CELLS)
    return jnp.where(hit, along, jnp.inf)


def _in_buffer(r: _Rays, w: _Walk, live, size: int, run) -> _Walk:
    """``run`` on the first ``size`` ``live`` rays, gathered into a buffer; the rest
    wait."""
    n = w.px.shape[0]
    pick = jnp.nonzero(live, size=size, fill_value=n)[0]
    take = jnp.minimum(pick, n - 1)
    sub = jax.tree.map(lambda a: a[take], w)
    sub = run(jax.tree.map(lambda a: a[take], r), sub._replace(done=~live[take] | (pick >= n)))
    return jax.tree.map(lambda a, s: a.at[pick].set(s, mode="drop"), w, sub)


def _bounded(r: _Rays, max_cells, body, carry):
    """``body`` on (walk, turns) until no ray is live or `MAX_STEPS` turns are taken."""
    return jax.lax.while_loop(
        lambda c: jnp.any(_live(r, c[0], max_cells)) & (c[1] < MAX_STEPS), body, carry)


def _walk(field, max_cells: float, r: _Rays, w: _Walk, schedule: Schedule) -> _Walk:
    step = functools.partial(_step, field)
    n = r.fx.shape[0]

    def steps(count):
        return lambda rays, s: jax.lax.fori_loop(0, count, lambda _, s: step(rays, s), s)

    w = steps(schedule.first_steps)(r, w)
    for share, count in schedule.stages:
        size = max(1, math.ceil(n * share))
        if size >= n:
            w = steps(count)(r, w)
        else:
            w = _in_buffer(r, w, _live(r, w, max_cells), size, steps(count))

    def until_done(rays, s):
        def body(carry):
            s, turns = carry
            for _ in range(schedule.unroll):
                s = step(rays, s)
            return s, turns + 1
        return _bounded(rays, max_cells, body, (s, 0))[0]

    size = min(n, max(schedule.tail_min, math.ceil(n * schedule.tail_share)))
    return _bounded(r, max_cells, lambda c: (
        _in_buffer(r, c[0], _live(r, c[0], max_cells), size, until_done), c[1] + 1),
        (w, 0))[0]


def _loop(field, max_cells: float, r: _Rays, w: _Walk) -> _Walk:
    """Every ray stepped side by side until the last is done: the same steps as `_walk`,
    in one loop."""
    step = functools.partial(_step, field)
    return _bounded(r, max_cells, lambda c: (step(r, c[0]), c[1] + 1), (w, 0))[0]


@functools.cache
def _caster(max_range: float, schedule: Schedule | None):
    """The walk of rays (R,) with their own grids, to ranges in cells: batched (vmapped)
    calls walk the rays of the whole batch together, by ``schedule`` (None: `_loop`);
    batches under `WALK_MIN_RAYS` rays take `_loop`."""
    max_cells = max_range / RES_M

    def flat(field, offset, shape, origin, world_half_m, xy, cos, sin):
        r = _rays(offset, shape, origin, xy, cos, sin)
        w = _start(r, xy, world_half_m, max_cells)
        if schedule is not None and cos.shape[0] >= WALK_MIN_RAYS:
            w = _walk(field, max_cells, r, w, schedule)
        else:
            w = _loop(field, max_cells, r, w)
        return _result(field, r, w, max_cells)

    @jax.custom_batching.custom_vmap
    def cast_rays(field, offset, shape, origin, world_half_m, xy, cos, sin):
        return flat(field, offset, shape, origin, world_half_m, xy, cos, sin)

    @cast_rays.def_vmap
    def _batched(axis_size, in_batched, field, *per_ray):
        if in_batched[0]:  # one field per batch element: each walked on its own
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


def cast_cells(field, grid: FieldGrid, origins, cos, sin, max_range: float,
               schedule: Schedule | None):
    """Distance (in 20 mm cells) along each ray (R,) from ``origins`` (R, 2) or (2,) (m)
    in the directions (``cos``, ``sin``) (R,) to where Stage's walk enters the first
    occupied cell; inf when it enters none within ``max_range`` (m), leaves the map's grid
    or starts outside Stage's. ``field`` is the flat `raster.node_levels` of all maps
    (`World.field`). Under `jax.vmap`, the rays of the whole batch are walked together
    by ``schedule`` (None: side by side until the longest is done); the ranges are the
    same."""
    rays = cos.shape[0]
    dtypes = (jnp.int32, jnp.int32, jnp.int32, jnp.float32)  # FieldGrid's fields
    per_ray = [jnp.broadcast_to(jnp.asarray(a, dtype), (rays, *jnp.shape(a)))
               for a, dtype in zip(grid, dtypes)]
    xy = jnp.broadcast_to(jnp.asarray(origins, jnp.float32), (rays, 2))
    return _caster(float(max_range), schedule)(
        field, *per_ray, xy, jnp.asarray(cos, jnp.float32), jnp.asarray(sin, jnp.float32))


def cast(field, grid: FieldGrid, origins, headings, max_range: float,
         schedule: Schedule | None):
    """`cast_cells` along ``headings`` (R,) (rad), in m."""
    headings = jnp.asarray(headings, jnp.float32)
    cells = cast_cells(field, grid, origins, jnp.cos(headings), jnp.sin(headings),
                       max_range, schedule)
    return cells * jnp.float32(RES_M)
