"""MobileSim's position model (Stage, as MobileSim 0.9.8 builds it), in SI.

Once per 100 ms update Stage computes a desired velocity from the last command (VEL
directly; HEAD through a proportional heading controller with gain 1/s, compared against
the simulator's odometric heading), clamps it to the model's maximum speed, ramps the
velocity toward it (`accelerate`, with its quirks: a turn rate whose sign flips from + to -
jumps to the new rate at once) and moves the robot by velocity x 0.1 s along its heading
at the start of the update (explicit Euler). A move whose new pose collides while the
robot translates is not made and the velocity is zeroed (a stall); see `mjxbot.sim`.
"""

from __future__ import annotations

from typing import NamedTuple

import jax.numpy as jnp

from mjxbot import units
from mjxbot.robot import peoplebot as pb


class MotionLimits(NamedTuple):
    """The PeopleBot's limits in SI, after ARIA's connect-time SETA/SETRA/SETRV."""

    max_speed: float = units.mm_to_m(pb.MAX_TRANS_VEL_MM_S)
    accel: float = units.mm_to_m(pb.TRANS_ACCEL_MM_S2)
    decel: float = units.mm_to_m(pb.TRANS_DECEL_MM_S2)
    max_rot_speed: float = pb.MAX_ROT_VEL_RAD_S
    default_rot_speed: float = units.deg_to_rad(pb.DEFAULT_ROT_VEL_DEG_S)
    rot_accel: float = units.deg_to_rad(pb.ROT_ACCEL_DEG_S2)
    rot_decel: float = units.deg_to_rad(pb.ROT_DECEL_DEG_S2)
    heading_gain: float = pb.HEADING_GAIN_PER_S
    head_close_enough: float = pb.HEAD_CLOSE_ENOUGH_RAD
    head_minimum_speed: float = pb.HEAD_MINIMUM_SPEED_RAD_S
    accel_threshold: float = pb.ACCEL_THRESHOLD_M_S
    rot_accel_threshold: float = pb.ROT_ACCEL_THRESHOLD_RAD_S
    min_speed_threshold: float = pb.MIN_SPEED_THRESHOLD


def wrap_angle(a):
    """Radians into [-pi, pi)."""
    return (a + jnp.pi) % (2.0 * jnp.pi) - jnp.pi


def accelerate(desired, current, accel, decel, dt, threshold, min_speed):
    """Stage's ``accelerate()``, case by case (``model_position.c``)."""
    close = (desired == current) | (jnp.abs(jnp.abs(current) - jnp.abs(desired))
                                    <= threshold)
    forward_up = (current >= 0) & (desired >= 0) & (desired > current)
    backward_up = (current <= 0) & (desired < 0) & (desired < current)
    forward_down = (current >= 0) & (desired >= 0) & (desired < current)
    slowed = jnp.where((current - desired) < decel * dt,
                       desired, jnp.maximum(desired, jnp.abs(current - decel * dt)))
    forward_down_value = jnp.where(jnp.abs(current - desired) <= min_speed, desired, slowed)
    # Everything else, a sign change included: min(desired, current + decel dt), which
    # jumps straight to a negative desired from a positive current.
    otherwise = jnp.where(jnp.abs(current - desired) <= min_speed, desired,
                          jnp.minimum(desired, current + decel * dt))
    return jnp.select(
        [close, forward_up, backward_up, forward_down],
        [desired, jnp.minimum(desired, current + accel * dt),
         jnp.maximum(desired, current - accel * dt), forward_down_value],
        otherwise)


def heading_rate(target, heading, limits: MotionLimits):
    """The HEAD controller: desired turn rate toward ``target`` (rad/s), 0 once close."""
    error = wrap_angle(target - heading)
    rate = jnp.clip(limits.heading_gain * jnp.abs(error), limits.head_minimum_speed,
                    limits.default_rot_speed)
    return jnp.where(jnp.abs(error) <= limits.head_close_enough, 0.0,
                     jnp.sign(error) * rate)


def velocity(speed_target, heading_target, rot_stopped, odom_heading, vel, dt,
             limits: MotionLimits):
    """One Stage update of the velocity (forward m/s, turn rad/s) from the command.

    ``vel`` is the velocity Stage holds (zero after a stall); ``odom_heading`` is
    MobileSim's odometric heading, against which HEAD targets are taken.
    """
    desired_speed = jnp.clip(speed_target, -limits.max_speed, limits.max_speed)
    desired_rate = jnp.where(rot_stopped, 0.0,
                             heading_rate(heading_target, odom_heading, limits))
    desired_rate = jnp.clip(desired_rate, -limits.max_rot_speed, limits.max_rot_speed)
    speed = accelerate(desired_speed, vel[0], limits.accel, limits.decel, dt,
                       limits.accel_threshold, limits.min_speed_threshold)
    rate = accelerate(desired_rate, vel[1], limits.rot_accel, limits.rot_decel, dt,
                      limits.rot_accel_threshold, limits.min_speed_threshold)
    return jnp.stack([speed, rate])


def move(pose, vel, interval):
    """Stage's pose update: the velocity over ``interval`` along the current heading."""
    x, y, th = pose[0], pose[1], pose[2]
    return jnp.stack([x + vel[0] * jnp.cos(th) * interval,
                      y + vel[0] * jnp.sin(th) * interval,
                      th + vel[1] * interval])
