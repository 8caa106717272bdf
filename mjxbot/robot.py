"""The PeopleBot as a MuJoCo model, generated from `mjxbot.peoplebot`.

The robot is a planar body (slide x, slide y, hinge about z) whose collision shape is two
boxes, the cross whose convex hull is the PeopleBot's octagon. Three velocity actuators
on the drive site hold the forward speed and turn rate that the motion model asks for and
keep sideways speed at zero, within force limits, so a wall stops the robot by contact.

The world has ``contact_walls`` wall slots: box geoms that each control cycle takes the
place of the map walls nearest the robot (`neighbourhood`). The robot can move at most
75 mm in a cycle, so only walls within reach can be touched; sonar and metrics use all
walls of the map. Slot geoms change pose and size at run time, so their frames are never
cached (``geom_sameframe``) and MuJoCo's static mid-phase is off.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import mujoco
import numpy as np

from mjxbot import geometry, units
from mjxbot import peoplebot as pb
from mjxbot.config import PhysicsConfig
from mjxbot.world import WALL_HALF_THICKNESS_M

WALL_HALF_HEIGHT_M = 0.3
BODY_HALF_HEIGHT_M = units.mm_to_m(pb.HEIGHT_MM) / 2.0
BODY_CENTRE_Z_M = units.mm_to_m(pb.SONAR_HEIGHT_MM)
DRIVE_TIME_CONSTANT_S = 0.01  # how fast the drive servo reaches a new velocity target
DRIVE_FORCE_LIMIT_N = 200.0
TURN_TORQUE_LIMIT_NM = 30.0
PARKED_SLOT_M = 1000.0  # where unused wall slots wait, far from any robot
# How far beyond the footprint a wall may be and still be touched within one cycle: the
# largest advance (75 mm) plus the sweep of the farthest corner turning at 99.7 deg/s for
# 100 ms (55 mm), rounded up.
REACH_M = 0.15


def mjcf(physics: PhysicsConfig = PhysicsConfig()) -> str:
    """The MJCF text of the PeopleBot world."""
    physics.validate()
    hz = BODY_HALF_HEIGHT_M
    off = units.mm_to_m(pb.BODY_OFFSET_X_MM)
    boxes = [tuple(units.mm_to_m(v) for v in half) for half in pb.collision_boxes_mm()]
    chassis = "\n".join(
        f'      <geom name="chassis{i}" type="box" size="{hx:.9f} {hy:.9f} {hz:.4f}" '
        f'pos="{off:.9f} 0 {BODY_CENTRE_Z_M:.4f}" material="body" '
        'contype="1" conaffinity="2" condim="1"/>'
        for i, (hx, hy) in enumerate(boxes))
    inertia = yaw_inertia()
    sonars = "\n".join(
        f'      <site name="sonar{i}" pos="{units.mm_to_m(x):.4f} {units.mm_to_m(y):.4f} '
        f'{BODY_CENTRE_Z_M:.4f}" euler="0 0 {th:g}" size="0.01" rgba="0 0.4 1 1"/>'
        for i, (x, y, th) in enumerate(pb.SONAR_TABLE[: pb.NUM_SIMULATED_SONARS]))
    slots = "\n".join(
        f'    <geom name="wall_slot{i}" type="box" size="1 {WALL_HALF_THICKNESS_M} '
        f'{WALL_HALF_HEIGHT_M}" pos="{PARKED_SLOT_M + 10 * i} {PARKED_SLOT_M} '
        f'{WALL_HALF_HEIGHT_M}" euler="0 0 1" material="wall" contype="2" '
        'conaffinity="1" condim="1"/>'
        for i in range(physics.contact_walls))
    kv = pb.MASS_KG / DRIVE_TIME_CONSTANT_S
    kv_turn = inertia / DRIVE_TIME_CONSTANT_S
    f, t = DRIVE_FORCE_LIMIT_N, TURN_TORQUE_LIMIT_NM
    # Contact stiffness: the shortest time constant MuJoCo keeps stable (2 timesteps).
    solref = 2.0 * physics.timestep
    return f"""<mujoco model="peoplebot">
  <compiler angle="degree"/>
  <option timestep="{physics.timestep}" integrator="{physics.integrator}"
          solver="{physics.solver}"
          iterations="{physics.iterations}" ls_iterations="{physics.ls_iterations}"
          gravity="0 0 0">
    <flag midphase="disable"/>
  </option>
  <default>
    <geom solref="{solref:.4f} 1"/>
  </default>
  <asset>
    <material name="body" rgba="0.75 0.2 0.15 1"/>
    <material name="wall" rgba="0.55 0.55 0.6 1"/>
    <material name="floor" rgba="0.92 0.92 0.9 1"/>
  </asset>
  <worldbody>
    <light pos="0 0 8" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="floor" contype="0"
          conaffinity="0"/>
{slots}
    <body name="robot" pos="0 0 0">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="y" type="slide" axis="0 1 0"/>
      <joint name="heading" type="hinge" axis="0 0 1"/>
      <inertial pos="0 0 {BODY_CENTRE_Z_M:.4f}" mass="{pb.MASS_KG:g}"
                diaginertia="{inertia:.6f} {inertia:.6f} {inertia:.6f}"/>
{chassis}
      <site name="drive" pos="0 0 {BODY_CENTRE_Z_M:.4f}" size="0.02"/>
{sonars}
    </body>
  </worldbody>
  <actuator>
    <velocity name="forward" site="drive" gear="1 0 0 0 0 0" kv="{kv:g}"
              forcerange="{-f:g} {f:g}" forcelimited="true" ctrlrange="-1 1" ctrllimited="true"/>
    <velocity name="sideways" site="drive" gear="0 1 0 0 0 0" kv="{kv:g}"
              forcerange="{-f:g} {f:g}" forcelimited="true" ctrlrange="-1 1" ctrllimited="true"/>
    <velocity name="turn" site="drive" gear="0 0 0 0 0 1" kv="{kv_turn:.4f}"
              forcerange="{-t:g} {t:g}" forcelimited="true" ctrlrange="-2 2" ctrllimited="true"/>
  </actuator>
</mujoco>
"""


def yaw_inertia() -> float:
    """The inertia about the turning axis of a uniform 513 x 425 mm slab (kg m^2)."""
    length, width = units.mm_to_m(pb.LENGTH_MM), units.mm_to_m(pb.WIDTH_MM)
    return pb.MASS_KG * (length**2 + width**2) / 12.0


class Robot(NamedTuple):
    """A compiled PeopleBot world and the ids a simulation needs."""

    model: mujoco.MjModel
    physics: PhysicsConfig
    slot_geoms: np.ndarray  # ids of the wall slots


def build(physics: PhysicsConfig = PhysicsConfig()) -> Robot:
    model = mujoco.MjModel.from_xml_string(mjcf(physics))
    slots = np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"wall_slot{i}")
                      for i in range(physics.contact_walls)])
    # Slots move: never reuse a frame cached at compile time.
    model.geom_sameframe[slots] = mujoco.mjtSameFrame.mjSAMEFRAME_NONE
    return Robot(model, physics, slots)


class SlotGeometry(NamedTuple):
    """Pose and size of the wall slots (what `neighbourhood` writes into the model)."""

    pos: jnp.ndarray  # (K, 3)
    quat: jnp.ndarray  # (K, 4)
    size: jnp.ndarray  # (K, 3)


def neighbourhood(walls: geometry.Walls, clearances, n_slots: int):
    """Slot geometry for the ``n_slots`` walls nearest the footprint.

    Returns the geometry and how many walls were within reach (if more than the slots,
    the nearest ones win and the excess is reported as an overflow).
    """
    missing = max(0, n_slots - clearances.shape[0])  # fewer walls than slots: pad
    padded = jnp.concatenate([clearances, jnp.full(missing, jnp.inf, clearances.dtype)])
    _, nearest = jax.lax.top_k(-padded, n_slots)
    used = jnp.isfinite(padded[nearest])
    nearest = jnp.minimum(nearest, clearances.shape[0] - 1)
    boxes = geometry.wall_boxes(geometry.Walls(walls.segments[nearest],
                                               walls.mask[nearest]), WALL_HALF_THICKNESS_M)
    parked = PARKED_SLOT_M + 10.0 * jnp.arange(n_slots)
    cx = jnp.where(used, boxes.centre[:, 0], parked)
    cy = jnp.where(used, boxes.centre[:, 1], PARKED_SLOT_M)
    angle = jnp.arctan2(boxes.direction[:, 1], boxes.direction[:, 0])
    quat = jnp.stack([jnp.cos(angle / 2), jnp.zeros_like(angle), jnp.zeros_like(angle),
                      jnp.sin(angle / 2)], axis=1)
    pos = jnp.stack([cx, cy, jnp.full_like(cx, WALL_HALF_HEIGHT_M)], axis=1)
    size = jnp.stack([boxes.half_length, boxes.half_width,
                      jnp.full_like(cx, WALL_HALF_HEIGHT_M)], axis=1)
    in_reach = jnp.sum(clearances < REACH_M)
    return SlotGeometry(pos, quat, size), in_reach


def write_slots(model: mujoco.MjModel, slots: np.ndarray, geometry_: SlotGeometry) -> None:
    """Puts slot geometry into a C MuJoCo model (with the bounds its broad phase uses)."""
    size = np.asarray(geometry_.size, np.float64)
    model.geom_pos[slots] = np.asarray(geometry_.pos, np.float64)
    model.geom_quat[slots] = np.asarray(geometry_.quat, np.float64)
    model.geom_size[slots] = size
    model.geom_rbound[slots] = np.linalg.norm(size, axis=1)
    model.geom_aabb[slots, :3] = 0.0
    model.geom_aabb[slots, 3:] = size


def wall_slot_fields(base_pos, base_quat, base_size, slots, geometry_: SlotGeometry):
    """The model's geom_pos, geom_quat and geom_size with the slots replaced (JAX)."""
    return (base_pos.at[slots].set(geometry_.pos), base_quat.at[slots].set(geometry_.quat),
            base_size.at[slots].set(geometry_.size))
