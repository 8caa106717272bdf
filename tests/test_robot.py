"""The MuJoCo model of a robot, and contact: both engines say the robot touches a box
exactly where its footprint's geometry does, for the PeopleBot's octagon and the Pioneer
LX's twelve-sided outline."""

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from mjxbot import sim, units
from mjxbot.robot import mjcf, models
from mjxbot.sim import engines
from mjxbot.world import planar

ROBOTS = ("peoplebot-sh", "p3dx", "p3at", "amigo", "powerbot", "patrolbot-sh", "pioneer-lx")


@pytest.fixture(scope="module", params=("peoplebot-sh", "pioneer-lx"))
def rb(request):
    return mjcf.build(models.builtin(request.param))


@pytest.mark.parametrize("name", ROBOTS)
def test_model_carries_the_sonar_ring(name):
    robot = models.builtin(name)
    m = mjcf.build(robot).model
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    assert m.nsite == len(robot.ring)
    for i, t in enumerate(robot.ring):
        x, y, th = t.x_mm, t.y_mm, t.th_deg
        site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"sonar{i}")
        assert np.allclose(d.site_xpos[site][:2], [x / 1000, y / 1000], atol=1e-6)
        axis = d.site_xmat[site].reshape(3, 3)[:, 0]
        assert np.allclose(axis[:2], [np.cos(np.deg2rad(th)), np.sin(np.deg2rad(th))],
                           atol=1e-6)


@pytest.mark.parametrize("name", ROBOTS)
def test_collision_boxes_meet_a_wall_where_the_footprint_would(name):
    """The chassis boxes' support in every direction equals the footprint's, centred on
    the centre of rotation as Stage tests it."""
    robot = models.builtin(name)
    m = mjcf.build(robot).model
    corners = []
    for g in range(m.ngeom):
        if m.geom_bodyid[g] == 1 and m.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX:
            hx, hy = m.geom_size[g][:2]
            corners += [m.geom_pos[g][:2] + np.array([sx * hx, sy * hy])
                        for sx in (-1, 1) for sy in (-1, 1)]
    assert len(corners) == len(robot.footprint_mm)  # a box per two vertices: 4 corners
    corners = np.array(corners)
    outline = robot.footprint_m()[0]
    for angle in np.linspace(0, 2 * np.pi, 73):
        n = np.array([np.cos(angle), np.sin(angle)])
        assert (corners @ n).max() == pytest.approx((outline @ n).max(), abs=1e-6)
    size = units.mm_to_m(np.array([robot.length_mm, robot.width_mm]))
    assert np.allclose(corners.max(0) - corners.min(0), size, atol=1e-6)
    assert np.allclose(corners.mean(0), 0.0, atol=1e-9)


def scene(n, seed=0):
    rng = np.random.default_rng(seed)
    qpos = np.c_[rng.uniform(-0.6, 0.6, (n, 2)), rng.uniform(-np.pi, np.pi, n)]
    lo = rng.uniform(-0.5, 0.5, (n, 2))
    hi = lo + rng.uniform(0.02, 0.3, (n, 2))
    return qpos.astype(np.float32), lo.astype(np.float32), hi.astype(np.float32)


def boxes_m(robot):
    """The chassis: the boxes' corners (K, 4, 2), counter-clockwise."""
    return np.stack([units.mm_to_m(np.array([(hx, -hy), (hx, hy), (-hx, hy), (-hx, -hy)]))
                     for hx, hy in robot.collision_boxes_mm()])


def test_both_engines_touch_exactly_where_the_geometry_says(rb):
    """Random poses against a random box each: C MuJoCo and MJX report contact where the
    chassis boxes overlap the box (gaps of +-2 mm aside). Where MuJoCo's boxes and Stage's
    footprint differ (a corner in a chamfer: up to 76 mm deep), a few cases."""
    n = 400
    qpos, lo, hi = scene(n)

    def gaps(outline):
        outline = jnp.asarray(outline, jnp.float32)
        return np.asarray(jax.vmap(lambda q, a, b: planar.footprint_box_gaps(
            planar.transform(outline, *q), a[None], b[None])[0])(qpos, lo, hi))

    boxes, outline = gaps(boxes_m(rb.robot)), gaps(rb.robot.footprint_m())
    slots = jax.vmap(lambda a, b: mjcf.slots_for(a[None], b[None], jnp.zeros(1), 1))(
        jnp.asarray(lo), jnp.asarray(hi))
    act = sim.Actuation(jnp.asarray(qpos), slots)
    touched_c = engines.MujocoContacts(rb, n).contacts(act)
    physics = sim.put_physics(rb)
    touched_x = np.asarray(jax.jit(jax.vmap(lambda a: sim.contact_mjx(physics, a)))(act))
    clear = np.abs(boxes) > 0.002
    assert clear.sum() > 300 and 50 < (boxes < 0).sum() < 350
    np.testing.assert_array_equal(touched_c[clear], boxes[clear] < 0)
    np.testing.assert_array_equal(touched_x[clear], boxes[clear] < 0)
    assert (touched_c == touched_x).mean() > 0.99
    assert (boxes >= outline - 1e-6).all()  # the boxes lie inside the outline
    assert ((boxes > 0) & (outline < 0)).sum() <= 0.02 * n


def test_slots_take_the_nearest_solids_and_park_the_rest():
    lo = jnp.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]])
    hi = lo + 0.1
    geometry_ = mjcf.slots_for(lo, hi, jnp.array([0.3, -0.01, jnp.inf]), 2)
    assert np.allclose(geometry_.pos[0, :2], [1.05, 1.05])
    assert np.allclose(geometry_.pos[1, :2], [0.05, 0.05])
    geometry_ = mjcf.slots_for(lo, hi, jnp.array([-0.2, -0.01, -0.05]), 2)
    assert np.allclose(geometry_.pos[:, :2], [[0.05, 0.05], [2.05, 2.05]])  # most overlap
    far = mjcf.slots_for(lo[:1], hi[:1], jnp.array([jnp.inf]), 2)
    assert (np.asarray(far.pos[:, :2]) >= mjcf.PARKED_SLOT_M).all()
