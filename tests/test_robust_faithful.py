"""The robust controller in JAX against its C++ twin, cycle by cycle.

``mjxbot/aria_cpp/robustFollow.cpp`` (the code `mjxbot mobilesim --controller robust` builds
against the real ARIA) is compiled against the ARIA stand-in of ``tests/seed_cpp`` with
``twin_harness.cpp``, which feeds it cycles from stdin; the same cycles go through
`mjxbot.controllers.ROBUST.step` in one jitted `jax.lax.scan`. Both sides draw from glibc's
``rand()`` after the same ``srand``, so a branch that draws differently shows up as a
difference. The cycles are the seed test's random regimes (every state and transition of
the FSM) with bursts of stall flags, so that recoveries start from every state, back off,
turn on the spot when backing off stalls too, and end.
"""

from __future__ import annotations

import functools
import subprocess
from collections import Counter
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from test_seed_faithful import BATCH, LENGTH, PEOPLEBOT, random_batch, sonar_table_line
from toolcheck import program_or_skip

from mjxbot.controllers import (
    FOLLOW_WALL_LEFT,
    FOLLOW_WALL_RIGHT,
    RECOVER,
    ROBUST,
    STATE_NAMES,
    WANDER,
    Observation,
)
from mjxbot.robot import models
from mjxbot.robot.model import SonarTable

CPP_DIR = Path(__file__).parent / "seed_cpp"
SOURCE_DIR = Path(__file__).parent.parent / "mjxbot" / "aria_cpp"
OUTPUTS = ("state", "speed", "delta_heading", "filtered_left", "filtered_right",
           "i_left", "i_right", "stall_count", "obstacle_left", "recover_left", "start_x",
           "start_y", "wander_distance", "left", "right", "front")
# float32 against double: the filter and the output carry rounding; states never do.
TOLERANCE = {"delta_heading": 1e-2, "filtered_left": 1e-2, "filtered_right": 1e-2}
MIN_COUNT = 300
SONAR = PEOPLEBOT.sonar
OTHER = {"p": 0.11, "i": 0.002, "d": 3.5, "i_max": 150.0, "smoothing": 0.3,
         "capture_mm": 90.0, "max_turn_deg": 12.0, "angle_weight": 0.6, "entry_mm": 800.0,
         "corner_mm": 850.0, "stall_cycles": 3.0,
         "backoff_ms": 800.0,
         "backoff_speed_mm_s": 150.0, "recover_turn_deg": 45.0}


def compile_harness(tmp_path_factory, twin: str) -> Path:
    """``tests/seed_cpp/twin_harness.cpp`` for the ``twin`` ("robust" or "fixed")
    compiled against the ARIA stand-in."""
    gxx = program_or_skip("g++", "the C++ twin cannot be compiled to compare the JAX "
                          "controller with it")
    exe = tmp_path_factory.mktemp(twin) / f"{twin}_harness"
    define = ["-DMJXBOT_FIXED"] if twin == "fixed" else []
    proc = subprocess.run(
        [gxx, "-std=c++17", "-O1", "-Wall", "-Wextra", *define, "-I", str(CPP_DIR), "-I",
         str(SOURCE_DIR), "-o", str(exe), str(CPP_DIR / "twin_harness.cpp")],
        capture_output=True, text=True, check=False)
    assert proc.returncode == 0, f"compiling the {twin} harness failed:\n{proc.stderr}"
    assert "warning" not in proc.stderr, proc.stderr
    return exe


@pytest.fixture(scope="module")
def harness(tmp_path_factory) -> Path:
    return compile_harness(tmp_path_factory, "robust")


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


def run_cpp(harness: Path, seq: dict, srand: int, params: dict | None,
            outputs: tuple[str, ...] = OUTPUTS, sonar: SonarTable = SONAR
            ) -> tuple[dict, dict]:
    """One sequence through a twin for a robot with ``sonar`` (its table)."""
    n = len(sonar)
    table = np.concatenate([seq["sonar"], seq["x"][:, None], seq["y"][:, None]], axis=1)
    lines = [sonar_table_line(sonar)]
    lines += [" ".join(map(str, row[:n + 2])) + f" {th:.3f} {t} {int(s)}"
              for row, th, t, s in zip(table.tolist(), seq["th"], seq["time"], seq["stalled"])]
    args = [str(harness), str(srand)]
    args += [f"{k}={v!r}" for k, v in (params or {}).items()]
    proc = subprocess.run(args, input="\n".join(lines) + "\n", capture_output=True,
                          text=True, check=False)
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout.splitlines()
    assert out[0].startswith("P ")
    declared = {k: float(v) for k, v in (item.split("=") for item in out[0][2:].split())}
    rows = np.array(" ".join(r[2:] for r in out[1:]).split(), np.float64)
    rows = rows.reshape(len(seq["x"]), len(outputs))
    return {name: rows[:, k] for k, name in enumerate(outputs)}, declared


@functools.partial(jax.jit, static_argnames="table")
def run_ours(params, srands, sonar, x, y, th, time_ms, stalled, table: SonarTable = SONAR):
    def one(srand, *xs):
        def body(state, cycle):
            s, xx, yy, tt, ms, st = cycle
            new, cmd, rd = ROBUST.step(params, state, Observation(s, table, xx, yy, tt, ms, st))
            return new, (new.mode, cmd.speed_mm_s, cmd.delta_heading_deg,
                         new.pid.filtered[0], new.pid.filtered[1], new.pid.i_state[0],
                         new.pid.i_state[1], new.stall_count, new.obstacle_left,
                         new.recover_left, new.start_wander_x_mm, new.start_wander_y_mm,
                         new.wander_distance_mm, rd.left, rd.right, rd.front)

        return jax.lax.scan(body, ROBUST.init(srand), xs)[1]

    return jax.vmap(one)(srands, sonar, x, y, th, time_ms, stalled)


def compare(harness, seqs: dict, params: dict, srands: np.ndarray,
            table: SonarTable = SONAR) -> dict:
    f32 = {k: jnp.float32(v) for k, v in params.items()}
    ours = run_ours(f32, jnp.asarray(srands, jnp.uint32),
                    *(jnp.asarray(seqs[k], dtype) for k, dtype in (
                        ("sonar", jnp.float32), ("x", jnp.float32), ("y", jnp.float32),
                        ("th", jnp.float32), ("time", jnp.int32), ("stalled", bool))),
                    table=table)
    ours = {name: np.asarray(v, np.float64) for name, v in zip(OUTPUTS, ours)}
    given = None if params == ROBUST.defaults() else params
    runs = [run_cpp(harness, {k: v[b] for k, v in seqs.items()}, int(srands[b]), given,
                    sonar=table)
            for b in range(len(srands))]
    cpp = {name: np.stack([r[0][name] for r in runs]) for name in OUTPUTS}
    for declared in (r[1] for r in runs):
        assert declared == pytest.approx(params, rel=1e-12)
    mismatches = {name: int((np.abs(ours[name] - cpp[name]) > TOLERANCE.get(name, 0.0)).sum())
                  for name in OUTPUTS}
    assert sum(mismatches.values()) == 0, mismatches
    return ours


def transitions(states: np.ndarray) -> Counter:
    prev = np.concatenate([np.full((states.shape[0], 1), WANDER), states[:, :-1]], axis=1)
    return Counter(zip(prev.ravel().astype(int).tolist(),
                       states.ravel().astype(int).tolist()))


def test_cpp_defaults_are_the_declared_defaults(harness):
    seq = with_stalls(random_batch(seed=5), 5)
    _, declared = run_cpp(harness, {k: v[0][:3] for k, v in seq.items()}, 1, None)
    assert declared == ROBUST.defaults()


@pytest.mark.parametrize("params", [ROBUST.defaults(), OTHER], ids=["defaults", "other"])
def test_robust_matches_its_cpp_twin_cycle_by_cycle(harness, params):
    seqs = with_stalls(random_batch(seed=2024), 7)
    ours = compare(harness, seqs, params, np.arange(BATCH) + 3)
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
    ours = compare(harness, short, OTHER, np.arange(6) + 11, table)
    following = np.isin(ours["state"], [FOLLOW_WALL_LEFT, FOLLOW_WALL_RIGHT]).sum()
    assert following == 0 if name == "pioneer-lx" else following > 200
