"""MobileSim's position model: Stage's velocity ramps (quirks included), the heading
controller and the pose update."""

import jax.numpy as jnp
import numpy as np
import pytest

from mjxbot.robot import models, motion

LIMITS = motion.limits_of(models.builtin("peoplebot-sh"))
DT = 0.1


def velocity(speed_target, heading_target, heading, speed=0.0, rate=0.0, stopped=False):
    v, w = motion.velocity(jnp.float32(speed_target), jnp.float32(heading_target),
                           jnp.bool_(stopped), jnp.float32(heading),
                           jnp.array([speed, rate], jnp.float32), DT, LIMITS)
    return float(v), float(w)


def test_speed_ramps_at_300_mm_s2_and_caps_at_750():
    speed, history = 0.0, []
    for _ in range(40):
        speed, _ = velocity(1.0, 0.0, 0.0, speed)
        history.append(speed)
    assert history[0] == pytest.approx(0.03, abs=1e-6)
    assert np.allclose(np.diff(history[:20]), 0.03, atol=1e-6)
    assert max(history) == pytest.approx(0.75, abs=1e-6)


def test_braking_from_500_mm_s_takes_about_1_7_s():
    speed, cycles = 0.5, 0
    while speed > 0:
        speed, _ = velocity(0.0, 0.0, 0.0, speed)
        cycles += 1
    assert cycles == 17  # 300 mm/s^2; the last 20 mm/s go at once (within 30 mm/s of 0)


def test_speed_snaps_to_target_within_threshold():
    speed, _ = velocity(0.5, 0.0, 0.0, speed=0.495)
    assert speed == pytest.approx(0.5)


def test_heading_rate_is_error_times_one_per_second():
    # 10 deg of error asks for 10 deg/s, reached through the 100 deg/s^2 ramp.
    _, w = velocity(0.0, np.deg2rad(10.0), 0.0, rate=np.deg2rad(5.0))
    assert np.rad2deg(w) == pytest.approx(10.0, abs=1e-3)


def test_heading_rate_caps_at_99_7_deg_s_and_ramps_at_100_deg_s2():
    rate, rates = 0.0, []
    for _ in range(15):
        _, rate = velocity(0.0, np.deg2rad(179.0), 0.0, rate=rate)
        rates.append(np.rad2deg(rate))
    assert rates[0] == pytest.approx(10.0, abs=1e-3)
    assert max(rates) == pytest.approx(99.69, abs=0.02)


def test_a_turn_rate_flipping_from_positive_to_negative_jumps_at_once():
    """Stage's accelerate() ramps a negative rate up toward positive, but sends a positive
    one straight to a negative desired rate (as MobileSim's logs show: +20 to -96 deg/s
    in one update)."""
    _, w = velocity(0.0, np.deg2rad(-84.0), 0.0, rate=np.deg2rad(20.0))
    assert np.rad2deg(w) == pytest.approx(-84.0, abs=1e-3)
    _, w = velocity(0.0, np.deg2rad(84.0), 0.0, rate=np.deg2rad(-20.0))
    assert np.rad2deg(w) == pytest.approx(-10.0, abs=1e-3)


def test_heading_error_wraps_the_short_way():
    _, w = velocity(0.0, np.deg2rad(-170.0), np.deg2rad(170.0), rate=np.deg2rad(20.0))
    # +20 deg the short way round (not -340): a rate of 20 deg/s at the gain of 1/s.
    assert np.rad2deg(w) == pytest.approx(20.0, abs=1e-3)


def test_close_enough_heading_stops_turning_and_rotation_stop_decelerates():
    _, w = velocity(0.0, 0.0001, 0.0, rate=0.0)
    assert w == 0.0
    _, w = velocity(0.0, 1.0, 0.0, rate=np.deg2rad(50.0), stopped=True)
    assert np.rad2deg(w) == pytest.approx(40.0, abs=1e-3)


def test_minimum_turn_rate_for_small_errors():
    _, w = velocity(0.0, 0.002, 0.0, rate=0.007)
    assert w == pytest.approx(0.007, abs=1e-6)


def test_a_move_goes_along_the_heading_it_starts_with():
    pose = motion.move(jnp.array([1.0, 2.0, np.pi / 2]), jnp.array([0.5, 1.0]), DT)
    np.testing.assert_allclose(np.asarray(pose), [1.0, 2.05, np.pi / 2 + 0.1], atol=1e-6)
