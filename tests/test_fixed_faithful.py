"""The fixed controller (the seed's FSM with the PID repaired) in JAX against its C++
twin ``mjxbot/aria_cpp/fixedFollow.cpp``, cycle by cycle, as tests/test_robust_faithful.py
does for the robust one: the seed test's random regimes, glibc's ``rand()`` on both
sides, 100,000 cycles."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from test_robust_faithful import compile_harness, run_cpp, with_stalls
from test_seed_faithful import BATCH, LENGTH, PEOPLEBOT, random_batch

from mjxbot.controllers import FIXED, FOLLOW_WALL_LEFT, FOLLOW_WALL_RIGHT, Observation

OUTPUTS = ("state", "speed", "delta_heading", "d_left", "d_right", "i_left", "i_right",
           "obstacle_left", "start_x", "start_y", "wander_distance", "left", "right",
           "front")
TOLERANCE = {"delta_heading": 1e-3, "i_left": 1e-3, "i_right": 1e-3}
SONAR = PEOPLEBOT.sonar
LIVE = {"p": 0.2, "i": 0.002, "d": 2.0, "i_min": -120.0, "i_max": 120.0}


@pytest.fixture(scope="module")
def harness(tmp_path_factory) -> Path:
    return compile_harness(tmp_path_factory, "fixed")


@jax.jit
def run_ours(params, srands, sonar, x, y, th, time_ms, stalled):
    def one(srand, *xs):
        def body(state, cycle):
            s, xx, yy, tt, ms, st = cycle
            new, cmd, rd = FIXED.step(params, state, Observation(s, SONAR, xx, yy, tt, ms, st))
            return new, (new.mode, cmd.speed_mm_s, cmd.delta_heading_deg,
                         new.pid.d_state[0], new.pid.d_state[1], new.pid.i_state[0],
                         new.pid.i_state[1], new.obstacle_left, new.start_wander_x_mm,
                         new.start_wander_y_mm, new.wander_distance_mm, rd.left, rd.right,
                         rd.front)

        return jax.lax.scan(body, FIXED.init(srand), xs)[1]

    return jax.vmap(one)(srands, sonar, x, y, th, time_ms, stalled)


def test_cpp_defaults_are_the_seed_gains(harness):
    seq = with_stalls(random_batch(seed=5), 5)
    _, declared = run_cpp(harness, {k: v[0][:3] for k, v in seq.items()}, 1, None, OUTPUTS)
    assert declared == FIXED.defaults()


@pytest.mark.parametrize("params", [FIXED.defaults(), LIVE], ids=["seed-gains", "live-pid"])
def test_fixed_matches_its_cpp_twin_cycle_by_cycle(harness, params):
    seqs = with_stalls(random_batch(seed=99), 1)
    srands = np.arange(BATCH) + 5
    f32 = {k: jnp.float32(v) for k, v in params.items()}
    ours = run_ours(f32, jnp.asarray(srands, jnp.uint32),
                    *(jnp.asarray(seqs[k], dtype) for k, dtype in (
                        ("sonar", jnp.float32), ("x", jnp.float32), ("y", jnp.float32),
                        ("th", jnp.float32), ("time", jnp.int32), ("stalled", bool))))
    ours = {name: np.asarray(v, np.float64) for name, v in zip(OUTPUTS, ours)}
    given = None if params == FIXED.defaults() else params
    runs = [run_cpp(harness, {k: v[b] for k, v in seqs.items()}, int(srands[b]), given,
                    OUTPUTS) for b in range(BATCH)]
    cpp = {name: np.stack([r[0][name] for r in runs]) for name in OUTPUTS}
    mismatches = {name: int((np.abs(ours[name] - cpp[name]) > TOLERANCE.get(name, 0.0)).sum())
                  for name in OUTPUTS}
    assert sum(mismatches.values()) == 0, mismatches
    assert ours["state"].size == BATCH * LENGTH
    counts = Counter(ours["state"].astype(int).ravel().tolist())
    assert min(counts[s] for s in range(5)) >= 300, counts
    following = np.isin(ours["state"], [FOLLOW_WALL_LEFT, FOLLOW_WALL_RIGHT])
    if params is LIVE:  # the integrator works: it reaches both clamps
        i_both = np.concatenate([ours["i_left"][following], ours["i_right"][following]])
        assert (i_both == 120).sum() > 300 and (i_both == -120).sum() > 300
