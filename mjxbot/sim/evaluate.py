"""Batch evaluation: gain sets x maps x robots in one MJX batch, run in chunks of cycles."""

from __future__ import annotations

import time
from collections.abc import Callable

import jax
import jax.numpy as jnp
import numpy as np

from mjxbot import config, controllers, sim, world
from mjxbot.errors import SettingError
from mjxbot.maps import Map
from mjxbot.robot import mjcf
from mjxbot.sim import engines
from mjxbot.sim.sharding import gather, replicate, spread

# Chunks of cycles per call of `sim.advance`: small enough for a live progress bar, large
# enough that the calls' overhead does not show.
CHUNKS = 20


class Evaluator:
    """A compiled batch for fixed maps, robots per map and settings; gains vary freely."""

    def __init__(self, maps: list[Map], cfg: sim.SimConfig, n_robots: int,
                 engine: str = "auto"):
        cfg.physics.validate()
        if n_robots < 1:
            raise SettingError("robots", f"must be at least 1, got {n_robots}")
        self.maps, self.cfg, self.n_robots = maps, cfg, n_robots
        self.robot = mjcf.build(cfg.robot, cfg.physics)
        self.engine_name = engines.resolve(engine)
        self.world = replicate(jax.tree.map(jnp.asarray, world.build(maps, cfg.robot)))
        self.engines: dict[int, engines.Engine] = {}  # by the number of gain sets
        self.compile_s = self.run_s = 0.0  # of the last run
        self.sharding = None  # how the last run's robots were spread over devices

    def run(self, gain_sets: controllers.Params, seconds: float, seed: int,
            progress: Callable[[int, int, float], None] | None = None,
            starts: np.ndarray | None = None, srands: np.ndarray | None = None) -> dict:
        """Per-robot metrics with leading axes (gain set, map, robot), as NumPy, with
        each robot's start (``start_pose``) and final pose (``pose``), SI.

        ``gain_sets`` holds (G,) arrays, one per parameter of the controller. The keys
        depend on the seed, map and robot only, so every gain set meets the same start
        poses and random draws. ``starts`` (maps, robots, 3), SI, places the robots
        instead of drawing their start poses; ``srands``
        (robots,) seeds each robot's controller ``rand()`` as a C program's ``srand``
        would (else a seed drawn from its key).
        ``progress(done_cycles, total_cycles, elapsed_s)`` is called after each chunk;
        ``elapsed_s`` and `run_s` leave out compilation, which `compile_s` holds.
        """
        total = config.cycles(seconds)
        gain_sets = jax.tree.map(lambda a: jnp.atleast_1d(jnp.asarray(a, jnp.float32)),
                                 gain_sets)
        n_sets = int(jax.tree.leaves(gain_sets)[0].shape[0])
        batch = sim.plan(self.n_robots, len(self.maps), n_sets, seed)
        n = len(batch.map_index)
        if starts is None:
            poses = np.full((n, 3), np.nan, np.float32)
        else:
            starts = np.asarray(starts, np.float32)
            if starts.shape != (len(self.maps), self.n_robots, 3):
                raise ValueError(f"starts must be (maps, robots, 3), got {starts.shape}")
            poses = starts[batch.map_index, batch.robot_index]
        if srands is None:
            seeds = srands_of(batch.keys)
        else:
            seeds = jnp.asarray(np.asarray(srands, np.uint32)[batch.robot_index])
        gains, map_index, key_data, poses, seeds = spread(
            (sim.gather_gains(gain_sets, batch.gain_index), jnp.asarray(batch.map_index),
             jax.random.key_data(batch.keys), jnp.asarray(poses), seeds), n)
        keys = jax.random.wrap_key_data(key_data)
        if n_sets not in self.engines:  # the gain sets fix the robots' maps
            self.engines[n_sets] = engines.make(self.engine_name, self.robot, self.cfg,
                                                self.world, map_index, replicate)
        engine = self.engines[n_sets]
        state = engine.start(keys, poses, seeds)
        start_pose = gather(state.carry.move.start)  # before `advance` donates the state
        began = time.perf_counter()
        state = engine.advance(gains, state, 1 if engine.name == "mujoco" else 0)  # compiles
        jax.block_until_ready(state.touched)
        self.compile_s = time.perf_counter() - began
        done = 1 if engine.name == "mujoco" else 0  # the compiling call ran one cycle
        chunk = max(1, -(-total // CHUNKS))
        began = time.perf_counter()
        while done < total:
            step = min(chunk, total - done)
            state = engine.advance(gains, state, step)
            done += step
            if progress is not None:
                jax.block_until_ready(state.touched)
                progress(done, total, time.perf_counter() - began)
        jax.block_until_ready(state.touched)
        self.run_s = time.perf_counter() - began
        self.sharding = state.touched.sharding
        out = {**gather(sim.results(self.cfg, state)), "start_pose": start_pose}
        shape = (n_sets, len(self.maps), self.n_robots)
        return {k: np.asarray(v)[:n].reshape(shape + np.shape(v)[1:])
                for k, v in out.items()}


@jax.jit
@jax.vmap
def srands_of(key):
    """Each robot's ``srand`` seed, drawn from its key, as a batch draws it."""
    return jax.random.bits(jax.random.fold_in(key, 1), dtype=jnp.uint32)


def gain_sets_of(gains: list[controllers.Params]) -> controllers.Params:
    """A list of parameter sets (dicts with the same names) as one dict of (G,) arrays."""
    return {name: np.array([g[name] for g in gains], np.float32) for name in gains[0]}
