"""One 100 ms control cycle of one robot: a pure function of pytrees, vmapped and jitted
from outside (`mjxbot.sim.batch`) and run alone in the single-robot replay.

A cycle is one ARIA cycle and one MobileSim update (100 ms). In this order:

1. the move the last cycle proposed is made, unless MuJoCo found the robot touching a
   solid at the new pose while it translates: then, as in Stage, the robot stays where it
   was, its velocity is zeroed and ARIA sees a stall; MobileSim's odometry follows;
2. MobileSim's sonar from the robot's pose, through Stage's grid (whole mm); for a
   controller that reads the laser, its scan of the last cycle's pose (ARIA handles the
   laser's packets a cycle after the sonar's), and the scan of this pose for the next;
3. the controller on ARIA's view (odometry in whole mm and ARIA's quantised degrees,
   ARIA's clock in ms);
4. ARIA's state reflector turns its command into VEL and HEAD/RVEL;
5. MobileSim's update applies the command ARIA sent two cycles ago, or the last one if
   that one reached MobileSim in time, as it mostly does unless ARIA wrote a motion
   packet in the cycle before it (`SLOW_AFTER_SEND`): the velocity ramps toward it, and
   the new pose is the old one moved by velocity x 0.1 s;
6. the solids nearest that pose go into the contact slots; metrics accumulate.

MuJoCo then computes the contacts at the new pose (kinematics and collision). `cycle` is
the same code for the MJX batch and for the single robot in C MuJoCo
(`mjxbot.sim.replay`); only who computes the contacts differs.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from mjxbot import controllers, metrics, units, world
from mjxbot.config import CONTROL_PERIOD_S
from mjxbot.robot import aria, mjcf, models, motion
from mjxbot.robot.model import RobotModel
from mjxbot.world import laser, sonar

# --- How ARIA and MobileSim share time (measured with `mjxbot mobilesim`) ----------------
# ARIA's clock: a cycle lasts 100.36 ms on average (MobileSim's packets come every 100 ms
# of its own loop, which overshoots), which ArTime's 2 s of TURN_RANDOMLY sees.
CYCLE_MS = 100.36
# A command ARIA computes from cycle k's packet moves the robot in MobileSim's update
# after cycle k + 2, or after k + 1 where it reached MobileSim in time: MobileSim reads
# client commands right after its update, which comes 0-11 ms after the packet. Whether
# ARIA's reply beats that read depends on whether ARIA wrote a motion command in the
# cycle before: MobileSim writes each cycle's SIM_STAT (which `mjxbot mobilesim`'s
# logging asks for) and packet as two small writes on a socket without TCP_NODELAY, so
# Nagle holds the packet until ARIA acknowledges the SIM_STAT, which its kernel delays
# (about 40 ms) after a cycle in which ARIA wrote. Fractions of commands that take the
# later update, pooled over 57 logged runs (they sharpen on a lightly loaded host: 85 of
# 85 and 2 of 36 with three MobileSims at once):
COMMAND_LATENCY_CYCLES = 2
SLOW_AFTER_SEND = 0.85
SLOW_AFTER_QUIET = 0.31


class MobileSimTiming(NamedTuple):
    """How ARIA and MobileSim share time (measured; see the constants above)."""

    latency_cycles: int = COMMAND_LATENCY_CYCLES
    slow_after_send: float = SLOW_AFTER_SEND
    slow_after_quiet: float = SLOW_AFTER_QUIET
    refresh_ms: float = aria.STATE_REFLECTION_REFRESH_MS
    cycle_ms: float = CYCLE_MS
    odometry_error: bool = True


class SimConfig(NamedTuple):
    """Everything static about a simulation; changing it recompiles."""

    physics: mjcf.PhysicsConfig = mjcf.PhysicsConfig()
    controller: str = "seed"  # a name for `mjxbot.controllers.get`
    robot: RobotModel = models.builtin(models.DEFAULT)
    sonar_noise_mm: float | None = None  # None: each transducer's own (MobileSim's)
    laser_noise: bool = True  # the laser's range and bearing noise (MobileSim's default)
    start_mode: str = "free"
    timing: MobileSimTiming = MobileSimTiming()


class Move(NamedTuple):
    """The move a cycle proposes for the coming update."""

    start: jnp.ndarray  # (3,) pose before: x m, y m, heading rad
    target: jnp.ndarray  # (3,) pose after
    vel: jnp.ndarray  # (2,) forward m/s, turn rad/s that Stage computed for it
    target_clearance_mm: jnp.ndarray  # gap between the robot at the target and a solid


class Carry(NamedTuple):
    """One robot's state between cycles."""

    fsm: object  # the controller's state
    queue: aria.RobotCommand  # commands sent but not yet acted on, oldest first
    reflector: aria.Reflector  # when ARIA last wrote VEL and the rotation
    sent: jnp.ndarray  # (2,) bool: ARIA wrote a motion packet in each of the last two
    #                    cycles, oldest first
    move: Move
    odom: jnp.ndarray  # (3,) MobileSim's odometric pose (m, rad), zero at the start
    sip_units: jnp.ndarray  # (2,) its position in its packets' units (`aria.odometry`)
    clearance_mm: jnp.ndarray  # gap between the robot where it is and the nearest solid
    key: jax.Array
    cycle: jnp.ndarray  # int32
    metrics: metrics.Accumulator
    laser_mm: jnp.ndarray  # (N,) the laser's scan the next cycle sees; (0,) unless the
    #                        controller reads the laser


class CycleInfo(NamedTuple):
    """A cycle's trace, for plots and tests."""

    pose: jnp.ndarray  # (3,) true pose the cycle sensed from
    mode: jnp.ndarray  # FSM state the cycle started in
    command: controllers.Command
    readings: controllers.Readings
    sonar_mm: jnp.ndarray  # (N,) ARIA's sonar table's readings
    stalled: jnp.ndarray  # bool: the last move was blocked


class Actuation(NamedTuple):
    """What a cycle asks the physics: contacts at ``qpos`` with these slots."""

    qpos: jnp.ndarray  # (3,)
    slots: mjcf.SlotGeometry


def init(cfg: SimConfig, w: world.World, scn: world.Scenario, key: jax.Array,
         start: jnp.ndarray | None = None, srand=None) -> tuple[Carry, jnp.ndarray]:
    """A robot at a start pose drawn from ``key`` (or at ``start``, unless it is NaN),
    standing still, its controller's ``rand()`` seeded with ``srand`` (else a value drawn
    from ``key``). Returns its carry and the 'touched' of the (empty) last move."""
    k_start, k_fsm, k_run = jax.random.split(key, 3)
    if srand is None:
        srand = jax.random.bits(k_fsm, dtype=jnp.uint32)
    pose = world.sample_start(scn, k_start, cfg.start_mode)
    if start is not None:
        start = jnp.asarray(start, jnp.float32)
        pose = jnp.where(jnp.isnan(start), pose, start)
    pose = jnp.asarray(pose, jnp.float32)
    still = aria.initial_command()
    queue = jax.tree.map(lambda v: jnp.stack([v] * cfg.timing.latency_cycles), still)
    zeros = jnp.zeros(2, jnp.float32)
    robot = cfg.robot
    solids, _ = world.nearest_solids(world.surroundings(w, scn, pose[0], pose[1]), pose,
                                     robot)
    clearance = world.clearance_mm(solids, pose, world.separations(solids, pose, robot),
                                   robot)
    ctl = controllers.get(cfg.controller)
    # ARIA connects the laser once MobileSim has scanned: the first cycle sees the start's.
    scan = _scan(cfg, w, scn, pose, jax.random.fold_in(k_run, 1), ctl)
    carry = Carry(fsm=ctl.init(srand), queue=queue,
                  # before the first cycle ARIA has just written its connect commands
                  reflector=aria.initial_reflector(), sent=jnp.ones(2, bool),
                  move=Move(pose, pose, zeros, clearance),
                  odom=jnp.zeros(3, jnp.float32), sip_units=jnp.zeros(2, jnp.float32),
                  clearance_mm=clearance, key=k_run,
                  cycle=jnp.int32(0), metrics=metrics.init(),
                  laser_mm=controllers.NO_SCAN if scan is None else scan)
    return carry, jnp.bool_(False)


def _scan(cfg: SimConfig, w: world.World, scn: world.Scenario, pose, key, ctl):
    """The robot's laser scan at ``pose`` for a controller that reads the laser (None for
    the others)."""
    if ctl.sensor != "laser":
        return None
    return laser.scan(w.field, scn.grid, pose, key, cfg.robot, cfg.laser_noise)[0]


def observe(odom, sip_units, sonar_mm, cycle, stalled, timing: MobileSimTiming,
            robot: RobotModel, laser_mm=None) -> tuple[controllers.Observation, jnp.ndarray]:
    """The controller's view: ARIA's odometry (mm, deg), its sonar table and readings,
    the laser's scan ``laser_mm`` (None: not read) with ARIA's bearings and mount, ARIA's
    clock (ms) and its stall flags (the last move was refused); and MobileSim's packets'
    position units after this cycle."""
    (x_mm, y_mm, th_deg), sip_units = aria.odometry(odom, sip_units, robot.odometry)
    obs = controllers.Observation(
        sonar_mm=sonar_mm, sonar=robot.sonar, x_mm=x_mm, y_mm=y_mm, th_deg=th_deg,
        time_ms=jnp.round(cycle * timing.cycle_ms).astype(jnp.int32), stalled=stalled)
    if laser_mm is not None:
        obs = obs._replace(laser_mm=laser_mm, laser_deg=jnp.asarray(laser.bearings_deg(robot)),
                           laser_xy_mm=jnp.asarray(laser.aria_mount_mm(robot.laser)))
    return obs, sip_units


def _failure(pose, vel, clearance_mm):
    finite = jnp.all(jnp.isfinite(pose)) & jnp.all(jnp.isfinite(vel))
    inside_wall = clearance_mm < -units.m_to_mm(metrics.INSIDE_WALL_M)
    flung = (jnp.abs(vel[0]) > metrics.FLUNG_SPEED_M_S) | (jnp.abs(vel[1])
                                                             > metrics.FLUNG_TURN_RAD_S)
    return jnp.select([~finite, inside_wall, flung], [1, 2, 3], 0).astype(jnp.int32)


def _odometry(odom, vel, key, enabled: bool, robot: RobotModel):
    """MobileSim's odometry after an update with velocity ``vel``: each update's distance
    and turn off by a relative error drawn uniformly, as Stage's random_each_update."""
    if enabled:
        e = jax.random.uniform(key, (2,), minval=-1.0, maxval=1.0)
        e = e * jnp.array([robot.odometry.error_xy, robot.odometry.error_th])
    else:
        e = jnp.zeros(2)
    step = vel[0] * CONTROL_PERIOD_S * (1.0 + e[0])
    return jnp.stack([odom[0] + step * jnp.cos(odom[2]), odom[1] + step * jnp.sin(odom[2]),
                      motion.wrap_angle(odom[2] + vel[1] * CONTROL_PERIOD_S * (1.0 + e[1]))])


def cycle(cfg: SimConfig, w: world.World, scn: world.Scenario, gains: controllers.Params,
          carry: Carry, touched) -> tuple[Carry, Actuation, CycleInfo]:
    """One 100 ms control cycle of one robot (pure; jit and vmap it from outside).

    ``touched``: whether MuJoCo found the robot in contact at the last move's target. The
    move is refused as well where the octagon itself overlaps a solid there (its exact
    clearance is negative): a convex corner can reach into the octagon's cut corners
    without touching MuJoCo's two crossed boxes, and Stage tests the octagon.
    """
    key, k_noise, k_early, k_odom = jax.random.split(carry.key, 4)
    move = carry.move
    overlaps = touched | (move.target_clearance_mm < 0.0)
    blocked = overlaps & (jnp.abs(move.vel[0]) > motion.TRANSLATING_M_S)
    pose = jnp.where(blocked, move.start, move.target)
    vel = jnp.where(blocked, 0.0, move.vel)
    clearance = jnp.where(blocked, carry.clearance_mm, move.target_clearance_mm)
    robot = cfg.robot
    odom = _odometry(carry.odom, vel, k_odom, cfg.timing.odometry_error, robot)

    sonar_mm = sonar.measure(w.field, scn.grid, pose, k_noise, robot, cfg.sonar_noise_mm)
    ctl = controllers.get(cfg.controller)
    scan = _scan(cfg, w, scn, pose, jax.random.fold_in(k_noise, 1), ctl)
    obs, sip_units = observe(odom, carry.sip_units, sonar_mm, carry.cycle, blocked,
                             cfg.timing, robot, None if scan is None else carry.laser_mm)
    fsm, command, readings = ctl.step(gains, carry.fsm, obs)
    sent = aria.reflect(command.speed_mm_s, command.delta_heading_deg, obs.th_deg)

    # This update acts on the oldest command in flight, or on the newest if it arrived in
    # time: mostly so unless ARIA wrote a packet in the cycle before it (`SLOW_AFTER_SEND`).
    t = cfg.timing
    previous = jax.tree.map(lambda q: q[-1], carry.queue)
    wrote, reflector = aria.sends(previous, sent, carry.reflector, obs.time_ms, t.refresh_ms)
    slow = jnp.where(carry.sent[0], t.slow_after_send, t.slow_after_quiet)
    early = jax.random.uniform(k_early) >= slow
    acting = jax.tree.map(lambda q: jnp.where(early & (q.shape[0] > 1), q[-1], q[0]),
                          carry.queue)
    queue = jax.tree.map(lambda q, s: jnp.concatenate([q[1:], s[None]]), carry.queue, sent)
    vel_next = motion.velocity(
        units.mm_to_m(acting.vel_mm_s.astype(jnp.float32)),
        units.deg_to_rad(acting.heading_deg.astype(jnp.float32)), acting.rot_stopped,
        odom[2], vel, CONTROL_PERIOD_S, motion.limits_of(robot))
    target = motion.move(pose, vel_next, CONTROL_PERIOD_S)

    near = world.surroundings(w, scn, pose[0], pose[1])
    solids, crowded = world.nearest_solids(near, target, robot)
    seps = world.separations(solids, target, robot)
    slots = mjcf.slots_for(solids.lo, solids.hi, seps, cfg.physics.contact_slots)
    true_left_mm, true_right_mm = world.true_distances(near, pose, robot)
    record = metrics.CycleRecord(
        mode=ctl.mode(carry.fsm), readings=readings,
        true_left_mm=true_left_mm, true_right_mm=true_right_mm, clearance_mm=clearance,
        turn_rate_deg_s=units.rad_to_deg(vel[1]), overflow=crowded,
        failure=_failure(pose, vel, clearance), stalled=blocked,
        pose=jnp.stack([units.m_to_mm(pose[0]), units.m_to_mm(pose[1]),
                        units.rad_to_deg(pose[2])]), outside=world.outside_map(pose, scn.bounds))
    acc = metrics.account_contact(carry.metrics, blocked)
    acc = metrics.update(acc, record, ctl.fsm.follow_wall_distance_mm)

    move = Move(pose, target, vel_next, world.clearance_mm(solids, target, seps, robot))
    carry = Carry(fsm=fsm, queue=queue, reflector=reflector,
                  sent=jnp.stack([carry.sent[1], wrote]), move=move, odom=odom,
                  sip_units=sip_units,
                  clearance_mm=clearance, key=key, cycle=carry.cycle + 1, metrics=acc,
                  laser_mm=carry.laser_mm if scan is None else scan)
    info = CycleInfo(pose, record.mode, command, readings, sonar_mm, blocked)
    return carry, Actuation(target, slots), info


def finish(cfg: SimConfig, carry: Carry) -> dict:
    """Per-robot metrics after the last cycle."""
    setpoint = controllers.get(cfg.controller).fsm.follow_wall_distance_mm
    return metrics.finalize(carry.metrics, setpoint, CONTROL_PERIOD_S)
