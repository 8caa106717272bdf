"""Plane geometry of walls and the robot, in metres, for one robot at a time.

A wall is the map's line segment thickened to a rectangle: ``half_thickness`` to either
side and square caps of the same size past each end (so walls meeting at a corner close
it). The physics uses the same rectangles as box geoms, and the sonar rays hit them.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

_EPS = 1e-9


class Walls(NamedTuple):
    """A padded set of wall segments; rows with ``mask`` False are padding."""

    segments: jnp.ndarray  # (W, 4) x1, y1, x2, y2 in m
    mask: jnp.ndarray  # (W,) bool


class WallBoxes(NamedTuple):
    """Wall rectangles: centre, unit direction along the segment, half extents."""

    centre: jnp.ndarray  # (W, 2)
    direction: jnp.ndarray  # (W, 2)
    half_length: jnp.ndarray  # (W,) along the segment, caps included
    half_width: jnp.ndarray  # (W,)


def wall_boxes(walls: Walls, half_thickness: float) -> WallBoxes:
    a, b = walls.segments[..., :2], walls.segments[..., 2:]
    delta = b - a
    length = jnp.linalg.norm(delta, axis=-1)
    # A zero-length wall (an ARIA DATA point) is a square, aligned with x.
    direction = jnp.where(length[..., None] > _EPS,
                          delta / jnp.maximum(length, _EPS)[..., None],
                          jnp.array([1.0, 0.0], delta.dtype))
    half_width = jnp.full_like(length, half_thickness)
    return WallBoxes((a + b) / 2.0, direction, length / 2.0 + half_thickness, half_width)


def _to_box_frame(point, box_centre, box_direction):
    rel = point - box_centre
    u, n = box_direction, jnp.array([-box_direction[1], box_direction[0]])
    return jnp.array([rel @ u, rel @ n])


def ray_box_distance(origin, direction, box_centre, box_direction, half_length,
                     half_width):
    """Distance along a unit ray to a rectangle (inf on a miss, 0 from inside)."""
    o = _to_box_frame(origin, box_centre, box_direction)
    d = jnp.array([direction @ box_direction,
                   direction @ jnp.array([-box_direction[1], box_direction[0]])])
    half = jnp.array([half_length, half_width])
    parallel = jnp.abs(d) < _EPS
    safe_d = jnp.where(parallel, 1.0, d)
    t1, t2 = (-half - o) / safe_d, (half - o) / safe_d
    t_near = jnp.where(parallel, -jnp.inf, jnp.minimum(t1, t2))
    t_far = jnp.where(parallel, jnp.inf, jnp.maximum(t1, t2))
    outside_slab = parallel & (jnp.abs(o) > half)
    enter, leave = jnp.max(t_near), jnp.min(t_far)
    hit = ~jnp.any(outside_slab) & (leave >= jnp.maximum(enter, 0.0))
    return jnp.where(hit, jnp.maximum(enter, 0.0), jnp.inf)


def ray_cast(origin, direction, boxes: WallBoxes, mask):
    """Distance along a unit ray to the nearest wall (inf if none)."""
    dist = jax.vmap(ray_box_distance, in_axes=(None, None, 0, 0, 0, 0))(
        origin, direction, boxes.centre, boxes.direction, boxes.half_length,
        boxes.half_width)
    return jnp.min(jnp.where(mask, dist, jnp.inf))


def point_segment_distance(p, a, b):
    ab = b - a
    t = jnp.clip(((p - a) @ ab) / jnp.maximum(ab @ ab, _EPS), 0.0, 1.0)
    return jnp.linalg.norm(p - (a + t * ab))


def point_wall_distance(point, walls: Walls, half_thickness: float):
    """Distance from a point to the nearest wall's surface (inf with no walls)."""
    a, b = walls.segments[:, :2], walls.segments[:, 2:]
    dist = jax.vmap(point_segment_distance, in_axes=(None, 0, 0))(point, a, b)
    return jnp.min(jnp.where(walls.mask, dist - half_thickness, jnp.inf))


def polygon_segment_distance(polygon, a, b):
    """Signed distance between a convex polygon (ccw vertices) and a segment.

    Positive: the gap between them. Negative: the depth to which they overlap, by the
    separating-axis test over the polygon's edge normals and the segment's normal.
    """
    nxt = jnp.roll(polygon, -1, axis=0)
    edges = nxt - polygon
    gap = jnp.minimum(
        jnp.min(jax.vmap(point_segment_distance, in_axes=(0, 0, 0))(
            jnp.concatenate([jnp.broadcast_to(a, polygon.shape),
                             jnp.broadcast_to(b, polygon.shape)]),
            jnp.concatenate([polygon, polygon]), jnp.concatenate([nxt, nxt]))),
        jnp.min(jax.vmap(point_segment_distance, in_axes=(0, None, None))(polygon, a, b)))
    normals = jnp.stack([edges[:, 1], -edges[:, 0]], axis=1)  # outward for ccw
    seg = b - a
    normals = jnp.concatenate([normals, jnp.array([[-seg[1], seg[0]]])])
    normals = normals / jnp.maximum(jnp.linalg.norm(normals, axis=1, keepdims=True), _EPS)
    proj_poly = polygon @ normals.T  # (V, A)
    proj_seg = jnp.stack([a, b]) @ normals.T  # (2, A)
    separation = jnp.maximum(proj_seg.min(0) - proj_poly.max(0),
                             proj_poly.min(0) - proj_seg.max(0))
    best = jnp.max(separation)
    return jnp.where(best > 0.0, gap, best)


def footprint_clearances(outline, walls: Walls, half_thickness: float):
    """Signed distance from the robot to each wall's surface (inf for padding).

    ``outline`` is a stack of convex polygons (P, V, 2) whose union is the robot.
    """
    a, b = walls.segments[:, :2], walls.segments[:, 2:]
    per_polygon = jax.vmap(polygon_segment_distance, in_axes=(None, 0, 0))
    dist = jnp.min(jax.vmap(per_polygon, in_axes=(0, None, None))(outline, a, b), axis=0)
    return jnp.where(walls.mask, dist - half_thickness, jnp.inf)


def transform(points, x, y, th):
    """Robot-frame points (..., 2) to the world, for a robot at (x, y, th)."""
    c, s = jnp.cos(th), jnp.sin(th)
    rot = jnp.array([[c, -s], [s, c]])
    return points @ rot.T + jnp.array([x, y])
