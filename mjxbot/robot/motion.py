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

from mjxbot.robot.model import RobotModel

# Stage's position model's constants (model_position.c).
HEADING_GAIN_PER_S = 1.0
HEAD_CLOSE_ENOUGH_RAD = 0.0003
HEAD_MINIMUM_SPEED_RAD_S = 0.007
ACCEL_THRESHOLD_M_S = 0.010
ROT_ACCEL_THRESHOLD_RAD_S = 0.05
MIN_SPEED_THRESHOLD = 0.009  # for both speed (m/s) and turn rate (rad/s)
# A translation slower than this does not count as moving into a wall (Stage's test).
TRANSLATING_M_S = 0.00002


class MotionLimits(NamedTuple):
    """One robot's limits in SI (`mjxbot.robot.model.Limits`) and Stage's constants."""

    max_speed: float
    accel: float
    decel: float
    max_rot_speed: float
    default_rot_speed: float  # HEAD's cap
    rot_accel: float
    rot_decel: float
    heading_gain: float = HEADING_GAIN_PER_S
    head_close_enough: float = HEAD_CLOSE_ENOUGH_RAD
    head_minimum_speed: float = HEAD_MINIMUM_SPEED_RAD_S
    accel_threshold: float = ACCEL_THRESHOLD_M_S
    rot_accel_threshold: float = ROT_ACCEL_THRESHOLD_RAD_S
    min_speed_threshold: float = MIN_SPEED_THRESHOLD


def limits_of(robot: RobotModel) -> MotionLimits:
    """How ``robot`` moves in MobileSim once ARIA has connected."""
    lim = robot.limits
    return MotionLimits(lim.max_speed, lim.accel, lim.decel, lim.max_rot_speed,
                        lim.head_rot_speed, lim.rot_accel, lim.rot_decel)


def wrap_angle(a):
    """Radians into [-pi, pi)."""
    return (a + jnp.pi) % (2.0 * jnp.pi) - jnp.pi


def accelerate(desired, current, accel, decel, dt, threshold, min_speed):
    """Stage's ``accelerate()``, case by case (``model_position.c``); an ``accel`` or
    ``decel`` of 0 (a model whose ramps ARIA leaves unset) jumps to ``desired``."""
    if accel == 0.0 or decel == 0.0:
        return jnp.asarray(desired, jnp.result_type(current))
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
