"""The MJX batch: agreement with C MuJoCo, determinism, no recompiles, failure reports.

Every batch here has 6 robots and the built-in maps (padded to 16 walls), so the rollout
compiles once for the whole file.
"""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjxbot import controller, evaluate, maps, metrics, replay, sim, world

CFG = sim.SimConfig()
SEED = 7


@pytest.fixture(scope="module")
def three_maps():
    return [maps.load_map(name) for name in ("map1", "map2", "map3")]


@pytest.fixture(scope="module")
def two_per_map(three_maps):
    """2 robots on each built-in map."""
    return evaluate.Evaluator(three_maps, CFG, n_robots=2)


@pytest.fixture(scope="module")
def one_per_map(three_maps):
    """1 robot on each map, for two gain sets at once (also 6 robots)."""
    return evaluate.Evaluator(three_maps, CFG, n_robots=1)


def seed_gain_sets(n=1):
    return evaluate.gain_sets_of([controller.SEED_GAINS] * n)


# Agreement between the MJX batch and the C MuJoCo replay of the same robots (same key,
# same start). Over the first AGREE_S seconds positions agree within 2 mm and headings
# within 0.2 deg, and each state gets the same number of cycles. Over LONG_S seconds the
# FSM's branching lets tiny float32-vs-float64 differences grow, so there the metrics
# are compared: follow fraction within 0.05, rmse within 15 %.
AGREE_S, LONG_S = 30.0, 120.0


@pytest.fixture(scope="module")
def replays(three_maps):
    out = []
    for index, m in enumerate(three_maps):
        scn = world.scenario(m, 16)
        runner = replay.Replay(CFG, scn, controller.SEED_GAINS, SEED, map_index=index,
                               robot_index=0)
        short, trace = runner.run(round(AGREE_S / 0.1))
        pose_short = np.asarray(runner.readout.qpos)
        long, _ = runner.run(round((LONG_S - AGREE_S) / 0.1))
        out.append((short, pose_short, long, trace))
    return out


def test_mjx_agrees_with_c_mujoco_for_30_s(two_per_map, replays):
    per_robot = two_per_map.run(seed_gain_sets(), AGREE_S, SEED)
    for m, (short, pose, _, _) in enumerate(replays):
        mjx_pose = per_robot["pose"][0, m, 0]
        assert np.abs(mjx_pose[:2] - pose[:2]).max() < 0.002, (m, mjx_pose, pose)
        assert abs(np.rad2deg(mjx_pose[2] - pose[2])) < 0.2
        assert (per_robot["time_in_state_s"][0, m, 0] == short["time_in_state_s"]).all()
        assert per_robot["rmse_mm"][0, m, 0] == pytest.approx(short["rmse_mm"], rel=1e-3)


def test_mjx_metrics_agree_with_c_mujoco_over_120_s(two_per_map, replays):
    per_robot = two_per_map.run(seed_gain_sets(), LONG_S, SEED)
    for m, (_, _, long, _) in enumerate(replays):
        assert per_robot["follow_fraction"][0, m, 0] == pytest.approx(
            long["follow_fraction"], abs=0.05)
        assert per_robot["rmse_mm"][0, m, 0] == pytest.approx(long["rmse_mm"], rel=0.15)
        assert per_robot["collisions"][0, m, 0] == long["collisions"]


def test_replay_trace_follows_walls(replays):
    for _, _, long, trace in replays:
        assert long["follow_fraction"] > 0.3
        assert set(np.unique(trace.mode)) >= {controller.WANDER,
                                               controller.OBSTACLE_INFRONT}


def test_same_seed_same_results_and_new_seed_new_results(two_per_map):
    a = two_per_map.run(seed_gain_sets(), 5.0, SEED)
    b = two_per_map.run(seed_gain_sets(), 5.0, SEED)
    c = two_per_map.run(seed_gain_sets(), 5.0, SEED + 1)
    for name in ("pose", "rmse_mm", "time_in_state_s"):
        np.testing.assert_array_equal(a[name], b[name])
    assert not np.array_equal(a["pose"], c["pose"])
    # Robots of one batch start at different poses.
    starts = a["pose"].reshape(-1, 3)
    assert len(np.unique(starts[:, 0])) == len(starts)


def test_gain_sets_share_seeds_and_changing_gains_does_not_recompile(one_per_map,
                                                                     two_per_map):
    two_per_map.run(seed_gain_sets(), 1.0, SEED)
    compiled = sim.advance._cache_size()
    same = one_per_map.run(seed_gain_sets(2), 5.0, SEED)
    # Two gain sets, one robot per map each: identical gains, identical robots.
    np.testing.assert_array_equal(same["pose"][0], same["pose"][1])
    other = controller.Gains(p=0.05, i=0.001, d=1.0, i_min=-50.0, i_max=50.0)
    mixed = one_per_map.run(evaluate.gain_sets_of([controller.SEED_GAINS, other]), 5.0,
                            SEED)
    np.testing.assert_array_equal(mixed["pose"][0], same["pose"][0])
    assert not np.array_equal(mixed["pose"][1], mixed["pose"][0])
    # New gains, new seconds, new seed, another Evaluator: still the same program.
    assert sim.advance._cache_size() == compiled


def test_a_map_gives_the_same_results_whatever_it_is_batched_with(three_maps):
    """Padding to a common wall count (here 32 for a 20-wall room) changes nothing."""
    walls = []
    for i in range(5):  # a 10 m x 8 m room, each side in five pieces
        walls += [(2000 * i, 0, 2000 * i + 2000, 0), (2000 * i, 8000, 2000 * i + 2000, 8000),
                  (0, 1600 * i, 0, 1600 * i + 1600), (10000, 1600 * i, 10000, 1600 * i + 1600)]
    text = "\n".join(["mjxbot-map 1", "name: pieces", "start: 1000 1000 0"]
                     + ["wall: " + " ".join(map(str, w)) for w in walls])
    pieces = maps.parse_mjxmap(text, "pieces.mjxmap")
    alone = evaluate.Evaluator(three_maps[:1], CFG, n_robots=6)
    padded = evaluate.Evaluator([three_maps[0], pieces], CFG, n_robots=3)
    a = alone.run(seed_gain_sets(), 3.0, SEED)
    b = padded.run(seed_gain_sets(), 3.0, SEED)
    assert padded.scenarios.walls.segments.shape[1] == 32
    np.testing.assert_allclose(a["pose"][0, 0, :3], b["pose"][0, 0], atol=1e-6)


def test_start_poses_are_clear_of_walls_and_from_the_map_when_asked(three_maps):
    scn = jax.tree.map(jnp.asarray, world.scenario(three_maps[2], 16))
    keys = jax.random.split(jax.random.key(0), 256)
    free = jax.vmap(lambda k: world.sample_start(scn, k, "free"))(keys)
    for x, y, th in np.asarray(free)[:64]:
        m = three_maps[2]
        assert world.start_clearance_mm(m, x * 1000, y * 1000, np.rad2deg(th)) > 50
    listed = np.asarray(jax.vmap(lambda k: world.sample_start(scn, k, "map"))(keys))
    expected = np.array([[x / 1000, y / 1000, np.deg2rad(t)]
                         for x, y, t in three_maps[2].starts])
    nearest = np.abs(listed[:, None, :] - expected[None]).max(-1).argmin(1)
    assert np.allclose(listed, expected[nearest], atol=1e-6)
    assert sorted(set(nearest.tolist())) == list(range(len(expected)))


def test_a_robot_stuck_in_a_wall_is_reported_and_left_out(three_maps, two_per_map):
    """A start pose overlapping a wall: that robot fails; the others are unaffected."""
    scenarios = two_per_map.scenarios
    bad = scenarios._replace(free_points=scenarios.free_points.at[1].set(
        jnp.full_like(scenarios.free_points[1], jnp.array([5.0, 0.15]))))
    healthy = two_per_map.run(seed_gain_sets(), 2.0, SEED)
    two_per_map.scenarios = bad
    try:
        per_robot = two_per_map.run(seed_gain_sets(), 2.0, SEED)
    finally:
        two_per_map.scenarios = scenarios
    failure = per_robot["failure"][0]
    assert (failure[1] == 3).all()  # map2's robots start inside its bottom wall
    assert (failure[[0, 2]] == 0).all()
    np.testing.assert_array_equal(per_robot["pose"][0, 0], healthy["pose"][0, 0])
    summary = metrics.summarize({k: v[0, 1] for k, v in per_robot.items()})
    assert summary["failed_robots"] == 2 and summary["rmse_mm"]["n"] == 0
    assert np.isnan(per_robot["rmse_mm"][0, 1]).all()
