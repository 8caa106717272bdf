"""Metric bookkeeping on scripted cycles: follow cycles, episodes, contacts, failures."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjxbot import controller, metrics

SETPOINT = 500.0


def record(mode, left=5000.0, right=5000.0, failure=0, clearance=300.0):
    return metrics.CycleRecord(
        mode=jnp.int32(mode),
        readings=controller.Readings(jnp.float32(left), jnp.float32(right),
                                     jnp.float32(5000.0)),
        true_left_mm=jnp.float32(left - 10), true_right_mm=jnp.float32(right + 10),
        clearance_mm=jnp.float32(clearance), turn_rate_deg_s=jnp.float32(3.0),
        overflow=jnp.bool_(False), failure=jnp.int32(failure))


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
    left = [record(controller.FOLLOW_WALL_LEFT, left=520.0)] * 40  # a 4 s episode
    wander = [record(controller.WANDER)] * 10
    right = [record(controller.FOLLOW_WALL_RIGHT, right=470.0)] * 20  # 2 s: too short
    lost = [record(controller.FOLLOW_WALL_LEFT, left=1200.0)]  # PID does not run
    out = run(update, left + wander + right + lost)
    assert out["rmse_mm"] == pytest.approx(np.sqrt((40 * 20**2 + 20 * 30**2) / 60))
    assert out["settled_rmse_mm"] == pytest.approx(20.0)  # cycles 30..39 of the left wall
    assert out["seed_rmse_mm"] == pytest.approx(20.0)  # one episode of >= 3 s, mean 520
    assert out["true_rmse_mm"] == pytest.approx(np.sqrt((40 * 10**2 + 20 * 20**2) / 60))
    assert out["follow_fraction"] == pytest.approx(61 / 71)
    assert out["follow_cycles"] == 60 and out["episodes"] == 1
    assert out["time_in_state_s"].tolist() == pytest.approx([1.0, 4.1, 2.0, 0.0, 0.0])


def test_seed_rmse_is_the_rms_of_episode_means(update):
    first = [record(controller.FOLLOW_WALL_LEFT, left=v) for v in [480.0, 540.0] * 20]
    gap = [record(controller.OBSTACLE_INFRONT)]
    second = [record(controller.FOLLOW_WALL_RIGHT, right=440.0)] * 30
    out = run(update, first + gap + second)
    # Episode means 510 and 440: errors 10 and -60.
    assert out["seed_rmse_mm"] == pytest.approx(np.sqrt((10**2 + 60**2) / 2))
    assert out["episodes"] == 2


def test_undefined_metrics_are_nan_not_zero(update):
    out = run(update, [record(controller.WANDER)] * 5)
    for name in ("rmse_mm", "settled_rmse_mm", "seed_rmse_mm", "true_rmse_mm"):
        assert np.isnan(out[name])
    assert out["follow_fraction"] == 0.0


def test_contact_events_count_rising_edges(update):
    touches = [False, True, True, False, True, True, True, False]
    out = run(update, [record(controller.WANDER, clearance=-1.0)] * 8, touches)
    assert out["collisions"] == 2
    assert out["contact_time_s"] == pytest.approx(0.5)
    assert out["min_clearance_mm"] == pytest.approx(-1.0)


def test_a_failed_robot_stops_accumulating(update):
    good = [record(controller.FOLLOW_WALL_LEFT, left=510.0)] * 10
    broken = [record(controller.FOLLOW_WALL_LEFT, left=900.0, failure=1)]
    after = [record(controller.FOLLOW_WALL_LEFT, left=100.0)] * 10
    out = run(update, good + broken + after, [False] * 15 + [True] * 6)
    assert out["failure"] == 1 and out["failure_time_s"] == pytest.approx(1.0)
    assert out["rmse_mm"] == pytest.approx(10.0)
    assert out["simulated_s"] == pytest.approx(1.0) and out["collisions"] == 0


def test_summaries_leave_out_failed_robots_and_count_them():
    per_robot = {name: np.array([10.0, 20.0, np.nan, 1000.0]) for name in
                 metrics.METRIC_NAMES}
    per_robot["failure"] = np.array([0, 0, 0, 2])
    per_robot["time_in_state_s"] = np.ones((4, 5))
    per_robot["overflow_cycles"] = np.zeros(4, int)
    summary = metrics.summarize(per_robot)
    assert summary["failed_robots"] == 1 and summary["robots"] == 4
    assert summary["rmse_mm"]["mean"] == pytest.approx(15.0)
    assert summary["rmse_mm"]["n"] == 2  # the robot that never followed has no rmse
