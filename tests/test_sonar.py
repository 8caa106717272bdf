"""The sonar's march (`sonar.cast`) reads what the plain loop (`sonar.cast_loop`) reads, bit
for bit: on random rays over the built-in maps, procedural rooms and the generated office,
and when its buffers overflow."""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from office_map import office_map_text

from mjxbot import maps, world
from mjxbot.maps import rooms
from mjxbot.robot import models
from mjxbot.world import sonar

PEOPLEBOT = models.builtin(models.DEFAULT)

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
    march, loop = _casters(field.size)
    hits = 0
    for seed in seeds:
        grids, origins, headings = _rays(w, len(map_list), seed)
        a, b = np.asarray(march(field, grids, origins, headings)), np.asarray(
            loop(field, grids, origins, headings))
        assert a.tobytes() == b.tobytes(), f"{np.count_nonzero(a != b)} rays differ"
        hits += int(np.count_nonzero(np.isfinite(a)))
    return hits


def test_the_march_reads_the_loops_ranges_on_the_built_in_maps():
    hits = _compare([maps.load_map(name) for name in ("map1", "map2", "map3")], range(4))
    assert hits > 0.5 * 4 * ROBOTS * RAYS  # most rays end on a wall, not out of range


def test_the_march_reads_the_loops_ranges_in_procedural_rooms():
    _compare(rooms.rooms("random:6", 7), range(3))


def test_the_march_reads_the_loops_ranges_in_the_generated_office(tmp_path):
    path = tmp_path / "office50.map"
    path.write_text(office_map_text(seed=3))
    _compare([maps.load_map(str(path))], range(2))


def test_overflowing_buffers_and_lone_calls_read_the_same(monkeypatch):
    """Rays along the walls take 50 to 250 steps: with buffers far too small for them
    (a 64th, then 2 rays at a time) the march still ends every ray where the loop does;
    and unbatched, and under two vmaps, `cast` gives the loop's ranges too (marched,
    although these batches are small enough to loop)."""
    monkeypatch.setattr(sonar, "MARCH_MIN_RAYS", 0)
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
    per_ray = [jnp.broadcast_to(a, (n, *a.shape)) for a in grid]
    ray = sonar._rays(*per_ray, origins, headings)
    tiny = jax.jit(lambda ray: sonar._march(field, 5.0, ray, first_steps=2,
                                             stages=((1 / 64, 3),), tail_share=0.0,
                                             tail_min=2, unroll=3))
    assert np.asarray(tiny(ray)).tobytes() == ref.tobytes()
    steps = np.asarray(jax.jit(lambda ray: jax.lax.while_loop(
        lambda s: jnp.any(sonar._live(s)), lambda s: sonar._step(field, 5.0, ray, s),
        sonar._start(ray, 5.0)).n)(ray))
    assert np.median(steps) > 40  # long rays indeed: the buffers overflowed
    lone = jax.jit(sonar.cast, static_argnums=4)(field, grid, origins, headings, 5.0)
    assert np.asarray(lone).tobytes() == ref.tobytes()
    twice = jax.jit(jax.vmap(jax.vmap(lambda o, h: sonar.cast(field, grid, o, h, 5.0))))(
        origins.reshape(4, 8, 8, 2), headings.reshape(4, 8, 8))
    assert np.asarray(twice).reshape(-1).tobytes() == ref.tobytes()


@pytest.mark.parametrize("max_range", [0.3, 5.0])
def test_the_march_stops_at_the_range_as_the_loop_does(max_range):
    w = world.build([maps.load_map("map3")], PEOPLEBOT)
    field = jnp.asarray(w.field)
    grids, origins, headings = _rays(w, 1, 5)

    def run(f):
        return np.asarray(jax.jit(jax.vmap(lambda g, o, h: f(field, g, o, h, max_range)))(
            grids, origins, headings))

    a, b = run(sonar.cast), run(sonar.cast_loop)
    assert a.tobytes() == b.tobytes()
    assert np.all(np.isinf(a) | (a < max_range))
