"""What lies around a robot (JAX, per robot): the solids and surfaces near a pose, the
nearest solids and the robot's separation and clearance from them, the true distances of
its sides, and whether it has left its map."""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from mjxbot import units
from mjxbot.robot.model import RobotModel
from mjxbot.world import planar, sonar
from mjxbot.world.batch import Scenario, World
from mjxbot.world.geometry import INDEX_CELL_M, REACH_M

# Solids given the exact tests each cycle (the nearest to the robot): a robot touches few;
# a crowded cell lists hundreds.
NEAREST_SOLIDS = 32
# Beyond the map's bounds by this much, a robot has left the map (counted, no failure).
LEFT_MAP_MARGIN_M = 1.0


def index_row(scn: Scenario, x, y):
    """The row of the index tables for a robot at (x, y) m (JAX)."""
    cell = jnp.floor((jnp.stack([x, y]) - scn.index_origin) / INDEX_CELL_M).astype(jnp.int32)
    cell = jnp.clip(cell, 0, scn.index_shape - 1)
    return scn.index_offset + cell[0] * scn.index_shape[1] + cell[1]



class Surroundings(NamedTuple):
    """The solids and surfaces near a robot (from its map's index)."""

    lo: jnp.ndarray  # (Ks, 2) solid boxes
    hi: jnp.ndarray
    solid: jnp.ndarray  # (Ks,) bool: a real solid, not padding
    a: jnp.ndarray  # (Kf, 2) surface segments
    b: jnp.ndarray
    radius: jnp.ndarray  # (Kf,)
    surface: jnp.ndarray  # (Kf,) bool


def surroundings(w: World, scn: Scenario, x, y) -> Surroundings:
    row = index_row(scn, x, y)
    solids, surfaces = w.solid_index[row], w.surface_index[row]
    s, f = jnp.maximum(solids, 0), jnp.maximum(surfaces, 0)
    return Surroundings(w.solids.lo[s], w.solids.hi[s], solids >= 0,
                        w.surfaces.a[f], w.surfaces.b[f], w.surfaces.radius[f], surfaces >= 0)


def nearest_solids(near: Surroundings, pose, robot: RobotModel
                   ) -> tuple[Surroundings, jnp.ndarray]:
    """The `NEAREST_SOLIDS` solids nearest the robot's centre at ``pose`` (box distance),
    which get the exact tests; and whether more than that many lie within the robot's
    radius, so that one it touches may have been left out (counted as an overflow)."""
    if near.lo.shape[0] <= NEAREST_SOLIDS:
        return near, jnp.bool_(False)
    gap = jnp.maximum(jnp.maximum(near.lo - pose[:2], pose[:2] - near.hi), 0.0)
    d = jnp.where(near.solid, jnp.hypot(gap[:, 0], gap[:, 1]), jnp.inf)
    _, pick = jax.lax.top_k(-d, NEAREST_SOLIDS)
    crowded = jnp.sum(d <= robot.turning_radius_m()) > NEAREST_SOLIDS
    return near._replace(lo=near.lo[pick], hi=near.hi[pick], solid=near.solid[pick]), crowded


def separations(near: Surroundings, pose, robot: RobotModel):
    """The separating-axis separation (m) of the robot at ``pose`` and each nearby solid
    (`planar.polygon_box_separation`; inf where there is none)."""
    outline = planar.transform(jnp.asarray(robot.footprint_m(), jnp.float32), *pose)
    return jnp.where(near.solid,
                     planar.footprint_box_separations(outline, near.lo, near.hi), jnp.inf)


def clearance_mm(near: Surroundings, pose, seps, robot: RobotModel):
    """The gap (mm) between the robot at ``pose`` and the nearest solid (negative: the
    depth of an overlap), exact for the two solids whose separations ``seps`` are least;
    gaps beyond the solids' reach (`REACH_M`) read as that reach."""
    outline = planar.transform(jnp.asarray(robot.footprint_m(), jnp.float32), *pose)
    _, two = jax.lax.top_k(-seps, min(2, seps.shape[0]))
    exact = planar.footprint_box_gaps(outline, near.lo[two], near.hi[two])
    gap = jnp.min(jnp.where(jnp.isfinite(seps[two]), exact, jnp.inf))
    return units.m_to_mm(jnp.minimum(gap, REACH_M))


def true_distances(near: Surroundings, pose, robot: RobotModel):
    """The distances (mm) from the robot's sides at ``pose`` (its side transducers,
    `RobotModel.side_point_mm`) to the nearest of the map's lines and points: what the
    metrics call true distances."""
    origins = sonar.robot_points((robot.side_point_mm(0), robot.side_point_mm(1)), pose)

    def side_mm(index):
        d = jax.vmap(planar.point_segment_distance, in_axes=(None, 0, 0))(
            origins[index], near.a, near.b)
        d = jnp.maximum(d - near.radius, 0.0)
        return units.m_to_mm(jnp.min(jnp.where(near.surface, d, jnp.inf)))

    return side_mm(0), side_mm(1)


def ground_truth(near: Surroundings, pose, robot: RobotModel):
    """What the metrics measure from a true pose: the true distances (mm) of both sides
    and the clearance (mm)."""
    left, right = true_distances(near, pose, robot)
    solids, _ = nearest_solids(near, pose, robot)
    return left, right, clearance_mm(solids, pose, separations(solids, pose, robot), robot)


def outside_map(pose, bounds):
    """Whether the robot's centre is beyond the map's bounds (by the margin): a metric, as
    MobileSim lets a robot drive on past its map into an empty world."""
    x, y, m = pose[0], pose[1], LEFT_MAP_MARGIN_M
    return (x < bounds[0] - m) | (y < bounds[1] - m) | (x > bounds[2] + m) | (y > bounds[3] + m)

