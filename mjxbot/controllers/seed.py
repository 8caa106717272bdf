"""The seed controller: the report's finite state machine and PID, one 100 ms cycle at a
time, and its ``fixed`` variant.

Written to match the report's C++ (``FSM::fire`` and ``updatePID``, in
``mjxbot/aria_cpp/wanderAndAvoid.cpp``) cycle by cycle, including its quirks:

- one ``dState``/``iState`` pair shared by left and right following;
- the integrator clamped to ``[i_min, i_max]``, which the seed leaves at 0 (so I is inert);
- the derivative on the measurement, with ``dState`` starting at 0 (the first-cycle kick);
- ``deltaHeading`` kept from the previous cycle when following ends without an obstacle.

Each branch of the ``switch`` is computed for every robot and the state integer picks one
with `jnp.select`, so a batch of robots in different states runs as one program.

The ``fixed`` variant keeps the structure but repairs the PID: separate left and right
states, no derivative kick on the first cycle of each wall, and a working clamped
integrator.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from mjxbot.controllers import crand
from mjxbot.controllers.base import (
    FOLLOW_WALL_LEFT,
    FOLLOW_WALL_RIGHT,
    OBSTACLE_INFRONT,
    TURN_RANDOMLY,
    WANDER,
    Command,
    Controller,
    Draws,
    FsmParams,
    Observation,
    Parameter,
    Params,
    Readings,
    draws,
    random_between,
    read_sectors,
    where_tree,
)

PER_MM = "deg of heading change per cycle per mm"
PID_PARAMETERS = (
    Parameter("p", 0.02, (0.0, 10.0), (1e-3, 3.0), unit=f"{PER_MM} of error"),
    Parameter("i", 0.0, (0.0, 10.0), (1e-6, 0.1), unit=f"{PER_MM} of accumulated error"),
    Parameter("d", 2.0, (0.0, 100.0), (1e-2, 30.0), unit=f"{PER_MM} of change in the reading"),
    Parameter("i_min", 0.0, (-1e6, 0.0), unit="mm (integrator clamp; searched as -i_max)"),
    Parameter("i_max", 0.0, (0.0, 1e6), (1.0, 1e5), unit="mm (integrator clamp)"),
)


class PidState(NamedTuple):
    """``dState`` and ``iState``; slot 0 is the seed's shared pair, [left, right] when fixed."""

    d_state: jnp.ndarray  # (2,)
    i_state: jnp.ndarray  # (2,)
    primed: jnp.ndarray  # (2,) bool, the fixed variant's "d_state holds this wall's reading"


class FsmState(NamedTuple):
    """The members and globals of the seed's FSM that persist between cycles."""

    mode: jnp.ndarray  # int32, one of WANDER..TURN_RANDOMLY
    speed_mm_s: jnp.ndarray  # int32
    delta_heading_deg: jnp.ndarray
    pid: PidState
    start_wander_x_mm: jnp.ndarray
    start_wander_y_mm: jnp.ndarray
    wander_distance_mm: jnp.ndarray
    started_random_ms: jnp.ndarray  # int32
    obstacle_left: jnp.ndarray  # bool
    rand: crand.State  # the C library's rand() state


def init_fsm(srand, params: FsmParams, dtype=jnp.float32) -> FsmState:
    """The state after ``srand(srand)`` and the constructor ``FSM::FSM()`` (with its one
    ``rand()`` call for the first wander distance) and zero-initialised globals."""
    rand = crand.seed(srand)
    wander = random_between(draws(rand).first, params.wander_min_mm, params.wander_max_mm)
    zeros2 = jnp.zeros(2, dtype)
    return FsmState(
        mode=jnp.int32(WANDER),
        speed_mm_s=jnp.int32(params.full_speed_mm_s),
        delta_heading_deg=jnp.zeros((), dtype),
        pid=PidState(zeros2, zeros2, jnp.zeros(2, bool)),
        start_wander_x_mm=jnp.zeros((), dtype),
        start_wander_y_mm=jnp.zeros((), dtype),
        wander_distance_mm=wander.astype(dtype),
        started_random_ms=jnp.int32(0),
        obstacle_left=jnp.bool_(False),
        rand=crand.advance(rand, 1),
    )


def _update_pid(gains: Params, pid: PidState, slot, error, position, variant: str):
    """``updatePID(error, position)`` on PID slot ``slot``; returns (output, new pid)."""
    d_prev = pid.d_state[slot]
    if variant == "fixed":
        # No kick: on the first cycle of a wall the derivative starts from this reading.
        d_prev = jnp.where(pid.primed[slot], d_prev, position)
    i_state = pid.i_state[slot] + error
    i_state = jnp.where(i_state > gains["i_max"], gains["i_max"],
                        jnp.where(i_state < gains["i_min"], gains["i_min"], i_state))
    output = gains["p"] * error + gains["i"] * i_state - gains["d"] * (position - d_prev)
    new_pid = PidState(
        d_state=pid.d_state.at[slot].set(position),
        i_state=pid.i_state.at[slot].set(i_state),
        primed=pid.primed.at[slot].set(True),
    )
    return output, new_pid


def restart_wander(state, obs: Observation, new_distance=None):
    """Back to WANDER from here: a new wander origin (and, if given, a new distance)."""
    return state._replace(
        mode=jnp.int32(WANDER),
        start_wander_x_mm=obs.x_mm.astype(state.start_wander_x_mm.dtype),
        start_wander_y_mm=obs.y_mm.astype(state.start_wander_y_mm.dtype),
        wander_distance_mm=(state.wander_distance_mm if new_distance is None
                            else new_distance.astype(state.wander_distance_mm.dtype)),
    )


def obstacle_ahead(params: FsmParams, readings: Readings):
    """``frontSonar < OBSTACLE_DISTANCE + 1000``."""
    return readings.front < blocked_mm(params)


def blocked_mm(params: FsmParams):
    """The front reading under which the seed stops and turns: ``OBSTACLE_DISTANCE + 1000``."""
    return params.obstacle_distance_mm + params.obstacle_lookahead_mm


def lose_wall_or_block(params: FsmParams, state, following, obs: Observation,
                       draws: Draws, readings: Readings, near_wall, front_limit_mm=None):
    """The end of a FOLLOW branch: ``following`` while the wall is near, else back to
    WANDER with a new wander distance; and OBSTACLE_INFRONT, stopped, if the front reads
    under ``front_limit_mm`` (default: the seed's `blocked_mm`)."""
    dtype = state.delta_heading_deg.dtype
    new_distance = random_between(draws.first, params.wander_min_mm, params.wander_max_mm)
    lost_wall = restart_wander(
        state._replace(speed_mm_s=jnp.int32(params.full_speed_mm_s)), obs, new_distance)
    state = where_tree(near_wall, following, lost_wall)
    blocked = state._replace(
        mode=jnp.int32(OBSTACLE_INFRONT), speed_mm_s=jnp.int32(0),
        delta_heading_deg=jnp.zeros((), dtype),
        obstacle_left=readings.left < readings.right)
    limit = blocked_mm(params) if front_limit_mm is None else front_limit_mm
    return where_tree(readings.front < limit, blocked, state)


def _follow(gains, params, state, obs, draws, readings, side, variant):
    """FOLLOW_WALL_LEFT (side 0) or FOLLOW_WALL_RIGHT (side 1)."""
    dtype = state.delta_heading_deg.dtype
    side_reading = readings.left if side == 0 else readings.right
    slot = side if variant == "fixed" else 0
    setpoint = params.follow_wall_distance_mm
    near_wall = side_reading < 2.0 * setpoint
    # Left: error = setpoint - left, heading -= PID.  Right: error = -(right - setpoint),
    # heading += PID.  Both are the same error; only the output's sign differs.
    error = setpoint - side_reading
    output, pid = _update_pid(gains, state.pid, slot, error, side_reading, variant)
    turn = (-output if side == 0 else output).astype(dtype)
    following = state._replace(
        speed_mm_s=jnp.int32(params.full_speed_mm_s), delta_heading_deg=turn, pid=pid)
    return lose_wall_or_block(params, state, following, obs, draws, readings, near_wall)


def wander(params: FsmParams, state, obs: Observation, readings: Readings,
           distance_squared, beside=(True, True)):
    """The WANDER branch: straight ahead, into OBSTACLE_INFRONT, a FOLLOW state or, past
    the wander distance, TURN_RANDOMLY. ``beside`` (left, right): whether a wall found on
    that side may be followed (the seed's: always)."""
    dtype = state.delta_heading_deg.dtype
    state = state._replace(speed_mm_s=jnp.int32(params.full_speed_mm_s),
                           delta_heading_deg=jnp.zeros((), dtype))
    obstacle = obstacle_ahead(params, readings)
    wall_left = (readings.left < params.find_wall_distance_mm) & beside[0]
    wall_right = (readings.right < params.find_wall_distance_mm) & beside[1]
    mode = jnp.select([obstacle, wall_left, wall_right],
                      [OBSTACLE_INFRONT, FOLLOW_WALL_LEFT, FOLLOW_WALL_RIGHT],
                      WANDER).astype(jnp.int32)
    obstacle_left = jnp.where(obstacle, readings.left < readings.right, state.obstacle_left)
    turn = (mode == WANDER) & (distance_squared > state.wander_distance_mm**2)
    return state._replace(
        mode=jnp.where(turn, TURN_RANDOMLY, mode).astype(jnp.int32),
        started_random_ms=jnp.where(turn, obs.time_ms, state.started_random_ms),
        obstacle_left=obstacle_left,
    )


def obstacle_in_front(params: FsmParams, state, obs: Observation, readings: Readings):
    """The OBSTACLE_INFRONT branch: stopped, turning away 30 deg a cycle until clear."""
    dtype = state.delta_heading_deg.dtype
    turn = jnp.where(state.obstacle_left, -params.avoid_turn_deg, params.avoid_turn_deg)
    state = state._replace(speed_mm_s=jnp.int32(0), delta_heading_deg=turn.astype(dtype))
    return where_tree(~obstacle_ahead(params, readings), restart_wander(state, obs), state)


def turn_randomly(params: FsmParams, state, obs: Observation, draws: Draws):
    """The TURN_RANDOMLY branch: a random turn each cycle for 2 s, then WANDER."""
    dtype = state.delta_heading_deg.dtype
    angle = random_between(draws.first, params.turn_min_deg, params.turn_max_deg)
    angle = jnp.where(random_between(draws.second, 0, 1) == 0, -angle, angle)
    state = state._replace(speed_mm_s=jnp.int32(0), delta_heading_deg=angle.astype(dtype))
    done = obs.time_ms - state.started_random_ms > params.turn_duration_ms
    new_distance = random_between(draws.third, params.wander_min_mm, params.wander_max_mm)
    return where_tree(done, restart_wander(state, obs, new_distance), state)


def fsm_cpp_state(state) -> dict:
    """What every twin of the seed's FSM prints after its own state (``SeedFsm``'s
    ``printState``)."""
    return {"obstacle_left": state.obstacle_left, "start_x": state.start_wander_x_mm,
            "start_y": state.start_wander_y_mm, "wander_distance": state.wander_distance_mm}


def wander_distance_squared(state, obs: Observation):
    """``distanceBetween(...)`` squared: sqrt in float32 can round an exact Pythagorean
    distance up past the (whole-mm) wander distance."""
    dx, dy = state.start_wander_x_mm - obs.x_mm, state.start_wander_y_mm - obs.y_mm
    return dx * dx + dy * dy


def seed_rand_calls(params: FsmParams, mode, started_random_ms, obs: Observation,
                    readings: Readings):
    """How many times the seed's branch for ``mode`` calls ``rand()``."""
    turning = 2 + (obs.time_ms - started_random_ms > params.turn_duration_ms)
    lost = 2.0 * params.follow_wall_distance_mm
    return jnp.select(
        [mode == TURN_RANDOMLY,
         (mode == FOLLOW_WALL_LEFT) & (readings.left >= lost),
         (mode == FOLLOW_WALL_RIGHT) & (readings.right >= lost)],
        [turning, 1, 1], 0).astype(jnp.int32)


SEED_HEADER = """\
// PID gains tuned by mjxbot for the seed wall-follower (FSM + updatePID).
// Generated from {source}; do not edit by hand.
//   controller: {controller}
//   robot: {robot} (MobileSim's -r {robot}; ARIA's parameter file for its subtype)
//   units: degrees of heading change per 100 ms cycle per mm (as in the seed)
//   tuned with: {command}
//   created: {created}
{variant_note}//
// Use in the seed's source (wanderAndAvoid.cpp): include this header, and in FSM::FSM()
// replace "pGain = 0.02; iGain = 0; dGain = 2;" with "mjxbotApplyTunedGains();", or set
// pGain, iGain, dGain, iMin and iMax from the constants below.
#ifndef MJXBOT_TUNED_GAINS_H
#define MJXBOT_TUNED_GAINS_H

const double MJXBOT_P_GAIN = {p!r};
const double MJXBOT_I_GAIN = {i!r};
const double MJXBOT_D_GAIN = {d!r};
const double MJXBOT_I_MIN = {i_min!r};  // integrator clamp (the seed leaves it at 0)
const double MJXBOT_I_MAX = {i_max!r};

// Sets the seed's PID globals (declared in wanderAndAvoid.cpp) to the tuned values.
#define mjxbotApplyTunedGains() \\
    (pGain = MJXBOT_P_GAIN, iGain = MJXBOT_I_GAIN, dGain = MJXBOT_D_GAIN, \\
     iMin = MJXBOT_I_MIN, iMax = MJXBOT_I_MAX)

#endif  // MJXBOT_TUNED_GAINS_H
"""

FIXED_NOTE = """\
//   NOTE: these gains are for the "fixed" PID: separate left/right dState/iState, no
//   derivative kick on the first cycle of a wall, a working clamped integrator, as in
//   mjxbot/aria_cpp/fixedFollow.cpp (compile it with -DMJXBOT_GAINS_HEADER='"this
//   file"'); the seed's updatePID() needs those three changes for them to behave as tuned.
"""


class SeedController(Controller):
    """The report's FSM and PID (``variant="seed"``), or with the PID repaired
    (``variant="fixed"``)."""

    parameters = PID_PARAMETERS

    def __init__(self, variant: str):
        if variant not in ("seed", "fixed"):
            raise ValueError(variant)
        self.variant = self.name = variant
        self.cpp_sources = (("wanderAndAvoid.cpp",) if variant == "seed"
                            else ("seedFsm.cpp", "fixedFollow.cpp"))
        self.cpp_class = "FSM" if variant == "seed" else "FixedFSM"
        # The report's gains are globals of wanderAndAvoid.cpp, not members.
        self.cpp_define = "MJXBOT_SEED" if variant == "seed" else None

    def derive(self, values):
        return {**values, "i_min": -values["i_max"]}

    def cpp_state(self, state):
        pid = state.pid
        sides = ({"d_state": pid.d_state[0], "i_state": pid.i_state[0]}
                 if self.variant == "seed" else
                 {"d_left": pid.d_state[0], "d_right": pid.d_state[1],
                  "i_left": pid.i_state[0], "i_right": pid.i_state[1]})
        return {**sides, **fsm_cpp_state(state)}

    def check(self, values):
        if values["i_min"] > values["i_max"]:
            return "i_min is greater than i_max"
        return super().check(values)

    def describe(self, values):
        return (f"P={float(values['p']):.4g} I={float(values['i']):.4g} "
                f"D={float(values['d']):.4g} clamp=[{float(values['i_min']) + 0.0:.4g}, "
                f"{float(values['i_max']):.4g}]")  # no "-0"

    def init(self, srand, dtype=jnp.float32) -> FsmState:
        return init_fsm(srand, self.fsm, dtype)

    def transition(self, params: Params, state: FsmState, obs: Observation,
                   draws: Draws) -> tuple[FsmState, Command, Readings]:
        """One call of ``FSM::fire`` given the cycle's raw draws."""
        fsm, variant = self.fsm, self.variant
        readings = read_sectors(obs, fsm)
        branches = [None] * 5
        branches[WANDER] = wander(fsm, state, obs, readings,
                                  wander_distance_squared(state, obs))
        branches[FOLLOW_WALL_LEFT] = _follow(params, fsm, state, obs, draws, readings, 0,
                                             variant)
        branches[FOLLOW_WALL_RIGHT] = _follow(params, fsm, state, obs, draws, readings, 1,
                                              variant)
        branches[OBSTACLE_INFRONT] = obstacle_in_front(fsm, state, obs, readings)
        branches[TURN_RANDOMLY] = turn_randomly(fsm, state, obs, draws)
        which = [state.mode == mode for mode in range(5)]
        new_state = jax.tree.map(lambda *leaves: jnp.select(which, leaves, leaves[0]),
                                 *branches)
        if variant == "fixed":
            # A wall's derivative memory is forgotten when its FOLLOW episode ends.
            following = jnp.array([new_state.mode == FOLLOW_WALL_LEFT,
                                   new_state.mode == FOLLOW_WALL_RIGHT])
            new_state = new_state._replace(
                pid=new_state.pid._replace(primed=new_state.pid.primed & following))
        command = Command(new_state.speed_mm_s, new_state.delta_heading_deg)
        return new_state, command, readings

    def rand_calls(self, state: FsmState, obs: Observation, readings: Readings):
        """How many times the cycle's branch of ``fire`` calls ``rand()``."""
        return seed_rand_calls(self.fsm, state.mode, state.started_random_ms, obs, readings)

    def step(self, params, state, obs):
        new_state, command, readings = self.transition(params, state, obs, draws(state.rand))
        consumed = self.rand_calls(state, obs, readings)
        return new_state._replace(rand=crand.advance(state.rand, consumed)), command, readings

    def header(self, values, notes):
        return SEED_HEADER.format(
            controller=self.name, variant_note=FIXED_NOTE if self.variant == "fixed" else "",
            **notes, **{k: float(values[k]) + 0.0 for k in self.names})


SEED = SeedController("seed")
FIXED = SeedController("fixed")
SEED_GAINS = SEED.defaults()
