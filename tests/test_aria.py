"""ARIA's angle helpers, sonar sectors and state reflector."""

import dataclasses

import jax.numpy as jnp
import numpy as np
import pytest

from mjxbot.robot import aria, models

TH = jnp.asarray(models.builtin("peoplebot-sh").sonar.th_deg)


@pytest.mark.parametrize("angle, wrapped", [
    (0, 0), (180, 180), (-180, 180), (190, -170), (-190, 170), (360, 0), (540, 180),
    (-540, 180), (1606, 166), (-359.5, 0.5), (179.5, 179.5)])
def test_fix_angle_wraps_into_half_open_interval(angle, wrapped):
    assert float(aria.fix_angle(jnp.float32(angle))) == pytest.approx(wrapped, abs=1e-4)


def sector(start, end):
    return sorted(np.flatnonzero(np.asarray(aria.angle_between(TH, start, end))).tolist())


@pytest.mark.parametrize("start, end, sonars", [
    # The PeopleBot-SH sonars each sector selects (strict bounds, wrap when start > end).
    ((-20), 20, [3, 4, 19, 20]),
    (80, 100, [0, 15, 16, 31]),
    (-100, -80, [7, 8, 23, 24]),
    (-90, 90, [1, 2, 3, 4, 5, 6, 17, 18, 19, 20, 21, 22]),
    (20, 100, [0, 1, 2, 15, 16, 17, 18, 31]),
    (-100, -20, [5, 6, 7, 8, 21, 22, 23, 24]),
    (-20, 100, [0, 1, 2, 3, 4, 15, 16, 17, 18, 19, 20, 31]),
    (-100, 20, [3, 4, 5, 6, 7, 8, 19, 20, 21, 22, 23, 24]),
    (45, 135, [0, 1, 14, 15, 16, 17, 30, 31]),
    (-10, 10, []), (90, 90, []), (170, -170, []), (-180, 180, []),
])
def test_sectors_select_the_aria_sonars(start, end, sonars):
    assert sector(start, end) == sonars


def test_wrapping_sector_is_everything_but_the_front():
    assert sector(20, -20) == [i for i in range(32) if i not in (3, 4, 19, 20)]


def test_closest_sonar_range_minimum_in_sector_and_minus_one_when_empty():
    ranges = jnp.full(32, 5000.0).at[2].set(800.0).at[18].set(700.0).at[5].set(300.0)
    assert float(aria.closest_sonar_range(ranges, TH, -20, 100)) == 700.0
    assert float(aria.closest_sonar_range(ranges, TH, -100, 20)) == 300.0
    assert float(aria.closest_sonar_range(ranges, TH, -10, 10)) == -1.0


def test_reflect_targets_heading_plus_delta_in_whole_degrees():
    cmd = aria.reflect(jnp.int32(500), jnp.float32(12.4), jnp.float32(170.3))
    assert int(cmd.vel_mm_s) == 500 and not bool(cmd.rot_stopped)
    assert int(cmd.heading_deg) == -177  # 182.7 wraps to -177.3, rounds to -177


@pytest.mark.parametrize("delta, stopped", [(0.49, True), (-0.49, True), (0.5, True),
                                            (0.51, False), (-0.5, False), (0.0, True),
                                            (30.0, False)])
def test_reflect_stops_rotation_when_the_delta_rounds_to_zero(delta, stopped):
    """ARIA rounds with floor(x + 0.49): -0.49 <= delta < 0.51 sends a rotation stop."""
    cmd = aria.reflect(jnp.int32(0), jnp.float32(delta), jnp.float32(10.0))
    assert bool(cmd.rot_stopped) == stopped


def test_round_is_arias_floor_of_x_plus_0_49():
    x = jnp.array([0.5, 0.51, 1.5, 2.5, -0.5, -0.49, -2.5, 2.49])
    assert np.asarray(aria.round_aria(x)).tolist() == [0, 1, 1, 2, -1, 0, -3, 2]


@pytest.mark.parametrize("odom_deg, aria_deg", [
    # MobileSim sends whole degrees in its units (0.001534 rad, truncated); ARIA reads them
    # back with peoplebot-sh.p's 0.00153: 90 deg is 1023 units, read as 89.679 deg.
    (0.0, 0.0), (90.0, 89.6788), (-90.0, -89.6788), (45.4, 44.7956), (179.8, 179.4452),
    (-179.8, -179.4452), (10.2, 9.9059)])
def test_aria_sees_odometry_in_whole_degrees_and_its_own_units(odom_deg, aria_deg):
    conv = models.builtin("peoplebot-sh").odometry
    (x, y, th), units = aria.odometry(jnp.array([1.2344, -0.0005, np.deg2rad(odom_deg)]),
                                      jnp.zeros(2), conv)
    assert float(th) == pytest.approx(aria_deg, abs=1e-3)
    assert (float(x), float(y)) == (1234.0, -1.0)  # floor(-0.5 + 0.49)
    assert np.asarray(units).tolist() == [1234.0, -1.0]  # a distance factor of 1: mm


def test_positions_travel_in_the_packets_units_and_accumulate():
    """MobileSim moves its count of units by the whole units the position is off
    (truncated); ARIA multiplies them back by its factor: with a factor of 2 mm a unit,
    1235 mm is 617 units, read as 1234 mm, and the remainder is not lost on the way."""
    conv = dataclasses.replace(models.builtin("p3dx").odometry, sip_dist_conv=2.0,
                               aria_dist_conv=2.0)
    units = jnp.zeros(2)
    seen = []
    for x_m in (1.235, 1.236, 1.2371, 0.0):
        (x, _, _), units = aria.odometry(jnp.array([x_m, 0.0, 0.0]), units, conv)
        seen.append((float(x), float(units[0])))
    assert seen == [(1234.0, 617.0), (1236.0, 618.0), (1236.0, 618.0), (0.0, 0.0)]
