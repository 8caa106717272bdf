"""Plane geometry of the robot and the world's boxes and segments, in metres (JAX).

The robot's collision shape is a union of convex polygons (its footprint); the world's
solids are axis-aligned boxes (`mjxbot.world.Solids`), its surfaces line segments.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

_EPS = 1e-9


def transform(points, x, y, th):
    """Robot-frame points (..., 2) to the world, for a robot at (x, y, th)."""
    c, s = jnp.cos(th), jnp.sin(th)
    rot = jnp.array([[c, -s], [s, c]])
    return points @ rot.T + jnp.array([x, y])


def point_segment_distance(p, a, b):
    """Distance from point ``p`` to the segment from ``a`` to ``b`` (a point if a == b)."""
    ab = b - a
    t = jnp.clip(((p - a) @ ab) / jnp.maximum(ab @ ab, _EPS), 0.0, 1.0)
    return jnp.linalg.norm(p - (a + t * ab))


def _point_box_distance(p, lo, hi):
    return jnp.linalg.norm(jnp.maximum(0.0, jnp.maximum(lo - p, p - hi)))


def _corners(lo, hi):
    return jnp.stack([lo, jnp.stack([hi[0], lo[1]]), hi, jnp.stack([lo[0], hi[1]])])


def _axes(polygon):
    nxt = jnp.roll(polygon, -1, axis=0)
    edges = nxt - polygon
    normals = jnp.stack([edges[:, 1], -edges[:, 0]], axis=1)  # outward for ccw
    normals = normals / jnp.maximum(jnp.linalg.norm(normals, axis=1, keepdims=True), _EPS)
    return jnp.concatenate([normals, jnp.eye(2, dtype=polygon.dtype)])


def polygon_box_separation(polygon, lo, hi):
    """The separating-axis separation of a convex polygon (V, 2, counter-clockwise) and
    the box [lo, hi]: positive, a lower bound of the gap between them (exact unless the
    nearest features are two corners); negative, minus the depth of their overlap."""
    axes = _axes(polygon)
    proj_poly, proj_box = polygon @ axes.T, _corners(lo, hi) @ axes.T
    return jnp.max(jnp.maximum(proj_box.min(0) - proj_poly.max(0),
                               proj_poly.min(0) - proj_box.max(0)))


def polygon_box_distance(polygon, lo, hi):
    """Signed distance between a convex polygon (V, 2, counter-clockwise) and the box
    [lo, hi]: the gap between them, or minus the depth to which they overlap (by the
    separating-axis test over the polygon's edge normals and the box's axes)."""
    nxt = jnp.roll(polygon, -1, axis=0)
    corners = _corners(lo, hi)
    best = polygon_box_separation(polygon, lo, hi)
    gap = jnp.minimum(
        jnp.min(jax.vmap(_point_box_distance, in_axes=(0, None, None))(polygon, lo, hi)),
        jnp.min(jax.vmap(jax.vmap(point_segment_distance, in_axes=(None, 0, 0)),
                         in_axes=(0, None, None))(corners, polygon, nxt)))
    return jnp.where(best > 0.0, gap, best)


def footprint_box_gaps(outline, lo, hi):
    """Signed distance from the robot (a stack (P, V, 2) of convex polygons whose union
    it is) to each box (N,)."""
    per_polygon = jax.vmap(polygon_box_distance, in_axes=(None, 0, 0))
    return jnp.min(jax.vmap(per_polygon, in_axes=(0, None, None))(outline, lo, hi), axis=0)


def footprint_box_separations(outline, lo, hi):
    """`polygon_box_separation` of the robot (a stack (P, V, 2) of convex polygons whose
    union it is) and each box (N,)."""
    per_polygon = jax.vmap(polygon_box_separation, in_axes=(None, 0, 0))
    return jnp.min(jax.vmap(per_polygon, in_axes=(0, None, None))(outline, lo, hi), axis=0)
