"""MobileSim's sonar ("ranger") for a robot's ring, cast as Stage's ray tracer walks its grid.

One ray per transducer along its axis, from its mounting point (the robot's own body is
not seen). The range is the length of Stage's walk to where it enters the first occupied
20 mm cell (`raytrace`); then, as MobileSim: at least the transducer's minimum (100 mm
for the Pioneers' rings), exactly its maximum when nothing is hit within it (5000 mm),
uniform noise (0.5 mm peak to peak), and ARIA's rounding to whole mm (``floor(mm +
0.49)``). A transducer whose view Stage gives a field of 0 (the PowerBot's dummies) reads
its maximum without a ray; one that ARIA lists but MobileSim does not simulate (the
PeopleBot's 24-31) keeps ARIA's initial 5000 mm.

Stage's walk moves a ray going down 1e-5 m lower at each node it leaves through its
bottom edge, enough for a ray that passes within hundredths of a mm of an occupied cell's
corner to end in it: the PowerBot's sonar 28 at (11341 mm, 3327 mm, -176 deg) in the
held-out office leaves 6 bottom edges, enters a diagonal wall's cell 0.06 mm lower and
reads 1001 mm in MobileSim, where the ray's own line passes that cell and reads 1062 mm.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from mjxbot import units
from mjxbot.maps.raster import FieldGrid
from mjxbot.robot.model import UNREPORTED_MM, RobotModel
from mjxbot.world import raytrace

# How a batch's rays are walked (`raytrace.Schedule`): in the built-in maps a sonar ray
# crosses 8 nodes on average; 38 % are left after 8, 8 % after 14, 1 % after 24.
SCHEDULE = raytrace.Schedule(first_steps=8, stages=((1 / 2, 6), (1 / 8, 12)),
                             tail_share=1 / 64)


def robot_points(points_mm, pose):
    """World positions (N, 2) (m) of points given in the robot's frame (mm), for a robot
    at ``pose`` (x m, y m, heading rad)."""
    local = units.mm_to_m(jnp.asarray(np.asarray(points_mm, np.float32).reshape(-1, 2)))
    x, y, th = pose[0], pose[1], pose[2]
    c, s = jnp.cos(th), jnp.sin(th)
    return jnp.stack([x + c * local[:, 0] - s * local[:, 1],
                      y + s * local[:, 0] + c * local[:, 1]], axis=1)


def _cast_ring(robot: RobotModel) -> list[int]:
    """The ring's transducers that cast a ray and that ARIA's table lists."""
    return [i for i, t in enumerate(robot.ring[: len(robot.sonar)]) if t.cast]


def transducer_poses(pose, robot: RobotModel):
    """World position (K, 2) and heading (K,) of the transducers that cast rays (SI)."""
    table = np.array([(robot.ring[i].x_mm, robot.ring[i].y_mm, robot.ring[i].th_deg)
                      for i in _cast_ring(robot)], np.float32).reshape(-1, 3)
    headings = jnp.asarray(table[:, 2])
    return robot_points(table[:, :2], pose), pose[2] + units.deg_to_rad(headings)


def cast(field, grid: FieldGrid, origins, headings, max_range: float):
    """Distance (m) along each ray (R,) to where Stage's walk enters the first occupied
    cell (`raytrace`); inf when it enters none within ``max_range``, leaves the grid or
    starts outside Stage's. ``field`` is the flat node levels of all maps (`World.field`).
    Under `jax.vmap`, the rays of the whole batch are walked together (`SCHEDULE`); the
    ranges are `cast_loop`'s."""
    return raytrace.cast(field, grid, origins, headings, max_range, SCHEDULE)


def cast_loop(field, grid: FieldGrid, origins, headings, max_range: float):
    """`cast` as one loop of every ray side by side until the longest is done (vmapped:
    the batch's longest): the reference the walk is tested and timed against."""
    return raytrace.cast(field, grid, origins, headings, max_range, None)


def measure(field, grid: FieldGrid, pose, key: jax.Array, robot: RobotModel,
            noise_mm: float | None = None) -> jnp.ndarray:
    """Every range of ARIA's sonar table (N,) in whole mm, for a robot at ``pose`` (SI):
    MobileSim's rays for the transducers that cast one (``noise_mm`` replaces their noise
    where given), a Stage field of view of 0 at its maximum, a transducer MobileSim does
    not simulate at ARIA's initial 5000 mm."""
    n = len(robot.sonar)
    casting = _cast_ring(robot)
    fixed = [i for i in range(min(n, len(robot.ring))) if not robot.ring[i].cast]
    parts = []
    if casting:
        ring = [robot.ring[i] for i in casting]
        origins, headings = transducer_poses(pose, robot)
        max_mm = np.array([t.max_mm for t in ring], np.float32)
        hit_m = cast(field, grid, origins, headings, units.mm_to_m(float(max_mm.max())))
        no_echo = ~jnp.isfinite(hit_m)
        if np.ptp(max_mm) > 0:  # a shorter view than the longest: beyond it, no echo
            no_echo = no_echo | (units.m_to_mm(hit_m) >= max_mm)
        ranges = jnp.maximum(units.m_to_mm(jnp.where(no_echo, 0.0, hit_m)),
                             _constant([t.min_mm for t in ring]))
        noise = (np.array([t.noise_mm for t in ring], np.float32) if noise_mm is None
                 else np.full(len(ring), noise_mm, np.float32))
        if noise.any():
            ranges = ranges + _constant(noise) * jax.random.uniform(
                key, ranges.shape, minval=-0.5, maxval=0.5)
        parts.append(jnp.where(no_echo, _constant(max_mm), jnp.floor(ranges + 0.49)))
    if fixed:
        parts.append(jnp.asarray(np.array([robot.ring[i].max_mm for i in fixed], np.float32)))
    parts.append(jnp.full(max(0, n - len(casting) - len(fixed)), UNREPORTED_MM, jnp.float32))
    # Where each of ARIA's readings comes from: a ray, a fixed reading or ARIA's initial.
    source = np.full(n, len(casting) + len(fixed), np.int32)
    source[casting] = np.arange(len(casting))
    source[fixed] = len(casting) + np.arange(len(fixed))
    unreported = [i for i in range(n) if i not in casting and i not in fixed]
    source[unreported] = len(casting) + len(fixed) + np.arange(len(unreported))
    readings = jnp.concatenate(parts).astype(jnp.float32)
    if np.array_equal(source, np.arange(n)):
        return readings
    return readings[jnp.asarray(source)]


def _constant(values) -> jnp.ndarray:
    """Per-transducer values as a float32 constant, a scalar where they all agree."""
    values = np.asarray(values, np.float32)
    if values.size and np.all(values == values[0]):
        return jnp.float32(values[0])
    return jnp.asarray(values)
