"""Per-robot metrics, accumulated on the device cycle by cycle, in the seed's units (mm)
(their names, units and labels: `mjxbot.metrics.registry`).

A *follow cycle* is a cycle whose FSM branch was FOLLOW_WALL_LEFT/RIGHT and whose PID ran
(the followed-side reading was under twice the setpoint). An *episode* is a run of
contiguous follow cycles on one side.

- ``rmse_mm``: RMS over follow cycles of (followed-side sonar range - setpoint);
- ``settled_rmse_mm``: the same over follow cycles at least `SETTLE_S` (3 s) into
  their episode;
- ``seed_rmse_mm``: the report's method: episodes lasting at least `EPISODE_MIN_S` (3 s),
  each reduced to its mean sonar range, RMSE of those means against the setpoint;
- ``true_rmse_mm``: like ``rmse_mm`` with the true distance from the side transducer
  (sonar 0 or 7) to the nearest wall surface;
- ``follow_fraction``: share of cycles that started in a FOLLOW state, leaving out the
  stretches in which the robot was stuck (see ``stuck``): a robot pinned against a wall
  in a FOLLOW state is not following it (``time_in_state_s`` still counts those cycles);
- ``collisions``: robot-wall contact events (cycles in contact after cycles free);
- ``min_clearance_mm``: smallest gap between the footprint and any solid, leaving out the
  cycles before the robot first gets `RELEASE_MM` farther from the walls than it started
  in which it is no closer than it started (a start near a wall is not the controller's
  doing); gaps are measured up to 150 mm (`mjxbot.world.REACH_M`), larger ones read as 150;
  ``start_clearance_mm``: the gap at the start;
- ``stalled_fraction``: share of cycles in which the robot could not move as commanded
  (MobileSim's stall flag; in mjxbot, a move blocked by a wall);
- ``stuck``: the robot did not move (by more than `STILL_MM` or `STILL_DEG`) for
  `STUCK_S` (10 s) or more at some point; ``stuck_time_s``: time spent past that;
- ``trapped``: the robot stayed within `TRAP_RADIUS_MM` (0.5 m) of where a stretch began
  for `TRAPPED_S` (30 s) or more: it catches a robot turning back and forth in a corner
  without ever stalling; ``trapped_time_s``: time spent past that;
- time in each state, contact time, heading-rate RMS (oscillation);
- ``left_map``: the robot's centre went more than 1 m beyond the map's bounding box
  (through an opening; `mjxbot.world.LEFT_MAP_MARGIN_M`); ``left_map_time_s``: when. As
  in MobileSim, whose Stage world holds nothing beyond the map, the robot drives on and
  is counted, not failed;
- ``failed`` / ``failure``: a robot whose physics broke (NaN, inside a wall, flung) stops
  accumulating at that cycle; it is reported, not averaged.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from mjxbot import config, controllers

SETTLE_S = 3.0  # on a wall this long, a robot has settled
EPISODE_MIN_S = 3.0  # a wall episode shorter than this is left out
STUCK_S = 10.0  # without motion this long, a robot is stuck
SETTLE_CYCLES = config.cycles(SETTLE_S)
EPISODE_MIN_CYCLES = config.cycles(EPISODE_MIN_S)
STUCK_CYCLES = config.cycles(STUCK_S)
TRAPPED_S = 30.0  # this long within TRAP_RADIUS_MM of one place, a robot is trapped
TRAP_RADIUS_MM = 500.0
TRAPPED_CYCLES = config.cycles(TRAPPED_S)
STILL_MM = 20.0  # motion smaller than this (and than STILL_DEG) is no motion
STILL_DEG = 5.0
RELEASE_MM = 50.0
FAILURES = ("", "NaN in the physics state", "inside a wall",
            "flung faster than the robot can drive")
# Thresholds of the failure checks (SI).
# Stage turns a robot in place even into a wall (only translation is checked), which can
# sink a corner of the octagon up to 119 mm (its 332 mm reach less its 212.5 mm side);
# deeper than this is no motion MobileSim makes: a bug.
INSIDE_WALL_M = 0.15
FLUNG_SPEED_M_S = 1.5
FLUNG_TURN_RAD_S = 4.0


class Accumulator(NamedTuple):
    cycles: jnp.ndarray  # int32
    state_cycles: jnp.ndarray  # (len(STATE_NAMES),) int32
    follow_n: jnp.ndarray  # int32
    follow_sq: jnp.ndarray  # sum of squared sonar error, mm^2
    true_sq: jnp.ndarray  # sum of squared true-distance error, mm^2
    settled_n: jnp.ndarray
    settled_sq: jnp.ndarray
    episode_side: jnp.ndarray  # int32: -1 none, 0 left, 1 right
    episode_len: jnp.ndarray  # int32
    episode_sum: jnp.ndarray  # sum of sonar ranges in the open episode, mm
    seed_n: jnp.ndarray  # int32: episodes of at least 3 s closed so far
    seed_sq: jnp.ndarray  # sum over those of (mean - setpoint)^2
    collisions: jnp.ndarray  # int32
    contact_cycles: jnp.ndarray  # int32
    in_contact: jnp.ndarray  # bool
    min_clearance_mm: jnp.ndarray
    turn_rate_sq: jnp.ndarray  # sum of (deg/s)^2
    overflow_cycles: jnp.ndarray  # int32: more solids in reach than the exact tests take
    failure: jnp.ndarray  # int32 index into FAILURES, 0 = none
    failure_cycle: jnp.ndarray  # int32
    start_clearance_mm: jnp.ndarray  # gap at the first cycle
    released: jnp.ndarray  # bool: the gap has been wider than at the start
    stalled_cycles: jnp.ndarray  # int32
    still_pose: jnp.ndarray  # (3,) where the current motionless stretch began (mm, deg)
    still_cycles: jnp.ndarray  # int32: cycles since then
    stuck_cycles: jnp.ndarray  # int32: cycles beyond STUCK_CYCLES of such stretches
    still_follow: jnp.ndarray  # int32: cycles in a FOLLOW state in the current stretch
    stuck_follow: jnp.ndarray  # int32: cycles in a FOLLOW state in stuck stretches
    left_map_cycle: jnp.ndarray  # int32: the cycle it first was outside the map, -1 never
    trap_anchor: jnp.ndarray  # (2,) where the current stretch near one place began (mm)
    trap_cycles: jnp.ndarray  # int32: cycles since then
    trapped_cycles: jnp.ndarray  # int32: cycles beyond TRAPPED_CYCLES of such stretches


def init() -> Accumulator:
    i0, f0 = jnp.int32(0), jnp.float32(0.0)
    return Accumulator(
        cycles=i0, state_cycles=jnp.zeros(len(controllers.STATE_NAMES), jnp.int32),
        follow_n=i0, follow_sq=f0, true_sq=f0, settled_n=i0, settled_sq=f0,
        episode_side=jnp.int32(-1), episode_len=i0, episode_sum=f0, seed_n=i0, seed_sq=f0,
        collisions=i0, contact_cycles=i0, in_contact=jnp.bool_(False),
        min_clearance_mm=jnp.float32(jnp.inf), turn_rate_sq=f0, overflow_cycles=i0,
        failure=i0, failure_cycle=jnp.int32(-1), start_clearance_mm=jnp.float32(jnp.nan),
        released=jnp.bool_(False), stalled_cycles=i0,
        still_pose=jnp.full(3, jnp.nan, jnp.float32), still_cycles=i0, stuck_cycles=i0,
        still_follow=i0, stuck_follow=i0,
        left_map_cycle=jnp.int32(-1), trap_anchor=jnp.full(2, jnp.nan, jnp.float32),
        trap_cycles=i0, trapped_cycles=i0)


class CycleRecord(NamedTuple):
    """What one cycle contributes to the metrics."""

    mode: jnp.ndarray  # int32, FSM state the cycle started in
    readings: controllers.Readings
    true_left_mm: jnp.ndarray
    true_right_mm: jnp.ndarray
    clearance_mm: jnp.ndarray
    turn_rate_deg_s: jnp.ndarray
    overflow: jnp.ndarray  # bool
    failure: jnp.ndarray  # int32, 0 = healthy
    stalled: jnp.ndarray  # bool: the robot could not move as commanded
    pose: jnp.ndarray  # (3,) true pose: x mm, y mm, heading deg
    outside: jnp.ndarray  # bool: beyond the map's bounds (`mjxbot.world.outside_map`)


def _close_episode(acc: Accumulator, setpoint, closing):
    long_enough = closing & (acc.episode_len >= EPISODE_MIN_CYCLES)
    mean = acc.episode_sum / jnp.maximum(acc.episode_len, 1)
    return acc._replace(
        seed_n=acc.seed_n + long_enough,
        seed_sq=acc.seed_sq + jnp.where(long_enough, (mean - setpoint) ** 2, 0.0),
        episode_side=jnp.where(closing, -1, acc.episode_side),
        episode_len=jnp.where(closing, 0, acc.episode_len),
        episode_sum=jnp.where(closing, 0.0, acc.episode_sum))


def account_contact(acc: Accumulator, touched) -> Accumulator:
    """Adds an interval's robot-wall contact (an event when the last one was free)."""
    live = acc.failure == 0
    return acc._replace(
        collisions=acc.collisions + (live & touched & ~acc.in_contact),
        contact_cycles=acc.contact_cycles + (live & touched),
        in_contact=jnp.where(live, touched, acc.in_contact))


def update(acc: Accumulator, rec: CycleRecord, setpoint_mm: float) -> Accumulator:
    """Adds one cycle; a robot that has failed keeps its metrics as they were."""
    healthy = acc.failure == 0
    new_failure = healthy & (rec.failure != 0)
    live = healthy & ~new_failure

    side = jnp.select([rec.mode == controllers.FOLLOW_WALL_LEFT,
                       rec.mode == controllers.FOLLOW_WALL_RIGHT], [0, 1], -1)
    side_range = jnp.where(side == 0, rec.readings.left, rec.readings.right)
    pid_ran = (side >= 0) & (side_range < 2.0 * setpoint_mm)
    error = side_range - setpoint_mm
    true_error = jnp.where(side == 0, rec.true_left_mm, rec.true_right_mm) - setpoint_mm
    follow = live & pid_ran

    closing = live & (acc.episode_side >= 0) & ~(pid_ran & (side == acc.episode_side))
    acc = _close_episode(acc, setpoint_mm, closing)
    settled = follow & (acc.episode_len >= SETTLE_CYCLES)
    f = jnp.float32
    first = acc.cycles == 0
    start_clearance = jnp.where(first, rec.clearance_mm, acc.start_clearance_mm)
    released = acc.released | (rec.clearance_mm > start_clearance + RELEASE_MM)
    turned = jnp.abs((rec.pose[2] - acc.still_pose[2] + 180.0) % 360.0 - 180.0)
    shift = jnp.hypot(rec.pose[0] - acc.still_pose[0], rec.pose[1] - acc.still_pose[1])
    moved = first | (shift > STILL_MM) | (turned > STILL_DEG)
    away = first | (jnp.hypot(rec.pose[0] - acc.trap_anchor[0], rec.pose[1] - acc.trap_anchor[1])
                    > TRAP_RADIUS_MM)
    trap_cycles = jnp.where(away, 0, acc.trap_cycles + 1)
    still_cycles = jnp.where(moved, 0, acc.still_cycles + 1)
    in_follow = live & (side >= 0)
    still_follow = jnp.where(moved, 0, acc.still_follow) + in_follow
    # A stretch that becomes stuck takes back all its FOLLOW cycles, then each later one.
    stuck_follow = acc.stuck_follow + jnp.select(
        [still_cycles == STUCK_CYCLES, still_cycles > STUCK_CYCLES],
        [still_follow, in_follow.astype(jnp.int32)], 0)
    return acc._replace(
        cycles=acc.cycles + live,
        state_cycles=acc.state_cycles + live * (jnp.arange(acc.state_cycles.shape[-1])
                                                == rec.mode),
        follow_n=acc.follow_n + follow,
        follow_sq=acc.follow_sq + jnp.where(follow, error**2, f(0)),
        true_sq=acc.true_sq + jnp.where(follow, true_error**2, f(0)),
        settled_n=acc.settled_n + settled,
        settled_sq=acc.settled_sq + jnp.where(settled, error**2, f(0)),
        episode_side=jnp.where(follow, side, acc.episode_side),
        episode_len=acc.episode_len + follow,
        episode_sum=acc.episode_sum + jnp.where(follow, side_range, f(0)),
        start_clearance_mm=start_clearance,
        released=jnp.where(live, released, acc.released),
        min_clearance_mm=jnp.where(live & (released | (rec.clearance_mm < start_clearance)),
                                   jnp.minimum(acc.min_clearance_mm, rec.clearance_mm),
                                   acc.min_clearance_mm),
        stalled_cycles=acc.stalled_cycles + (live & rec.stalled),
        still_pose=jnp.where(live & moved, rec.pose.astype(f), acc.still_pose),
        still_cycles=jnp.where(live, still_cycles, acc.still_cycles),
        stuck_cycles=acc.stuck_cycles + (live & (still_cycles >= STUCK_CYCLES)),
        still_follow=jnp.where(live, still_follow, acc.still_follow),
        stuck_follow=jnp.where(live, stuck_follow, acc.stuck_follow),
        turn_rate_sq=acc.turn_rate_sq + jnp.where(live, rec.turn_rate_deg_s**2, f(0)),
        overflow_cycles=acc.overflow_cycles + (live & rec.overflow),
        failure=jnp.where(new_failure, rec.failure, acc.failure),
        failure_cycle=jnp.where(new_failure, acc.cycles, acc.failure_cycle),
        left_map_cycle=jnp.where(live & rec.outside & (acc.left_map_cycle < 0), acc.cycles,
                                 acc.left_map_cycle),
        trap_anchor=jnp.where(live & away, rec.pose[:2].astype(f), acc.trap_anchor),
        trap_cycles=jnp.where(live, trap_cycles, acc.trap_cycles),
        trapped_cycles=acc.trapped_cycles + (live & (trap_cycles >= TRAPPED_CYCLES)),
    )


def finalize(acc: Accumulator, setpoint_mm: float, period_s: float) -> dict:
    """Per-robot metrics (arrays with the batch's shape); NaN where undefined."""
    healthy = acc.failure == 0
    acc = _close_episode(acc, setpoint_mm, healthy & (acc.episode_side >= 0))

    def rms(total, n):
        return jnp.where(n > 0, jnp.sqrt(total / jnp.maximum(n, 1)), jnp.nan)

    cycles = jnp.maximum(acc.cycles, 1)
    follow_cycles = (acc.state_cycles[..., controllers.FOLLOW_WALL_LEFT]
                     + acc.state_cycles[..., controllers.FOLLOW_WALL_RIGHT])
    return {
        "rmse_mm": rms(acc.follow_sq, acc.follow_n),
        "settled_rmse_mm": rms(acc.settled_sq, acc.settled_n),
        "seed_rmse_mm": rms(acc.seed_sq, acc.seed_n),
        "true_rmse_mm": rms(acc.true_sq, acc.follow_n),
        "follow_fraction": (follow_cycles - acc.stuck_follow) / cycles,
        "collisions": acc.collisions,
        # A robot that never got farther from the walls, nor closer: its start's gap.
        "min_clearance_mm": jnp.where(jnp.isinf(acc.min_clearance_mm),
                                      acc.start_clearance_mm, acc.min_clearance_mm),
        "start_clearance_mm": acc.start_clearance_mm,
        "stalled_fraction": acc.stalled_cycles / cycles,
        "stuck": acc.stuck_cycles > 0,
        "stuck_time_s": acc.stuck_cycles * period_s,
        "trapped": acc.trapped_cycles > 0,
        "trapped_time_s": acc.trapped_cycles * period_s,
        "contact_time_s": acc.contact_cycles * period_s,
        "time_in_state_s": acc.state_cycles * period_s,
        "heading_rate_rms_deg_s": jnp.sqrt(acc.turn_rate_sq / cycles),
        "follow_cycles": acc.follow_n,
        "episodes": acc.seed_n,
        "overflow_cycles": acc.overflow_cycles,
        "left_map": acc.left_map_cycle >= 0,
        "left_map_time_s": jnp.where(acc.left_map_cycle >= 0,
                                     acc.left_map_cycle * period_s, jnp.nan),
        "failure": acc.failure,
        "failure_time_s": jnp.where(healthy, jnp.nan, acc.failure_cycle * period_s),
        "simulated_s": acc.cycles * period_s,
    }


def over_cycles(records: CycleRecord, touched, setpoint_mm: float, period_s: float) -> dict:
    """One robot's metrics from its cycles' records (leading axis: cycles), accumulated
    exactly as the simulator does it; ``touched[k]``: contact in the interval before
    cycle ``k``."""

    def step(acc, inputs):
        record, touch = inputs
        return update(account_contact(acc, touch), record, setpoint_mm), None

    acc, _ = jax.lax.scan(step, init(), (records, touched))
    return finalize(acc, setpoint_mm, period_s)
