"""A robot as a MuJoCo model, generated from its `mjxbot.robot.model.RobotModel`, and its
contact.

The robot is a planar body (slide x, slide y, hinge about z) whose collision shape is a
few boxes whose union lies inside its footprint and whose convex hull is it (for the
PeopleBot's octagon, a cross of two), centred on the rotation centre as Stage tests
collisions. The world has ``contact_slots`` slots: box geoms that each
control cycle takes the place of the solids (`mjxbot.world`) nearest the pose the robot
is about to move to. MuJoCo's collision detection then says whether that pose touches one:
Stage's test, which decides whether MobileSim makes the move (`mjxbot.sim`). Slot geoms
change pose and size at run time, so their frames are never cached (``geom_sameframe``)
and MuJoCo's static mid-phase is off.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import mujoco
import numpy as np

from mjxbot import units
from mjxbot.config import CONTROL_PERIOD_S, PhysicsConfig
from mjxbot.robot.model import RobotModel

SLOT_HALF_HEIGHT_M = 0.3
# MobileSim is kinematic: the body's mass and height only load the planar joints.
MASS_KG = 20.0
BODY_HALF_HEIGHT_M = 0.2
BODY_CENTRE_Z_M = 0.25  # also the sonar sites' height
PARKED_SLOT_M = 1000.0  # where unused slots wait, far from any robot


def xml(robot: RobotModel, physics: PhysicsConfig = PhysicsConfig(),
        contact_sensor: bool = False) -> str:
    """The MJCF text of a world holding ``robot``; with ``contact_sensor``, a sensor
    reporting the robot's contacts and the deepest one's distance (for C MuJoCo's
    batch)."""
    physics.validate()
    hz = BODY_HALF_HEIGHT_M
    boxes = [tuple(units.mm_to_m(v) for v in half) for half in robot.collision_boxes_mm()]
    chassis = "\n".join(
        f'      <geom name="chassis{i}" type="box" size="{hx:.9f} {hy:.9f} {hz:.4f}" '
        f'pos="0 0 {BODY_CENTRE_Z_M:.4f}" material="body" contype="1" conaffinity="2" '
        'condim="1"/>'
        for i, (hx, hy) in enumerate(boxes))
    sonars = "\n".join(
        f'      <site name="sonar{i}" pos="{units.mm_to_m(x):.4f} {units.mm_to_m(y):.4f} '
        f'{BODY_CENTRE_Z_M:.4f}" euler="0 0 {th:g}" size="0.01" rgba="0 0.4 1 1"/>'
        for i, (x, y, th) in enumerate((t.x_mm, t.y_mm, t.th_deg) for t in robot.ring))
    slots = "\n".join(
        f'    <geom name="slot{i}" type="box" size="0.01 0.01 {SLOT_HALF_HEIGHT_M}" '
        f'pos="{PARKED_SLOT_M + 10 * i} {PARKED_SLOT_M} {SLOT_HALF_HEIGHT_M}" '
        'material="wall" contype="2" conaffinity="1" condim="1"/>'
        for i in range(physics.contact_slots))
    inertia = MASS_KG * (units.mm_to_m(robot.length_mm) ** 2
                         + units.mm_to_m(robot.width_mm) ** 2) / 12.0
    period = CONTROL_PERIOD_S
    sensor = ('  <sensor>\n    <contact name="touch" body1="robot" data="found dist" '
              'reduce="mindist" num="1"/>\n  </sensor>\n') if contact_sensor else ""
    return f"""<mujoco model="{robot.name}">
  <compiler angle="degree"/>
  <option timestep="{period}" gravity="0 0 0">
    <flag midphase="disable"/>
  </option>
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
      <inertial pos="0 0 {BODY_CENTRE_Z_M:.4f}" mass="{MASS_KG:g}"
                diaginertia="{inertia:.6f} {inertia:.6f} {inertia:.6f}"/>
{chassis}
{sonars}
    </body>
  </worldbody>
{sensor}</mujoco>
"""


class Robot(NamedTuple):
    """A compiled world of one robot and the ids a simulation needs."""

    model: mujoco.MjModel
    robot: RobotModel
    physics: PhysicsConfig
    slot_geoms: np.ndarray  # ids of the contact slots


def build(robot: RobotModel, physics: PhysicsConfig = PhysicsConfig()) -> Robot:
    model = mujoco.MjModel.from_xml_string(xml(robot, physics))
    slots = np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"slot{i}")
                      for i in range(physics.contact_slots)])
    # Slots move: never reuse a frame cached at compile time.
    model.geom_sameframe[slots] = mujoco.mjtSameFrame.mjSAMEFRAME_NONE
    return Robot(model, robot, physics, slots)


class SlotGeometry(NamedTuple):
    """Centre and half extents of the contact slots (what `slots_for` writes)."""

    pos: jnp.ndarray  # (K, 3)
    size: jnp.ndarray  # (K, 3)


def slots_for(lo, hi, gaps, n_slots: int):
    """Slot geometry for the ``n_slots`` solids (boxes ``lo``..``hi``, (N, 2)) with the
    smallest ``gaps`` (inf: no solid; unused slots are parked far away).

    An overlapping solid left out of the slots changes no move: it overlaps the octagon,
    whose exact clearance over the same solids refuses the move already (`sim.cycle`)."""
    missing = max(0, n_slots - gaps.shape[0])  # fewer candidates than slots: pad
    padded = jnp.concatenate([gaps, jnp.full(missing, jnp.inf, gaps.dtype)])
    _, nearest = jax.lax.top_k(-padded, n_slots)
    used = jnp.isfinite(padded[nearest])
    nearest = jnp.minimum(nearest, gaps.shape[0] - 1)
    centre = (lo[nearest] + hi[nearest]) / 2.0
    half = (hi[nearest] - lo[nearest]) / 2.0
    parked = PARKED_SLOT_M + 10.0 * jnp.arange(n_slots)
    cx = jnp.where(used, centre[:, 0], parked)
    cy = jnp.where(used, centre[:, 1], PARKED_SLOT_M)
    z = jnp.full_like(cx, SLOT_HALF_HEIGHT_M)
    pos = jnp.stack([cx, cy, z], axis=1)
    size = jnp.stack([jnp.where(used, half[:, 0], 0.01), jnp.where(used, half[:, 1], 0.01),
                      z], axis=1)
    return SlotGeometry(pos, size)


def slot_fields(base_pos, base_size, slots, geometry_: SlotGeometry):
    """The model's geom_pos and geom_size with the slots replaced (JAX)."""
    return base_pos.at[slots].set(geometry_.pos), base_size.at[slots].set(geometry_.size)
