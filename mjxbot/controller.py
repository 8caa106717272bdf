"""The seed controller: its finite state machine and PID, one 100 ms cycle at a time.

A pure function of pytrees in the seed's units (sonar and pose in mm, heading in degrees,
time in ms; speed out in mm/s, heading change in degrees), written to match the report's
C++ (``FSM::fire`` and ``updatePID``) cycle by cycle, including its quirks:

- one ``dState``/``iState`` pair shared by left and right following;
- the integrator clamped to ``[i_min, i_max]``, which the seed leaves at 0 (so I is inert);
- the derivative on the measurement, with ``dState`` starting at 0 (the first-cycle kick);
- ``deltaHeading`` kept from the previous cycle when following ends without an obstacle.

Each branch of the ``switch`` is computed for every robot and the state integer picks one
with `jnp.select`, so a batch of robots in different states runs as one program.

The ``"fixed"`` variant keeps the structure but repairs the PID: separate left and right
states, no derivative kick on the first cycle of each wall, and a working clamped
integrator.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from mjxbot import aria, crand
from mjxbot.peoplebot import SONAR_TABLE

WANDER, FOLLOW_WALL_LEFT, FOLLOW_WALL_RIGHT, OBSTACLE_INFRONT, TURN_RANDOMLY = range(5)
STATE_NAMES = ("WANDER", "FOLLOW_WALL_LEFT", "FOLLOW_WALL_RIGHT", "OBSTACLE_INFRONT",
               "TURN_RANDOMLY")
VARIANTS = ("seed", "fixed")
RAND_MAX = crand.RAND_MAX  # glibc's: the draws are raw rand() values in [0, RAND_MAX]


class Gains(NamedTuple):
    """PID gains in the seed's units: degrees of heading change per cycle per mm."""

    p: jnp.ndarray | float
    i: jnp.ndarray | float
    d: jnp.ndarray | float
    i_min: jnp.ndarray | float
    i_max: jnp.ndarray | float


SEED_GAINS = Gains(p=0.02, i=0.0, d=2.0, i_min=0.0, i_max=0.0)


class FsmParams(NamedTuple):
    """The seed's thresholds and sectors (header #defines and literals of ``fire``)."""

    full_speed_mm_s: float = 500.0
    obstacle_distance_mm: float = 100.0
    obstacle_lookahead_mm: float = 1000.0  # the "+ 1000" added to OBSTACLE_DISTANCE
    find_wall_distance_mm: float = 1000.0
    follow_wall_distance_mm: float = 500.0
    avoid_turn_deg: float = 30.0
    wander_min_mm: int = 500
    wander_max_mm: int = 1500
    turn_min_deg: int = 20
    turn_max_deg: int = 160
    turn_duration_ms: int = 2000
    left_sector: tuple[float, float] = (-20.0, 100.0)
    right_sector: tuple[float, float] = (-100.0, 20.0)
    front_sector: tuple[float, float] = (-20.0, 20.0)


class Observation(NamedTuple):
    """What ``fire`` reads in one cycle."""

    sonar_mm: jnp.ndarray  # (32,) latest range of every transducer, whole mm
    x_mm: jnp.ndarray  # odometric pose
    y_mm: jnp.ndarray
    th_deg: jnp.ndarray
    time_ms: jnp.ndarray  # int32, the cycle's time stamp


class Draws(NamedTuple):
    """The next three raw ``rand()`` values, in [0, RAND_MAX], in the order a cycle's
    calls take them: TURN_RANDOMLY takes the angle, the sign and, when it ends, a wander
    distance; a FOLLOW state that loses its wall takes a wander distance."""

    first: jnp.ndarray  # int32
    second: jnp.ndarray  # int32
    third: jnp.ndarray  # int32


class Command(NamedTuple):
    """The action's desired state: ``setVel(speed)`` and ``setDeltaHeading(delta)``."""

    speed_mm_s: jnp.ndarray  # int32
    delta_heading_deg: jnp.ndarray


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


class Readings(NamedTuple):
    """The three sector readings of a cycle (mm; -1 for an empty sector)."""

    left: jnp.ndarray
    right: jnp.ndarray
    front: jnp.ndarray


def random_between(raw, low, high):
    """The seed's ``rand() % (max - min + 1) + min`` on a raw draw."""
    return raw % (high - low + 1) + low


def draws(rand: crand.State) -> Draws:
    """The next three ``rand()`` values (not yet consumed)."""
    first, second, third = crand.peek(rand)
    return Draws(first, second, third)


def init(srand, params: FsmParams, dtype=jnp.float32) -> FsmState:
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


def read_sectors(sonar_mm, params: FsmParams) -> Readings:
    """``getClosestSonarRange`` for the seed's left, right and front sectors."""
    th = jnp.asarray(SONAR_TABLE[:, 2], sonar_mm.dtype)

    def sector(bounds):
        return aria.closest_sonar_range(sonar_mm, th, bounds[0], bounds[1])

    return Readings(sector(params.left_sector), sector(params.right_sector),
                    sector(params.front_sector))


def _update_pid(gains: Gains, pid: PidState, slot, error, position, variant: str):
    """``updatePID(error, position)`` on PID slot ``slot``; returns (output, new pid)."""
    d_prev = pid.d_state[slot]
    if variant == "fixed":
        # No kick: on the first cycle of a wall the derivative starts from this reading.
        d_prev = jnp.where(pid.primed[slot], d_prev, position)
    i_state = pid.i_state[slot] + error
    i_state = jnp.where(i_state > gains.i_max, gains.i_max,
                        jnp.where(i_state < gains.i_min, gains.i_min, i_state))
    output = gains.p * error + gains.i * i_state - gains.d * (position - d_prev)
    new_pid = PidState(
        d_state=pid.d_state.at[slot].set(position),
        i_state=pid.i_state.at[slot].set(i_state),
        primed=pid.primed.at[slot].set(True),
    )
    return output, new_pid


def _restart_wander(state: FsmState, obs: Observation, new_distance=None) -> FsmState:
    """Back to WANDER from here: a new wander origin (and, if given, a new distance)."""
    return state._replace(
        mode=jnp.int32(WANDER),
        start_wander_x_mm=obs.x_mm.astype(state.start_wander_x_mm.dtype),
        start_wander_y_mm=obs.y_mm.astype(state.start_wander_y_mm.dtype),
        wander_distance_mm=(state.wander_distance_mm if new_distance is None
                            else new_distance.astype(state.wander_distance_mm.dtype)),
    )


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
    new_distance = random_between(draws.first, params.wander_min_mm, params.wander_max_mm)
    lost_wall = _restart_wander(
        state._replace(speed_mm_s=jnp.int32(params.full_speed_mm_s)), obs, new_distance)
    state = jax.tree.map(lambda a, b: jnp.where(near_wall, a, b), following, lost_wall)

    obstacle = readings.front < params.obstacle_distance_mm + params.obstacle_lookahead_mm
    blocked = state._replace(
        mode=jnp.int32(OBSTACLE_INFRONT), speed_mm_s=jnp.int32(0),
        delta_heading_deg=jnp.zeros((), dtype),
        obstacle_left=readings.left < readings.right)
    return jax.tree.map(lambda a, b: jnp.where(obstacle, a, b), blocked, state)


def _wander(params, state, obs, readings, distance_squared):
    dtype = state.delta_heading_deg.dtype
    state = state._replace(speed_mm_s=jnp.int32(params.full_speed_mm_s),
                           delta_heading_deg=jnp.zeros((), dtype))
    obstacle = readings.front < params.obstacle_distance_mm + params.obstacle_lookahead_mm
    wall_left = readings.left < params.find_wall_distance_mm
    wall_right = readings.right < params.find_wall_distance_mm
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


def _obstacle_in_front(params, state, obs, readings):
    dtype = state.delta_heading_deg.dtype
    turn = jnp.where(state.obstacle_left, -params.avoid_turn_deg, params.avoid_turn_deg)
    state = state._replace(speed_mm_s=jnp.int32(0), delta_heading_deg=turn.astype(dtype))
    clear = readings.front >= params.obstacle_distance_mm + params.obstacle_lookahead_mm
    return jax.tree.map(lambda a, b: jnp.where(clear, a, b),
                        _restart_wander(state, obs), state)


def _turn_randomly(params, state, obs, draws):
    dtype = state.delta_heading_deg.dtype
    angle = random_between(draws.first, params.turn_min_deg, params.turn_max_deg)
    angle = jnp.where(random_between(draws.second, 0, 1) == 0, -angle, angle)
    state = state._replace(speed_mm_s=jnp.int32(0), delta_heading_deg=angle.astype(dtype))
    done = obs.time_ms - state.started_random_ms > params.turn_duration_ms
    new_distance = random_between(draws.third, params.wander_min_mm, params.wander_max_mm)
    return jax.tree.map(lambda a, b: jnp.where(done, a, b),
                        _restart_wander(state, obs, new_distance), state)


def transition(gains: Gains, params: FsmParams, state: FsmState, obs: Observation,
               draws: Draws, variant: str = "seed") -> tuple[FsmState, Command, Readings]:
    """One call of ``FSM::fire``: the next state, the command, and the sector readings.

    Deterministic given ``draws``; `step` draws them from a key.
    """
    readings = read_sectors(obs.sonar_mm, params)
    # distanceBetween(...) > wanderDistance, compared squared: sqrt in float32 can round
    # an exact Pythagorean distance up past the (whole-mm) wander distance.
    dx, dy = state.start_wander_x_mm - obs.x_mm, state.start_wander_y_mm - obs.y_mm
    distance_squared = dx * dx + dy * dy
    branches = [None] * 5
    branches[WANDER] = _wander(params, state, obs, readings, distance_squared)
    branches[FOLLOW_WALL_LEFT] = _follow(gains, params, state, obs, draws, readings, 0,
                                         variant)
    branches[FOLLOW_WALL_RIGHT] = _follow(gains, params, state, obs, draws, readings, 1,
                                          variant)
    branches[OBSTACLE_INFRONT] = _obstacle_in_front(params, state, obs, readings)
    branches[TURN_RANDOMLY] = _turn_randomly(params, state, obs, draws)
    which = [state.mode == mode for mode in range(5)]
    new_state = jax.tree.map(lambda *leaves: jnp.select(which, leaves, leaves[0]), *branches)
    if variant == "fixed":
        # A wall's derivative memory is forgotten when its FOLLOW episode ends.
        following = jnp.array([new_state.mode == FOLLOW_WALL_LEFT,
                               new_state.mode == FOLLOW_WALL_RIGHT])
        new_state = new_state._replace(
            pid=new_state.pid._replace(primed=new_state.pid.primed & following))
    command = Command(new_state.speed_mm_s, new_state.delta_heading_deg)
    return new_state, command, readings


def rand_calls(params: FsmParams, state: FsmState, obs: Observation, readings: Readings):
    """How many times the cycle's branch of ``fire`` calls ``rand()``."""
    turning = 2 + (obs.time_ms - state.started_random_ms > params.turn_duration_ms)
    lost = 2.0 * params.follow_wall_distance_mm
    return jnp.select(
        [state.mode == TURN_RANDOMLY,
         (state.mode == FOLLOW_WALL_LEFT) & (readings.left >= lost),
         (state.mode == FOLLOW_WALL_RIGHT) & (readings.right >= lost)],
        [turning, 1, 1], 0).astype(jnp.int32)


def step(gains: Gains, params: FsmParams, state: FsmState, obs: Observation,
         variant: str = "seed") -> tuple[FsmState, Command, Readings]:
    """One control cycle, its random draws taken from (and consumed in) the state's
    ``rand()``."""
    new_state, command, readings = transition(gains, params, state, obs, draws(state.rand),
                                              variant)
    consumed = rand_calls(params, state, obs, readings)
    return new_state._replace(rand=crand.advance(state.rand, consumed)), command, readings
