"""MobileSim's position model: how a VEL / HEAD / RVEL command becomes velocities (SI).

Once per 100 ms update, Stage computes a desired velocity (VEL directly; HEAD through a
proportional heading controller with gain 1/s), clamps it to the model's maximum speed
and ramps the current velocity toward it within the acceleration limits. The result is
held for the update and handed to the physics as the drive's velocity targets.
"""

from __future__ import annotations

from typing import NamedTuple

import jax.numpy as jnp

from mjxbot import peoplebot as pb
from mjxbot import units


class MotionLimits(NamedTuple):
    """The PeopleBot's limits in SI."""

    max_speed: float = units.mm_to_m(pb.MAX_TRANS_VEL_MM_S)
    accel: float = units.mm_to_m(pb.TRANS_ACCEL_MM_S2)
    decel: float = units.mm_to_m(pb.TRANS_DECEL_MM_S2)
    max_rot_speed: float = units.deg_to_rad(pb.MAX_ROT_VEL_DEG_S)
    rot_accel: float = units.deg_to_rad(pb.ROT_ACCEL_DEG_S2)
    rot_decel: float = units.deg_to_rad(pb.ROT_DECEL_DEG_S2)
    heading_gain: float = pb.HEADING_GAIN_PER_S
    head_close_enough: float = pb.HEAD_CLOSE_ENOUGH_RAD
    head_minimum_speed: float = pb.HEAD_MINIMUM_SPEED_RAD_S
    accel_threshold: float = pb.ACCEL_THRESHOLD_M_S
    rot_accel_threshold: float = pb.ROT_ACCEL_THRESHOLD_RAD_S


def wrap_angle(a):
    """Radians into [-pi, pi)."""
    return (a + jnp.pi) % (2.0 * jnp.pi) - jnp.pi


def accelerate(desired, current, accel, decel, dt, threshold):
    """Stage's ``accelerate()``: ramp ``current`` toward ``desired`` within the limits."""
    speeding_up = jnp.abs(desired) > jnp.abs(current)
    up = jnp.where(desired > current, jnp.minimum(desired, current + accel * dt),
                   jnp.maximum(desired, current - accel * dt))
    down = jnp.where(desired > current, jnp.minimum(desired, current + decel * dt),
                     jnp.maximum(desired, current - decel * dt))
    ramped = jnp.where(speeding_up, up, down)
    close = jnp.abs(jnp.abs(current) - jnp.abs(desired)) <= threshold
    return jnp.where(close, desired, ramped)


def heading_rate(target, heading, limits: MotionLimits):
    """The HEAD controller: turn rate toward ``target`` (rad/s), 0 once close enough."""
    error = wrap_angle(target - heading)
    rate = jnp.clip(limits.heading_gain * jnp.abs(error), limits.head_minimum_speed,
                    limits.max_rot_speed)
    return jnp.where(jnp.abs(error) <= limits.head_close_enough, 0.0,
                     jnp.sign(error) * rate)


def drive(speed_target, heading_target, rot_stopped, heading, speed, turn_rate, dt,
          limits: MotionLimits):
    """One Stage update: the (forward speed, turn rate) to hold for the next ``dt``.

    ``speed`` and ``turn_rate`` are the robot's current velocities; a robot stopped by a
    wall therefore starts again from rest, as MobileSim's stall does.
    """
    desired_speed = jnp.clip(speed_target, -limits.max_speed, limits.max_speed)
    desired_rate = jnp.where(rot_stopped, 0.0,
                             heading_rate(heading_target, heading, limits))
    desired_rate = jnp.clip(desired_rate, -limits.max_rot_speed, limits.max_rot_speed)
    new_speed = accelerate(desired_speed, speed, limits.accel, limits.decel, dt,
                           limits.accel_threshold)
    new_rate = accelerate(desired_rate, turn_rate, limits.rot_accel, limits.rot_decel, dt,
                          limits.rot_accel_threshold)
    return new_speed, new_rate
