"""Metric bookkeeping on scripted cycles: follow cycles, episodes, contacts, failures."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjxbot import controllers, metrics
from mjxbot.metrics import registry

SETPOINT = 500.0


def record(mode, left=5000.0, right=5000.0, failure=0, clearance=300.0, stalled=False,
           pose=(0.0, 0.0, 0.0), outside=False):
    return metrics.CycleRecord(
        mode=jnp.int32(mode),
        readings=controllers.Readings(jnp.float32(left), jnp.float32(right),
                                     jnp.float32(5000.0)),
        true_left_mm=jnp.float32(left - 10), true_right_mm=jnp.float32(right + 10),
        clearance_mm=jnp.float32(clearance), turn_rate_deg_s=jnp.float32(3.0),
        overflow=jnp.bool_(False), failure=jnp.int32(failure), stalled=jnp.bool_(stalled),
        pose=jnp.asarray(pose, jnp.float32), outside=jnp.bool_(outside))


@pytest.fixture(scope="module")
def update():
    return jax.jit(metrics.update, static_argnums=2)


def run(update, records, touches=None):
    acc = metrics.init()
    touches = touches or [False] * len(records)
    for rec, touched in zip(records, touches):
        acc = metrics.account_contact(acc, jnp.bool_(touched))
        acc = update(acc, rec, SETPOINT)
    return {k: np.asarray(v) for k, v in metrics.finalize(acc, SETPOINT, 0.1).items()}


def test_follow_cycles_episodes_and_settling(update):
    left = [record(controllers.FOLLOW_WALL_LEFT, left=520.0)] * 40  # a 4 s episode
    wander = [record(controllers.WANDER)] * 10
    right = [record(controllers.FOLLOW_WALL_RIGHT, right=470.0)] * 20  # 2 s: too short
    lost = [record(controllers.FOLLOW_WALL_LEFT, left=1200.0)]  # PID does not run
    out = run(update, left + wander + right + lost)
    assert out["rmse_mm"] == pytest.approx(np.sqrt((40 * 20**2 + 20 * 30**2) / 60))
    assert out["settled_rmse_mm"] == pytest.approx(20.0)  # cycles 30..39 of the left wall
    assert out["seed_rmse_mm"] == pytest.approx(20.0)  # one episode of >= 3 s, mean 520
    assert out["true_rmse_mm"] == pytest.approx(np.sqrt((40 * 10**2 + 20 * 20**2) / 60))
    assert out["follow_fraction"] == pytest.approx(61 / 71)
    assert out["follow_cycles"] == 60 and out["episodes"] == 1
    assert out["time_in_state_s"].tolist() == pytest.approx([1.0, 4.1, 2.0, 0.0, 0.0, 0.0])


def test_seed_rmse_is_the_rms_of_episode_means(update):
    first = [record(controllers.FOLLOW_WALL_LEFT, left=v) for v in [480.0, 540.0] * 20]
    gap = [record(controllers.OBSTACLE_INFRONT)]
    second = [record(controllers.FOLLOW_WALL_RIGHT, right=440.0)] * 30
    out = run(update, first + gap + second)
    # Episode means 510 and 440: errors 10 and -60.
    assert out["seed_rmse_mm"] == pytest.approx(np.sqrt((10**2 + 60**2) / 2))
    assert out["episodes"] == 2


def test_undefined_metrics_are_nan_not_zero(update):
    out = run(update, [record(controllers.WANDER)] * 5)
    for name in ("rmse_mm", "settled_rmse_mm", "seed_rmse_mm", "true_rmse_mm"):
        assert np.isnan(out[name])
    assert out["follow_fraction"] == 0.0


def test_contact_events_count_rising_edges(update):
    touches = [False, True, True, False, True, True, True, False]
    out = run(update, [record(controllers.WANDER, clearance=-1.0)] * 8, touches)
    assert out["collisions"] == 2
    assert out["contact_time_s"] == pytest.approx(0.5)
    assert out["min_clearance_mm"] == pytest.approx(-1.0)


def moving(k):
    return (50.0 * k, 0.0, 0.0)


def test_min_clearance_leaves_out_a_start_near_a_wall(update):
    """A robot placed 110 mm from a wall: the cycles before it first gets farther away
    do not count, unless it comes closer than it started."""
    gaps = [110, 110, 112, 300, 250, 180, 400]
    out = run(update, [record(controllers.WANDER, clearance=c, pose=moving(k))
                       for k, c in enumerate(gaps)])
    assert out["min_clearance_mm"] == pytest.approx(180.0)
    assert out["start_clearance_mm"] == pytest.approx(110.0)
    closer = run(update, [record(controllers.WANDER, clearance=c, pose=moving(k))
                          for k, c in enumerate([110, 95, 300])])
    assert closer["min_clearance_mm"] == pytest.approx(95.0)
    never = run(update, [record(controllers.WANDER, clearance=110.0, pose=moving(k))
                         for k in range(5)])
    assert never["min_clearance_mm"] == pytest.approx(110.0)  # never got away: its start


def test_stalls_and_a_stuck_robot(update):
    """Stalled cycles count; 10 s without moving more than 20 mm or 5 deg is stuck."""
    going = [record(controllers.FOLLOW_WALL_RIGHT, right=500.0, pose=moving(k))
             for k in range(20)]
    wedged = [record(controllers.FOLLOW_WALL_RIGHT, right=103.0, stalled=True,
                     pose=(1000.0 + 0.5 * (k % 2), 0.0, 3.0 * (k % 2))) for k in range(130)]
    out = run(update, going + wedged)
    assert out["stalled_fraction"] == pytest.approx(130 / 150)
    assert out["stuck"] and out["stuck_time_s"] == pytest.approx(3.0)  # 130 - 100 cycles
    # Pinned in FOLLOW_WALL_RIGHT is not following: the whole stuck stretch is left out.
    assert out["follow_fraction"] == pytest.approx(20 / 150)
    assert out["time_in_state_s"][controllers.FOLLOW_WALL_RIGHT] == pytest.approx(15.0)
    paused = run(update, going + wedged[:60] + going)  # 6 s still: not stuck
    assert not paused["stuck"] and paused["follow_fraction"] == pytest.approx(1.0)
    turning = [record(controllers.OBSTACLE_INFRONT, pose=(1000.0, 0.0, 6.0 * k))
               for k in range(130)]
    assert not run(update, going + turning)["stuck"]  # turning in place is motion


def test_a_robot_turning_back_and_forth_in_one_place_is_trapped_not_stuck(update):
    """30 s within 0.5 m of where the stretch began is trapped, however much the robot
    moves meanwhile; leaving that circle starts a new stretch."""
    going = [record(controllers.WANDER, pose=(600.0 * k, 0.0, 0.0)) for k in range(20)]

    def dither(n, amplitude=300.0):
        return [record(controllers.OBSTACLE_INFRONT,
                       pose=(12000.0 + amplitude * np.sin(0.3 * k), 0.0, (40.0 * k) % 360))
                for k in range(n)]

    out = run(update, going + dither(metrics.TRAPPED_CYCLES + 20))
    assert out["trapped"] and not out["stuck"]
    assert out["trapped_time_s"] == pytest.approx(2.0)  # the 20 cycles past 30 s
    assert not run(update, going + dither(metrics.TRAPPED_CYCLES - 10))["trapped"]
    # Swinging 0.6 m either way leaves the circle: never 30 s within 0.5 m of one place.
    assert not run(update, going + dither(metrics.TRAPPED_CYCLES + 20, amplitude=600.0))[
        "trapped"]


def test_over_cycles_is_the_simulators_accumulation(update):
    records = [record(controllers.FOLLOW_WALL_LEFT, left=480.0 + k, clearance=300.0 - k,
                      pose=moving(k), stalled=k % 7 == 0) for k in range(40)]
    touched = [k % 7 == 0 for k in range(40)]
    stepwise = run(update, records, touched)
    stacked = jax.tree.map(lambda *xs: jnp.stack(xs), *records)
    scanned = metrics.over_cycles(stacked, jnp.array(touched), SETPOINT, 0.1)
    for name in ("rmse_mm", "settled_rmse_mm", "collisions", "min_clearance_mm",
                 "stalled_fraction", "time_in_state_s"):
        np.testing.assert_allclose(np.asarray(scanned[name]), stepwise[name], rtol=1e-6)


def test_a_failed_robot_stops_accumulating(update):
    good = [record(controllers.FOLLOW_WALL_LEFT, left=510.0)] * 10
    broken = [record(controllers.FOLLOW_WALL_LEFT, left=900.0, failure=1)]
    after = [record(controllers.FOLLOW_WALL_LEFT, left=100.0)] * 10
    out = run(update, good + broken + after, [False] * 15 + [True] * 6)
    assert out["failure"] == 1 and out["failure_time_s"] == pytest.approx(1.0)
    assert out["rmse_mm"] == pytest.approx(10.0)
    assert out["simulated_s"] == pytest.approx(1.0) and out["collisions"] == 0


def test_a_robot_that_leaves_the_map_is_counted_and_goes_on(update):
    inside = [record(controllers.FOLLOW_WALL_LEFT, left=510.0)] * 10
    out_there = [record(controllers.WANDER, outside=True)] * 5
    back = [record(controllers.FOLLOW_WALL_LEFT, left=530.0, outside=i > 0) for i in range(5)]
    out = run(update, inside + out_there + back)
    assert out["left_map"] and out["left_map_time_s"] == pytest.approx(1.0)  # first time
    assert out["failure"] == 0 and np.isnan(out["failure_time_s"])
    assert out["simulated_s"] == pytest.approx(2.0)  # every cycle counted
    assert out["follow_cycles"] == 15
    stayed = run(update, inside)
    assert not stayed["left_map"] and np.isnan(stayed["left_map_time_s"])


def test_summaries_leave_out_failed_robots_and_count_them():
    per_robot = {name: np.array([10.0, 20.0, np.nan, 1000.0]) for name in
                 registry.SUMMARIZED}
    per_robot["failure"] = np.array([0, 0, 0, 2])
    per_robot["time_in_state_s"] = np.ones((4, len(controllers.STATE_NAMES)))
    per_robot["overflow_cycles"] = np.zeros(4, int)
    per_robot["left_map"] = np.array([False, True, False, False])
    summary = metrics.summarize(per_robot)
    assert summary["failed_robots"] == 1 and summary["robots"] == 4
    assert summary["left_map_robots"] == 1
    assert summary["rmse_mm"]["max"] == pytest.approx(20.0)  # a robot that left still counts
    assert summary["rmse_mm"]["mean"] == pytest.approx(15.0)
    assert summary["rmse_mm"]["n"] == 2  # the robot that never followed has no rmse
