"""The sonar's batched walk (`sonar.cast`) reads what the plain loop (`sonar.cast_loop`)
reads, bit for bit: on random rays over the built-in maps, procedural rooms and the
generated office, and when its buffers overflow; and Stage's walk, which moves a ray
going down at every bottom edge it leaves, reads what MobileSim read where a plain cell
walk does not."""

from __future__ import annotations

import functools
import warnings
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from office_map import office_map_text

from mjxbot import maps, units, world
from mjxbot.maps import rooms
from mjxbot.robot import models
from mjxbot.world import raytrace, sonar

PEOPLEBOT = models.builtin(models.DEFAULT)
ROBOTS_DATA = Path(__file__).parent / "data" / "mobilesim" / "robots"

ROBOTS, RAYS = 512, 24  # rays per map set: 12,288


def _rays(w: world.World, n_maps: int, seed: int):
    """Per robot a map, 24 origins and headings: most anywhere in the map's box, some near
    free points, a third of the headings within a degree of an axis (rays that graze)."""
    rng = np.random.default_rng(seed)
    scn = w.scenarios
    mi = rng.integers(0, n_maps, ROBOTS)
    lo, hi = np.asarray(scn.bounds)[mi, :2], np.asarray(scn.bounds)[mi, 2:]
    anywhere = lo[:, None] + rng.random((ROBOTS, RAYS, 2)) * (hi - lo)[:, None]
    free = np.asarray(scn.free_points)[mi, (rng.random(ROBOTS) * np.asarray(scn.n_free)[mi])
                                       .astype(int)]
    near = free[:, None] + rng.uniform(-0.4, 0.4, (ROBOTS, RAYS, 2))
    origins = np.where(rng.random((ROBOTS, RAYS, 1)) < 0.5, anywhere, near)
    headings = rng.uniform(-np.pi, np.pi, (ROBOTS, RAYS))
    axis = rng.integers(0, 4, (ROBOTS, RAYS)) * np.pi / 2 + rng.uniform(-0.02, 0.02,
                                                                        (ROBOTS, RAYS))
    headings = np.where(rng.random((ROBOTS, RAYS)) < 1 / 3, axis, headings)
    grids = jax.tree.map(lambda a: jnp.asarray(a)[mi], scn.grid)
    return grids, jnp.asarray(origins, jnp.float32), jnp.asarray(headings, jnp.float32)


@functools.cache
def _casters(field_size: int):
    def batched(f):
        return jax.jit(jax.vmap(lambda field, g, o, h: f(field, g, o, h, 5.0),
                                in_axes=(None, 0, 0, 0)))
    return batched(sonar.cast), batched(sonar.cast_loop)


def _compare(map_list: list[maps.Map], seeds) -> int:
    w = world.build(map_list, PEOPLEBOT)
    field = jnp.asarray(w.field)
    walk, loop = _casters(field.size)
    hits = 0
    for seed in seeds:
        grids, origins, headings = _rays(w, len(map_list), seed)
        a, b = np.asarray(walk(field, grids, origins, headings)), np.asarray(
            loop(field, grids, origins, headings))
        assert a.tobytes() == b.tobytes(), f"{np.count_nonzero(a != b)} rays differ"
        hits += int(np.count_nonzero(np.isfinite(a)))
    return hits


def test_the_walk_reads_the_loops_ranges_on_the_built_in_maps():
    hits = _compare([maps.load_map(name) for name in ("map1", "map2", "map3")], range(4))
    assert hits > 0.5 * 4 * ROBOTS * RAYS  # most rays end on a wall, not out of range


def test_the_walk_reads_the_loops_ranges_in_procedural_rooms():
    _compare(rooms.rooms("random:6", 7), range(3))


def test_the_walk_reads_the_loops_ranges_in_the_generated_office(tmp_path):
    path = tmp_path / "office50.map"
    path.write_text(office_map_text(seed=3))
    _compare([maps.load_map(str(path))], range(2))


def test_overflowing_buffers_and_lone_calls_read_the_same(monkeypatch):
    """Rays along the walls cross many small nodes: with buffers far too small for them
    (a 64th, then 2 rays at a time) the walk still ends every ray where the loop does;
    and unbatched, and under two vmaps, `cast` gives the loop's ranges too (walked in
    stages, although these batches are small enough to loop)."""
    monkeypatch.setattr(raytrace, "WALK_MIN_RAYS", 0)
    w = world.build([maps.load_map("map2")], PEOPLEBOT)
    field = jnp.asarray(w.field)
    grid = jax.tree.map(lambda a: jnp.asarray(a)[0], w.scenarios.grid)
    x0, y0, x1, y1 = np.asarray(w.scenarios.bounds)[0]
    n = 256
    rng = np.random.default_rng(1)
    along_x = rng.random(n) < 0.5
    # A few cells off the outer walls, heading along them.
    origins = np.where(along_x[:, None],
                       np.c_[rng.uniform(x0, x1, n), y0 + rng.uniform(0.02, 0.08, n)],
                       np.c_[x0 + rng.uniform(0.02, 0.08, n), rng.uniform(y0, y1, n)])
    headings = np.where(along_x, 0.0, np.pi / 2) + rng.uniform(-0.004, 0.004, n)
    origins, headings = jnp.asarray(origins, jnp.float32), jnp.asarray(headings, jnp.float32)
    ref = np.asarray(jax.jit(sonar.cast_loop, static_argnums=4)(field, grid, origins,
                                                                 headings, 5.0))
    tiny = raytrace.Schedule(first_steps=2, stages=((1 / 64, 3),), tail_share=0.0,
                             tail_min=2, unroll=3)
    small = jax.jit(lambda o, h: raytrace.cast(field, grid, o, h, 5.0, tiny))
    assert np.asarray(small(origins, headings)).tobytes() == ref.tobytes()
    cells = 5.0 / raytrace.RES_M
    rays = raytrace._rays(*(jnp.broadcast_to(jnp.asarray(a), (n, *np.shape(a)))
                            for a in grid[:3]), origins, jnp.cos(headings), jnp.sin(headings))

    def count(c):
        s, steps = c
        return raytrace._step(field, rays, s), steps + raytrace._live(rays, s, cells)

    start = raytrace._start(rays, origins, grid.world_half_m, cells)
    steps = np.asarray(jax.jit(lambda s: jax.lax.while_loop(
        lambda c: jnp.any(raytrace._live(rays, c[0], cells)), count,
        (s, jnp.zeros(n, jnp.int32)))[1])(start))
    assert np.median(steps) > 20  # long walks indeed: the buffers overflowed
    lone = jax.jit(sonar.cast, static_argnums=4)(field, grid, origins, headings, 5.0)
    assert np.asarray(lone).tobytes() == ref.tobytes()
    twice = jax.jit(jax.vmap(jax.vmap(lambda o, h: sonar.cast(field, grid, o, h, 5.0))))(
        origins.reshape(4, 8, 8, 2), headings.reshape(4, 8, 8))
    assert np.asarray(twice).reshape(-1).tobytes() == ref.tobytes()


@pytest.mark.parametrize("max_range", [0.3, 5.0])
def test_the_walk_stops_at_the_range_as_the_loop_does(max_range):
    w = world.build([maps.load_map("map3")], PEOPLEBOT)
    field = jnp.asarray(w.field)
    grids, origins, headings = _rays(w, 1, 5)

    def run(f):
        return np.asarray(jax.jit(jax.vmap(lambda g, o, h: f(field, g, o, h, max_range)))(
            grids, origins, headings))

    a, b = run(sonar.cast), run(sonar.cast_loop)
    assert a.tobytes() == b.tobytes()
    assert np.all(np.isinf(a) | (a < max_range))


def test_a_ray_that_stage_moves_onto_a_cells_corner_reads_mobilesims_range():
    """The PowerBot's sonar 28 in the held-out office, heading -41 deg past the corner of
    an occupied cell of a diagonal wall: the 6 node bottom edges it leaves on the way move
    it 0.06 mm down, into that cell, and MobileSim reads 1001 mm; the ray's own line
    passes the corner and would read 1062 mm (the next cell of the wall)."""
    robot = models.builtin("powerbot")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # an ARIA map's RobotHome headings
        office = maps.load_map(ROBOTS_DATA / "heldout-office.map")
    w, scn = world.one_map(office, robot)
    pose = jnp.array([units.mm_to_m(11341.0), units.mm_to_m(3327.0),
                      units.deg_to_rad(-176.0)], jnp.float32)
    ranges = jax.jit(lambda p: sonar.measure(w.field, scn.grid, p, jax.random.key(0), robot,
                                             0.0))(pose)
    assert abs(float(ranges[28]) - 1001.0) <= 1.0
    origins, headings = sonar.transducer_poses(pose, robot)
    k = sonar._cast_ring(robot).index(28)  # its ray (the dummies cast none)
    origin, heading = origins[k:k + 1], headings[k:k + 1]
    # Without Stage's steps down (the shift held at 0) the walk ends behind the corner.
    rays = raytrace._rays(*(jnp.broadcast_to(jnp.asarray(a), (1, *np.shape(a)))
                            for a in scn.grid[:3]), origin, jnp.cos(heading),
                          jnp.sin(heading))
    cells = 5.0 / raytrace.RES_M

    def plain(c):
        s = raytrace._step(w.field, rays, c)
        return s._replace(shift=jnp.zeros_like(s.shift))

    end = jax.lax.while_loop(lambda s: jnp.any(raytrace._live(rays, s, cells)), plain,
                             raytrace._start(rays, origin, scn.grid.world_half_m, cells))
    behind = float(raytrace._result(w.field, rays, end, cells)[0]) * units.m_to_mm(
        raytrace.RES_M)
    assert abs(behind - 1062.0) <= 1.0
