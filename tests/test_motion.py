"""MobileSim's position model: velocity ramps and the heading controller."""

import jax.numpy as jnp
import numpy as np
import pytest

from mjxbot import motion

LIMITS = motion.MotionLimits()
DT = 0.1


def drive(speed_target, heading_target, heading, speed=0.0, rate=0.0, stopped=False):
    v, w = motion.drive(jnp.float32(speed_target), jnp.float32(heading_target),
                        jnp.bool_(stopped), jnp.float32(heading), jnp.float32(speed),
                        jnp.float32(rate), DT, LIMITS)
    return float(v), float(w)


def test_speed_ramps_at_300_mm_s2_and_caps_at_750():
    speed, history = 0.0, []
    for _ in range(40):
        speed, _ = drive(1.0, 0.0, 0.0, speed)
        history.append(speed)
    assert history[0] == pytest.approx(0.03, abs=1e-6)
    assert np.allclose(np.diff(history[:20]), 0.03, atol=1e-6)
    assert max(history) == pytest.approx(0.75, abs=1e-6)


def test_speed_snaps_to_target_within_threshold():
    speed, _ = drive(0.5, 0.0, 0.0, speed=0.495)
    assert speed == pytest.approx(0.5)


def test_heading_rate_is_error_times_one_per_second():
    # 10 deg of error asks for 10 deg/s, reached through the 100 deg/s^2 ramp.
    target = np.deg2rad(10.0)
    _, w = drive(0.0, target, 0.0, rate=np.deg2rad(5.0))
    assert np.rad2deg(w) == pytest.approx(10.0, abs=1e-3)


def test_heading_rate_caps_at_99_7_deg_s_and_ramps_at_100_deg_s2():
    rate, rates = 0.0, []
    for _ in range(15):
        _, rate = drive(0.0, np.deg2rad(179.0), 0.0, rate=rate)
        rates.append(np.rad2deg(rate))
    assert rates[0] == pytest.approx(10.0, abs=1e-3)
    assert max(rates) == pytest.approx(99.69, abs=0.02)


def test_heading_error_wraps_the_short_way():
    _, w = drive(0.0, np.deg2rad(-170.0), np.deg2rad(170.0), rate=np.deg2rad(20.0))
    assert w > 0  # +20 deg the short way round, not -340


def test_close_enough_heading_stops_turning_and_rotation_stop_decelerates():
    _, w = drive(0.0, 0.0001, 0.0, rate=0.0)
    assert w == 0.0
    _, w = drive(0.0, 1.0, 0.0, rate=np.deg2rad(50.0), stopped=True)
    assert np.rad2deg(w) == pytest.approx(40.0, abs=1e-3)


def test_minimum_turn_rate_for_small_errors():
    _, w = drive(0.0, 0.002, 0.0, rate=0.007)
    assert w == pytest.approx(0.007, abs=1e-6)
