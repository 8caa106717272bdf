"""The robust controller in JAX against its C++ twin, cycle by cycle.

``mjxbot/aria_cpp/robustFollow.cpp`` (the code `mjxbot mobilesim --controller robust` builds
against the real ARIA) is compiled against the ARIA stand-in with `mjxbot parity`'s harness,
which feeds it cycles from stdin; the same cycles go through `mjxbot.controllers.ROBUST.step`
in one jitted `jax.lax.scan` (`mjxbot.parity`). Both sides draw from glibc's ``rand()``
after the same ``srand``, so a branch that draws differently shows up as a difference. The
cycles are the seed test's random regimes (every state and transition of the FSM) with
bursts of stall flags, so that recoveries start from every state, back off, turn on the
spot when backing off stalls too, and end.
"""

from __future__ import annotations

import dataclasses
from collections import Counter

import numpy as np
import pytest
from test_seed_faithful import BATCH, LENGTH, PEOPLEBOT, random_batch

from mjxbot import parity
from mjxbot.controllers import (
    FOLLOW_WALL_LEFT,
    FOLLOW_WALL_RIGHT,
    RECOVER,
    ROBUST,
    STATE_NAMES,
    WANDER,
)
from mjxbot.robot import models
from mjxbot.robot.model import SonarTable

MIN_COUNT = 300
OTHER = {"p": 0.11, "i": 0.002, "d": 3.5, "i_max": 150.0, "smoothing": 0.3,
         "capture_mm": 90.0, "max_turn_deg": 12.0, "angle_weight": 0.6, "entry_mm": 800.0,
         "corner_mm": 850.0, "stall_cycles": 3.0,
         "backoff_ms": 800.0,
         "backoff_speed_mm_s": 150.0, "recover_turn_deg": 45.0}


@pytest.fixture(scope="module")
def harness(twin_exe):
    return twin_exe(ROBUST)


def with_stalls(seqs: dict, seed: int) -> dict:
    """The sequences with bursts of stall flags (1 to 25 cycles, about 8 % of cycles)."""
    rng = np.random.default_rng(seed)
    stalled = np.zeros(seqs["x"].shape, bool)
    for b in range(stalled.shape[0]):
        t = 0
        while t < stalled.shape[1]:
            t += int(rng.geometric(1 / 60))
            stalled[b, t:t + int(rng.integers(1, 26))] = True
            t += 25
    return {**seqs, "stalled": stalled}


def observations(seqs: dict) -> dict:
    """The seed test's sequences as the Observation's fields (the draws left out: both
    sides draw from their own rand())."""
    return {"sonar_mm": seqs["sonar"], "x_mm": seqs["x"], "y_mm": seqs["y"],
            "th_deg": seqs["th"], "time_ms": seqs["time"], "stalled": seqs["stalled"]}


def with_sonar(robot, table: SonarTable):
    """``robot`` with ARIA's sonar table ``table``."""
    return dataclasses.replace(robot, sonar=table)


def compare(harness, controller, inputs: dict, params: dict, srands: np.ndarray,
            robot=PEOPLEBOT) -> dict:
    """Every sequence of the Observation's fields ``inputs`` ((B, T, ...) each) through
    both sides; no cycle differs; ours, (B, T) by name."""
    ours = parity.run_jax(controller, robot, params, inputs, srands)
    given = None if params == controller.defaults() else params
    for b in range(len(srands)):
        cpp, declared = parity.run_cpp(harness, robot, {k: v[b] for k, v in inputs.items()},
                                       int(srands[b]), given)
        assert declared == pytest.approx(params, rel=1e-12)
        mismatch = parity.first_mismatch({k: v[b] for k, v in ours.items()}, cpp)
        assert mismatch is None, f"sequence {b}: {mismatch}"
    return {k: v.astype(np.float64) for k, v in ours.items()}


def transitions(states: np.ndarray) -> Counter:
    prev = np.concatenate([np.full((states.shape[0], 1), WANDER), states[:, :-1]], axis=1)
    return Counter(zip(prev.ravel().astype(int).tolist(),
                       states.ravel().astype(int).tolist()))


def test_cpp_defaults_are_the_declared_defaults(harness):
    seq = observations(with_stalls(random_batch(seed=5), 5))
    _, declared = parity.run_cpp(harness, PEOPLEBOT, {k: v[0][:3] for k, v in seq.items()}, 1)
    assert declared == ROBUST.defaults()


@pytest.mark.parametrize("params", [ROBUST.defaults(), OTHER], ids=["defaults", "other"])
def test_robust_matches_its_cpp_twin_cycle_by_cycle(harness, params):
    seqs = with_stalls(random_batch(seed=2024), 7)
    ours = compare(harness, ROBUST, observations(seqs), params, np.arange(BATCH) + 3)
    assert ours["state"].size == BATCH * LENGTH == 100_000
    counts = Counter(ours["state"].astype(int).ravel().tolist())
    assert all(counts[s] >= MIN_COUNT for s in range(len(STATE_NAMES))), counts
    moves = transitions(ours["state"])
    for start in (WANDER, FOLLOW_WALL_LEFT, FOLLOW_WALL_RIGHT):
        assert moves[start, RECOVER] > 20, moves  # recoveries start from these states
    assert moves[RECOVER, WANDER] > 20, moves  # and end
    recovering = ours["state"] == RECOVER
    speeds = ours["speed"][recovering]
    assert (speeds == -int(params["backoff_speed_mm_s"])).sum() > MIN_COUNT  # backing off
    assert (speeds == 0).sum() > 20  # turning on the spot where backing off stalled too
    following = np.isin(ours["state"], [FOLLOW_WALL_LEFT, FOLLOW_WALL_RIGHT])
    turns = np.abs(ours["delta_heading"][following])
    assert np.isclose(turns, params["max_turn_deg"]).sum() > 50  # the turn clamp is live
    assert (turns < params["max_turn_deg"] - 1).sum() > MIN_COUNT


@pytest.mark.parametrize("name", ["p3dx", "amigo", "powerbot", "pioneer-lx"])
def test_the_twin_finds_its_sonars_by_angle_in_any_robots_table(harness, name):
    """On another robot's sonar table, its transducers listed in a shuffled order, the
    twin reads the side and oblique sonars where the JAX controller does: both find them
    by their headings (the Pioneer LX has none: its side sectors hold no sonar, read -1,
    and it never follows a wall)."""
    units = models.builtin(name).sonar.units
    order = np.random.default_rng(len(units)).permutation(len(units))
    table = SonarTable(tuple(units[k] for k in order))
    assert (table.side(0) is None) == (name == "pioneer-lx")
    seqs = with_stalls(random_batch(seed=99), 9)
    # Each transducer reads what the PeopleBot's sonar of the nearest heading read.
    nearest = [int(np.argmin(np.abs((PEOPLEBOT.sonar.th_deg - th + 180) % 360 - 180)))
               for _, _, th in table.units]
    short = {k: v[:6, :1500] for k, v in seqs.items()}
    short["sonar"] = seqs["sonar"][:6, :1500][:, :, nearest]
    ours = compare(harness, ROBUST, observations(short), OTHER, np.arange(6) + 11,
                   with_sonar(PEOPLEBOT, table))
    following = np.isin(ours["state"], [FOLLOW_WALL_LEFT, FOLLOW_WALL_RIGHT]).sum()
    assert following == 0 if name == "pioneer-lx" else following > 200
