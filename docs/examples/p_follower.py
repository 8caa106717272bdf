"""A small controller of one's own: follow the nearer wall with a P term, stop and turn
when something is ahead. Load it with ``--controller docs/examples/p_follower.py``.

It reads the same sectors as the seed (`read_sectors`), keeps its state in a NamedTuple
and reports its mode as one of the shared FSM states, so every metric means what it does
for the built-in controllers. Its C++ twin, an ARIA action, is ``p_follower.cpp`` and
``p_follower.h`` beside it: ``mjxbot parity`` checks the two agree, ``mjxbot mobilesim``
runs the twin in MobileSim.
"""

from typing import NamedTuple

import jax.numpy as jnp

from mjxbot.controllers import (
    FOLLOW_WALL_LEFT,
    FOLLOW_WALL_RIGHT,
    OBSTACLE_INFRONT,
    WANDER,
    Command,
    Controller,
    Parameter,
)
from mjxbot.controllers.base import read_sectors


class State(NamedTuple):
    mode: jnp.ndarray  # int32, one of the shared states


class PFollower(Controller):
    name = "p_follower"
    cpp_sources = ("p_follower.cpp",)  # beside this file; p_follower.h declares the class
    cpp_class = "PFollower"
    parameters = (
        Parameter("p", 0.1, (0.0, 5.0), (0.01, 1.0),
                  unit="deg of heading change per cycle per mm of error"),
        Parameter("speed_mm_s", 300.0, (50.0, 750.0), (100.0, 600.0), "linear",
                  unit="mm/s while following or wandering"),
    )

    def init(self, srand, dtype=jnp.float32) -> State:
        return State(mode=jnp.int32(WANDER))

    def step(self, params, state, obs):
        fsm = self.fsm  # the seed's thresholds: 500 mm setpoint, 1 m to find a wall
        readings = read_sectors(obs, fsm)
        left_nearer = readings.left <= readings.right
        side = jnp.where(left_nearer, readings.left, readings.right)
        blocked = readings.front < fsm.obstacle_distance_mm + fsm.obstacle_lookahead_mm
        near = side < fsm.find_wall_distance_mm
        mode = jnp.select([blocked, near & left_nearer, near],
                          [OBSTACLE_INFRONT, FOLLOW_WALL_LEFT, FOLLOW_WALL_RIGHT], WANDER)
        # Left wall: too close (positive error) turns right; right wall: turns left.
        turn = params["p"] * (fsm.follow_wall_distance_mm - side)
        turn = jnp.where(left_nearer, -turn, turn)
        delta = jnp.select([blocked, near], [fsm.avoid_turn_deg, turn], 0.0)
        speed = jnp.where(blocked, 0, params["speed_mm_s"]).astype(jnp.int32)
        command = Command(speed, delta.astype(jnp.float32))
        return State(mode=mode.astype(jnp.int32)), command, readings


CONTROLLER = PFollower()
