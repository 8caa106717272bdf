"""The MuJoCo model of the PeopleBot, and contact: both engines say the robot touches a
box exactly where the octagon's geometry does."""

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from mjxbot import sim, units
from mjxbot.robot import mjcf
from mjxbot.robot import peoplebot as pb
from mjxbot.sim import engines
from mjxbot.world import planar


@pytest.fixture(scope="module")
def rb():
    return mjcf.build()


def test_model_carries_the_sonar_table(rb):
    m, d = rb.model, mujoco.MjData(rb.model)
    mujoco.mj_forward(m, d)
    for i, (x, y, th) in enumerate(pb.SONAR_TABLE[: pb.NUM_SIMULATED_SONARS]):
        site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"sonar{i}")
        assert np.allclose(d.site_xpos[site][:2], [x / 1000, y / 1000], atol=1e-6)
        axis = d.site_xmat[site].reshape(3, 3)[:, 0]
        assert np.allclose(axis[:2], [np.cos(np.deg2rad(th)), np.sin(np.deg2rad(th))],
                           atol=1e-6)


def test_collision_boxes_meet_a_wall_where_the_octagon_would(rb):
    """The two chassis boxes' support in every direction equals the octagon's, centred on
    the centre of rotation as Stage tests it."""
    m = rb.model
    corners = []
    for g in range(m.ngeom):
        if m.geom_bodyid[g] == 1 and m.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX:
            hx, hy = m.geom_size[g][:2]
            corners += [m.geom_pos[g][:2] + np.array([sx * hx, sy * hy])
                        for sx in (-1, 1) for sy in (-1, 1)]
    assert len(corners) == 8
    corners = np.array(corners)
    octagon = units.mm_to_m(pb.footprint_polygon_mm())
    for angle in np.linspace(0, 2 * np.pi, 73):
        n = np.array([np.cos(angle), np.sin(angle)])
        assert (corners @ n).max() == pytest.approx((octagon @ n).max(), abs=1e-6)
    assert np.allclose(corners.max(0) - corners.min(0), [0.513, 0.425], atol=1e-6)
    assert np.allclose(corners.mean(0), 0.0, atol=1e-9)


def scene(n, seed=0):
    rng = np.random.default_rng(seed)
    qpos = np.c_[rng.uniform(-0.6, 0.6, (n, 2)), rng.uniform(-np.pi, np.pi, n)]
    lo = rng.uniform(-0.5, 0.5, (n, 2))
    hi = lo + rng.uniform(0.02, 0.3, (n, 2))
    return qpos.astype(np.float32), lo.astype(np.float32), hi.astype(np.float32)


def cross_m():
    """The chassis: two boxes' corners (2, 4, 2), counter-clockwise."""
    return np.stack([units.mm_to_m(np.array([(hx, -hy), (hx, hy), (-hx, hy), (-hx, -hy)]))
                     for hx, hy in pb.collision_boxes_mm()])


def test_both_engines_touch_exactly_where_the_geometry_says(rb):
    """Random poses against a random box each: C MuJoCo and MJX report contact where the
    chassis boxes overlap the box (gaps of +-2 mm aside). Where MuJoCo's cross and Stage's
    octagon differ (a corner in a chamfer: up to 76 mm deep), a few cases."""
    n = 400
    qpos, lo, hi = scene(n)

    def gaps(outline):
        outline = jnp.asarray(outline, jnp.float32)
        return np.asarray(jax.vmap(lambda q, a, b: planar.footprint_box_gaps(
            planar.transform(outline, *q), a[None], b[None])[0])(qpos, lo, hi))

    cross, octagon = gaps(cross_m()), gaps(pb.footprint_m())
    slots = jax.vmap(lambda a, b: mjcf.slots_for(a[None], b[None], jnp.zeros(1), 1))(
        jnp.asarray(lo), jnp.asarray(hi))
    act = sim.Actuation(jnp.asarray(qpos), slots)
    touched_c = engines.MujocoContacts(rb, n).contacts(act)
    physics = sim.put_physics(rb)
    touched_x = np.asarray(jax.jit(jax.vmap(lambda a: sim.contact_mjx(physics, a)))(act))
    clear = np.abs(cross) > 0.002
    assert clear.sum() > 300 and 50 < (cross < 0).sum() < 350
    np.testing.assert_array_equal(touched_c[clear], cross[clear] < 0)
    np.testing.assert_array_equal(touched_x[clear], cross[clear] < 0)
    assert (touched_c == touched_x).mean() > 0.99
    assert (cross >= octagon - 1e-6).all()  # the cross lies inside the octagon
    assert ((cross > 0) & (octagon < 0)).sum() <= 0.02 * n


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
