"""One robot in plain MuJoCo (the C library, on the CPU), with the batch's own cycle.

`sim.cycle` (sonar, controller, motion model, metrics) runs jitted for a single robot;
between cycles C MuJoCo's kinematics and collision detection say whether the robot
touches a solid at the pose it is to move to, as MJX does in the batch.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import jax
import jax.numpy as jnp
import mujoco
import numpy as np

from mjxbot import controller, robot, sim, world


class Trace(NamedTuple):
    """A replay's per-cycle record (NumPy)."""

    time_s: np.ndarray  # (T,)
    pose: np.ndarray  # (T, 3) x m, y m, heading rad the cycle sensed from
    mode: np.ndarray  # (T,) FSM state the cycle started in
    speed_mm_s: np.ndarray  # (T,) commanded
    delta_heading_deg: np.ndarray  # (T,) commanded
    left_mm: np.ndarray  # (T,) sector readings
    right_mm: np.ndarray
    front_mm: np.ndarray
    sonar_mm: np.ndarray  # (T, 32)
    stalled: np.ndarray  # (T,) bool: the move into this cycle was blocked by a wall


@functools.partial(jax.jit, static_argnames=("cfg",))
def _cycle(cfg, w, scn, gains, carry, touched):
    return sim.cycle(cfg, w, scn, gains, carry, touched)


@functools.partial(jax.jit, static_argnames=("cfg", "use_start"))
def _init(cfg, scn, key, start, use_start):
    return sim.init(cfg, scn, key, start if use_start else None)


def contact(model: mujoco.MjModel, data: mujoco.MjData, slots: np.ndarray,
            act: sim.Actuation) -> bool:
    """Whether the robot at ``act.qpos`` touches a slot (C MuJoCo)."""
    robot.write_slots(model, slots, act.slots)
    data.qpos[:] = np.asarray(act.qpos, np.float64)
    mujoco.mj_kinematics(model, data)
    mujoco.mj_collision(model, data)
    return bool(np.any(data.contact.dist[: data.ncon] < 0.0))


class Replay:
    """A single robot with C MuJoCo contacts; `run` simulates and records a trace."""

    def __init__(self, cfg: sim.SimConfig, m, gains: controller.Gains, seed: int,
                 start: np.ndarray | None = None, map_index: int = 0, robot_index: int = 0):
        """``m`` is the map; ``seed``, ``map_index`` and ``robot_index`` pick the key as
        the batch does."""
        self.cfg = cfg
        self.world = jax.tree.map(jnp.asarray, world.build([m]))
        self.scn = jax.tree.map(lambda a: a[0], self.world.scenarios)
        self.gains = jax.tree.map(lambda v: jnp.asarray(v, jnp.float32), gains)
        self.rb = robot.build(cfg.physics)
        self.model = self.rb.model
        self.data = mujoco.MjData(self.model)
        key = sim.robot_key(seed, map_index, robot_index)
        use_start = start is not None
        placeholder = jnp.zeros(3, jnp.float32) if start is None else jnp.asarray(start)
        self.carry, self.touched = _init(cfg, self.scn, key, placeholder, use_start)
        self.data.qpos[:] = np.asarray(self.carry.move.start, np.float64)
        mujoco.mj_forward(self.model, self.data)

    def run(self, n_cycles: int, on_cycle=None) -> tuple[dict, Trace]:
        """Simulates ``n_cycles``; ``on_cycle(data)`` is called after each (the viewer)."""
        infos = []
        for _ in range(n_cycles):
            self.carry, act, info = _cycle(self.cfg, self.world, self.scn, self.gains,
                                           self.carry, self.touched)
            self.touched = jnp.bool_(contact(self.model, self.data, self.rb.slot_geoms, act))
            infos.append(info)
            if on_cycle is not None:
                on_cycle(self.data)
        result = jax.tree.map(np.asarray, sim.finish(self.cfg, self.carry))
        return result, _trace(infos)


def _trace(infos) -> Trace:
    stacked = jax.tree.map(lambda *xs: np.stack([np.asarray(x) for x in xs]), *infos)
    n = len(infos)
    return Trace(
        time_s=np.arange(n) * sim.PERIOD_S, pose=stacked.pose, mode=stacked.mode,
        speed_mm_s=stacked.command.speed_mm_s,
        delta_heading_deg=stacked.command.delta_heading_deg,
        left_mm=stacked.readings.left, right_mm=stacked.readings.right,
        front_mm=stacked.readings.front, sonar_mm=stacked.sonar_mm,
        stalled=stacked.stalled)
