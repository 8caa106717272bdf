"""Stage's grid: which cells a map's lines and points occupy, the distance field, and the
sonar's rays through it."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjxbot.maps import raster
from mjxbot.world import sonar

HALF = 20.48  # Stage's grid for a 10 m room: 20 mm x 2^11 across


def cells(x1, y1, x2, y2):
    return raster.line_cells(x1, y1, x2, y2, HALF)


def test_axis_aligned_lines_mark_the_cells_they_start_in_by_direction():
    """Stage walks a line from its first point; the cell of its last point is not marked,
    and leftward or downward lines step a millimetre past each cell."""
    assert [i for i, _ in cells(1.0, 0.5, 3.0, 0.5)] == list(range(50, 150))
    assert [i for i, _ in cells(3.0, 0.5, 1.0, 0.5)] == list(range(150, 50, -1))
    assert {j for _, j in cells(1.0, 0.5, 3.0, 0.5)} == {25}
    assert [j for _, j in cells(0.5, 1.0, 0.5, 3.0)] == list(range(50, 150))


def test_short_lines_mark_nothing_and_points_one_cell():
    assert cells(1.0, 1.0, 1.015, 1.01) == []
    assert cells(1.0, 1.0, 1.0, 1.0) == []
    got = raster.point_cells(np.array([[1.0, 1.0], [1.019, 1.0], [-0.001, 0.0],
                                       [40.0, 0.0]]), HALF)
    assert got.tolist() == [[50, 50], [50, 50], [-1, 0]]  # the last is outside the grid


def test_oblique_lines_are_connected_staircases_from_start_to_end():
    walk = np.array(cells(0.0, 0.0, 2.0, 0.7))
    steps = np.abs(np.diff(walk, axis=0))
    assert (steps.max(axis=1) == 1).all()  # every cell touches the last, maybe diagonally
    assert walk[0].tolist() == [0, 0] and walk[-1].tolist() in ([99, 34], [99, 35])


def test_the_world_half_size_is_stages():
    assert raster.world_half_size((0.0, 0.0, 10.0, 8.0)) == pytest.approx(HALF)
    assert raster.world_half_size((0.0, 0.0, 30.0, 15.0)) == pytest.approx(40.96)
    # A line that leaves Stage's grid stops there.
    assert len(raster.line_cells(HALF - 0.1, 0.0, HALF + 5.0, 0.0, HALF)) == 5


def test_distance_field_is_the_chebyshev_distance_to_the_nearest_occupied_cell():
    rng = np.random.default_rng(0)
    occupied = rng.random((40, 30)) < 0.01
    field = raster.distance_field(occupied, cap=12)
    ii, jj = np.nonzero(occupied)
    grid = np.stack(np.meshgrid(np.arange(40), np.arange(30), indexing="ij"), -1)
    brute = np.abs(grid[:, :, None, :] - np.stack([ii, jj], -1)[None, None]).max(-1).min(-1)
    np.testing.assert_array_equal(field, np.minimum(brute, 12))


def test_sonar_reads_the_cell_boundary_short_from_one_side_exact_from_the_other():
    """A wall along y = 2 m occupies the cells [2.00, 2.02): seen from below, a ray ends
    at 2.00 (the true distance); a wall along y = 1 m seen from above ends at 1.02, 20 mm
    short, as MobileSim reads walls from their +y side."""
    grid = raster.rasterize(np.array([[0.0, 1.0, 4.0, 1.0], [4.0, 2.0, 0.0, 2.0]]),
                            np.zeros((0, 2)), (0.0, 1.0, 4.0, 2.0))
    field = raster.node_levels(grid)
    info = raster.FieldGrid(jnp.int32(0), jnp.array(field.shape, jnp.int32),
                            jnp.array(grid.origin, jnp.int32))
    origins = jnp.array([[2.0, 1.5], [2.0, 1.5], [1.03, 1.5], [2.0, 1.5]], jnp.float32)
    headings = jnp.array([np.pi / 2, -np.pi / 2, -np.pi / 2, 0.0], jnp.float32)
    hit = np.asarray(jax.jit(sonar.cast, static_argnums=4)(
        jnp.asarray(field.ravel()), info, origins, headings, 5.0))
    np.testing.assert_allclose(hit[:3], [0.5, 0.48, 0.48], atol=1e-5)
    assert np.isinf(hit[3])  # along the corridor: out of the grid, no echo
