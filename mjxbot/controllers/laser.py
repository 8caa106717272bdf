"""``laser``: the robust wall-follower reading the laser instead of the sonar.

The FSM is the robust controller's (`mjxbot.controllers.robust`: the seed's states,
transitions and ``rand()`` calls, stall recovery, the filtered derivative, the clamped
capture, corners turned at ``corner_mm``); what it reads comes from the laser's scan as
ARIA's ``ArLaser`` holds it (ranges in mm, ARIA's bearings, the laser's position on the
robot from ARIA's parameter file):

- **The wall on each side by a line fit.** The readings whose bearings lie within
  `SIDE_WINDOW_DEG` of +-90 deg and that are shorter than `FIT_RANGE_MM`, as points in the
  robot's frame, get a least-squares line ``y = a + b x`` (the right side mirrored onto
  the left). Where at least `MIN_POINTS` points fit it, spread over at least
  `MIN_SPREAD_MM` along the heading, within `MAX_RESIDUAL_MM` (rms) of it, and it lies
  within 60 deg of the heading on its side, the side's reading is the distance to that
  line from the side sonar's mount (ARIA's sonar table's transducer facing that side,
  where the metrics measure the true distance from, so that sonar and laser controllers
  follow at the same distance; the robot's centre on a robot without one), and the
  wall's slope (the sine of its angle to the heading,
  positive where it falls away ahead) is the line's, which the derivative blends in as
  the robust controller does its two sonars' slope. Elsewhere the side's reading is the
  nearest of the window's readings across the heading (the least of their distances
  beside that mount; no slope).
- **The front** is the shortest reading within +-20 deg of the heading (the seed's front
  sector); its left and right sectors are the sides' readings above.
- **A wall is followed once it is beside the robot**: WANDER hands over to FOLLOW where
  the side's line fits and lies within ``entry_mm``.

Its C++ twin is ``mjxbot/aria_cpp/laserFollow.cpp``, an ARIA action reading the robot's
first laser (tests/test_laser_faithful.py checks them cycle by cycle).
"""

from __future__ import annotations

import dataclasses

import jax.numpy as jnp
import numpy as np

from mjxbot.controllers.base import Observation, Params, Readings
from mjxbot.controllers.robust import PARAMETERS as ROBUST_PARAMETERS
from mjxbot.controllers.robust import RobustController, Sensed

SIDE_WINDOW_DEG = 30.0  # the side's readings: bearings within this of +-90 deg
FIT_RANGE_MM = 2000.0  # longer readings are left out of the fit
MIN_POINTS = 5  # a side's line needs at least this many readings
MIN_SPREAD_MM = 100.0  # ... spread over this much along the heading (std)
MAX_RESIDUAL_MM = 30.0  # ... within this of the line (rms)
FRONT_DEG = 20.0  # the front: bearings within this of the heading
TAN_60 = float(np.tan(np.deg2rad(60.0)))

_UNITS = {
    "angle_weight": "share of the derivative taken from the fitted wall's angle",
    "entry_mm": "mm: a wall is followed once its fitted line lies within this",
}
PARAMETERS = tuple(dataclasses.replace(p, unit=_UNITS.get(p.name, p.unit))
                   for p in ROBUST_PARAMETERS)


def side_fit(obs: Observation, side: int):
    """The wall on ``side`` (0 left, 1 right) from the laser (see the module): the
    side's reading (mm), the wall's slope, and whether the line fits."""
    dtype = obs.laser_mm.dtype
    mirror = 1.0 if side == 0 else -1.0
    r = obs.laser_mm
    bearing = obs.laser_deg.astype(dtype) * mirror  # the right side mirrored
    window = jnp.abs(bearing - 90.0) <= SIDE_WINDOW_DEG
    rad = jnp.deg2rad(bearing)
    x = obs.laser_xy_mm[0] + r * jnp.cos(rad)
    y = obs.laser_xy_mm[1] * mirror + r * jnp.sin(rad)
    w = (window & (r < FIT_RANGE_MM)).astype(dtype)
    n = jnp.sum(w)
    safe_n = jnp.maximum(n, 1.0)
    mx, my = jnp.sum(w * x) / safe_n, jnp.sum(w * y) / safe_n
    dx, dy = (x - mx) * w, (y - my) * w
    sxx, sxy, syy = jnp.sum(dx * dx), jnp.sum(dx * dy), jnp.sum(dy * dy)
    b = sxy / jnp.maximum(sxx, 1e-9)
    a = my - b * mx
    norm = jnp.sqrt(1.0 + b * b)
    residual = jnp.maximum(syy - b * sxy, 0.0) / safe_n
    valid = ((n >= MIN_POINTS) & (sxx >= MIN_SPREAD_MM * MIN_SPREAD_MM * n)
             & (residual <= MAX_RESIDUAL_MM * MAX_RESIDUAL_MM) & (jnp.abs(b) < TAN_60)
             & (a > 0.0))
    k = obs.sonar.side(side)
    px, py = (0.0, 0.0) if k is None else (float(obs.sonar.units[k][0]),
                                           float(obs.sonar.units[k][1]) * mirror)
    nearest = jnp.min(jnp.where(window, y - py, jnp.inf))
    reading = jnp.where(valid, (a + b * px - py) / norm, nearest)
    return reading, b / norm, valid


def front_mm(obs: Observation):
    """The shortest reading within `FRONT_DEG` of the heading."""
    ahead = jnp.abs(obs.laser_deg.astype(obs.laser_mm.dtype)) <= FRONT_DEG
    return jnp.min(jnp.where(ahead, obs.laser_mm, jnp.inf))


class LaserController(RobustController):
    name = "laser"
    parameters = PARAMETERS
    cpp_sources = ("seedFsm.cpp", "robustFollow.cpp", "laserFollow.cpp")
    cpp_define = "MJXBOT_LASER"
    cpp_class = "LaserFSM"
    sensor = "laser"

    def sense(self, params: Params, obs: Observation) -> Sensed:
        """The sides' lines and the front from the laser's scan (see the module)."""
        fits = [side_fit(obs, side) for side in (0, 1)]
        readings = Readings(fits[0][0], fits[1][0], front_mm(obs))
        valid = jnp.stack([v for _, _, v in fits])
        distance = jnp.stack([d for d, _, _ in fits])
        return Sensed(readings, jnp.stack([s for _, s, _ in fits]), valid,
                      valid & (distance <= params["entry_mm"]))


LASER = LaserController()
