"""One robot in plain MuJoCo (the C library, on the CPU), with the batch's own cycle.

`sim.cycle` (sonar, controller, motion model, metrics) runs jitted for a single robot;
between cycles C MuJoCo's kinematics and collision detection (`engines.MujocoEngine`)
say whether the robot touches a solid at the pose it is to move to.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import mujoco
import numpy as np

from mjxbot import controllers, sim, world
from mjxbot.config import CONTROL_PERIOD_S
from mjxbot.robot import mjcf
from mjxbot.sim import engines, evaluate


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
    sonar_mm: np.ndarray  # (T, N): ARIA's sonar table's readings
    stalled: np.ndarray  # (T,) bool: the move into this cycle was blocked by a wall


class Replay:
    """A single robot with C MuJoCo's contacts; `run` simulates and records a trace."""

    def __init__(self, cfg: sim.SimConfig, m, gains: controllers.Params, seed: int,
                 start: np.ndarray | None = None, map_index: int = 0, robot_index: int = 0,
                 engine: str = "mujoco", srand: int | None = None):
        """``m`` is the map; ``seed``, ``map_index`` and ``robot_index`` pick the key, and
        with it the start, the sonar noise and the ``rand()`` seed, as the batch does
        (``srand`` seeds ``rand()`` instead, as a C program's ``srand`` would);
        ``engine`` computes the contacts (`mjxbot.engines`)."""
        self.cfg = cfg
        self.world, _ = world.one_map(m, cfg.robot)
        self.map_index = jnp.zeros(1, jnp.int32)
        self.gains = jax.tree.map(lambda v: jnp.full(1, v, jnp.float32), gains)
        self.rb = mjcf.build(cfg.robot, cfg.physics)
        self.engine = engines.make(engine, self.rb, cfg, self.world, self.map_index)
        key = sim.robot_key(seed, map_index, robot_index)[None]
        pose = jnp.full((1, 3), jnp.nan) if start is None else jnp.asarray(start)[None]
        seeds = evaluate.srands_of(key) if srand is None else jnp.full(1, srand, jnp.uint32)
        self.state = self.engine.start(key, pose, seeds)
        self.model = self.rb.model
        self.data = mujoco.MjData(self.model)  # what a viewer shows

    def run(self, n_cycles: int, on_cycle=None) -> tuple[dict, Trace]:
        """Simulates ``n_cycles``; ``on_cycle(data)`` is called after each (the viewer)."""
        infos = []
        for _ in range(n_cycles):
            self.state, info = self.engine.step(self.gains, self.state)
            infos.append(jax.tree.map(lambda a: np.asarray(a)[0], info))
            if on_cycle is not None:
                self.data.qpos[:] = np.asarray(self.state.carry.move.start[0], np.float64)
                mujoco.mj_forward(self.model, self.data)
                on_cycle(self.data)
        result = jax.tree.map(lambda a: np.asarray(a)[0], sim.results(self.cfg, self.state))
        return result, _trace(infos)


def _trace(infos) -> Trace:
    stacked = jax.tree.map(lambda *xs: np.stack([np.asarray(x) for x in xs]), *infos)
    n = len(infos)
    return Trace(
        time_s=np.arange(n) * CONTROL_PERIOD_S, pose=stacked.pose, mode=stacked.mode,
        speed_mm_s=stacked.command.speed_mm_s,
        delta_heading_deg=stacked.command.delta_heading_deg,
        left_mm=stacked.readings.left, right_mm=stacked.readings.right,
        front_mm=stacked.readings.front, sonar_mm=stacked.sonar_mm,
        stalled=stacked.stalled)
