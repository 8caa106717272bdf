"""The MuJoCo model: geometry from the PeopleBot's parameters, sonar rays, real contact."""

import functools

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from mjxbot import geometry, robot, sonar, units, world
from mjxbot import peoplebot as pb


@pytest.fixture(scope="module")
def rb():
    return robot.build()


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
    """The two chassis boxes' support in every direction equals the octagon's."""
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
    extent = corners.max(0) - corners.min(0)
    assert np.allclose(extent, [0.513, 0.425], atol=1e-6)


def all_walls_world(segments_mm):
    """A robot model whose wall slots hold every wall of a small map."""
    walls = geometry.Walls(jnp.asarray(units.mm_to_m(np.array(segments_mm)), jnp.float32),
                           jnp.ones(len(segments_mm), bool))
    rb = robot.build(robot.PhysicsConfig(contact_walls=len(segments_mm)))
    slots, _ = robot.neighbourhood(walls, jnp.zeros(len(segments_mm)), len(segments_mm))
    robot.write_slots(rb.model, rb.slot_geoms, slots)
    return rb, walls


ROOM = [[0, 0, 4000, 0], [4000, 0, 4000, 3000], [4000, 3000, 0, 3000], [0, 3000, 0, 0],
        [1500, 1200, 2300, 1700]]


def test_sonar_rays_match_mujoco_ray_casts(rb):
    """Our sonar model measures what mujoco.mj_ray measures from each sonar site."""
    rb, walls = all_walls_world(ROOM)
    m, d = rb.model, mujoco.MjData(rb.model)
    boxes = geometry.wall_boxes(walls, world.WALL_HALF_THICKNESS_M)
    origins_fn = jax.jit(sonar.transducer_poses)
    cast = jax.jit(jax.vmap(geometry.ray_cast, in_axes=(0, 0, None, None)))
    rng = np.random.default_rng(0)
    geomid = np.zeros(1, np.int32)
    poly = jnp.asarray(world.footprint_m(), jnp.float32)
    checked = 0
    while checked < 30:
        pose = [rng.uniform(0.5, 3.5), rng.uniform(0.5, 2.5), rng.uniform(-np.pi, np.pi)]
        footprint = geometry.transform(poly, *pose)
        if geometry.footprint_clearances(footprint, walls, 0.01).min() <= 0:
            continue  # the robot would stand inside the obstacle
        checked += 1
        d.qpos[:] = pose
        mujoco.mj_forward(m, d)
        origins, headings = origins_fn(*[jnp.float32(v) for v in pose])
        dirs = jnp.stack([jnp.cos(headings), jnp.sin(headings)], 1)
        ours = np.asarray(cast(origins, dirs, boxes, walls.mask))
        for i in range(pb.NUM_SIMULATED_SONARS):
            site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"sonar{i}")
            ray = d.site_xmat[site].reshape(3, 3)[:, 0].copy()
            theirs = mujoco.mj_ray(m, d, d.site_xpos[site], ray, None, 1, 1, geomid)
            assert ours[i] == pytest.approx(theirs, abs=2e-5)


def test_sonar_clamps_rounds_and_reads_5000_without_echo():
    walls = geometry.Walls(jnp.asarray([[1.0, -3.0, 1.0, 3.0], [0.0, 0.0, 0.0, 0.0]]),
                           jnp.asarray([True, False]))
    boxes = geometry.wall_boxes(walls, world.WALL_HALF_THICKNESS_M)
    key = jax.random.key(0)

    def ranges_at(x):
        origins, headings = sonar.transducer_poses(x, 0.0, 0.0)
        return np.asarray(sonar.measure(origins, headings, boxes, walls.mask, key))

    ranges = ranges_at(0.0)
    # Sonar 3 sits at x = 166 mm facing 10 deg: (1000 - 10 - 166) / cos(10 deg).
    assert ranges[3] == np.floor((1000 - 10 - 166) / np.cos(np.deg2rad(10)) + 0.5)
    assert ranges[11] == 5000.0  # facing backwards: nothing within 5 m
    assert (ranges[24:] == 5000.0).all()
    assert (ranges == np.round(ranges)).all()
    close = ranges_at(0.78)
    assert close[3] == 100.0  # 44 mm from the wall: clamped to the 100 mm minimum


@functools.cache
def _neighbourhood_fn(n_slots):
    poly = jnp.asarray(world.footprint_m(), jnp.float32)

    def fn(walls, x, y, th):
        footprint = geometry.transform(poly, x, y, th)
        gaps = geometry.footprint_clearances(footprint, walls, world.WALL_HALF_THICKNESS_M)
        slots, _ = robot.neighbourhood(walls, gaps, n_slots)
        return slots, jnp.min(gaps)

    return jax.jit(fn)


def drive(segments_mm, pose, ctrl, seconds=3.0, physics=None):
    """Drives the robot with constant actuator targets; returns the poses and clearances."""
    physics = physics or robot.PhysicsConfig()
    rb = robot.build(physics)
    walls = geometry.Walls(jnp.asarray(units.mm_to_m(np.array(segments_mm)), jnp.float32),
                           jnp.ones(len(segments_mm), bool))
    m, d = rb.model, mujoco.MjData(rb.model)
    d.qpos[:] = pose
    d.ctrl[:] = ctrl
    neighbourhood = _neighbourhood_fn(physics.contact_walls)
    poses, gaps = [], []
    for _ in range(round(seconds / 0.1)):
        slots, gap = neighbourhood(walls, *[jnp.float32(v) for v in d.qpos])
        robot.write_slots(m, rb.slot_geoms, slots)
        gaps.append(float(gap))
        for _ in range(physics.substeps):
            mujoco.mj_step(m, d)
        poses.append(d.qpos.copy())
    return np.array(poses), np.array(gaps)


WALL = [[2000, -3000, 2000, 3000]]  # a lone thin wall, free on both sides
# Physics settings and how deep soft contact may let the robot into a wall at 750 mm/s.
PHYSICS = {"default": (robot.PhysicsConfig(), 0.015),
           "largest-timestep": (robot.PhysicsConfig(timestep=0.05), 0.035)}


@pytest.mark.parametrize("physics", list(PHYSICS))
@pytest.mark.parametrize("angle_deg", [0, 20, 45, 70])
@pytest.mark.parametrize("hit_mm", [0, 2850])  # the middle of the wall, and near its end
def test_no_tunnelling_at_top_speed(physics, angle_deg, hit_mm):
    """750 mm/s straight into a 20 mm wall: the wall stops the robot, whatever the angle."""
    config, softness = PHYSICS[physics]
    heading = np.deg2rad(angle_deg)
    start = np.array([2.0, hit_mm / 1000]) - 1.5 * np.array([np.cos(heading),
                                                             np.sin(heading)])
    poses, gaps = drive(WALL, [*start, heading], [0.75, 0.0, 0.0], physics=config)
    assert gaps.min() > -softness
    # The centre crosses the wall's line only by going round its end (y > 3.01 m).
    crossed = poses[:, 0] >= 2.0
    assert (poses[crossed, 1] > 3.01 + world.WALL_HALF_THICKNESS_M).all()
    if hit_mm == 0:
        outline = geometry.transform(jnp.asarray(world.footprint_m()), *poses[-1])
        assert float(jnp.max(outline[..., 0])) < 2.0  # no part of the robot is through


def test_no_tunnelling_into_a_corner_while_turning():
    room = [[0, 0, 3000, 0], [3000, 0, 3000, 3000], [3000, 3000, 0, 3000], [0, 3000, 0, 0]]
    poses, gaps = drive(room, [2.5, 2.5, np.deg2rad(45)], [0.75, 0.0, 1.7], seconds=6.0)
    assert ((poses[:, :2] > 0.0) & (poses[:, :2] < 3.0)).all()
    assert gaps.min() > -0.03


def test_drive_servo_holds_the_commanded_velocities():
    poses, _ = drive(WALL, [-3.0, 0.0, 0.0], [0.5, 0.0, np.deg2rad(10)], seconds=2.0)
    turn = np.diff(np.unwrap(poses[:, 2])) / 0.1
    assert np.rad2deg(turn[5:]).mean() == pytest.approx(10.0, abs=0.01)
    step = np.linalg.norm(np.diff(poses[:, :2], axis=0), axis=1) / 0.1
    assert step[5:].mean() == pytest.approx(0.5, abs=0.002)


def test_wall_slots_hold_the_nearest_walls():
    _, walls = all_walls_world(ROOM)
    poly = jnp.asarray(world.footprint_m(), jnp.float32)
    footprint = geometry.transform(poly, 0.5, 0.5, 0.0)
    gaps = geometry.footprint_clearances(footprint, walls, world.WALL_HALF_THICKNESS_M)
    slots, in_reach = robot.neighbourhood(walls, gaps, 2)
    # Near the bottom-left corner: the slots take the bottom and left walls, though both
    # are beyond the 150 mm reach (the rear 189 mm and the side 278 mm from them).
    centres = np.asarray(slots.pos[:, :2])
    assert sorted(map(tuple, np.round(centres, 3))) == [(0.0, 1.5), (2.0, 0.0)]
    assert int(in_reach) == 0
    footprint = geometry.transform(poly, 0.4, 0.3, 0.0)  # 89 mm and 78 mm away
    gaps = geometry.footprint_clearances(footprint, walls, world.WALL_HALF_THICKNESS_M)
    assert int(robot.neighbourhood(walls, gaps, 2)[1]) == 2


def test_physics_settings_the_model_cannot_run_are_refused():
    from mjxbot.errors import InputError

    for bad in (robot.PhysicsConfig(timestep=0.1), robot.PhysicsConfig(timestep=0.03),
                robot.PhysicsConfig(iterations=0), robot.PhysicsConfig(contact_walls=0),
                robot.PhysicsConfig(solver="PGS"), robot.PhysicsConfig(integrator="RK4")):
        with pytest.raises(InputError):
            bad.validate()


def test_sonar_noise_is_bounded_reproducible_and_absent_without_an_echo():
    walls = geometry.Walls(jnp.asarray([[1.0, -3.0, 1.0, 3.0]]), jnp.asarray([True]))
    boxes = geometry.wall_boxes(walls, world.WALL_HALF_THICKNESS_M)
    origins, headings = sonar.transducer_poses(0.0, 0.0, 0.0)

    def ranges(key, noise):
        return np.asarray(sonar.measure(origins, headings, boxes, walls.mask,
                                        jax.random.key(key), noise))

    clean, noisy = ranges(0, 0.0), ranges(0, 40.0)
    echo = clean < 5000
    assert (noisy == ranges(0, 40.0)).all() and not (noisy == ranges(1, 40.0)).all()
    assert (np.abs(noisy - clean)[echo] <= 21).all()  # +-20 mm, then rounding
    assert np.abs(noisy - clean)[echo].max() > 5
    assert (noisy[~echo] == 5000).all()
