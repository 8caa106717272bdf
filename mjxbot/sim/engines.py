"""Who computes the contacts: MJX inside the jitted rollout, or C MuJoCo on all cores.

Both run the same `sim.cycle` (vmapped and jitted) for the controller side and put the
same contact slots around the same poses; they differ only in who then says whether the
robot touches a slot:

- ``mjx``: `sim.contact_mjx` inside the rollout's loop; the whole rollout is one XLA
  program, on any JAX device (the choice on a GPU or TPU);
- ``mujoco``: MuJoCo's own batch of simulations (`mujoco.batch.Batch`), one per robot,
  each with its slots written into its expanded model fields, its position stage
  (kinematics and collision) computed on a thread pool over all cores, and a contact
  sensor reporting the deepest contact. The rollout returns to Python once a cycle.
  On a CPU it is the faster one (docs/BENCHMARKS.md), so ``auto`` picks it there (on
  one host: a multi-host run takes ``mjx``).

Both are an `Engine`: bound when made to the settings, the world and the robots' maps, so
a call passes only the gains, the state and the number of cycles.
"""

from __future__ import annotations

import abc

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from mujoco import batch as mj_batch

from mjxbot import sim, world
from mjxbot.errors import InputError
from mjxbot.robot import mjcf

ENGINES = ("auto", "mjx", "mujoco")


def resolve(name: str) -> str:
    """The engine ``name`` stands for: ``auto`` is ``mujoco`` on one CPU host, else
    ``mjx``."""
    if name not in ENGINES:
        raise InputError(f"engine '{name}' is not one of {', '.join(ENGINES)}")
    if name == "auto":
        one_cpu_host = jax.default_backend() == "cpu" and jax.process_count() == 1
        return "mujoco" if one_cpu_host else "mjx"
    return name


class Engine(abc.ABC):
    """A batch of robots bound at construction to its settings, world and maps (one map
    index per robot); a call passes the gains, the state and the number of cycles."""

    name: str

    def __init__(self, cfg: sim.SimConfig, w: world.World, map_index):
        self.cfg, self.world, self.map_index = cfg, w, map_index

    @property
    def n_robots(self) -> int:
        return int(self.map_index.shape[0])

    def start(self, keys, poses=None, srands=None) -> sim.BatchState:
        """The robots at their start poses, standing still (`sim.start`)."""
        return sim.start(self.cfg, self.world, self.map_index, keys, poses, srands)

    @abc.abstractmethod
    def step(self, gains, state: sim.BatchState) -> tuple[sim.BatchState, sim.CycleInfo]:
        """One cycle, with its trace (for replays)."""

    @abc.abstractmethod
    def advance(self, gains, state: sim.BatchState, n_cycles: int) -> sim.BatchState:
        """``n_cycles`` more cycles of every robot."""

    def memory_analysis(self, gains, state: sim.BatchState, n_cycles: int):
        """What the compiled rollout holds in memory (XLA's analysis), where the whole
        rollout is one program; else None."""
        return None


class MjxEngine(Engine):
    name = "mjx"

    def __init__(self, rb: mjcf.Robot, cfg: sim.SimConfig, w: world.World, map_index,
                 place=lambda tree: tree):
        super().__init__(cfg, w, map_index)
        self.physics = place(sim.put_physics(rb))

    def _args(self, gains):
        return self.cfg, self.physics, self.world, self.map_index, gains

    def advance(self, gains, state: sim.BatchState, n_cycles: int) -> sim.BatchState:
        return sim.advance(*self._args(gains), state, n_cycles)

    def step(self, gains, state: sim.BatchState):
        carry, touched, info = sim.step_mjx(*self._args(gains), *state)
        return sim.BatchState(carry, touched), info

    def memory_analysis(self, gains, state: sim.BatchState, n_cycles: int):
        return sim.advance.lower(*self._args(gains), state, n_cycles).compile(
        ).memory_analysis()


class MujocoContacts:
    """MuJoCo's batch of ``n_robots`` simulations of the robot, for its contacts."""

    def __init__(self, rb: mjcf.Robot, n_robots: int, threads: int = 0):
        if jax.process_count() > 1:
            raise InputError("the mujoco engine runs on one host; use `engine` mjx for "
                             "a multi-host run")
        self.model = mujoco.MjModel.from_xml_string(mjcf.xml(rb.robot, rb.physics,
                                                               contact_sensor=True))
        self.slots = rb.slot_geoms
        self.batch = mj_batch.Batch(self.model, nsim=n_robots, nthread=threads)
        self.pos, self.size = self.batch.expand("geom_pos"), self.batch.expand("geom_size")
        self.rbound, self.aabb = (self.batch.expand("geom_rbound"),
                                  self.batch.expand("geom_aabb"))
        self.qpos, self.sensor = self.batch.bind("qpos"), self.batch.bind("sensordata")

    def contacts(self, act: sim.Actuation) -> np.ndarray:
        """Whether each robot at ``act.qpos`` touches one of its slots (bool, (B,))."""
        pos = np.asarray(act.slots.pos, np.float64)
        size = np.asarray(act.slots.size, np.float64)
        self.pos[:, self.slots] = pos
        self.size[:, self.slots] = size
        self.rbound[:, self.slots] = np.linalg.norm(size, axis=-1)
        self.aabb[:, self.slots, :3] = 0.0
        self.aabb[:, self.slots, 3:] = size
        self.qpos[:] = np.asarray(act.qpos, np.float64)
        self.batch.forward(stage=mujoco.mjtStage.mjSTAGE_POS.value)
        return (self.sensor[:, 0] > 0) & (self.sensor[:, 1] < 0.0)


class MujocoEngine(Engine):
    name = "mujoco"

    def __init__(self, rb: mjcf.Robot, cfg: sim.SimConfig, w: world.World, map_index,
                 threads: int = 0):
        super().__init__(cfg, w, map_index)
        self.mujoco = MujocoContacts(rb, self.n_robots, threads)

    def step(self, gains, state: sim.BatchState):
        carry, act, info = sim.cycle_batch(self.cfg, self.world, self.map_index, gains,
                                           *state)
        return sim.BatchState(carry, jnp.asarray(self.mujoco.contacts(act))), info

    def advance(self, gains, state: sim.BatchState, n_cycles: int) -> sim.BatchState:
        for _ in range(n_cycles):
            state, _ = self.step(gains, state)
        return state


def make(name: str, rb: mjcf.Robot, cfg: sim.SimConfig, w: world.World, map_index,
         place=lambda tree: tree) -> Engine:
    """The engine ``name`` (resolved) for the robots of ``map_index``, one map index per
    robot; ``place`` puts what every robot reads where the robots run (`MjxEngine`)."""
    name = resolve(name)
    if name == "mjx":
        return MjxEngine(rb, cfg, w, map_index, place)
    return MujocoEngine(rb, cfg, w, map_index)
