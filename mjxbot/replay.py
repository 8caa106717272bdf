"""One robot in plain MuJoCo (the C library, on the CPU), with the batch's own cycle.

`sim.cycle` (sonar, controller, motion model, metrics) runs jitted for a single robot;
between cycles ``mujoco.mj_step`` advances the same model the MJX batch uses.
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
    pose: np.ndarray  # (T, 3) x m, y m, heading rad at the start of each cycle
    mode: np.ndarray  # (T,) FSM state the cycle started in
    speed_mm_s: np.ndarray  # (T,) commanded
    delta_heading_deg: np.ndarray  # (T,) commanded
    left_mm: np.ndarray  # (T,) sector readings
    right_mm: np.ndarray
    front_mm: np.ndarray
    contact: np.ndarray  # (T,) bool: touching a wall during the cycle


@functools.partial(jax.jit, static_argnames=("cfg",))
def _cycle(cfg, scn, gains, carry, readout):
    return sim.cycle(cfg, scn, gains, carry, readout)


@functools.partial(jax.jit, static_argnames=("cfg", "use_start"))
def _init(cfg, scn, key, start, use_start):
    return sim.init(cfg, scn, key, start if use_start else None)


def touching(data: mujoco.MjData) -> bool:
    """Whether any robot-wall contact penetrates (every contact pair is robot-wall)."""
    return bool(np.any(data.contact.dist[: data.ncon] < 0.0))


class Replay:
    """A single robot stepped by C MuJoCo; `run` simulates and records a trace."""

    def __init__(self, cfg: sim.SimConfig, scn: world.Scenario, gains: controller.Gains,
                 seed: int, start: np.ndarray | None = None, map_index: int = 0,
                 robot_index: int = 0):
        """``seed``, ``map_index`` and ``robot_index`` pick the key as the batch does."""
        self.cfg, self.scn = cfg, jax.tree.map(jnp.asarray, scn)
        self.gains = jax.tree.map(lambda v: jnp.asarray(v, jnp.float32), gains)
        self.rb = robot.build(cfg.physics)
        self.model = self.rb.model
        self.data = mujoco.MjData(self.model)
        key = sim.robot_key(seed, map_index, robot_index)
        use_start = start is not None
        placeholder = jnp.zeros(3, jnp.float32) if start is None else jnp.asarray(start)
        self.carry, self.readout = _init(cfg, self.scn, key, placeholder, use_start)
        self.data.qpos[:] = np.asarray(self.readout.qpos, np.float64)
        mujoco.mj_forward(self.model, self.data)

    def _physics(self, act: sim.Actuation) -> sim.Readout:
        robot.write_slots(self.model, self.rb.slot_geoms, act.slots)
        self.data.ctrl[:] = np.asarray(act.ctrl, np.float64)
        touched = False
        for _ in range(self.cfg.physics.substeps):
            mujoco.mj_step(self.model, self.data)
            touched |= touching(self.data)
        return sim.Readout(jnp.asarray(self.data.qpos, jnp.float32),
                           jnp.asarray(self.data.qvel, jnp.float32), jnp.bool_(touched))

    def run(self, n_cycles: int, on_cycle=None) -> tuple[dict, Trace]:
        """Simulates ``n_cycles``; ``on_cycle(data)`` is called after each (the viewer)."""
        rows = []
        for _ in range(n_cycles):
            self.carry, act, info = _cycle(self.cfg, self.scn, self.gains, self.carry,
                                           self.readout)
            self.readout = self._physics(act)
            rows.append((info, bool(self.readout.touched)))
            if on_cycle is not None:
                on_cycle(self.data)
        result = jax.tree.map(np.asarray, sim.finish(self.cfg, self.carry, self.readout))
        return result, _trace(rows)


def _trace(rows) -> Trace:
    infos = jax.tree.map(lambda *xs: np.stack([np.asarray(x) for x in xs]),
                         *[info for info, _ in rows])
    n = len(rows)
    return Trace(
        time_s=np.arange(n) * sim.PERIOD_S, pose=infos.pose, mode=infos.mode,
        speed_mm_s=infos.command.speed_mm_s, delta_heading_deg=infos.command.delta_heading_deg,
        left_mm=infos.readings.left, right_mm=infos.readings.right,
        front_mm=infos.readings.front, contact=np.array([touched for _, touched in rows]))
