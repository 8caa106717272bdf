"""The fixed controller (the seed's FSM with the PID repaired) in JAX against its C++
twin ``mjxbot/aria_cpp/fixedFollow.cpp``, cycle by cycle through `mjxbot.parity`, as
tests/test_robust_faithful.py does for the robust one: the seed test's random regimes,
glibc's ``rand()`` on both sides, 100,000 cycles."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest
from test_robust_faithful import compare, observations, with_stalls
from test_seed_faithful import BATCH, LENGTH, PEOPLEBOT, random_batch

from mjxbot import parity
from mjxbot.controllers import FIXED, FOLLOW_WALL_LEFT, FOLLOW_WALL_RIGHT

LIVE = {"p": 0.2, "i": 0.002, "d": 2.0, "i_min": -120.0, "i_max": 120.0}


@pytest.fixture(scope="module")
def harness(twin_exe):
    return twin_exe(FIXED)


def test_cpp_defaults_are_the_seed_gains(harness):
    seq = observations(with_stalls(random_batch(seed=5), 5))
    _, declared = parity.run_cpp(harness, PEOPLEBOT, {k: v[0][:3] for k, v in seq.items()}, 1)
    assert declared == FIXED.defaults()


@pytest.mark.parametrize("params", [FIXED.defaults(), LIVE], ids=["seed-gains", "live-pid"])
def test_fixed_matches_its_cpp_twin_cycle_by_cycle(harness, params):
    seqs = with_stalls(random_batch(seed=99), 1)
    ours = compare(harness, FIXED, observations(seqs), params, np.arange(BATCH) + 5)
    assert ours["state"].size == BATCH * LENGTH
    counts = Counter(ours["state"].astype(int).ravel().tolist())
    assert min(counts[s] for s in range(5)) >= 300, counts
    following = np.isin(ours["state"], [FOLLOW_WALL_LEFT, FOLLOW_WALL_RIGHT])
    if params is LIVE:  # the integrator works: it reaches both clamps
        i_both = np.concatenate([ours["i_left"][following], ours["i_right"][following]])
        assert (i_both == 120).sum() > 300 and (i_both == -120).sum() > 300
