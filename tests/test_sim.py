"""The batch: both engines agree, replays agree with batches, the timing of MobileSim's
command pipeline, stalls, determinism, no recompiles, failure reports.

Batches here have 6 robots on the built-in maps, so each engine compiles once.
"""

import contextlib
import itertools
import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjxbot import cli, config, controllers, maps, metrics, sim, world
from mjxbot.robot import aria, models
from mjxbot.sim import evaluate, replay

PEOPLEBOT = models.builtin(models.DEFAULT)

CFG = sim.SimConfig()
SEED = 7
SECONDS = 40.0


@pytest.fixture(scope="module")
def three_maps():
    return [maps.load_map(name) for name in ("map1", "map2", "map3")]


@pytest.fixture(scope="module")
def batches(three_maps):
    """The same 2 robots per map with contacts from C MuJoCo and from MJX."""
    out = {}
    for engine in ("mujoco", "mjx"):
        ev = evaluate.Evaluator(three_maps, CFG, n_robots=2, engine=engine)
        out[engine] = (ev, ev.run(seed_gain_sets(), SECONDS, SEED))
    return out


def seed_gain_sets(n=1):
    return evaluate.gain_sets_of([controllers.SEED_GAINS] * n)


def test_both_engines_give_the_same_robots(batches):
    (_, c), (_, x) = batches["mujoco"], batches["mjx"]
    np.testing.assert_allclose(c["pose"], x["pose"], atol=1e-5)
    for name in ("time_in_state_s", "collisions", "stuck", "follow_cycles"):
        np.testing.assert_array_equal(c[name], x[name], err_msg=name)
    np.testing.assert_allclose(c["rmse_mm"], x["rmse_mm"], rtol=1e-5)
    assert c["follow_fraction"].mean() > 0.3  # they did follow walls


def test_a_replay_is_the_batch_robot_with_the_same_key(three_maps, batches):
    _, batch = batches["mujoco"]
    for index in (1, 2):  # map2, map3: robot 1 meets a wall within the 40 s on both
        runner = replay.Replay(CFG, three_maps[index], controllers.SEED_GAINS, SEED,
                               map_index=index, robot_index=1)
        result, trace = runner.run(config.cycles(SECONDS))
        np.testing.assert_allclose(np.asarray(runner.state.carry.move.start[0]),
                                   batch["pose"][0, index, 1], atol=1e-5)
        assert result["rmse_mm"] == pytest.approx(batch["rmse_mm"][0, index, 1], rel=1e-5)
        assert len(trace.mode) == config.cycles(SECONDS)
        assert set(np.unique(trace.mode)) >= {controllers.WANDER, controllers.OBSTACLE_INFRONT}


def test_a_command_moves_the_robot_three_cycles_later(three_maps):
    """MobileSim's pipeline: ARIA's command from cycle k's packet is applied by the update
    after cycle k + 2 when ARIA wrote a command the cycle before (as it has before the
    first cycle, at connection), so the first commanded speed shows in the pose sensed at
    cycle 3, as in MobileSim's logs."""
    timing = sim.MobileSimTiming(slow_after_send=1.0)
    cfg = CFG._replace(timing=timing)
    start = np.array([5.0, 4.0, 0.0], np.float32)  # map1's open middle, facing +x
    runner = replay.Replay(cfg, three_maps[0], controllers.SEED_GAINS, 0, start)
    _, trace = runner.run(6)
    moved = np.abs(trace.pose[:, 0] - start[0]) > 1e-6
    assert moved.tolist() == [False, False, False, True, True, True]
    assert trace.pose[3, 0] - start[0] == pytest.approx(0.003, abs=1e-6)  # 30 mm/s x 0.1 s
    assert trace.speed_mm_s[0] == 500


def test_a_stop_after_a_quiet_cycle_acts_a_cycle_sooner(three_maps):
    """The seed's robot wanders straight across map1 at 500 mm/s, ARIA writing nothing but
    the 500 ms refreshes; its stop at the wall ahead reaches MobileSim a cycle sooner
    (the pose sensed two cycles later already slows) when the cycle before the stop was
    quiet, and three cycles later when ARIA wrote a refresh in it."""
    start = np.array([5.0, 4.0, 0.0], np.float32)  # map1's open middle, facing +x
    lags = {}
    for quiet_slow in (0.0, 1.0):
        timing = sim.MobileSimTiming(slow_after_send=1.0, slow_after_quiet=quiet_slow)
        runner = replay.Replay(CFG._replace(timing=timing), three_maps[0],
                               controllers.SEED_GAINS, 0, start)
        _, trace = runner.run(60)
        step = np.hypot(*np.diff(trace.pose[:, :2], axis=0).T)  # step[j]: into cycle j+1
        stop = int(np.argmax(trace.speed_mm_s == 0))
        assert np.all(trace.speed_mm_s[stop - 5:stop] == 500)
        assert step[stop - 1] == pytest.approx(0.05, abs=1e-4)  # at full speed
        lags[quiet_slow] = next(j + 1 - stop for j in range(stop, stop + 5)
                                if step[j] < 0.049)
    assert lags == {0.0: 2, 1.0: 3}


def test_aria_writes_a_motion_packet_only_on_a_change_or_a_refresh():
    """ArRobot's state reflector: VEL when its value changes or 500 ms after the last
    VEL; the rotation when it switches between RVEL 0 and HEAD, when HEAD's target
    changes, or more than 500 ms after the last rotation packet."""
    def cmd(vel, stopped, heading):
        return aria.RobotCommand(jnp.int32(vel), jnp.bool_(stopped), jnp.int32(heading))

    state = aria.Reflector(jnp.float32(0.0), jnp.float32(0.0))
    same = cmd(500, True, 12)
    wrote, _ = aria.sends(same, cmd(500, True, 40), state, 300.0)
    assert not wrote  # a rotational stop's heading does not matter
    assert aria.sends(same, cmd(0, True, 12), state, 300.0)[0]
    assert aria.sends(same, cmd(500, False, 12), state, 300.0)[0]
    head = cmd(500, False, 12)
    assert not aria.sends(head, cmd(500, False, 12), state, 300.0)[0]
    assert aria.sends(head, cmd(500, False, 13), state, 300.0)[0]
    wrote, new = aria.sends(same, same, state, 500.0)  # VEL's refresh (>=), not yet HEAD's
    assert wrote and float(new.vel_sent_ms) == 500.0 and float(new.rot_sent_ms) == 0.0
    wrote, new = aria.sends(same, same, aria.Reflector(jnp.float32(400.0),
                                                       jnp.float32(0.0)), 500.5)
    assert wrote and float(new.rot_sent_ms) == 500.5


POINT_ROOM = """mjxbot-map 1
name: point_room
start: 3000 3000 0
wall: 0 0 6000 0
wall: 6000 0 6000 6000
wall: 6000 6000 0 6000
wall: 0 6000 0 0
point: 3290 3090
"""


def test_a_robot_that_drives_into_an_obstacle_stalls_and_stays(tmp_path):
    """A point obstacle just ahead of the robot's front face, where no sonar ray passes:
    the wandering robot drives into it, is stopped by the contact (not pushed aside),
    reports a stall every cycle from then on and is stuck, in both engines."""
    path = tmp_path / "point_room.mjxmap"
    path.write_text(POINT_ROOM)
    m = maps.load_map(path)
    start = np.array([3.0, 3.0, 0.0], np.float32)
    for engine in ("mujoco", "mjx"):
        runner = replay.Replay(CFG, m, controllers.SEED_GAINS, 0, start, engine=engine)
        result, trace = runner.run(160)
        assert (trace.front_mm > 1100).all()  # the sonar never saw the point
        first = int(np.argmax(trace.stalled))
        assert 5 < first < 30, engine
        # From then on it inches forward from rest (30 mm/s for an update) and is blocked
        # again, as in Stage: almost every cycle stalls and it gets no nearer the cell.
        assert trace.stalled[first:].mean() > 0.9, engine
        assert np.abs(trace.pose[first:, 1:] - trace.pose[first, 1:]).max() < 1e-6
        assert 3.28 - 0.004 < trace.pose[first:, 0].max() + 0.2565 <= 3.28, engine
        assert result["stuck"] and result["stalled_fraction"] > 0.8, engine


def test_a_corner_reaching_into_the_octagons_cut_corner_stops_the_robot(tmp_path):
    """A point cell just beside the front face (100-120 mm left of the axis), where
    MuJoCo's crossed boxes reach only 154 mm forward but the octagon 238-256 mm: the robot
    stops where the octagon meets the cell, as Stage stops it, not 100 mm further on."""
    path = tmp_path / "corner_room.mjxmap"
    path.write_text(POINT_ROOM.replace("point: 3290 3090", "point: 3290 3110"))
    m = maps.load_map(path)
    runner = replay.Replay(CFG, m, controllers.SEED_GAINS, 0, np.array([3.0, 3.0, 0.0]))
    result, trace = runner.run(160)
    assert (trace.front_mm > 1100).all()  # the sonar never saw the cell
    assert trace.stalled.any() and result["stuck"]
    reach = 0.2565 - (0.100 - 0.0994) * (0.1026 / 0.1131)  # the octagon's, 100 mm left
    assert 3.28 - 0.004 < trace.pose[:, 0].max() + reach <= 3.2801


@pytest.mark.slow
def test_slots_beyond_the_nearest_solid_change_no_robot(three_maps, batches, tmp_path):
    """MuJoCo tests the robot against the solids least separated from it; with 8 slots
    instead of the default 1, every robot of the batch and the robots wedged against a
    point and a corner move exactly as before, in both engines."""
    eight = sim.SimConfig(physics=config.PhysicsConfig(contact_slots=8))
    assert CFG.physics.contact_slots == 1
    wide = evaluate.Evaluator(three_maps, eight, n_robots=2, engine="mujoco")
    out, default = wide.run(seed_gain_sets(), SECONDS, SEED), batches["mujoco"][1]
    for name, values in default.items():
        np.testing.assert_array_equal(out[name], values, err_msg=name)
    for point in ("3290 3090", "3290 3110"):
        path = tmp_path / "room.mjxmap"
        path.write_text(POINT_ROOM.replace("point: 3290 3090", f"point: {point}"))
        m = maps.load_map(path)
        for engine in ("mujoco", "mjx"):
            traces = [replay.Replay(cfg, m, controllers.SEED_GAINS, 0,
                                    np.array([3.0, 3.0, 0.0]), engine=engine).run(60)[1]
                      for cfg in (CFG, eight)]
            assert traces[0].stalled.sum() > 10, (point, engine)
            np.testing.assert_array_equal(traces[0].pose, traces[1].pose)
            np.testing.assert_array_equal(traces[0].stalled, traces[1].stalled)


def test_same_seed_same_results_and_new_seed_new_results(batches):
    ev, a = batches["mujoco"]
    b = ev.run(seed_gain_sets(), SECONDS, SEED)
    c = ev.run(seed_gain_sets(), 5.0, SEED + 1)
    for name in ("pose", "rmse_mm", "time_in_state_s"):
        np.testing.assert_array_equal(a[name], b[name])
    assert not np.array_equal(a["pose"][:, :, :], c["pose"])
    starts = a["pose"].reshape(-1, 3)
    assert len(np.unique(starts[:, 0])) == len(starts)


BACKEND_COMPILE_EVENT = "/jax/core/compile/backend_compile_duration"  # jax.monitoring's
_FRESH = itertools.count(1)


@contextlib.contextmanager
def compilations():
    """The names of the programs XLA compiles within (through `jax.monitoring`); checked
    to see a fresh program, so that a JAX which stops reporting fails here."""
    names: list[str] = []

    def listen(event, value, **kwargs):
        if event == BACKEND_COMPILE_EVENT:
            names.append(str(kwargs.get("fun_name", "")))

    jax.monitoring.register_scalar_listener(listen)
    offset = next(_FRESH)  # a program no process compiled before, cache or not
    try:
        def fresh_program(x):
            return x * 3 + offset

        jax.jit(fresh_program)(jnp.float32(SEED))
        assert any("fresh_program" in n for n in names), f"no compilation reported: {names}"
        yield names
    finally:
        jax.monitoring.unregister_scalar_listener(listen)


def test_gain_sets_share_seeds_and_changing_gains_does_not_recompile(three_maps, batches):
    assert batches["mjx"]  # its batch, of the same size, compiled the rollout already
    with compilations() as compiled:
        one_per_map = evaluate.Evaluator(three_maps, CFG, n_robots=1, engine="mjx")
        same = one_per_map.run(seed_gain_sets(2), 5.0, SEED)
    np.testing.assert_array_equal(same["pose"][0], same["pose"][1])
    other = {"p": 0.05, "i": 0.001, "d": 1.0, "i_min": -50.0, "i_max": 50.0}
    with compilations() as recompiled:
        mixed = one_per_map.run(evaluate.gain_sets_of([controllers.SEED_GAINS, other]), 5.0,
                                SEED)
    np.testing.assert_array_equal(mixed["pose"][0], same["pose"][0])
    assert not np.array_equal(mixed["pose"][1], mixed["pose"][0])
    # New gains, new seconds, new seed, another Evaluator of the same size: same program.
    assert not [n for n in compiled + recompiled if "advance" in n], compiled + recompiled


def test_robots_start_where_asked_with_the_rand_seeds_asked(three_maps, batches):
    ev, _ = batches["mujoco"]  # its batch: compiled already
    starts = np.zeros((3, 2, 3), np.float32)
    for k, m in enumerate(three_maps):  # each map's first start, two headings each
        starts[k, :, :2] = m.starts[0, :2] / 1000.0
    starts[:, :, 2] = np.linspace(-3, 3, 6).reshape(3, 2)
    out = ev.run(seed_gain_sets(), 0.1, SEED, starts=starts, srands=np.array([1, 2]))
    np.testing.assert_allclose(out["pose"][0], starts, atol=1e-6)  # not moved yet
    state = sim.start(CFG, ev.world, jnp.repeat(jnp.arange(3, dtype=jnp.int32), 2),
                      jax.random.split(jax.random.key(0), 6), jnp.asarray(starts.reshape(6, 3)),
                      jnp.array([1, 1, 2, 2, 3, 3], jnp.uint32))
    draws = np.asarray(state.carry.fsm.rand.r)
    assert np.array_equal(draws[0], draws[1])  # the same srand, the same rand() stream
    assert np.array_equal(draws[2], draws[3]) and np.array_equal(draws[4], draws[5])
    assert not np.array_equal(draws[0], draws[2]) and not np.array_equal(draws[2], draws[4])


def test_start_poses_are_clear_of_walls_and_from_the_map_when_asked(three_maps):
    w = world.build(three_maps[2:], PEOPLEBOT)
    scn = jax.tree.map(lambda a: jnp.asarray(a)[0], w.scenarios)
    keys = jax.random.split(jax.random.key(0), 256)
    free = jax.vmap(lambda k: world.sample_start(scn, k, "free"))(keys)
    for x, y, th in np.asarray(free)[:64]:
        assert world.start_clearance_mm(three_maps[2], PEOPLEBOT, x * 1000, y * 1000,
                                        np.rad2deg(th)) > 50
    listed = np.asarray(jax.vmap(lambda k: world.sample_start(scn, k, "map"))(keys))
    expected = np.array([[x / 1000, y / 1000, np.deg2rad(t)]
                         for x, y, t in three_maps[2].starts])
    nearest = np.abs(listed[:, None, :] - expected[None]).max(-1).argmin(1)
    assert np.allclose(listed, expected[nearest], atol=1e-6)
    assert sorted(set(nearest.tolist())) == list(range(len(expected)))


def test_a_robot_that_breaks_is_reported_and_left_out(three_maps, batches):
    """A robot placed across a wall fails at once; the others are unaffected, and one far
    outside its map drives on, counted as having left it."""
    ev, healthy = batches["mujoco"]
    starts = np.full((3, 2, 3), np.nan, np.float32)
    starts[1, 0] = [0.0, 4.0, 0.0]  # map2, robot 0: its centre on the left wall
    starts[2, 1] = [50.0, 50.0, 0.0]  # map3, robot 1: 40 m outside the room
    per_robot = ev.run(seed_gain_sets(), SECONDS, SEED, starts=starts)
    failure = per_robot["failure"][0]
    assert failure[1, 0] == 2 and np.count_nonzero(failure) == 1
    np.testing.assert_array_equal(per_robot["pose"][0, 0], healthy["pose"][0, 0])
    summary = metrics.summarize({k: v[0, 1] for k, v in per_robot.items()})
    assert summary["failed_robots"] == 1 and summary["rmse_mm"]["n"] <= 1
    assert np.isnan(per_robot["rmse_mm"][0, 1, 0])
    lines = metrics.failure_report(per_robot, ["map1", "map2", "map3"], ["the seed gains"])
    assert lines == ["robot 0 on map2 (from x 0 mm, y 4000 mm, heading 0.0 deg) with the "
                     "seed gains failed at 0.0 s: inside a wall"]
    np.testing.assert_array_equal(per_robot["start_pose"][0, 1, 0], starts[1, 0])
    left = per_robot["left_map"][0]
    assert left[2, 1] and np.count_nonzero(left) == 1
    assert per_robot["left_map_time_s"][0, 2, 1] == 0.0
    assert per_robot["simulated_s"][0, 2, 1] == pytest.approx(SECONDS)  # it drove on
    assert per_robot["follow_fraction"][0, 2, 1] == 0.0  # no wall out there to follow


# A room open on its right side (x = 3 m): a robot can drive out of it.
OPEN_ROOM = """mjxbot-map 1
name: open
start: 1000 1500 0
wall: 0 0 3000 0
wall: 0 3000 3000 3000
wall: 0 0 0 3000
"""


def test_a_robot_that_drives_out_of_the_map_is_counted_not_failed(tmp_path):
    """As in MobileSim, whose world holds nothing beyond the map: the robot drives on out
    of the opening, its sonar sees the map from outside, and the run succeeds."""
    path = tmp_path / "open.mjxmap"
    path.write_text(OPEN_ROOM)
    m = maps.load_map(path)
    runner = replay.Replay(CFG, m, controllers.SEED_GAINS, 0, np.array([2.8, 1.5, 0.0]))
    result, trace = runner.run(100)
    assert result["left_map"] and result["failure"] == 0
    assert 1.0 < result["left_map_time_s"] < 10.0
    assert trace.pose[:, 0].max() > 3.0 + world.LEFT_MAP_MARGIN_M
    # 2 m above the room, beyond its grid, facing down onto its top wall: an echo from it
    above = np.array([1.5, 3.0 + 2.0, -np.pi / 2], np.float32)
    _, looking = replay.Replay(CFG, m, controllers.SEED_GAINS, 0, above).run(1)
    front = looking.sonar_mm[0, 3:5]  # the two front transducers (+-10 deg)
    assert np.all(np.abs(front - (2000 - 138)) < 40), front
    out = tmp_path / "eval.json"
    assert cli.main(["eval", "--maps", str(path), "--robots", "2", "--seconds", "30",
                     "--starts", "map", "--json", str(out)]) == 0
    summary = json.loads(out.read_text())["maps"]["open"]
    assert summary["left_map_robots"] >= 1 and summary["failed_robots"] == 0
