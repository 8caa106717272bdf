"""MobileSim's sonar ("ranger") model for the PeopleBot ring.

One ray per transducer along its axis, cast from its mounting point; the range is clamped
to 100-5000 mm, exactly 5000 mm when nothing is hit, optionally perturbed by uniform noise
(MobileSim: +-0.25 mm) and rounded to whole mm. Transducers 24-31, listed by ARIA but not
simulated by MobileSim, read 5000 mm.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from mjxbot import geometry, units
from mjxbot import peoplebot as pb


def transducer_poses(x, y, th):
    """World position (N, 2) and heading (N,) of the simulated transducers (SI)."""
    table = jnp.asarray(pb.SONAR_TABLE[: pb.NUM_SIMULATED_SONARS], jnp.float32)
    positions = geometry.transform(units.mm_to_m(table[:, :2]), x, y, th)
    return positions, th + units.deg_to_rad(table[:, 2])


def measure(origins, headings, boxes: geometry.WallBoxes, mask, key: jax.Array,
            noise_mm: float = 0.0) -> jnp.ndarray:
    """All 32 sonar ranges in whole mm, from the transducers' world poses (SI)."""
    directions = jnp.stack([jnp.cos(headings), jnp.sin(headings)], axis=1)
    hit_m = jax.vmap(geometry.ray_cast, in_axes=(0, 0, None, None))(
        origins, directions, boxes, mask)
    hit_mm = units.m_to_mm(hit_m)
    no_echo = hit_mm > pb.SONAR_MAX_RANGE_MM
    ranges = jnp.maximum(hit_mm, pb.SONAR_MIN_RANGE_MM)
    if noise_mm:
        ranges = ranges + noise_mm * jax.random.uniform(
            key, ranges.shape, minval=-0.5, maxval=0.5)
    ranges = jnp.where(no_echo, pb.SONAR_MAX_RANGE_MM, jnp.floor(ranges + 0.5))
    unsimulated = jnp.full(pb.NUM_SONARS - pb.NUM_SIMULATED_SONARS, pb.SONAR_MAX_RANGE_MM)
    return jnp.concatenate([ranges, unsimulated]).astype(jnp.float32)
