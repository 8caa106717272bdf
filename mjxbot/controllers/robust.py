"""``robust``: the seed's FSM with the wall-follower a careful engineer would write.

The seed's five states, sectors and thresholds stay as they are (WANDER, FOLLOW_WALL_LEFT,
FOLLOW_WALL_RIGHT, OBSTACLE_INFRONT, TURN_RANDOMLY, with the same transitions and
``rand()`` calls); what changes is how it follows a wall and what it does when stalled:

- **Stall recovery** (a sixth state, RECOVER). ARIA reports a stall when the robot could
  not move as commanded; after ``stall_cycles`` stalled cycles in a row the robot backs
  off at ``backoff_speed_mm_s`` for ``backoff_ms`` while turning ``recover_turn_deg`` a
  cycle toward the more open side, then wanders on. If backing off stalls too for
  ``stall_cycles`` cycles, it turns on the spot for the rest of the recovery, and a
  recovery does not end on a stalled cycle. So no robot stays wedged against a wall or
  in a corner.
- **The derivative on a filtered measurement.** Each side keeps a first-order filter of
  its reading (weight ``smoothing`` on the new reading) and the derivative is the
  filtered reading's change, so the 20 mm raster's jitter on angled walls does not kick
  the heading. Each side has its own PID state, primed on the first cycle of a wall (no
  derivative kick), with a working symmetric integrator clamp ``i_max``.
- **The wall's angle.** Where the side sonar (+-90 deg) and the oblique one (+-50 deg)
  both see one straight wall, their hits give its angle to the heading, and so the rate
  the reading changes at; ``angle_weight`` blends that rate (no lag, two rays) with the
  filtered one.
- **A wall is followed once it is beside the robot.** The seed starts following when any
  sonar of a side sector reads under 1 m, so a wall that begins ahead (a block's corner
  seen by the oblique sonars) is "followed" at 0.8-1 m before the robot reaches it, and the
  error of those cycles is geometry, not control. Here WANDER hands over to FOLLOW only
  once the side sonar itself (+-90 deg) reads under ``entry_mm`` (5000: always, as the
  seed). Its default, 650, is where 600 s runs on map1-3 measured the lowest rmse and
  report-style RMSE (24 robots a map; 500 loses a tenth of the following).
- **Corners turned at the setpoint.** The seed stops and turns on the spot once the front
  (+-20 deg) reads under 1100 mm, from WANDER and from FOLLOW alike; a robot following a
  wall at 0.5 m then meets the next wall 630-690 mm beside it and captures it again, and
  that error counts. Here FOLLOW stops once the front reads under ``corner_mm``: where the
  robot comes to rest sets how far the next wall is after the turn (at full speed about
  ``corner_mm`` less 450 mm; 1000 puts it at the setpoint: 16 robots a map x 600 s on
  map1-3 measured rmse 0.13-0.19x the seed's there against 0.40-0.69x at 1100). WANDER
  keeps the seed's 1100.
- **Capture without overshoot.** The proportional term sees the distance error clamped
  to +-``capture_mm``: a wall found 1 m away is approached at the rate where the
  derivative balances that clamped term (about ``p * capture_mm / d`` mm a cycle), not
  with the full error's swerve; and the heading change is limited to ``max_turn_deg`` a
  cycle.

Its C++ twin is ``mjxbot/aria_cpp/robustFollow.cpp`` (tests/test_robust_faithful.py checks
them cycle by cycle).
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from mjxbot.config import CONTROL_PERIOD_S
from mjxbot.controllers import crand, seed
from mjxbot.controllers.base import (
    FOLLOW_WALL_LEFT,
    FOLLOW_WALL_RIGHT,
    OBSTACLE_INFRONT,
    RECOVER,
    TURN_RANDOMLY,
    WANDER,
    Command,
    Controller,
    Observation,
    Parameter,
    Params,
    Readings,
    draws,
    read_sectors,
    where_tree,
)

PER_MM = "deg of heading change per cycle per mm"
ANGLE_RANGE_MM = 2000.0  # beyond this a sonar's hit is too uncertain for the wall's angle
TAN_60 = float(np.tan(np.deg2rad(60.0)))
PARAMETERS = (
    Parameter("p", 0.2, (0.0, 10.0), (0.02, 2.0), unit=f"{PER_MM} of error"),
    Parameter("i", 0.0, (0.0, 10.0), (1e-6, 0.01), unit=f"{PER_MM} of accumulated error"),
    Parameter("d", 2.0, (0.0, 100.0), (0.1, 20.0),
              unit=f"{PER_MM} of change in the filtered reading"),
    Parameter("i_max", 0.0, (0.0, 1e6), (1.0, 1e4),
              unit="mm (symmetric integrator clamp)"),
    Parameter("smoothing", 0.5, (0.01, 1.0), (0.1, 1.0), "linear",
              unit="weight of the new reading in the derivative's filter (1: none)"),
    Parameter("capture_mm", 150.0, (1.0, 1000.0), (30.0, 500.0),
              unit="mm: the largest distance error the P term sees"),
    Parameter("max_turn_deg", 30.0, (1.0, 180.0), (5.0, 90.0),
              unit="deg: the largest heading change a cycle while following"),
    Parameter("angle_weight", 0.5, (0.0, 1.0), (0.0, 1.0), "linear",
              unit="share of the derivative taken from the wall's angle (two sonars)"),
    Parameter("entry_mm", 650.0, (0.0, 5000.0), (500.0, 1500.0), "linear",
              unit="mm: a wall is followed once the side sonar (+-90 deg) reads under this"),
    Parameter("corner_mm", 1000.0, (0.0, 5000.0), (700.0, 1300.0), "linear",
              unit="mm: a following robot stops to turn once the front (+-20 deg) reads "
                   "under this"),
    Parameter("stall_cycles", 5.0, (1.0, 100.0), (3.0, 15.0), "linear",
              unit="stalled cycles in a row that start a recovery"),
    Parameter("backoff_ms", 1500.0, (0.0, 10000.0), (500.0, 4000.0), "linear",
              unit="ms a recovery lasts"),
    Parameter("backoff_speed_mm_s", 200.0, (0.0, 750.0), unit="mm/s backwards"),
    Parameter("recover_turn_deg", 30.0, (0.0, 180.0), (10.0, 60.0), "linear",
              unit="deg of heading change a cycle while recovering"),
)


class PidState(NamedTuple):
    """Per side ([left, right]): the filtered reading, the integrator, and whether the
    filter holds this wall's reading."""

    filtered: jnp.ndarray  # (2,)
    i_state: jnp.ndarray  # (2,)
    primed: jnp.ndarray  # (2,) bool


class RobustState(NamedTuple):
    mode: jnp.ndarray  # int32, one of WANDER..RECOVER
    speed_mm_s: jnp.ndarray  # int32
    delta_heading_deg: jnp.ndarray
    pid: PidState
    start_wander_x_mm: jnp.ndarray
    start_wander_y_mm: jnp.ndarray
    wander_distance_mm: jnp.ndarray
    started_random_ms: jnp.ndarray  # int32
    obstacle_left: jnp.ndarray  # bool
    stall_count: jnp.ndarray  # int32: stalled cycles in a row
    recover_started_ms: jnp.ndarray  # int32
    recover_left: jnp.ndarray  # bool: the recovery turns left (counter-clockwise)
    recover_spin: jnp.ndarray  # bool: backing off stalled too; turning on the spot
    rand: crand.State


def wall_slope(obs: Observation, side: int):
    """The sine of the angle between the robot's heading and the wall on ``side`` (0 left,
    1 right), positive where the wall falls away ahead, from the hits of the side sonar
    (facing +-90 deg) and the oblique one (+-50 deg) of the robot's table; and whether
    both see one straight wall: both under `ANGLE_RANGE_MM` and the wall within 60 deg of
    the heading. Never valid on a robot without both sonars."""
    side_sonar, oblique = obs.sonar.side(side), obs.sonar.oblique(side)
    if side_sonar is None or oblique is None:
        return jnp.zeros((), obs.sonar_mm.dtype), jnp.bool_(False)
    sonar_mm = obs.sonar_mm
    mirror = 1.0 if side == 0 else -1.0  # the right side, mirrored onto the left
    hits = []
    for k in (side_sonar, oblique):
        x, y, th = (float(v) for v in obs.sonar.units[k])
        th = np.deg2rad(th * mirror)
        r = sonar_mm[k]
        hits.append((x + r * float(np.cos(th)), y * mirror + r * float(np.sin(th))))
    dx, dy = hits[1][0] - hits[0][0], hits[1][1] - hits[0][1]
    valid = ((sonar_mm[side_sonar] < ANGLE_RANGE_MM) & (sonar_mm[oblique] < ANGLE_RANGE_MM)
             & (dx > 0.0) & (jnp.abs(dy) < TAN_60 * dx))
    return dy / jnp.sqrt(dx * dx + dy * dy + 1e-9), valid


def beside(obs: Observation, entry_mm, side: int):
    """Whether a wall found on ``side`` may be followed: once the side sonar reads it
    within ``entry_mm`` (always, on a robot without a side sonar)."""
    k = obs.sonar.side(side)
    return jnp.bool_(True) if k is None else obs.sonar_mm[k] <= entry_mm


class Sensed(NamedTuple):
    """What a cycle's sensing gives the FSM: the sector readings, and per side ([left,
    right]) the wall's slope (`wall_slope`), whether it is known, and whether a wall found
    there may be followed (`beside`)."""

    readings: Readings
    slope: jnp.ndarray  # (2,)
    slope_valid: jnp.ndarray  # (2,) bool
    beside: jnp.ndarray  # (2,) bool


def _follow(params: Params, fsm, state: RobustState, obs, draws, sensed: Sensed, side: int):
    """FOLLOW_WALL_LEFT (side 0) or FOLLOW_WALL_RIGHT (side 1)."""
    readings = sensed.readings
    dtype = state.delta_heading_deg.dtype
    reading = readings.left if side == 0 else readings.right
    setpoint = fsm.follow_wall_distance_mm
    pid = state.pid
    primed = pid.primed[side]
    old = pid.filtered[side]
    filtered = jnp.where(primed, old + params["smoothing"] * (reading - old), reading)
    rate = jnp.where(primed, filtered - old, 0.0)
    slope, valid = sensed.slope[side], sensed.slope_valid[side]
    # The wall's angle gives the rate the reading changes at, at full speed, with no lag.
    along = fsm.full_speed_mm_s * CONTROL_PERIOD_S * slope
    rate = jnp.where(valid, params["angle_weight"] * along
                     + (1.0 - params["angle_weight"]) * rate, rate)
    error = setpoint - reading
    capture = params["capture_mm"]
    clamped = jnp.clip(error, -capture, capture)
    i_prev = jnp.where(primed, pid.i_state[side], 0.0)
    i_state = jnp.clip(i_prev + error, -params["i_max"], params["i_max"])
    output = params["p"] * clamped + params["i"] * i_state - params["d"] * rate
    turn = jnp.clip(output, -params["max_turn_deg"], params["max_turn_deg"])
    following = state._replace(
        speed_mm_s=jnp.int32(fsm.full_speed_mm_s),
        delta_heading_deg=(-turn if side == 0 else turn).astype(dtype),
        pid=PidState(pid.filtered.at[side].set(filtered), pid.i_state.at[side].set(i_state),
                     pid.primed.at[side].set(True)))
    return seed.lose_wall_or_block(fsm, state, following, obs, draws, readings,
                                   reading < 2.0 * setpoint, params["corner_mm"])


def _recover(params: Params, state: RobustState, obs: Observation):
    """RECOVER: back off turning toward the open side; once backing off has stalled for
    ``stall_cycles`` cycles, turn on the spot for the rest of it. It ends after
    ``backoff_ms`` on a cycle without a stall, into WANDER from here."""
    dtype = state.delta_heading_deg.dtype
    spin = state.recover_spin | (state.stall_count >= params["stall_cycles"])
    backwards = -jnp.asarray(params["backoff_speed_mm_s"]).astype(jnp.int32)
    turn = jnp.where(state.recover_left, params["recover_turn_deg"],
                     -params["recover_turn_deg"])
    state = state._replace(speed_mm_s=jnp.where(spin, 0, backwards).astype(jnp.int32),
                           delta_heading_deg=turn.astype(dtype), recover_spin=spin)
    done = (obs.time_ms - state.recover_started_ms > params["backoff_ms"]) & ~obs.stalled
    return where_tree(done, seed.restart_wander(state, obs), state)


class RobustController(Controller):
    name = "robust"
    parameters = PARAMETERS
    cpp_sources = ("seedFsm.cpp", "robustFollow.cpp")
    cpp_class = "RobustFSM"

    def init(self, srand, dtype=jnp.float32) -> RobustState:
        s = seed.init_fsm(srand, self.fsm, dtype)
        zeros2 = jnp.zeros(2, dtype)
        return RobustState(
            mode=s.mode, speed_mm_s=s.speed_mm_s, delta_heading_deg=s.delta_heading_deg,
            pid=PidState(zeros2, zeros2, jnp.zeros(2, bool)),
            start_wander_x_mm=s.start_wander_x_mm, start_wander_y_mm=s.start_wander_y_mm,
            wander_distance_mm=s.wander_distance_mm, started_random_ms=s.started_random_ms,
            obstacle_left=s.obstacle_left, stall_count=jnp.int32(0),
            recover_started_ms=jnp.int32(0), recover_left=jnp.bool_(False),
            recover_spin=jnp.bool_(False), rand=s.rand)

    def sense(self, params: Params, obs: Observation) -> Sensed:
        """The sonar's sectors, the walls' slopes from the side and oblique sonars, and
        whether the side sonars see a wall within ``entry_mm``."""
        slopes = [wall_slope(obs, side) for side in (0, 1)]
        return Sensed(read_sectors(obs, self.fsm),
                      jnp.stack([s for s, _ in slopes]), jnp.stack([v for _, v in slopes]),
                      jnp.stack([beside(obs, params["entry_mm"], side) for side in (0, 1)]))

    def cpp_state(self, state):
        pid = state.pid
        return {"filtered_left": pid.filtered[0], "filtered_right": pid.filtered[1],
                "i_left": pid.i_state[0], "i_right": pid.i_state[1],
                "stall_count": state.stall_count, "recover_left": state.recover_left,
                **seed.fsm_cpp_state(state)}

    def transition(self, params: Params, state: RobustState, obs: Observation, draws):
        """One call of the C++ twin's ``fire`` given the cycle's raw draws."""
        fsm = self.fsm
        sensed = self.sense(params, obs)
        readings = sensed.readings
        stall_count = jnp.where(obs.stalled, state.stall_count + 1, 0).astype(jnp.int32)
        enter = (state.mode != RECOVER) & (stall_count >= params["stall_cycles"])
        state = state._replace(
            mode=jnp.where(enter, RECOVER, state.mode).astype(jnp.int32),
            stall_count=jnp.where(enter, 0, stall_count).astype(jnp.int32),
            recover_started_ms=jnp.where(enter, obs.time_ms, state.recover_started_ms),
            recover_left=jnp.where(enter, readings.left > readings.right,
                                   state.recover_left),
            recover_spin=state.recover_spin & ~enter)
        branches = [None] * 6
        may_follow = (sensed.beside[0], sensed.beside[1])
        branches[WANDER] = seed.wander(fsm, state, obs, readings,
                                       seed.wander_distance_squared(state, obs), may_follow)
        branches[FOLLOW_WALL_LEFT] = _follow(params, fsm, state, obs, draws, sensed, 0)
        branches[FOLLOW_WALL_RIGHT] = _follow(params, fsm, state, obs, draws, sensed, 1)
        branches[OBSTACLE_INFRONT] = seed.obstacle_in_front(fsm, state, obs, readings)
        branches[TURN_RANDOMLY] = seed.turn_randomly(fsm, state, obs, draws)
        branches[RECOVER] = _recover(params, state, obs)
        which = [state.mode == mode for mode in range(6)]
        new = jax.tree.map(lambda *leaves: jnp.select(which, leaves, leaves[0]), *branches)
        # A wall's filter and integrator are forgotten when its FOLLOW episode ends.
        following = jnp.array([new.mode == FOLLOW_WALL_LEFT, new.mode == FOLLOW_WALL_RIGHT])
        new = new._replace(pid=new.pid._replace(primed=new.pid.primed & following))
        return new, Command(new.speed_mm_s, new.delta_heading_deg), readings, state

    def step(self, params, state, obs):
        new, command, readings, entered = self.transition(params, state, obs,
                                                          draws(state.rand))
        consumed = seed.seed_rand_calls(self.fsm, entered.mode, entered.started_random_ms,
                                        obs, readings)
        return new._replace(rand=crand.advance(state.rand, consumed)), command, readings

    def header(self, values, notes):
        source, fsm_class = self.cpp_sources[-1], self.cpp_class
        guard = f"MJXBOT_{self.name.upper()}_PARAMS_H"
        lines = [
            f"// Parameters tuned by mjxbot for the {self.name} wall-follower",
            f"// (mjxbot/aria_cpp/{source}). Generated from "
            f"{notes['source']}; do not edit by hand.",
            f"//   robot: {notes['robot']} (MobileSim's -r {notes['robot']})",
            f"//   tuned with: {notes['command']}",
            f"//   created: {notes['created']}",
            f"// Compile {source} with -DMJXBOT_GAINS_HEADER='\"this file\"': the",
            f"// constructor of {fsm_class} then starts from these values.",
            f"#ifndef {guard}",
            f"#define {guard}",
            "",
        ]
        for p in self.parameters:
            lines.append(f"#define MJXBOT_{p.name.upper()} {float(values[p.name]) + 0.0!r}"
                         f"  // {p.unit}")
        lines += ["", f"#endif  // {guard}", ""]
        return "\n".join(lines)


ROBUST = RobustController()
