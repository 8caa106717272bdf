"""The simulation: one control cycle for one robot, and the batched MJX rollout.

A cycle (100 ms) reads the physics, then, in this order:

1. MobileSim's sonar ranges from the robot's pose (whole mm);
2. the seed controller on the ARIA-side view (odometry in mm/deg, time in ms);
3. MobileSim's motion model on the command ARIA sent *last* cycle (one cycle of latency);
4. ARIA's state reflector turns this cycle's command into the next pending command;
5. the walls nearest the robot go into the physics' contact slots; metrics accumulate.

The physics then runs ``substeps`` MuJoCo steps with the actuation. `cycle` is the same
code for the MJX batch (`simulate`) and for the single robot in C MuJoCo
(`mjxbot.replay`); only who steps the physics differs.
"""

from __future__ import annotations

import contextlib
import functools
import io
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from mjxbot import aria, controller, geometry, metrics, motion, robot, sonar, units, world
from mjxbot import peoplebot as pb
from mjxbot.config import CONTROL_PERIOD_S
from mjxbot.world import WALL_HALF_THICKNESS_M

with contextlib.redirect_stdout(io.StringIO()):  # MJX prints when warp is absent
    from mujoco import mjx

PERIOD_S = CONTROL_PERIOD_S


class SimConfig(NamedTuple):
    """Everything static about a simulation; changing it recompiles."""

    physics: robot.PhysicsConfig = robot.PhysicsConfig()
    fsm: controller.FsmParams = controller.FsmParams()
    variant: str = "seed"
    sonar_noise_mm: float = 0.0
    start_mode: str = "free"
    limits: motion.MotionLimits = motion.MotionLimits()


class Readout(NamedTuple):
    """What a cycle reads from the physics."""

    qpos: jnp.ndarray  # (3,) x m, y m, heading rad
    qvel: jnp.ndarray  # (3,)
    touched: jnp.ndarray  # bool: robot-wall contact during the last interval


class Actuation(NamedTuple):
    """What a cycle writes into the physics."""

    ctrl: jnp.ndarray  # (3,) forward speed m/s, sideways speed 0, turn rate rad/s
    slots: robot.SlotGeometry


class Carry(NamedTuple):
    """One robot's state between cycles, apart from the physics."""

    fsm: controller.FsmState
    pending: aria.RobotCommand  # sent last cycle, drives the coming interval
    origin: jnp.ndarray  # (3,) world pose where odometry reads zero
    key: jax.Array
    cycle: jnp.ndarray  # int32
    metrics: metrics.Accumulator


class CycleInfo(NamedTuple):
    """A cycle's trace, for plots and tests."""

    pose: jnp.ndarray  # (3,) world pose at the start of the cycle
    mode: jnp.ndarray  # FSM state the cycle started in
    command: controller.Command
    readings: controller.Readings
    sonar_mm: jnp.ndarray  # (32,)


def init(cfg: SimConfig, scn: world.Scenario, key: jax.Array,
         start: jnp.ndarray | None = None) -> tuple[Carry, Readout]:
    """A robot at a start pose drawn from ``key`` (or at ``start``), standing still."""
    k_start, k_fsm, k_run = jax.random.split(key, 3)
    pose = world.sample_start(scn, k_start, cfg.start_mode) if start is None else start
    pose = jnp.asarray(pose, jnp.float32)
    carry = Carry(fsm=controller.init(k_fsm, cfg.fsm), pending=aria.initial_command(),
                  origin=pose, key=k_run, cycle=jnp.int32(0), metrics=metrics.init())
    return carry, Readout(pose, jnp.zeros(3, jnp.float32), jnp.bool_(False))


def observe(origin, qpos, sonar_mm, cycle) -> controller.Observation:
    """The controller's view: odometry from the start pose in mm and degrees, time in ms."""
    c, s = jnp.cos(origin[2]), jnp.sin(origin[2])
    dx, dy = qpos[0] - origin[0], qpos[1] - origin[1]
    return controller.Observation(
        sonar_mm=sonar_mm,
        x_mm=units.m_to_mm(c * dx + s * dy),
        y_mm=units.m_to_mm(-s * dx + c * dy),
        th_deg=units.rad_to_deg(motion.wrap_angle(qpos[2] - origin[2])),
        time_ms=cycle * pb.CONTROL_PERIOD_MS,
    )


def _failure(readout: Readout, clearance_m, bounds):
    x, y = readout.qpos[0], readout.qpos[1]
    speed = jnp.hypot(readout.qvel[0], readout.qvel[1])
    m = metrics.LEFT_MAP_MARGIN_M
    finite = jnp.all(jnp.isfinite(readout.qpos)) & jnp.all(jnp.isfinite(readout.qvel))
    outside = ((x < bounds[0] - m) | (y < bounds[1] - m) | (x > bounds[2] + m)
               | (y > bounds[3] + m))
    flung = (speed > metrics.FLUNG_SPEED_M_S) | (jnp.abs(readout.qvel[2])
                                                 > metrics.FLUNG_TURN_RAD_S)
    return jnp.select([~finite, outside, clearance_m < -metrics.INSIDE_WALL_M, flung],
                      [1, 2, 3, 4], 0).astype(jnp.int32)


def cycle(cfg: SimConfig, scn: world.Scenario, gains: controller.Gains, carry: Carry,
          readout: Readout) -> tuple[Carry, Actuation, CycleInfo]:
    """One 100 ms control cycle of one robot (pure; jit and vmap it from outside)."""
    key, k_draw, k_noise = jax.random.split(carry.key, 3)
    x, y, th = readout.qpos[0], readout.qpos[1], readout.qpos[2]
    walls = scn.walls
    boxes = geometry.wall_boxes(walls, WALL_HALF_THICKNESS_M)

    origins, headings = sonar.transducer_poses(x, y, th)
    sonar_mm = sonar.measure(origins, headings, boxes, walls.mask, k_noise,
                             cfg.sonar_noise_mm)
    obs = observe(carry.origin, readout.qpos, sonar_mm, carry.cycle)
    fsm, command, readings = controller.step(gains, cfg.fsm, carry.fsm, obs, k_draw,
                                             cfg.variant)

    pending = carry.pending
    speed = readout.qvel[0] * jnp.cos(th) + readout.qvel[1] * jnp.sin(th)
    turn_rate = readout.qvel[2]
    new_speed, new_turn = motion.drive(
        units.mm_to_m(pending.vel_mm_s.astype(jnp.float32)),
        units.deg_to_rad(pending.heading_deg.astype(jnp.float32)), pending.rot_stopped,
        motion.wrap_angle(th - carry.origin[2]), speed, turn_rate, PERIOD_S, cfg.limits)
    next_pending = aria.reflect(command.speed_mm_s, command.delta_heading_deg, obs.th_deg)

    footprint = geometry.transform(jnp.asarray(world.footprint_m(), jnp.float32), x, y, th)
    clearances = geometry.footprint_clearances(footprint, walls, WALL_HALF_THICKNESS_M)
    slots, in_reach = robot.neighbourhood(walls, clearances, cfg.physics.contact_walls)

    def true_distance_mm(index):
        return units.m_to_mm(geometry.point_wall_distance(origins[index], walls,
                                                          WALL_HALF_THICKNESS_M))

    clearance = jnp.min(clearances)
    record = metrics.CycleRecord(
        mode=carry.fsm.mode, readings=readings,
        true_left_mm=true_distance_mm(pb.LEFT_SIDE_SONAR),
        true_right_mm=true_distance_mm(pb.RIGHT_SIDE_SONAR),
        clearance_mm=units.m_to_mm(clearance),
        turn_rate_deg_s=units.rad_to_deg(turn_rate),
        overflow=in_reach > cfg.physics.contact_walls,
        failure=_failure(readout, clearance, scn.bounds))
    acc = metrics.account_contact(carry.metrics, readout.touched)
    acc = metrics.update(acc, record, cfg.fsm.follow_wall_distance_mm)

    carry = Carry(fsm=fsm, pending=next_pending, origin=carry.origin, key=key,
                  cycle=carry.cycle + 1, metrics=acc)
    ctrl = jnp.stack([new_speed, jnp.zeros_like(new_speed), new_turn]).astype(jnp.float32)
    info = CycleInfo(readout.qpos, record.mode, command, readings, sonar_mm)
    return carry, Actuation(ctrl, slots), info


def finish(cfg: SimConfig, carry: Carry, readout: Readout) -> dict:
    """Per-robot metrics after the last cycle (its interval's contact included)."""
    acc = metrics.account_contact(carry.metrics, readout.touched)
    return metrics.finalize(acc, cfg.fsm.follow_wall_distance_mm, PERIOD_S)


# --- MJX ------------------------------------------------------------------------------------

def put_model(rb: robot.Robot):
    """The robot's model on this process's first device."""
    return mjx.put_model(rb.model, device=jax.local_devices()[0])


def physics_mjx(mx, slots_ids, data, act: Actuation, substeps: int, unroll: int = 1):
    """``substeps`` MJX steps with the actuation; returns the data and the next readout."""
    pos, quat, size = robot.wall_slot_fields(mx.geom_pos, mx.geom_quat, mx.geom_size,
                                             slots_ids, act.slots)
    m = mx.replace(geom_pos=pos, geom_quat=quat, geom_size=size)
    data = data.replace(ctrl=act.ctrl.astype(data.ctrl.dtype))

    def substep(state, _):
        d, touched = state
        d = mjx.step(m, d)
        return (d, touched | jnp.any(d._impl.contact.dist < 0.0)), None

    (data, touched), _ = jax.lax.scan(substep, (data, jnp.bool_(False)), None,
                                      length=substeps, unroll=unroll)
    # The physics runs in MJX's dtype (float64 under JAX_ENABLE_X64); the rest in float32.
    return data, Readout(data.qpos.astype(jnp.float32), data.qvel.astype(jnp.float32),
                         touched)


class BatchState(NamedTuple):
    """A batch of robots between calls of `advance` (leading axis: robots)."""

    carry: Carry
    readout: Readout
    data: object  # mjx.Data


def _robot_scenarios(scenarios: world.Scenario, map_index) -> world.Scenario:
    return jax.tree.map(lambda a: a[map_index], scenarios)


@functools.partial(jax.jit, static_argnames=("cfg",))
def start(cfg: SimConfig, mx, scenarios: world.Scenario, map_index, keys) -> BatchState:
    """Robots at their start poses (drawn from their keys), standing still."""
    scn = _robot_scenarios(scenarios, map_index)
    carry, readout = jax.vmap(functools.partial(init, cfg))(scn, keys)
    data0 = mjx.make_data(mx)
    data = jax.vmap(lambda q: data0.replace(qpos=q.astype(data0.qpos.dtype)))(readout.qpos)
    return BatchState(carry, readout, data)


def advance_batch(cfg: SimConfig, mx, slot_ids, scenarios: world.Scenario, map_index,
                  gains: controller.Gains, state: BatchState, n_cycles, unroll: int = 1
                  ) -> BatchState:
    """``n_cycles`` more control cycles for every robot of the batch.

    Gains, maps and the number of cycles are traced: changing them never recompiles.
    `advance` is this function jitted, with the state donated.
    """
    scn = _robot_scenarios(scenarios, map_index)

    def one(scn, gains, carry, readout, data):
        def body(_, s):
            carry, readout, data = s
            carry, act, _ = cycle(cfg, scn, gains, carry, readout)
            data, readout = physics_mjx(mx, slot_ids, data, act, cfg.physics.substeps,
                                        unroll)
            return carry, readout, data

        return jax.lax.fori_loop(0, n_cycles, body, (carry, readout, data))

    return BatchState(*jax.vmap(one)(scn, gains, *state))


# The batch's state is donated: each call reuses the memory of the last.
advance = jax.jit(advance_batch, static_argnames=("cfg", "unroll"),
                  donate_argnames=("state",))


@functools.partial(jax.jit, static_argnames=("cfg",))
def results(cfg: SimConfig, state: BatchState) -> dict:
    """Per-robot metrics of a batch, with its final poses under ``"pose"``."""
    out = jax.vmap(functools.partial(finish, cfg))(state.carry, state.readout)
    return {**out, "pose": state.readout.qpos}


def simulate(cfg: SimConfig, mx, slot_ids, scenarios: world.Scenario, map_index,
             gains: controller.Gains, keys, n_cycles: int, unroll: int = 1) -> dict:
    """Start, run ``n_cycles`` and score a batch in one go (see `advance`)."""
    state = start(cfg, mx, scenarios, map_index, keys)
    state = advance(cfg, mx, slot_ids, scenarios, map_index, gains, state, n_cycles,
                    unroll)
    return results(cfg, state)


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
    keys = jax.vmap(robot_key, in_axes=(None, 0, 0))(seed, m, r)
    return Batch(m, g, r, keys)


def gather_gains(gain_sets: controller.Gains, index) -> controller.Gains:
    """Per-robot gains from a pytree of (G,) gain sets."""
    return jax.tree.map(lambda a: jnp.asarray(a, jnp.float32)[index], gain_sets)
