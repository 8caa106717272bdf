"""Our rand() against the C library's own, seed by seed, and what advance() consumes."""

import ctypes
import ctypes.util

import numpy as np
import pytest

from mjxbot.controllers import crand

LIBC = ctypes.CDLL(ctypes.util.find_library("c"))


@pytest.mark.parametrize("seed", [1, 2, 0, 12345, 2**31, 2**32 - 1])
def test_the_stream_after_srand_is_glibcs(seed):
    LIBC.srand(ctypes.c_uint(seed))
    expected = [LIBC.rand() for _ in range(12)]
    state, got = crand.seed(seed), []
    for step in (3, 2, 1, 3, 3):  # consume a varying number per call, as cycles do
        got += np.asarray(crand.peek(state))[:step].tolist()
        state = crand.advance(state, step)
    assert got == expected


def test_advance_by_zero_keeps_the_state():
    state = crand.seed(7)
    assert np.array_equal(np.asarray(crand.advance(state, 0).r), np.asarray(state.r))
    assert np.asarray(crand.peek(state)).min() >= 0
