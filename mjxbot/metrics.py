"""Per-robot metrics, accumulated on the device cycle by cycle, in the seed's units (mm).

A *follow cycle* is a cycle whose FSM branch was FOLLOW_WALL_LEFT/RIGHT and whose PID ran
(the followed-side reading was under twice the setpoint). An *episode* is a run of
contiguous follow cycles on one side.

- ``rmse_mm``: RMS over follow cycles of (followed-side sonar range - setpoint);
- ``settled_rmse_mm``: the same over follow cycles at least 3 s into their episode;
- ``seed_rmse_mm``: the report's method: episodes lasting at least 3 s, each reduced to
  its mean sonar range, RMSE of those means against the setpoint;
- ``true_rmse_mm``: like ``rmse_mm`` with the true distance from the side transducer
  (sonar 0 or 7) to the nearest wall surface;
- ``follow_fraction``: share of cycles that started in a FOLLOW state;
- ``collisions``: robot-wall contact events (cycles in contact after cycles free);
- ``min_clearance_mm``: smallest gap between the footprint and any wall;
- time in each state, contact time, heading-rate RMS (oscillation);
- ``failed`` / ``failure``: a robot whose physics broke (NaN, left the map, inside a wall,
  flung) stops accumulating at that cycle; it is reported, not averaged.
"""

from __future__ import annotations

from typing import NamedTuple

import jax.numpy as jnp
import numpy as np

from mjxbot import controller

SETTLE_CYCLES = 30  # 3 s at 100 ms
EPISODE_MIN_CYCLES = 30
FAILURES = ("", "NaN in the physics state", "left the map", "inside a wall",
            "flung faster than the robot can drive")
# Thresholds of the failure checks (SI).
LEFT_MAP_MARGIN_M = 1.0
INSIDE_WALL_M = 0.05
FLUNG_SPEED_M_S = 1.5
FLUNG_TURN_RAD_S = 4.0


class Accumulator(NamedTuple):
    cycles: jnp.ndarray  # int32
    state_cycles: jnp.ndarray  # (5,) int32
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
    overflow_cycles: jnp.ndarray  # int32: more walls in reach than contact slots
    failure: jnp.ndarray  # int32 index into FAILURES, 0 = none
    failure_cycle: jnp.ndarray  # int32


def init() -> Accumulator:
    i0, f0 = jnp.int32(0), jnp.float32(0.0)
    return Accumulator(
        cycles=i0, state_cycles=jnp.zeros(5, jnp.int32), follow_n=i0, follow_sq=f0,
        true_sq=f0, settled_n=i0, settled_sq=f0, episode_side=jnp.int32(-1),
        episode_len=i0, episode_sum=f0, seed_n=i0, seed_sq=f0, collisions=i0,
        contact_cycles=i0, in_contact=jnp.bool_(False),
        min_clearance_mm=jnp.float32(jnp.inf), turn_rate_sq=f0, overflow_cycles=i0,
        failure=i0, failure_cycle=jnp.int32(-1))


class CycleRecord(NamedTuple):
    """What one cycle contributes to the metrics."""

    mode: jnp.ndarray  # int32, FSM state the cycle started in
    readings: controller.Readings
    true_left_mm: jnp.ndarray
    true_right_mm: jnp.ndarray
    clearance_mm: jnp.ndarray
    turn_rate_deg_s: jnp.ndarray
    overflow: jnp.ndarray  # bool
    failure: jnp.ndarray  # int32, 0 = healthy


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

    side = jnp.select([rec.mode == controller.FOLLOW_WALL_LEFT,
                       rec.mode == controller.FOLLOW_WALL_RIGHT], [0, 1], -1)
    side_range = jnp.where(side == 0, rec.readings.left, rec.readings.right)
    pid_ran = (side >= 0) & (side_range < 2.0 * setpoint_mm)
    error = side_range - setpoint_mm
    true_error = jnp.where(side == 0, rec.true_left_mm, rec.true_right_mm) - setpoint_mm
    follow = live & pid_ran

    closing = live & (acc.episode_side >= 0) & ~(pid_ran & (side == acc.episode_side))
    acc = _close_episode(acc, setpoint_mm, closing)
    settled = follow & (acc.episode_len >= SETTLE_CYCLES)
    f = jnp.float32
    return acc._replace(
        cycles=acc.cycles + live,
        state_cycles=acc.state_cycles + live * (jnp.arange(5) == rec.mode),
        follow_n=acc.follow_n + follow,
        follow_sq=acc.follow_sq + jnp.where(follow, error**2, f(0)),
        true_sq=acc.true_sq + jnp.where(follow, true_error**2, f(0)),
        settled_n=acc.settled_n + settled,
        settled_sq=acc.settled_sq + jnp.where(settled, error**2, f(0)),
        episode_side=jnp.where(follow, side, acc.episode_side),
        episode_len=acc.episode_len + follow,
        episode_sum=acc.episode_sum + jnp.where(follow, side_range, f(0)),
        min_clearance_mm=jnp.where(live, jnp.minimum(acc.min_clearance_mm,
                                                     rec.clearance_mm),
                                   acc.min_clearance_mm),
        turn_rate_sq=acc.turn_rate_sq + jnp.where(live, rec.turn_rate_deg_s**2, f(0)),
        overflow_cycles=acc.overflow_cycles + (live & rec.overflow),
        failure=jnp.where(new_failure, rec.failure, acc.failure),
        failure_cycle=jnp.where(new_failure, acc.cycles, acc.failure_cycle),
    )


def finalize(acc: Accumulator, setpoint_mm: float, period_s: float) -> dict:
    """Per-robot metrics (arrays with the batch's shape); NaN where undefined."""
    healthy = acc.failure == 0
    acc = _close_episode(acc, setpoint_mm, healthy & (acc.episode_side >= 0))

    def rms(total, n):
        return jnp.where(n > 0, jnp.sqrt(total / jnp.maximum(n, 1)), jnp.nan)

    cycles = jnp.maximum(acc.cycles, 1)
    follow_cycles = (acc.state_cycles[..., controller.FOLLOW_WALL_LEFT]
                     + acc.state_cycles[..., controller.FOLLOW_WALL_RIGHT])
    return {
        "rmse_mm": rms(acc.follow_sq, acc.follow_n),
        "settled_rmse_mm": rms(acc.settled_sq, acc.settled_n),
        "seed_rmse_mm": rms(acc.seed_sq, acc.seed_n),
        "true_rmse_mm": rms(acc.true_sq, acc.follow_n),
        "follow_fraction": follow_cycles / cycles,
        "collisions": acc.collisions,
        "min_clearance_mm": acc.min_clearance_mm,
        "contact_time_s": acc.contact_cycles * period_s,
        "time_in_state_s": acc.state_cycles * period_s,
        "heading_rate_rms_deg_s": jnp.sqrt(acc.turn_rate_sq / cycles),
        "follow_cycles": acc.follow_n,
        "episodes": acc.seed_n,
        "overflow_cycles": acc.overflow_cycles,
        "failure": acc.failure,
        "failure_time_s": jnp.where(healthy, jnp.nan, acc.failure_cycle * period_s),
        "simulated_s": acc.cycles * period_s,
    }


METRIC_NAMES = ("rmse_mm", "settled_rmse_mm", "seed_rmse_mm", "true_rmse_mm",
                "follow_fraction", "collisions", "min_clearance_mm")


def summarize(per_robot: dict) -> dict:
    """Mean, spread and count over the healthy robots of each metric (NumPy)."""
    failed = np.asarray(per_robot["failure"]) != 0
    out = {"robots": int(failed.size), "failed_robots": int(failed.sum())}
    for name in METRIC_NAMES:
        values = np.asarray(per_robot[name], np.float64)[~failed]
        values = values[np.isfinite(values)]
        out[name] = {
            "mean": float(values.mean()) if values.size else None,
            "std": float(values.std()) if values.size else None,
            "min": float(values.min()) if values.size else None,
            "max": float(values.max()) if values.size else None,
            "n": int(values.size),
        }
    states = np.asarray(per_robot["time_in_state_s"], np.float64)[~failed]
    out["time_in_state_s"] = {
        name: float(states[:, i].mean()) if len(states) else None
        for i, name in enumerate(controller.STATE_NAMES)}
    out["overflow_cycles"] = int(np.asarray(per_robot["overflow_cycles"]).sum())
    return out


def failure_report(per_robot: dict, map_names: list[str], gain_labels: list[str]) -> list[str]:
    """One line per failed robot of a (gain set, map, robot) batch: which, when and why."""
    failure = np.asarray(per_robot["failure"])
    when = np.asarray(per_robot["failure_time_s"])
    return [f"robot {r} on {map_names[m]} with {gain_labels[g]} failed at "
            f"{when[g, m, r]:.1f} s: {FAILURES[failure[g, m, r]]}"
            for g, m, r in zip(*np.nonzero(failure))]
