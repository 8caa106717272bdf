"""The batch: robots x maps x gain sets flattened into one vmapped, jitted rollout, with
MJX computing the contacts inside it (`advance`), or one cycle at a time for an engine that
computes them outside (`cycle_batch`)."""

from __future__ import annotations

import contextlib
import functools
import io
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from mjxbot import controllers, world
from mjxbot.robot import mjcf
from mjxbot.sim.core import Actuation, Carry, CycleInfo, SimConfig, cycle, finish, init

with contextlib.redirect_stdout(io.StringIO()):  # MJX prints when warp is absent
    from mujoco import mjx


class Physics(NamedTuple):
    """The robot's MJX model, a data template and the ids of its contact slots."""

    model: object  # mjx.Model
    data: object  # mjx.Data
    slot_ids: jnp.ndarray


def put_physics(rb: mjcf.Robot) -> Physics:
    """The robot's model on this process's first device."""
    device = jax.local_devices()[0]
    mx = mjx.put_model(rb.model, device=device)
    slots = jax.device_put(jnp.asarray(rb.slot_geoms), device)
    return Physics(mx, mjx.make_data(mx, device=device), slots)


def contact_mjx(physics: Physics, act: Actuation):
    """Whether the robot at ``act.qpos`` touches a slot (MJX kinematics and collision)."""
    mx = physics.model
    pos, size = mjcf.slot_fields(mx.geom_pos, mx.geom_size, physics.slot_ids, act.slots)
    m = mx.replace(geom_pos=pos.astype(mx.geom_pos.dtype),
                   geom_size=size.astype(mx.geom_size.dtype))
    d = physics.data.replace(qpos=act.qpos.astype(physics.data.qpos.dtype))
    d = mjx.collision(m, mjx.kinematics(m, d))
    return jnp.any(d._impl.contact.dist < 0.0)


class BatchState(NamedTuple):
    """A batch of robots between calls of `advance` (leading axis: robots)."""

    carry: Carry
    touched: jnp.ndarray  # (B,) bool


@functools.partial(jax.jit, static_argnames=("cfg",))
def start(cfg: SimConfig, w: world.World, map_index, keys, poses=None,
          srands=None) -> BatchState:
    """Robots at their start poses, standing still: ``poses`` (B, 3) where given (rows of
    NaN: none), else drawn from their keys; ``srands`` (B,) seed their ``rand()``."""
    scn = world.scenario(w, map_index)
    carry, touched = jax.vmap(functools.partial(init, cfg, w))(scn, keys, poses, srands)
    return BatchState(carry, touched)


def advance_batch(cfg: SimConfig, physics: Physics, w: world.World, map_index,
                  gains: controllers.Params, state: BatchState, n_cycles) -> BatchState:
    """``n_cycles`` more control cycles for every robot of the batch.

    Gains, maps and the number of cycles are traced: changing them never recompiles.
    `advance` is this function jitted, with the state donated.
    """
    scn = world.scenario(w, map_index)

    def one(scn, gains, carry, touched):
        def body(_, s):
            carry, touched = s
            carry, act, _ = cycle(cfg, w, scn, gains, carry, touched)
            return carry, contact_mjx(physics, act)

        return jax.lax.fori_loop(0, n_cycles, body, (carry, touched))

    return BatchState(*jax.vmap(one)(scn, gains, *state))


# The batch's state is donated: each call reuses the memory of the last.
advance = jax.jit(advance_batch, static_argnames=("cfg",), donate_argnames=("state",))


@functools.partial(jax.jit, static_argnames=("cfg",))
def step_mjx(cfg: SimConfig, physics: Physics, w: world.World, map_index,
             gains: controllers.Params, carry: Carry, touched):
    """One cycle of every robot with MJX's contacts, and its trace."""
    scn = world.scenario(w, map_index)

    def one(scn, gains, carry, touched):
        carry, act, info = cycle(cfg, w, scn, gains, carry, touched)
        return carry, contact_mjx(physics, act), info

    return jax.vmap(one)(scn, gains, carry, touched)


@functools.partial(jax.jit, static_argnames=("cfg",), donate_argnames=("carry",))
def cycle_batch(cfg: SimConfig, w: world.World, map_index, gains: controllers.Params,
                carry: Carry, touched) -> tuple[Carry, Actuation, CycleInfo]:
    """One cycle of every robot of a batch, for an engine that computes the contacts
    outside the jitted program (`engines.MujocoEngine`)."""
    scn = world.scenario(w, map_index)
    return jax.vmap(functools.partial(cycle, cfg, w))(scn, gains, carry, touched)


@functools.partial(jax.jit, static_argnames=("cfg",))
def results(cfg: SimConfig, state: BatchState) -> dict:
    """Per-robot metrics of a batch, with its final poses under ``"pose"``."""
    out = jax.vmap(functools.partial(finish, cfg))(state.carry)
    return {**out, "pose": state.carry.move.start}


class Batch(NamedTuple):
    """A robots x maps x gain-sets batch, flattened (gain-major, then map, then robot)."""

    map_index: np.ndarray  # (B,) int32
    gain_index: np.ndarray  # (B,) int32
    robot_index: np.ndarray  # (B,) int32
    keys: jax.Array  # (B,) one per (map, robot): shared by all gain sets


def robot_key(seed, map_index, robot_index) -> jax.Array:
    """The key of robot ``robot_index`` on map ``map_index``: the same for every gain set."""
    return jax.random.fold_in(jax.random.fold_in(jax.random.key(seed), map_index),
                              robot_index)


def plan(n_robots: int, n_maps: int, n_gain_sets: int, seed: int) -> Batch:
    """Index arrays and keys for every (gain set, map, robot) combination."""
    g, m, r = np.meshgrid(np.arange(n_gain_sets), np.arange(n_maps), np.arange(n_robots),
                          indexing="ij")
    g, m, r = (a.reshape(-1).astype(np.int32) for a in (g, m, r))
    keys = _robot_keys(np.uint32(int(seed) % 2**32), m, r)  # as `jax.random.key(seed)`
    return Batch(m, g, r, keys)


# Jitted, as everything run once per batch: one compile per batch shape instead of an
# eager compile of each operation.
_robot_keys = jax.jit(jax.vmap(robot_key, in_axes=(None, 0, 0)))


@jax.jit
def gather_gains(gain_sets: controllers.Params, index) -> controllers.Params:
    """Per-robot parameters from a pytree of (G,) parameter sets."""
    return jax.tree.map(lambda a: jnp.asarray(a, jnp.float32)[index], gain_sets)
