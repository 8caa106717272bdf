"""The world of a batch: maps laid end to end in the flat arrays (SI) that a jitted
rollout takes as input.

`build` lays the maps of a batch end to end (`World`), so maps of very different sizes
batch together without padding each to the largest; a robot's `Scenario` says where its
map's part of each array lies (its grid's: a `raster.FieldGrid`, which the sonar and
the laser cast through); `one_map` is the world of a single map; `sample_start` draws a
start pose from a map's free space.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from mjxbot import units
from mjxbot.maps import MAX_STARTS, Map, raster
from mjxbot.robot.model import RobotModel
from mjxbot.world.geometry import MapGeometry, Solids, Surfaces, map_geometry

MAX_FREE_POINTS = 4096  # free-space points a scenario carries
START_MODES = ("free", "map")


class Scenario(NamedTuple):
    """One map's small per-map arrays (stacked with a leading map axis in `World`)."""

    grid: raster.FieldGrid  # where its grid lies in `World.field`
    index_origin: jnp.ndarray  # (2,) m
    index_shape: jnp.ndarray  # (2,) int32
    index_offset: jnp.ndarray  # int32: its first row in the index tables
    solid_offset: jnp.ndarray  # int32: its first solid in `World.solids`
    surface_offset: jnp.ndarray  # int32
    starts: jnp.ndarray  # (S, 3) x m, y m, heading rad
    n_starts: jnp.ndarray  # int32
    free_points: jnp.ndarray  # (P, 2) m
    n_free: jnp.ndarray  # int32
    free_cell: jnp.ndarray  # m
    bounds: jnp.ndarray  # (4,) x_min, y_min, x_max, y_max, m


class World(NamedTuple):
    """The maps of a batch, their big arrays laid end to end."""

    scenarios: Scenario  # leading axis: maps
    field: jnp.ndarray  # (cells,) uint8, all maps' node levels (`raster.node_levels`)
    solids: Solids  # all maps' solids
    surfaces: Surfaces
    solid_index: jnp.ndarray  # (rows, Ks) int32, global solid indices, -1 none
    surface_index: jnp.ndarray  # (rows, Kf) int32


def _scenario(m: Map, g: MapGeometry, offsets: tuple[int, int, int, int]) -> Scenario:
    field_offset, index_offset, solid_offset, surface_offset = offsets
    starts = np.zeros((MAX_STARTS, 3), np.float32)
    chosen = m.starts[:MAX_STARTS]
    starts[: len(chosen), :2] = units.mm_to_m(chosen[:, :2])
    starts[: len(chosen), 2] = units.deg_to_rad(chosen[:, 2])
    free = units.mm_to_m(g.free_mm)
    if len(free) > MAX_FREE_POINTS:
        pick = np.random.default_rng(0).choice(len(free), MAX_FREE_POINTS, replace=False)
        free = free[np.sort(pick)]
    points = np.zeros((MAX_FREE_POINTS, 2), np.float32)
    points[: len(free)] = free
    x0, y0, x1, y1 = (units.mm_to_m(v) for v in m.bounds_mm)
    return Scenario(
        grid=raster.FieldGrid(np.int32(field_offset), np.array(g.field.shape, np.int32),
                              np.array(g.grid.origin, np.int32), np.float32(g.grid.half)),
        index_origin=g.index.origin, index_shape=np.array(g.index.shape, np.int32),
        index_offset=np.int32(index_offset), solid_offset=np.int32(solid_offset),
        surface_offset=np.int32(surface_offset),
        starts=starts, n_starts=np.int32(len(chosen)), free_points=points,
        n_free=np.int32(len(free)), free_cell=np.float32(g.free_cell_m),
        bounds=np.array([x0, y0, x1, y1], np.float32))


def _pad_columns(table: np.ndarray, width: int) -> np.ndarray:
    out = np.full((len(table), width), -1, np.int32)
    out[:, : table.shape[1]] = table
    return out


def build(maps: list[Map], robot: RobotModel) -> World:
    """The batch's world (NumPy arrays) for ``robot``, maps in the given order."""
    geometries = [map_geometry(m, robot) for m in maps]
    offsets = np.zeros((len(maps), 4), np.int64)
    for k, g in enumerate(geometries[:-1]):
        offsets[k + 1] = offsets[k] + (g.field.size, len(g.index.solids),
                                       len(g.solids.lo), len(g.surfaces.a))
    scenarios = [_scenario(m, g, tuple(int(v) for v in o))
                 for m, g, o in zip(maps, geometries, offsets)]
    ks = max(g.index.solids.shape[1] for g in geometries)
    kf = max(g.index.surfaces.shape[1] for g in geometries)

    def shifted(table, offset):
        return np.where(table >= 0, table + offset, -1).astype(np.int32)

    def laid_end_to_end(parts):
        # An empty world (no line or point in any map) keeps one row that no index lists,
        # so that the lookups of its (padding) entries have a row to read.
        whole = np.concatenate(parts)
        return whole if len(whole) else np.zeros((1, *whole.shape[1:]), whole.dtype)

    return World(
        scenarios=jax.tree.map(lambda *xs: np.stack(xs), *scenarios),
        field=np.concatenate([g.field.ravel() for g in geometries]),
        solids=Solids(*(laid_end_to_end([getattr(g.solids, name) for g in geometries])
                        for name in Solids._fields)),
        surfaces=Surfaces(*(laid_end_to_end([getattr(g.surfaces, name) for g in geometries])
                            for name in Surfaces._fields)),
        solid_index=np.concatenate([_pad_columns(shifted(g.index.solids, o[2]), ks)
                                    for g, o in zip(geometries, offsets)]),
        surface_index=np.concatenate([_pad_columns(shifted(g.index.surfaces, o[3]), kf)
                                      for g, o in zip(geometries, offsets)]))


def scenario(w: World, map_index) -> Scenario:
    """The scenario of map ``map_index`` of the world (an array of indices: one per robot)."""
    return jax.tree.map(lambda a: a[map_index], w.scenarios)


def one_map(m: Map, robot: RobotModel) -> tuple[World, Scenario]:
    """The world of one map for ``robot``, as JAX arrays, and that map's scenario."""
    w = jax.tree.map(jnp.asarray, build([m], robot))
    return w, scenario(w, 0)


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

