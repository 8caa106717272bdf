"""ARIA's semantics that the seed controller relies on, in ARIA's units (mm, degrees).

- `fix_angle` / `angle_between`: ARIA's angle helpers (strict sector bounds, wrap-around).
- `closest_sonar_range`: ``ArRobot::getClosestSonarRange(start, end)``.
- `reflect`: what ARIA's state reflector sends to the robot for an action's
  ``setVel`` / ``setDeltaHeading`` in one cycle;
- `odometry`: the pose ARIA reports (``getX``/``getY``/``getTh``) for MobileSim's
  odometric pose, in the resolution the robot's packets carry it;
- `sends`: whether the state reflector writes any motion packet in a cycle (VEL and the
  rotation go out only when they change, or to refresh them every 500 ms); what MobileSim
  makes of that is in `mjxbot.sim.core`.

Rounding is ARIA's ``ArMath::roundInt`` / ``roundShort``: ``floor(x + 0.49)``.
"""

from __future__ import annotations

from typing import NamedTuple

import jax.numpy as jnp

from mjxbot import units
from mjxbot.robot.model import Odometry


def fix_angle(angle):
    """Wraps degrees into (-180, 180]; 180 stays 180 and -180 becomes 180."""
    return angle - 360.0 * jnp.ceil((angle - 180.0) / 360.0)


def angle_between(angle, start, end):
    """True where ``angle`` lies strictly inside the sector from ``start`` to ``end``.

    The sector runs counter-clockwise; when ``start > end`` (after wrapping) it passes
    through +-180. Bounds are excluded, and ``start == end`` is an empty sector.
    """
    angle, start, end = fix_angle(angle), fix_angle(start), fix_angle(end)
    inside = (angle > start) & (angle < end)
    wrapped = (angle > start) | (angle < end)
    return jnp.where(start < end, inside, jnp.where(start > end, wrapped, False))


def closest_sonar_range(ranges_mm, sonar_th_deg, start, end):
    """The smallest range among sonars mounted strictly inside the sector, or -1 if none."""
    in_sector = angle_between(sonar_th_deg, start, end)
    closest = jnp.min(jnp.where(in_sector, ranges_mm, jnp.inf))
    return jnp.where(jnp.any(in_sector), closest, -1.0).astype(ranges_mm.dtype)


class RobotCommand(NamedTuple):
    """One cycle's motion command as the robot receives it (ARIA's VEL and HEAD/RVEL)."""

    vel_mm_s: jnp.ndarray  # int32: VEL, whole mm/s
    rot_stopped: jnp.ndarray  # bool: RVEL 0 was sent instead of HEAD
    heading_deg: jnp.ndarray  # int32: HEAD, absolute target in whole degrees (odometry)


def round_aria(x):
    """``ArMath::roundInt`` / ``roundShort``: ``floor(x + 0.49)``."""
    return jnp.floor(x + 0.49)


def reflect(vel_mm_s, delta_heading_deg, th_deg) -> RobotCommand:
    """ARIA's state reflector for an action that set velocity and delta heading.

    The delta is added to the heading of this cycle's odometry and sent as an absolute
    heading in whole degrees; a delta that rounds to zero (-0.49 <= delta < 0.51 deg)
    sends a rotational stop instead.
    """
    rot_stopped = round_aria(delta_heading_deg) == 0
    target = round_aria(fix_angle(delta_heading_deg + th_deg))
    return RobotCommand(
        vel_mm_s=round_aria(vel_mm_s).astype(jnp.int32),
        rot_stopped=rot_stopped,
        heading_deg=target.astype(jnp.int32),
    )


def odometry(odom, sip_units, conv: Odometry):
    """ARIA's view (x mm, y mm, heading deg) of MobileSim's odometric pose (x m, y m,
    heading rad), and MobileSim's position in its packets' units after this cycle.

    MobileSim rounds the position to whole mm and keeps it in its packets' units, each
    ``sip_dist_conv`` mm, moving its count ``sip_units`` by the whole units it is off
    (truncated); ARIA multiplies them back by its own factor. The heading goes as whole
    degrees in MobileSim's angular units (truncated), read back with ARIA's factor."""
    heading = jnp.arctan2(jnp.sin(odom[2]), jnp.cos(odom[2]))
    whole_deg = round_aria(units.rad_to_deg(heading))
    raw_units = jnp.trunc(units.deg_to_rad(whole_deg) / conv.sip_angle_conv_rad)
    th = fix_angle(units.rad_to_deg(raw_units * conv.aria_angle_conv_rad))
    mm = jnp.stack([round_aria(units.m_to_mm(odom[0])), round_aria(units.m_to_mm(odom[1]))])
    sip_units = sip_units + jnp.trunc(mm / conv.sip_dist_conv - sip_units)
    xy = sip_units * conv.aria_dist_conv
    return (xy[0], xy[1], th), sip_units


def initial_command() -> RobotCommand:
    """What the robot does before the first command arrives: stand still."""
    return RobotCommand(jnp.int32(0), jnp.bool_(True), jnp.int32(0))


# ArRobot's state reflection refresh time: an unchanged VEL is sent again once this many ms
# have passed since the last one (``>=``), an unchanged rotation (RVEL 0 or HEAD) once more
# than this many ms have (``>``).
STATE_REFLECTION_REFRESH_MS = 500.0


class Reflector(NamedTuple):
    """When ARIA's state reflector last wrote each motion packet (ARIA's clock, ms)."""

    vel_sent_ms: jnp.ndarray  # float32
    rot_sent_ms: jnp.ndarray  # float32


def initial_reflector() -> Reflector:
    """Nothing sent yet: the first cycle sends both."""
    never = jnp.float32(-1e9)
    return Reflector(never, never)


def sends(previous: RobotCommand, command: RobotCommand, state: Reflector, time_ms,
          refresh_ms: float = STATE_REFLECTION_REFRESH_MS):
    """Whether the state reflector writes a motion packet this cycle, and its new state.

    ``previous`` is the last cycle's command (ARIA compares against the values it computed
    then, sent or not). VEL goes out when its whole mm/s change or ``refresh_ms`` have
    passed since the last VEL; the rotation when it switches between a rotational stop and
    HEAD, when HEAD's whole-degree target changes, or after more than ``refresh_ms``.
    """
    time_ms = jnp.asarray(time_ms, jnp.float32)
    vel = ((command.vel_mm_s != previous.vel_mm_s)
           | (time_ms - state.vel_sent_ms >= refresh_ms))
    head_changed = ~command.rot_stopped & (command.heading_deg != previous.heading_deg)
    rot = ((command.rot_stopped != previous.rot_stopped) | head_changed
           | (time_ms - state.rot_sent_ms > refresh_ms))
    new = Reflector(jnp.where(vel, time_ms, state.vel_sent_ms),
                    jnp.where(rot, time_ms, state.rot_sent_ms))
    return vel | rot, new
