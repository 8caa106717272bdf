"""MobileSim's laser for a robot, cast as Stage's ray tracer walks its grid, and labelled as
ARIA's ``ArLaser`` gives it to a controller (JAX).

ARIA sets the laser up when it connects (`aria_scan`): from its laser type's defaults
(or the parameter file's) it sends MobileSim a start, an end and an increment, always
start < end, which also turns a model's ``reverse_scan`` off. Stage then casts
``samples = ceil(end - start) / increment + 1`` beams from the laser's centre (the
robot's rotation centre plus the laser's pose on it), ``fov / samples`` apart from
``-fov / 2``, and ARIA labels reading ``i`` ``start + i * increment``: the LMS200's 181
beams, 0.9945 deg apart, cover -90 .. +89.0 deg and are labelled -90 .. +90.

A beam's range is what Stage's tracer returns (`raytrace`: the length of its walk from
the laser's centre to where it enters the first occupied 20 mm cell; the robot's own body
is not seen), truncated to whole mm, at least the laser's minimum; a beam that enters
none within the laser's range reads that range (a miss). With noise (MobileSim's
default), each beam's bearing is off by a fresh uniform error of ``angle_error_rad`` peak
to peak, and a hit's range by a uniform ``noise_mm`` peak to peak, before the truncation.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from mjxbot import units
from mjxbot.maps.raster import RES_M, FieldGrid
from mjxbot.robot.model import Laser, RobotModel
from mjxbot.world import raytrace

# How a batch's beams are walked (`raytrace.Schedule`): in the built-in maps a beam
# crosses 10 nodes on average; 39 % are left after 10, 10 % after 16, 1 % after 28.
SCHEDULE = raytrace.Schedule(first_steps=10, stages=((1 / 2, 6), (1 / 8, 12)),
                             tail_share=1 / 64)

# ARIA's laser types as ArSimulatedLaser sets them up for MobileSim: start, end and
# increment (deg) of each type's defaults (ArLMS2xx: 180 deg at 1; ArLMS1XX as LMS1XX,
# LMS5XX and TiM3XX; ArS3Series), unless the parameter file gives its own.
ARIA_LASER_TYPES = {
    "lms2xx": (-90.0, 90.0, 1.0),
    "lms1XX": (-135.0, 135.0, 0.5),
    "lms5XX": (-95.0, 95.0, 1.0),
    "tim3XX": (-135.0, 135.0, 3.0),
    "tim5XX": (-135.0, 135.0, 3.0),
    "tim510": (-135.0, 135.0, 3.0),
    "s3series": (-135.0, 135.0, 0.5),
}
# Parameter files that set their own laser range: subtype -> start, end (deg).
ARIA_LASER_DEGREES = {"seekurjr": (-117.0, 117.0)}


class AriaScan(NamedTuple):
    """A laser's scan once ARIA has connected it to MobileSim."""

    start_deg: float  # ARIA's label of reading 0
    increment_deg: float  # ARIA's label step
    readings: int  # Stage's samples, each one of ARIA's readings
    fov_rad: float  # Stage's field of view, centred on the laser's heading
    reverse: bool = False  # Stage stores the beams last to first


def _round_aria(x: float) -> int:
    """``ArMath::roundInt``: ``floor(x + 0.49)``."""
    return math.floor(x + 0.49)


def aria_scan(laser: Laser, subtype: str = "") -> AriaScan:
    """The scan ARIA sets up (see the module): ARIA's laser type's start, end and
    increment (the subtype's parameter file's where it sets them), as MobileSim turns them
    into Stage's field of view and samples (``StageInterface::setAngles`` and
    ``setResolution``). A robot whose parameter file names no laser type gets no laser
    from ARIA; this is then the model file's own scan, labelled with its beams'
    directions."""
    if laser.aria_type not in ARIA_LASER_TYPES:
        fov = units.deg_to_rad(laser.fov_deg)
        return AriaScan(-laser.fov_deg / 2.0, laser.fov_deg / laser.samples, laser.samples,
                        fov, laser.reverse_scan)
    start, end, increment = ARIA_LASER_TYPES[laser.aria_type]
    start, end = ARIA_LASER_DEGREES.get(subtype, (start, end))
    begin, finish = min(start, end), max(start, end)
    # What ArSimulatedLaser sends: whole degrees, the increment in hundredths of one.
    sent_begin, sent_end = _round_aria(begin), _round_aria(finish)
    sent_increment = _round_aria(abs(increment) * 100) / 100.0
    fov = abs(abs(sent_end + 360.0) - abs(sent_begin + 360.0)) * math.pi / 180.0
    readings = math.ceil(math.ceil(fov * 180.0 / math.pi) / sent_increment) + 1
    return AriaScan(begin, abs(increment), int(readings), fov)


def miss_mm(laser: Laser) -> int:
    """What a miss reads: the laser's maximum range, truncated to whole mm."""
    return int(units.mm_to_m(laser.max_mm) * 1000.0)


def aria_mount_mm(laser: Laser) -> np.ndarray:
    """Where ARIA's parameter file puts the laser on the robot (x, y mm): what its
    readings' local coordinates start from (ARIA's, not the model file's pose)."""
    return np.array([laser.aria_x_mm, laser.aria_y_mm], np.float32)


# --- the scan ---------------------------------------------------------------------------

def laser_pose(pose, laser: Laser):
    """The laser's centre (2,) (m) and heading (rad) for a robot at ``pose`` (x m, y m,
    heading rad, the rotation centre)."""
    x, y, th = pose[0], pose[1], pose[2]
    lx, ly = units.mm_to_m(laser.x_mm), units.mm_to_m(laser.y_mm)
    c, s = jnp.cos(th), jnp.sin(th)
    return (jnp.stack([x + c * lx - s * ly, y + s * lx + c * ly]),
            th + units.deg_to_rad(laser.th_deg))


def bearings_deg(robot: RobotModel) -> np.ndarray:
    """ARIA's label (deg) of each reading of the robot's laser."""
    scan = aria_scan(robot.laser, robot.subtype)
    labels = scan.start_deg + scan.increment_deg * np.arange(scan.readings)
    return (labels[::-1] if scan.reverse else labels).astype(np.float32)


def beam_offsets_rad(robot: RobotModel) -> np.ndarray:
    """Stage's direction of each beam from the laser's heading (rad): fov / samples apart
    from -fov / 2 (not symmetric: the last is one step short of +fov / 2), in the order
    of ARIA's readings."""
    scan = aria_scan(robot.laser, robot.subtype)
    k = np.arange(scan.readings, dtype=np.float64)
    offsets = -scan.fov_rad / 2.0 + k * (scan.fov_rad / scan.readings)
    return offsets[::-1] if scan.reverse else offsets


def scan(field, grid: FieldGrid, pose, key: jax.Array, robot: RobotModel,
         noise: bool = True) -> tuple[jnp.ndarray, jnp.ndarray]:
    """The robot's laser scan at ``pose`` (x m, y m, heading rad) as ARIA's ``ArLaser``
    holds it (``getRawReadings()``): each reading's range (N,), in whole mm from the
    laser's centre, and ARIA's bearing label (N,) in degrees (see the module). ``field``
    is the flat node levels of all maps (`World.field`), ``grid`` the robot's map's part
    of it. ``noise`` False leaves out MobileSim's range and bearing noise."""
    laser = robot.laser
    if laser is None:
        raise ValueError(f"the {robot.name} robot has no laser")
    bearing_error = range_error = None
    if noise and (laser.angle_error_rad > 0 or laser.noise_mm > 0):
        # One draw per beam: its high half for the range, its low half for the bearing.
        bits = jax.random.bits(key, (aria_scan(laser, robot.subtype).readings,), jnp.uint32)
        halves = (jnp.right_shift(bits, 16), jnp.bitwise_and(bits, 0xFFFF))
        spread_range, spread_bearing = ((h.astype(jnp.float32) + 0.5) / 65536.0 - 0.5
                                        for h in halves)
        if laser.angle_error_rad > 0:
            bearing_error = laser.angle_error_rad * spread_bearing
        if laser.noise_mm > 0:
            range_error = laser.noise_mm * spread_range
    return (readings_mm(field, grid, pose, robot, bearing_error, range_error),
            jnp.asarray(bearings_deg(robot)))


def readings_mm(field, grid: FieldGrid, pose, robot: RobotModel, bearing_error_rad=None,
                range_error_mm=None) -> jnp.ndarray:
    """The ranges (N,) of `scan` (whole mm), each beam's bearing off by
    ``bearing_error_rad`` (N,) and each hit's range by ``range_error_mm`` (N,) (None:
    none)."""
    laser = robot.laser
    xy, heading = laser_pose(pose, laser)
    # Each beam's direction: the laser's heading turned by the beam's offset (constants)
    # and by its bearing error e (cos e = 1 - e^2 / 2 to within 1e-15).
    offsets = beam_offsets_rad(robot)
    c, s = jnp.cos(heading), jnp.sin(heading)
    co, so = (jnp.asarray(f(offsets), jnp.float32) for f in (np.cos, np.sin))
    cos, sin = c * co - s * so, s * co + c * so
    if bearing_error_rad is not None:
        e = jnp.asarray(bearing_error_rad, jnp.float32)
        ce = 1.0 - 0.5 * e * e
        cos, sin = cos * ce - sin * e, sin * ce + cos * e
    hit = raytrace.cast_cells(field, grid, xy, cos, sin, units.mm_to_m(laser.max_mm),
                              SCHEDULE)
    miss = ~jnp.isfinite(hit)
    mm = jnp.maximum(jnp.where(miss, 0.0, hit) * jnp.float32(units.m_to_mm(RES_M)),
                     jnp.float32(laser.min_mm))
    if range_error_mm is not None:
        mm = mm + jnp.asarray(range_error_mm, jnp.float32)
    # Stage truncates to whole mm (a negative range, noise near 0, reads 0 here).
    return jnp.where(miss, jnp.float32(miss_mm(laser)), jnp.maximum(jnp.floor(mm), 0.0))
