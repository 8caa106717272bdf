"""Intervals against synthetic data whose true answer is known."""

import numpy as np
import pytest

from mjxbot import stats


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
        hits += r["low"] <= 0.5 <= r["high"]
    assert 0.88 <= hits / draws <= 0.99


def test_pairing_narrows_the_interval_and_resampling_is_seeded():
    rng = np.random.default_rng(2)
    a, b = _pairs(rng, 64, 0.5)
    paired = stats.paired_ratio(a, b)
    unpaired = stats.paired_ratio(a, rng.permutation(b))  # the pairs broken
    assert paired["high"] - paired["low"] < 0.5 * (unpaired["high"] - unpaired["low"])
    assert stats.paired_ratio(a, b) == paired
    assert paired["ratio"] == pytest.approx(b.mean() / a.mean())


def test_missing_values_are_left_out_of_their_side_only():
    a = np.array([10.0, 20.0, np.nan, 30.0])
    b = np.array([5.0, np.nan, 8.0, 15.0])
    r = stats.paired_ratio(a, b)
    assert r["ratio"] == pytest.approx(np.mean([5, 8, 15]) / np.mean([10, 20, 30]))
    assert stats.paired_ratio([], [])["ratio"] is None


def test_the_t_interval_covers_a_known_ratio_with_three_pairs():
    rng = np.random.default_rng(3)
    hits = 0
    for _ in range(400):
        a = rng.normal(40.0, 6.0, 3)
        b = 0.3 * a + rng.normal(0.0, 2.0, 3)
        r = stats.paired_ratio_t(a, b)
        hits += r["low"] <= 0.3 <= r["high"]
    assert 0.9 <= hits / 400 <= 0.995
    assert stats.paired_ratio_t([4.0], [2.0]) == {"ratio": 0.5, "low": None, "high": None,
                                                   "n": 1}


def test_wilson_interval_on_known_counts():
    low, high = stats.wilson(5, 10)
    assert (low, high) == pytest.approx((0.2366, 0.7634), abs=1e-4)
    low, high = stats.wilson(0, 10)
    assert low == 0.0 and high == pytest.approx(0.2775, abs=1e-4)
    low, high = stats.wilson(2, 96)
    assert (low, high) == pytest.approx((0.00573, 0.0728), abs=1e-4)  # by hand
    assert stats.wilson(0, 0) is None
    rate = stats.stuck_rate(np.array([True, False, False, False]))
    assert rate["k"] == 1 and rate["n"] == 4 and rate["rate"] == 0.25


def test_wilson_covers_a_known_rate():
    rng = np.random.default_rng(4)
    k = rng.binomial(96, 0.03, 2000)
    bounds = np.array([stats.wilson(int(x), 96) for x in k])
    coverage = np.mean((bounds[:, 0] <= 0.03) & (bounds[:, 1] >= 0.03))
    assert 0.92 <= coverage <= 0.99


def test_stratified_ratio_resamples_within_groups():
    rng = np.random.default_rng(5)
    groups = []
    for scale in (10.0, 100.0):
        a, b = _pairs(rng, 32, 0.6)
        groups.append({"v": np.stack([scale * a, scale * b], axis=1)})

    def ratio(gs):  # mean over groups of each group's ratio of means
        return float(np.mean([g["v"][:, 1].mean() / g["v"][:, 0].mean() for g in gs]))

    r = stats.stratified_ratio(groups, ratio, count=300)
    assert r["low"] < r["ratio"] < r["high"] and r["n"] == 64
    assert r["low"] < 0.6 < r["high"]
    assert stats.half_width(r) == pytest.approx((r["high"] - r["low"]) / 2 / r["ratio"])


def test_robust_companions():
    values = np.array([10.0, 12.0, 11.0, 900.0])
    stuck = np.array([False, False, False, True])
    out = stats.robust(values, stuck)
    assert out["median"] == pytest.approx(11.5)
    assert out["moving_mean"] == pytest.approx(11.0) and out["moving_n"] == 3
    row = stats.ratio_row(values, values / 2, stuck, stuck)
    assert row["mean"]["ratio"] == pytest.approx(0.5)
    assert row["moving_mean"]["ratio"] == pytest.approx(0.5)
    assert stats.fmt_interval(row["mean"]).startswith("0.50 [")
