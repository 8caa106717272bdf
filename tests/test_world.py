"""A map's world: solids from Stage's cells, the index of what is near each place, free
space for starts, maps shifted on the grid, and batches of maps of different sizes."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjxbot import maps, world
from mjxbot.errors import InputError
from mjxbot.robot import models

PEOPLEBOT = models.builtin(models.DEFAULT)


@pytest.fixture(scope="module")
def map3():
    return maps.load_map("map3")


def test_solids_are_exactly_the_occupied_cells(map3):
    g = world.map_geometry(map3, PEOPLEBOT)
    covered = np.zeros_like(g.grid.occupied)
    res, (i0, j0) = g.grid.res, g.grid.origin
    for lo, hi in zip(g.solids.lo, g.solids.hi):
        a = np.rint(lo / res).astype(int) - (i0, j0)
        b = np.rint(hi / res).astype(int) - (i0, j0)
        assert not covered[a[0]:b[0], a[1]:b[1]].any()  # no two solids share a cell
        covered[a[0]:b[0], a[1]:b[1]] = True
    np.testing.assert_array_equal(covered, g.grid.occupied)
    # Axis-aligned walls are one solid each; the angled ones are staircases of runs.
    assert len(world.map_geometry(maps.load_map("map1"), PEOPLEBOT).solids.lo) == 8
    assert len(g.solids.lo) > 100


def test_the_index_lists_every_solid_and_surface_within_reach(map3):
    g = world.map_geometry(map3, PEOPLEBOT)
    rng = np.random.default_rng(1)
    nx, ny = g.index.shape
    for _ in range(200):
        p = g.index.origin + rng.uniform(0, 1, 2) * np.array([nx, ny]) * world.INDEX_CELL_M
        cell = np.floor((p - g.index.origin) / world.INDEX_CELL_M).astype(int)
        row = cell[0] * ny + cell[1]
        listed = set(g.index.solids[row][g.index.solids[row] >= 0].tolist())
        gap = np.hypot(*np.maximum(0, np.maximum(g.solids.lo - p, p - g.solids.hi)).T)
        near = set(np.flatnonzero(gap <= PEOPLEBOT.turning_radius_m() + world.REACH_M).tolist())
        assert near <= listed
        listed = set(g.index.surfaces[row][g.index.surfaces[row] >= 0].tolist())
        seg = np.stack([g.surfaces.a, g.surfaces.b], 1)
        t = np.clip(((p - seg[:, 0]) * (seg[:, 1] - seg[:, 0])).sum(1)
                    / np.maximum(((seg[:, 1] - seg[:, 0]) ** 2).sum(1), 1e-12), 0, 1)
        d = np.linalg.norm(p - (seg[:, 0] + t[:, None] * (seg[:, 1] - seg[:, 0])), axis=1)
        assert set(np.flatnonzero(d <= world.SURFACE_REACH_M).tolist()) <= listed


def test_free_space_is_clear_and_reachable_from_the_start(map3):
    g = world.map_geometry(map3, PEOPLEBOT)
    assert len(g.free_mm) > 3000
    for x, y in g.free_mm[::97]:
        for th in (0.0, 90.0, 45.0):
            assert world.start_clearance_mm(map3, PEOPLEBOT, x, y, th) > 0
    inside_block = (4900, 4000)  # the middle of map3's turned obstacle
    assert np.hypot(*(g.free_mm - inside_block).T).min() > 500


def test_a_map_without_room_to_turn_is_refused(tmp_path):
    path = tmp_path / "tight.mjxmap"
    path.write_text("mjxbot-map 1\nname: tight\nstart: 300 300 0\nwall: 0 0 600 0\n"
                    "wall: 600 0 600 600\nwall: 600 600 0 600\nwall: 0 600 0 0\n")
    m = maps.load_map(path)
    with pytest.raises(InputError, match="no room to turn") as info:
        world.map_geometry(m, PEOPLEBOT)
    assert info.value.line == 3  # the start's line


def test_a_shifted_map_is_the_same_room_on_other_cells():
    m = maps.load_map("map1")
    moved = maps.shifted(m, 7.0, 13.0)
    np.testing.assert_allclose(moved.walls_mm - m.walls_mm, np.tile([7.0, 13.0], 2)[None]
                               .repeat(len(m.walls_mm), 0))
    a, b = world.map_geometry(m, PEOPLEBOT), world.map_geometry(moved, PEOPLEBOT)
    assert a.grid.occupied.sum() == b.grid.occupied.sum()
    assert moved.name != m.name


def test_maps_of_different_sizes_batch_without_padding_to_the_largest():
    big = maps.parse_mjxmap("mjxbot-map 1\nname: hall\nstart: 2000 2000 0\n"
                            "wall: 0 0 40000 0\nwall: 40000 0 40000 30000\n"
                            "wall: 40000 30000 0 30000\nwall: 0 30000 0 0\n", "hall.mjxmap")
    small = maps.load_map("map1")
    w = world.build([small, big], PEOPLEBOT)
    sizes = [world.map_geometry(m, PEOPLEBOT).field.size for m in (small, big)]
    assert w.field.size == sum(sizes)  # laid end to end, not padded to the largest
    assert w.scenarios.grid.offset.tolist() == [0, sizes[0]]
    # Each map keeps its own results in a mixed batch.
    scn = jax.tree.map(lambda a: jnp.asarray(a)[0], w.scenarios)
    near = world.surroundings(jax.tree.map(jnp.asarray, w), scn, 0.3, 4.0)
    assert int(near.solid.sum()) == 1  # map1's left wall only


def test_memory_per_map_is_stated():
    """The bytes `mjxbot maps` states for a map are those its batch's world holds for it."""
    m = maps.load_map("map1")
    g = world.map_geometry(m, PEOPLEBOT)
    w = world.build([m], PEOPLEBOT)
    held = sum(np.asarray(a).nbytes for a in (w.field, *w.solids, *w.surfaces,
                                              w.solid_index, w.surface_index))
    info = world.summary(m, g)
    assert info["bytes"] == g.nbytes == held
    assert info["field_bytes"] == w.field.nbytes
    assert info["index_bytes"] == w.solid_index.nbytes + w.surface_index.nbytes


def test_a_map_too_large_for_memory_is_refused_in_one_line(tmp_path):
    path = tmp_path / "huge.mjxmap"
    path.write_text("mjxbot-map 1\nname: huge\nstart: 1000 1000 0\n"
                    "wall: 0 0 250000 0\nwall: 0 0 0 250000\n")  # 250 m x 250 m
    with pytest.raises(InputError) as err:
        world.map_geometry(maps.load_map(str(path)), PEOPLEBOT)
    assert "million cells, more than 110 million" in str(err.value)
    assert str(err.value).startswith(str(path)) and "\n" not in str(err.value)


def test_more_solids_in_reach_than_the_exact_tests_take_is_an_overflow():
    """The exact tests take the `NEAREST_SOLIDS` nearest solids; more than that within the
    robot's reach is flagged (one left out could touch it), more beyond it is not."""
    n = world.NEAREST_SOLIDS + 8
    angle = np.linspace(0.0, 2 * np.pi, n, endpoint=False)

    def crowded(ring_m):
        centres = ring_m * np.stack([np.cos(angle), np.sin(angle)], axis=1)
        lo = jnp.asarray(centres - 0.005, jnp.float32)
        near = world.Surroundings(lo, lo + 0.01, jnp.ones(n, bool), jnp.zeros((1, 2)),
                                  jnp.zeros((1, 2)), jnp.zeros(1), jnp.zeros(1, bool))
        picked, flag = world.nearest_solids(near, jnp.zeros(3), PEOPLEBOT)
        assert picked.lo.shape == (world.NEAREST_SOLIDS, 2)
        return bool(flag)

    reach = PEOPLEBOT.turning_radius_m()
    assert crowded(0.9 * reach) and not crowded(reach + 0.1)
