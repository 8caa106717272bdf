"""The world of a batch: maps as the arrays a jitted rollout reads, and what a robot
senses and touches in them.

- `geometry`: per map (NumPy, built once): Stage's grid as its quadtree, the solids
  and surfaces, the coarse index over them, the free space; `load_maps` checks maps;
- `batch`: the maps of a batch laid end to end (`World`) and each robot's view of its map
  (`Scenario`);
- `planar`: plane geometry of the footprint, boxes and segments (JAX);
- `raytrace`: Stage's ray tracer through that grid (JAX);
- `sonar`: MobileSim's sonar rays (JAX);
- `laser`: MobileSim's laser as ARIA gives it (JAX);
- `queries`: what lies around a robot: nearby solids, clearance, true distances (JAX).
"""

from mjxbot.world.batch import (
    START_MODES,
    Scenario,
    World,
    build,
    one_map,
    sample_start,
    scenario,
)
from mjxbot.world.geometry import (
    INDEX_CELL_M,
    REACH_M,
    SURFACE_REACH_M,
    MapGeometry,
    Solids,
    Surfaces,
    load_maps,
    map_geometry,
    solids_and_surfaces,
    start_clearance_mm,
    summary,
)
from mjxbot.world.queries import (
    LEFT_MAP_MARGIN_M,
    NEAREST_SOLIDS,
    Surroundings,
    clearance_mm,
    ground_truth,
    index_row,
    nearest_solids,
    outside_map,
    separations,
    surroundings,
    true_distances,
)

__all__ = ["INDEX_CELL_M", "LEFT_MAP_MARGIN_M", "NEAREST_SOLIDS", "REACH_M", "START_MODES",
           "SURFACE_REACH_M",
           "MapGeometry", "Scenario", "Solids", "Surfaces", "Surroundings", "World",
           "build", "clearance_mm", "ground_truth", "index_row", "load_maps",
           "map_geometry", "nearest_solids", "one_map", "outside_map", "sample_start",
           "scenario", "separations", "solids_and_surfaces", "start_clearance_mm",
           "summary", "surroundings", "true_distances"]
