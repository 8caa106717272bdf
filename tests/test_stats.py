"""Intervals against synthetic data whose true answer is known."""

import numpy as np
import pytest

from mjxbot import stats
from mjxbot.cli import tables


def _pairs(rng, n, ratio):
    """Heavy-tailed paired robots: a shared difficulty, a per-gain-set factor of mean 1
    and, now and then, a wedged robot with a huge error. True ratio of means: ``ratio``."""
    difficulty = rng.lognormal(3.0, 0.6, n)
    wedged = rng.random(n) < 0.04
    reference = difficulty * rng.gamma(20.0, 1 / 20.0, n) + wedged * 400.0
    other = ratio * (difficulty * rng.gamma(20.0, 1 / 20.0, n) + wedged * 400.0)
    return reference, other


def test_the_paired_interval_covers_a_known_ratio_about_95_percent_of_the_time():
    rng = np.random.default_rng(1)
    hits = 0
    draws = 200
    for _ in range(draws):
        a, b = _pairs(rng, 64, 0.5)
        r = stats.paired_ratio(a, b, count=400)
        hits += r.low <= 0.5 <= r.high
    assert 0.88 <= hits / draws <= 0.99


def test_pairing_narrows_the_interval_and_resampling_is_seeded():
    rng = np.random.default_rng(2)
    a, b = _pairs(rng, 64, 0.5)
    paired = stats.paired_ratio(a, b)
    unpaired = stats.paired_ratio(a, rng.permutation(b))  # the pairs broken
    assert paired.high - paired.low < 0.5 * (unpaired.high - unpaired.low)
    assert stats.paired_ratio(a, b) == paired
    assert paired.estimate == pytest.approx(b.mean() / a.mean())


def test_missing_values_are_left_out_of_their_side_only():
    a = np.array([10.0, 20.0, np.nan, 30.0])
    b = np.array([5.0, np.nan, 8.0, 15.0])
    r = stats.paired_ratio(a, b)
    assert r.estimate == pytest.approx(np.mean([5, 8, 15]) / np.mean([10, 20, 30]))
    assert stats.paired_ratio([], []).estimate is None


def test_the_t_interval_covers_a_known_ratio_with_three_pairs():
    rng = np.random.default_rng(3)
    hits = 0
    for _ in range(400):
        a = rng.normal(40.0, 6.0, 3)
        b = 0.3 * a + rng.normal(0.0, 2.0, 3)
        r = stats.paired_ratio_t(a, b)
        hits += r.low <= 0.3 <= r.high
    assert 0.9 <= hits / 400 <= 0.995
    assert stats.paired_ratio_t([4.0], [2.0]) == stats.Interval(0.5, None, None, 1)
    # Rare events (no stall in any run of one side; one stall, in the same run, on both):
    # a ratio, but no interval claiming certainty.
    assert stats.paired_ratio_t([1.0, 0.0, 2.0], [0.0, 0.0, 0.0]).low is None
    one = stats.paired_ratio_t([0.0, 0.0, 3.0], [0.0, 0.0, 3.0])
    assert one.estimate == 1.0 and one.low is None
    assert stats.paired_ratio_t([2.0, 2.0], [1.0, 1.0]).low == 0.5  # constant: exact


def test_the_rerun_interval_holds_a_second_checks_ratio():
    # Two checks of the same size from one population: the first's confidence interval
    # holds the second's ratio too rarely (each ratio has its own error), its rerun
    # interval about 95 % of the time.
    rng = np.random.default_rng(5)
    held_ci = held_rerun = 0
    trials = 600
    for _ in range(trials):
        a = rng.normal(40.0, 8.0, (2, 6))
        b = 0.4 * a + rng.normal(0.0, 4.0, (2, 6))
        first = stats.paired_ratio_t(a[0], b[0])
        second = b[1].mean() / a[1].mean()
        held_ci += first.low <= second <= first.high
        held_rerun += first.rerun.low <= second <= first.rerun.high
        assert first.rerun.pairs == 6
    assert held_ci / trials < 0.9
    assert 0.91 <= held_rerun / trials <= 0.99


def _checks(rng, maps=3, runs=6):
    """A MobileSim-like check: paired runs per map, the seed gains stuck in 3 % of runs,
    the tuned in 1 %, a stuck run's error five times a moving one's."""
    a = rng.normal(40.0, 8.0, (maps, runs))
    b = 0.4 * a + rng.normal(0.0, 3.0, (maps, runs))
    sa, sb = rng.random((maps, runs)) < 0.03, rng.random((maps, runs)) < 0.01
    a = np.where(sa, rng.normal(200.0, 40.0, a.shape), a)
    b = np.where(sb, rng.normal(200.0, 40.0, b.shape), b)
    return a, b, sa, sb


def test_the_stuck_aware_rerun_interval_holds_a_second_check_that_saw_stuck_runs():
    # The t interval over six pairs cannot foresee a stuck run that the first check did
    # not see; drawing the stuck counts from the posterior pooled over the maps can.
    rng = np.random.default_rng(7)
    held = held_t = 0
    trials = 250
    for _ in range(trials):
        (a, b, sa, sb), (a2, b2, _, _) = _checks(rng), _checks(rng)
        wedged = stats.wedged_values(np.stack([a, b]), np.stack([sa, sb]), fallback=150.0)
        first = stats.stuck_aware_ratio_t(a[0], b[0], sa[0], sb[0], wedged,
                                          (sa.ravel(), sb.ravel()), count=4000)
        second = b2[0].mean() / a2[0].mean()
        held += first.rerun.low <= second <= first.rerun.high
        t = stats.paired_ratio_t(a[0], b[0]).rerun
        held_t += t.low <= second <= t.high
        assert first.low <= first.estimate <= first.high
    assert held / trials >= 0.9 and held_t / trials < 0.88


def test_the_stuck_aware_t_interval_widens_the_t_interval_by_the_chance_of_a_wedge():
    rng = np.random.default_rng(1)
    a = rng.normal(40.0, 8.0, 6)
    b = 0.4 * a + rng.normal(0.0, 3.0, 6)
    never = np.zeros(6, bool)
    t = stats.paired_ratio_t(a, b)
    # None stuck of 6 here nor of 100,000 elsewhere, or of these 6 alone.
    rare = stats.stuck_aware_ratio_t(a, b, never, never, 400.0,
                                     (np.zeros(100_000, bool), np.zeros(100_000, bool)))
    unsure = stats.stuck_aware_ratio_t(a, b, never, never, 400.0)
    for wider, narrower in ((rare, t), (unsure, rare)):
        for w, n in ((wider, narrower), (wider.rerun, narrower.rerun)):
            assert w.low <= n.low and w.high >= n.high
    assert unsure.rerun.low < 0.5 * t.rerun.low
    assert unsure.rerun.high > 2.0 * t.rerun.high
    # Fewer than two never-stuck pairs: a ratio, no interval.
    stuck = np.array([True, True, True, True, True, False])
    assert stats.stuck_aware_ratio_t(a, b, stuck, never, 400.0).low is None


def test_a_stuck_runs_stand_in_is_the_worst_value_where_none_was_seen():
    values, none = np.array([[0.9, 0.7], [0.8, 0.95]]), np.zeros((2, 2), bool)
    assert stats.wedged_values(values, none, lower_is_worse=True) == 0.7
    assert stats.wedged_values(values, none, fallback=0.1, lower_is_worse=True) == 0.1
    per_robot = {"follow_fraction": values, "rmse_mm": values * 100, "stuck": none,
                 "failure": np.array([[0, 1], [0, 0]])}
    assert stats.stand_ins(per_robot) == {"rmse_mm": 95.0, "follow_fraction": 0.8}


def test_wilson_interval_on_known_counts():
    low, high = stats.wilson(5, 10)
    assert (low, high) == pytest.approx((0.2366, 0.7634), abs=1e-4)
    low, high = stats.wilson(0, 10)
    assert low == 0.0 and high == pytest.approx(0.2775, abs=1e-4)
    low, high = stats.wilson(2, 96)
    assert (low, high) == pytest.approx((0.00573, 0.0728), abs=1e-4)  # by hand
    assert stats.wilson(0, 0) is None
    rate = stats.stuck_rate(np.array([True, False, False, False]))
    assert rate.k == 1 and rate.n == 4 and rate.rate == 0.25


def test_wilson_covers_a_known_rate():
    rng = np.random.default_rng(4)
    k = rng.binomial(96, 0.03, 2000)
    bounds = np.array([stats.wilson(int(x), 96) for x in k])
    coverage = np.mean((bounds[:, 0] <= 0.03) & (bounds[:, 1] >= 0.03))
    assert 0.92 <= coverage <= 0.99


def test_the_expanded_percentile_interval_holds_for_a_sample_of_eight():
    # Without wedged robots, a mean over 8 robots: the plain percentile interval is too
    # narrow (the bootstrap's spread is sqrt(7/8) of the standard error, with normal
    # tails); read at the expanded level it holds nearer 95 % of the time (a ratio's skew
    # keeps it a little short).
    assert stats.expanded_level(0.95, 8) == pytest.approx(0.9886, abs=1e-3)
    assert stats.expanded_level(0.95, 128) == pytest.approx(0.953, abs=1e-3)
    assert stats.expanded_level(0.95, 1) == 0.95
    rng = np.random.default_rng(9)
    plain = expanded = 0
    draws = 400
    for _ in range(draws):
        difficulty = rng.lognormal(3.0, 0.6, 8)
        a = difficulty * rng.gamma(4.0, 1 / 4.0, 8)
        b = 0.5 * difficulty * rng.gamma(4.0, 1 / 4.0, 8)
        r = stats.paired_ratio(a, b, count=1000)
        idx = stats.resamples(8, 1000)
        low, high = stats.percentile_interval(b[idx].mean(1) / a[idx].mean(1))
        plain += low <= 0.5 <= high
        expanded += r.low <= 0.5 <= r.high
    assert plain / draws < 0.88  # 0.845 with these draws
    assert 0.9 <= expanded / draws <= 0.99 and expanded - plain >= 0.05 * draws  # 0.915
    half = r.half_width()
    assert half == pytest.approx((r.high - r.low) / 2 / r.estimate)


def test_a_widened_interval_of_rare_counts_stays_non_negative():
    # Stalls: mostly 0 per robot. Widening the resampled means for 8 robots must not
    # carry a ratio of non-negative means below 0.
    a = np.array([0.0, 0, 0, 1, 0, 0, 0, 0])
    b = np.array([0.0, 1, 0, 1, 0, 0, 1, 0])
    none = np.zeros(8, bool)
    r = stats.stuck_aware_ratio(a, b, none, none, 1.0)
    assert r.estimate == 3.0 and 0.0 <= r.low < 3.0 < r.high
    widened = stats.mean_interval(b, none)
    assert 0.0 <= widened.low < widened.estimate < widened.high


def test_robust_companions():
    values = np.array([10.0, 12.0, 11.0, 900.0])
    stuck = np.array([False, False, False, True])
    out = stats.robust(values, stuck)
    assert out["median"] == pytest.approx(11.5)
    assert out["moving_mean"] == pytest.approx(11.0) and out["moving_n"] == 3
    row = stats.ratio_row(values, values / 2, stuck, stuck)
    assert row["mean"].estimate == pytest.approx(0.5)
    assert row["moving_mean"].estimate == pytest.approx(0.5)
    assert tables.fmt_interval(row["mean"]).startswith("0.50 [")


def _wedging(rng, n, rate):
    """Independent stuck robots near 400 mm beside free ones of means 30 and 12 mm."""
    stuck = rng.random((2, n)) < rate
    free = np.stack([30.0 + 5.0 * rng.standard_normal(n), 12.0 + 2.0 * rng.standard_normal(n)])
    return np.where(stuck, 390.0 + 10.0 * rng.random((2, n)), free), stuck


def test_the_stuck_aware_interval_holds_where_a_small_sample_misses_the_stuck_robots():
    rate = 0.03
    truth = ((1 - rate) * 12.0 + rate * 395.0) / ((1 - rate) * 30.0 + rate * 395.0)
    rng = np.random.default_rng(5)
    plain = aware = 0
    draws = 150
    for _ in range(draws):
        values, stuck = _wedging(rng, 8, rate)
        p = stats.paired_ratio(values[0], values[1], count=500)
        a = stats.stuck_aware_ratio(values[0], values[1], stuck[0], stuck[1], 395.0,
                                    count=500)
        plain += p.low <= truth <= p.high
        aware += a.low <= truth <= a.high
        assert a.estimate == pytest.approx(p.estimate)  # the same point estimate
    assert plain / draws < 0.8  # most samples of 8 hold no stuck robot
    assert aware / draws >= 0.9


def test_the_stuck_aware_interval_is_no_wider_than_needed_where_stuck_robots_are_seen():
    values, stuck = _wedging(np.random.default_rng(6), 4000, 0.02)
    p = stats.paired_ratio(values[0], values[1])
    a = stats.stuck_aware_ratio(values[0], values[1], stuck[0], stuck[1], 395.0)
    assert a.half_width() < 1.3 * p.half_width()


def test_identical_sides_give_exactly_one_and_an_unseen_stuck_rate_keeps_its_mass():
    values, stuck = _wedging(np.random.default_rng(7), 8, 0.0)
    same = stats.stuck_aware_ratio(values[0], values[0], stuck[0], stuck[0], 395.0)
    assert same.low == pytest.approx(1.0) and same.high == pytest.approx(1.0)
    rates = stats.stuck_rates(np.zeros(8, bool), stats.rate_uniforms(4000))
    assert np.median(rates) < 0.05 and np.quantile(rates, 0.975) > 0.15  # none of 8
    assert stats.wedged_values(np.array([10.0, 20.0, 400.0]),
                               np.array([False, False, True])) == 400.0
    assert stats.wedged_values(np.array([10.0, 20.0]), np.zeros(2, bool)) == 20.0


def test_the_stuck_aware_interval_holds_its_ratio_where_one_side_wedges_often():
    rng = np.random.default_rng(8)
    values, _ = _wedging(rng, 256, 0.0)
    stuck = np.stack([rng.random(256) < 0.2, np.zeros(256, bool)])
    values[0] = np.where(stuck[0], 395.0, values[0])
    r = stats.stuck_aware_ratio(values[0], values[1], stuck[0], stuck[1], 395.0)
    assert r.low <= r.estimate <= r.high
    assert r.half_width() < 0.35  # the other side's unseen stuck rate widens it upwards
