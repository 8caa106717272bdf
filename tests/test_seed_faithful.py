"""Our JAX seed controller against the report's own C++, cycle by cycle.

``mjxbot/aria_cpp`` holds the report's Appendix A/B transcribed verbatim (the same files
`mjxbot mobilesim` builds against the real ARIA); it is compiled against the ARIA stand-in
(``mjxbot/aria_cpp/standin/Aria.h``) with ``tests/seed_cpp/harness.cpp``, which feeds it
cycles from stdin and routes its ``rand()`` calls to draws given with each cycle, so that
any state can be scripted; and with `mjxbot parity`'s harness, on glibc's ``rand()``. The
same cycles go through `SeedController.transition` (``mjxbot.controllers.SEED``) inside one
jitted `jax.lax.scan`, and every output of every cycle is compared.

Both sides draw from glibc's ``rand()`` (`mjxbot.crand` is it in JAX): most cycle-by-cycle
comparisons hand both the same raw draws, so that any state can be scripted; the
generators themselves are compared draw for draw, against the C++ and libc, after the
same ``srand``.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import subprocess
from collections import Counter
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from toolcheck import program_or_skip

from mjxbot import controllers, parity
from mjxbot.controllers import (
    FOLLOW_WALL_LEFT,
    FOLLOW_WALL_RIGHT,
    OBSTACLE_INFRONT,
    STATE_NAMES,
    TURN_RANDOMLY,
    WANDER,
    crand,
)
from mjxbot.controllers.base import Draws, random_between
from mjxbot.controllers.seed import SEED
from mjxbot.robot import aria, models

CPP_DIR = Path(__file__).parent / "seed_cpp"
SEED_DIR = Path(__file__).parent.parent / "mjxbot" / "aria_cpp"
STANDIN_DIR = SEED_DIR / "standin"
PARAMS = SEED.fsm
RAND_MAX = crand.RAND_MAX
NUM_SONAR = 32
PERIOD_MS = 100
BATCH, LENGTH = 8, 12_500  # every random-sequence call: 8 robots x 12,500 cycles = 100,000
SCRIPT_LENGTH = 40  # every scripted sequence is padded to this many cycles
MIN_COUNT = 300  # every state and transition must get at least this many cycles

# The seed's printf at the top of each branch of fire(), by state.
MESSAGES = ("Wandering", "Following wall left", "Following wall right", "Obstacle infront",
            "Turning randomly")
# Every (from, to) the seed's FSM can make in one cycle.
TRANSITIONS = (
    (WANDER, WANDER), (WANDER, FOLLOW_WALL_LEFT), (WANDER, FOLLOW_WALL_RIGHT),
    (WANDER, OBSTACLE_INFRONT), (WANDER, TURN_RANDOMLY),
    (FOLLOW_WALL_LEFT, FOLLOW_WALL_LEFT), (FOLLOW_WALL_LEFT, WANDER),
    (FOLLOW_WALL_LEFT, OBSTACLE_INFRONT),
    (FOLLOW_WALL_RIGHT, FOLLOW_WALL_RIGHT), (FOLLOW_WALL_RIGHT, WANDER),
    (FOLLOW_WALL_RIGHT, OBSTACLE_INFRONT),
    (OBSTACLE_INFRONT, OBSTACLE_INFRONT), (OBSTACLE_INFRONT, WANDER),
    (TURN_RANDOMLY, TURN_RANDOMLY), (TURN_RANDOMLY, WANDER),
)
# Sonar groups by mounting heading: front (+-10, in all three sectors), left-only (30, 50,
# 90: left sector), right-only (-30, -50, -90: right sector), rear (+-130..170: none).
PEOPLEBOT = models.builtin("peoplebot-sh")
TH = PEOPLEBOT.sonar.th_deg
FRONT = np.flatnonzero(np.abs(TH) < 20)
LEFT = np.flatnonzero((TH > 20) & (TH < 100))
RIGHT = np.flatnonzero((TH < -20) & (TH > -100))
REAR = np.flatnonzero(np.abs(TH) > 100)
OUTPUTS = ("state", "speed", "delta_heading", "d_state", "i_state", "obstacle_left",
           "start_x", "start_y", "wander_distance", "rand_calls", "left", "right", "front")


# --- The C++ side --------------------------------------------------------------------------

@pytest.fixture(scope="module")
def harness(tmp_path_factory) -> Path:
    """The seed's C++ compiled against the ARIA stand-in, with the harness's main."""
    gxx = program_or_skip("g++", "the seed's C++ cannot be compiled, so the JAX controller "
                          "cannot be checked against it")
    exe = tmp_path_factory.mktemp("seed_cpp") / "harness"
    proc = subprocess.run(
        [gxx, "-std=c++17", "-O1", "-Wall", "-I", str(STANDIN_DIR), "-I", str(SEED_DIR), "-o",
         str(exe), str(CPP_DIR / "harness.cpp")], capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        pytest.fail(f"compiling the seed harness failed:\n{proc.stderr}")
    return exe


def sonar_table_line(table) -> str:
    """A robot's sonar table as the harnesses read it: N, then x y th of each."""
    return " ".join([str(len(table)), *(f"{v:g}" for unit in table.units for v in unit)])


def _run_harness(harness: Path, args: list[str], stdin: str) -> str:
    proc = subprocess.run([str(harness), *args], input=stdin, capture_output=True, text=True,
                          check=False)
    assert proc.returncode == 0, f"harness {args} failed ({proc.returncode}): {proc.stderr}"
    return proc.stdout


_ROW_FORMAT = " ".join(["%d"] * (NUM_SONAR + 2) + ["%.3f"] + ["%d"] * 4)


def run_cpp(harness: Path, seq: dict, initial_raw: int, gains=None) -> dict:
    """One sequence (arrays of shape (T, ...)) through the seed's C++; outputs by name."""
    rows = np.concatenate([seq["sonar"], seq["x"][:, None], seq["y"][:, None]], axis=1)
    rows = rows.astype(np.int64).astype(object)
    tail = np.concatenate([seq["time"][:, None], seq["draws"]], axis=1).astype(np.int64)
    table = np.concatenate([rows, seq["th"][:, None].astype(object), tail.astype(object)], 1)
    stdin = (f"{sonar_table_line(PEOPLEBOT.sonar)}\n{initial_raw}\n"
             + "\n".join(_ROW_FORMAT % tuple(r) for r in table.tolist()))
    args = ["run"] if gains is None else ["run", *(repr(float(g)) for g in gains)]
    lines = _run_harness(harness, args, stdin + "\n").splitlines()

    head = lines[0].split()
    assert head[0] == "I", lines[0]
    body = lines[1:]
    assert len(body) == 2 * len(seq["x"]), "expected one printf and one R line per cycle"
    messages, records = body[0::2], body[1::2]
    assert all(r.startswith("R ") for r in records)
    values = np.array(" ".join(r[2:] for r in records).split(), dtype=np.float64)
    values = values.reshape(len(records), len(OUTPUTS))
    out = {name: values[:, k] for k, name in enumerate(OUTPUTS)}
    out["messages"] = np.array([m.strip() for m in messages])
    out["initial_wander_distance"] = float(head[1])
    out["initial_rand_calls"] = int(head[2])
    return out


def run_cpp_batch(harness, seqs: dict, initial_raws, gains=None) -> dict:
    runs = [run_cpp(harness, {k: v[b] for k, v in seqs.items()}, int(initial_raws[b]), gains)
            for b in range(len(initial_raws))]
    return {k: np.stack([r[k] for r in runs]) for k in runs[0]}


# --- Our side ------------------------------------------------------------------------------

TRACES = Counter()


def _run_one(gains, state0, sonar, x, y, th, time_ms, draws):
    def body(state, xs):
        s, xx, yy, tt, ms, d = xs
        obs = controllers.Observation(s, PEOPLEBOT.sonar, xx, yy, tt, ms, jnp.bool_(False))
        new, cmd, rd = SEED.transition(gains, state, obs, Draws(d[0], d[1], d[2]))
        return new, (new.mode, cmd.speed_mm_s, cmd.delta_heading_deg, new.pid.d_state[0],
                     new.pid.i_state[0], new.obstacle_left, new.start_wander_x_mm,
                     new.start_wander_y_mm, new.wander_distance_mm, rd.left, rd.right,
                     rd.front)

    _, out = jax.lax.scan(body, state0, (sonar, x, y, th, time_ms, draws))
    return out


@jax.jit
def run_ours_jit(gains, state0, sonar, x, y, th, time_ms, draws):
    TRACES["run_ours"] += 1  # runs once per trace, i.e. per compilation
    return jax.vmap(_run_one, in_axes=(None, 0, 0, 0, 0, 0, 0, 0))(
        gains, state0, sonar, x, y, th, time_ms, draws)


def as_gains(p, i, d, i_min, i_max) -> controllers.Params:
    return {k: jnp.float32(v) for k, v in zip(("p", "i", "d", "i_min", "i_max"),
                                             (p, i, d, i_min, i_max))}


def initial_states(seeds, raws=None):
    """`SEED.init` per srand seed; with ``raws``, its wander distance from those raw
    draws instead of the seed's first rand()."""
    seeds = jnp.asarray(seeds, jnp.uint32)
    states = jax.vmap(SEED.init)(seeds)
    if raws is None:
        raws = jax.vmap(lambda s: crand.peek(crand.seed(s))[0])(seeds)
    else:
        wander = random_between(jnp.asarray(raws, jnp.int32), PARAMS.wander_min_mm,
                                           PARAMS.wander_max_mm)
        states = states._replace(wander_distance_mm=wander.astype(jnp.float32))
    return states, np.asarray(raws)


def run_ours(gains, state0, seqs: dict) -> dict:
    out = run_ours_jit(
        gains, state0, jnp.asarray(seqs["sonar"], jnp.float32),
        jnp.asarray(seqs["x"], jnp.float32), jnp.asarray(seqs["y"], jnp.float32),
        jnp.asarray(seqs["th"], jnp.float32), jnp.asarray(seqs["time"], jnp.int32),
        jnp.asarray(seqs["draws"], jnp.int32))
    names = [n for n in OUTPUTS if n != "rand_calls"]
    res = {n: np.asarray(v) for n, v in zip(names, out)}
    # The rand() calls our FSM implies: TURN_RANDOMLY draws an angle and a sign, and a new
    # wander distance when it ends; following draws a wander distance when it loses the wall.
    prev = previous_states(res["state"], np.asarray(state0.mode))
    lost = 2.0 * PARAMS.follow_wall_distance_mm
    res["rand_calls"] = np.select(
        [prev == TURN_RANDOMLY, prev == FOLLOW_WALL_LEFT, prev == FOLLOW_WALL_RIGHT],
        [2 + (res["state"] == WANDER), res["left"] >= lost, res["right"] >= lost], 0)
    res["initial_wander_distance"] = np.asarray(state0.wander_distance_mm)
    return res


def previous_states(states, initial):
    return np.concatenate([np.broadcast_to(initial, states.shape[:1])[:, None],
                           states[:, :-1]], axis=1)


# --- Comparison ----------------------------------------------------------------------------

def _context(seqs, cpp, ours, b, t) -> str:
    lo = max(t - 3, 0)
    lines = [f"robot {b}, cycle {t}:"]
    for k in range(lo, t + 1):
        lines.append(
            f"  cycle {k}: time {seqs['time'][b, k]} pose ({seqs['x'][b, k]}, "
            f"{seqs['y'][b, k]}) draws {seqs['draws'][b, k].tolist()} sonar "
            f"{seqs['sonar'][b, k].tolist()}\n"
            + "".join(f"    {n}: C++ {float(cpp[n][b, k])!r} ours {float(ours[n][b, k])!r}\n"
                      for n in OUTPUTS))
    return "\n".join(lines)


def assert_same(seqs, cpp, ours, atol_heading=1e-3):
    """Every output of every cycle agrees; the first disagreement is shown with context."""
    assert np.array_equal(cpp["initial_wander_distance"], ours["initial_wander_distance"])
    assert np.all(cpp["initial_rand_calls"] == 1)
    tolerances = {"delta_heading": atol_heading, "d_state": 1e-3, "i_state": 1e-3}
    for name in OUTPUTS:
        a, b = cpp[name], ours[name].astype(np.float64)
        bad = ~np.isclose(a, b, rtol=0, atol=tolerances.get(name, 0.0))
        if bad.any():
            rb, rt = np.argwhere(bad)[0]
            pytest.fail(f"{name} differs on {bad.sum()} cycles; first at "
                        + _context(seqs, cpp, ours, rb, rt))
    # The seed's printf names the branch fire() ran: the state before the cycle.
    prev = previous_states(ours["state"], WANDER)
    assert np.array_equal(cpp["messages"], np.array(MESSAGES)[prev])


# --- Inputs --------------------------------------------------------------------------------

# Group-level value kinds; a regime gives each sonar group (front, left, right) weights.
FAR, NEAR500, NEAR1000, NEAR1100, SMALL, WALL, OPEN_SIDE, OPEN_FRONT, ANY, EDGE = range(10)
REGIMES = {  # name: (probability, segment lengths, {group: {kind: weight}})
    "open": (0.36, (10, 80), {"f": {FAR: .55, OPEN_FRONT: .42, NEAR1100: .03},
                              "l": {FAR: .55, OPEN_SIDE: .43, NEAR1000: .02},
                              "r": {FAR: .55, OPEN_SIDE: .43, NEAR1000: .02}}),
    "left": (0.16, (5, 60), {"f": {FAR: .45, OPEN_FRONT: .45, NEAR1100: .07, SMALL: .03},
                             "l": {WALL: .75, NEAR500: .12, NEAR1000: .10, OPEN_SIDE: .03},
                             "r": {FAR: .5, OPEN_SIDE: .4, WALL: .1}}),
    "right": (0.16, (5, 60), {"f": {FAR: .45, OPEN_FRONT: .45, NEAR1100: .07, SMALL: .03},
                              "r": {WALL: .75, NEAR500: .12, NEAR1000: .10, OPEN_SIDE: .03},
                              "l": {FAR: .5, OPEN_SIDE: .4, WALL: .1}}),
    "corridor": (0.08, (5, 40), {"f": {FAR: .45, OPEN_FRONT: .45, NEAR1100: .1},
                                 "l": {WALL: .7, NEAR500: .15, NEAR1000: .15},
                                 "r": {WALL: .7, NEAR500: .15, NEAR1000: .15}}),
    "obstacle": (0.14, (2, 30), {"f": {NEAR1100: .35, WALL: .3, SMALL: .2, NEAR1000: .15},
                                 "l": {ANY: .5, WALL: .3, FAR: .2},
                                 "r": {ANY: .5, WALL: .3, FAR: .2}}),
    # the end of a wall with something ahead: front in [1000, 1100), the side at ~1000
    "left_end": (0.07, (5, 40), {"f": {EDGE: .25, OPEN_FRONT: .5, FAR: .25},
                                 "l": {NEAR1000: .4, WALL: .4, OPEN_SIDE: .2},
                                 "r": {FAR: .5, OPEN_SIDE: .5}}),
    "right_end": (0.07, (5, 40), {"f": {EDGE: .25, OPEN_FRONT: .5, FAR: .25},
                                  "r": {NEAR1000: .4, WALL: .4, OPEN_SIDE: .2},
                                  "l": {FAR: .5, OPEN_SIDE: .5}}),
    "chaos": (0.10, (1, 8), {g: dict.fromkeys(range(10), 1.0) for g in "flr"}),
}


def _group_values(rng, weights: dict, n: int):
    """n group minima drawn from a mixture of value kinds."""
    near = np.where(rng.random(n) < 0.5, rng.integers(-3, 4, n), rng.integers(-150, 151, n))
    kinds = np.stack([
        np.full(n, 5000), 500 + near, 1000 + near, 1100 + near, rng.integers(0, 150, n),
        rng.integers(150, 1000, n), rng.integers(1000, 5001, n), rng.integers(1100, 5001, n),
        rng.integers(0, 5001, n), rng.integers(1000, 1100, n)])
    p = np.zeros(len(kinds))
    for kind, w in weights.items():
        p[kind] = w
    pick = rng.choice(len(kinds), size=n, p=p / p.sum())
    return kinds[pick, np.arange(n)]


def _fill_group(rng, sonar, idx, minima):
    """Sonars of a group: one of them at the group's minimum, the others at or above it."""
    n = len(minima)
    above = np.where(rng.random((n, len(idx))) < 0.4, 5000,
                     minima[:, None] + rng.integers(0, 4000, (n, len(idx))))
    above = np.minimum(above, 5000)
    above[np.arange(n), rng.integers(0, len(idx), n)] = minima
    sonar[:, idx] = above


def random_sequence(rng, n: int) -> dict:
    """n cycles of one robot, in regimes that drive the FSM through all its branches."""
    names = list(REGIMES)
    probs = np.array([REGIMES[k][0] for k in names])
    regime = np.empty(n, dtype=int)
    speed = np.empty(n)
    heading = np.empty(n)
    t = 0
    while t < n:
        k = rng.choice(len(names), p=probs / probs.sum())
        lo, hi = REGIMES[names[k]][1]
        length = int(rng.integers(lo, hi + 1))
        regime[t:t + length] = k
        speed[t:t + length] = 0.0 if rng.random() < 0.05 else rng.uniform(20, 150)
        heading[t:t + length] = rng.uniform(-np.pi, np.pi)
        t += length

    sonar = rng.integers(0, 5001, (n, NUM_SONAR))  # rear sonars: in no sector
    groups = {"f": FRONT, "l": LEFT, "r": RIGHT}
    minima = {}
    for k, name in enumerate(names):
        rows = np.flatnonzero(regime == k)
        for g in groups:
            minima[g, k] = _group_values(rng, REGIMES[name][2][g], len(rows))
        if name in ("corridor", "obstacle"):  # left == right readings: obstacleLeft ties
            tie = rng.random(len(rows)) < 0.15
            minima["r", k][tie] = minima["l", k][tie]
        for g, idx in groups.items():
            block = sonar[rows]
            _fill_group(rng, block, idx, minima[g, k])
            sonar[rows] = block

    # Poses: persistent straight runs folded back into +-2800 mm, whole mm.
    step = speed[:, None] * np.stack([np.cos(heading), np.sin(heading)], axis=1)
    path = rng.uniform(-2800, 2800, 2) + np.cumsum(step + rng.normal(0, 3, (n, 2)), axis=0)
    folded = 2800 - np.abs(np.mod(path + 2800, 11200) - 5600)
    pose = np.rint(folded).astype(np.int64)

    draws = rng.integers(0, RAND_MAX, (n, 3), endpoint=True)
    edge = rng.random((n, 3)) < 0.01
    draws[edge] = rng.choice([0, 1, 140, 141, 1000, 1001, RAND_MAX - 1, RAND_MAX],
                             size=edge.sum())
    return {
        "sonar": sonar, "x": pose[:, 0], "y": pose[:, 1],
        "th": np.round(rng.uniform(-180, 180, n), 3),
        "time": int(rng.integers(0, 1_000_000)) + PERIOD_MS * np.arange(n),
        "draws": draws,
    }


def random_batch(seed: int) -> dict:
    rng = np.random.default_rng(seed)
    seqs = [random_sequence(rng, LENGTH) for _ in range(BATCH)]
    return {k: np.stack([s[k] for s in seqs]) for k in seqs[0]}


def coverage(states, initial) -> tuple[Counter, Counter]:
    prev = previous_states(states, initial).ravel()
    return Counter(prev.tolist()), Counter(zip(prev.tolist(), states.ravel().tolist()))


def coverage_table(state_counts, transition_counts, extra: dict) -> str:
    lines = ["cycles per state (the state fire() ran in):"]
    lines += [f"  {STATE_NAMES[s]:<18} {state_counts[s]:>7}" for s in range(5)]
    lines.append("cycles per transition:")
    lines += [f"  {STATE_NAMES[a]:<18} -> {STATE_NAMES[b]:<18} {transition_counts[a, b]:>7}"
              for a, b in TRANSITIONS]
    lines.append("cycles per branch detail:")
    lines += [f"  {name:<42} {count:>7}" for name, count in extra.items()]
    return "\n".join(lines)


def branch_details(seqs, ours, initial) -> dict:
    prev = previous_states(ours["state"], initial)
    new = ours["state"]
    lost_left = (prev == FOLLOW_WALL_LEFT) & (ours["left"] >= 1000)
    lost_right = (prev == FOLLOW_WALL_RIGHT) & (ours["right"] >= 1000)
    entered_obstacle = (new == OBSTACLE_INFRONT) & (prev != OBSTACLE_INFRONT)
    return {
        "FOLLOW_WALL_LEFT lost wall and obstacle": int(
            (lost_left & (new == OBSTACLE_INFRONT)).sum()),
        "FOLLOW_WALL_RIGHT lost wall and obstacle": int(
            (lost_right & (new == OBSTACLE_INFRONT)).sum()),
        "WANDER with left and right walls": int(
            ((prev == WANDER) & (new == FOLLOW_WALL_LEFT) & (ours["right"] < 1000)).sum()),
        "enter OBSTACLE_INFRONT, obstacle left": int(
            (entered_obstacle & ours["obstacle_left"]).sum()),
        "enter OBSTACLE_INFRONT, obstacle right": int(
            (entered_obstacle & ~ours["obstacle_left"]).sum()),
        "enter OBSTACLE_INFRONT, left == right": int(
            (entered_obstacle & (ours["left"] == ours["right"])).sum()),
        "TURN_RANDOMLY turning left (+)": int(
            ((prev == TURN_RANDOMLY) & (ours["delta_heading"] > 0)).sum()),
        "TURN_RANDOMLY turning right (-)": int(
            ((prev == TURN_RANDOMLY) & (ours["delta_heading"] < 0)).sum()),
        "front reading < 100 mm": int((ours["front"] < 100).sum()),
    }


# --- Tests ---------------------------------------------------------------------------------

def test_harness_sectors_match_reference(harness):
    """The stand-in's getClosestSonarRange selects the sonars the reference lists."""
    expected = {  # ARIA's PeopleBot-SH sonar sectors (its sonar table's headings)
        (-20, 20): [3, 4, 19, 20], (80, 100): [0, 15, 16, 31], (-100, -80): [7, 8, 23, 24],
        (-90, 90): [1, 2, 3, 4, 5, 6, 17, 18, 19, 20, 21, 22],
        (20, 100): [0, 1, 2, 15, 16, 17, 18, 31], (-100, -20): [5, 6, 7, 8, 21, 22, 23, 24],
        (45, 135): [0, 1, 14, 15, 16, 17, 30, 31], (-135, -45): [6, 7, 8, 9, 22, 23, 24, 25],
        (-10, 10): [], (90, 90): [], (170, -170): [], (-180, 180): [],
        # the seed's own three sectors
        (-20, 100): [0, 1, 2, 3, 4, 15, 16, 17, 18, 19, 20, 31],
        (-100, 20): [3, 4, 5, 6, 7, 8, 19, 20, 21, 22, 23, 24],
    }
    out = _run_harness(harness, ["sectors"], sonar_table_line(PEOPLEBOT.sonar) + "\n"
                       + "".join(f"{a} {b}\n" for a, b in expected))
    for (start, end), line in zip(expected, out.splitlines(), strict=True):
        value, *members = (int(v) for v in line.split())
        assert members == expected[start, end], (start, end)
        assert value == (5000 if members else -1), (start, end)
        ours = np.flatnonzero(np.asarray(aria.angle_between(TH, start, end))).tolist()
        assert ours == members, (start, end)


def test_random_sequences_match_cycle_by_cycle(harness, capsys):
    """100,000 random cycles: C++ and JAX agree on every output of every cycle."""
    seqs = random_batch(seed=20141022)
    state0, raws = initial_states(np.arange(BATCH) + 7)
    gains = as_gains(**controllers.SEED_GAINS)
    ours = run_ours(gains, state0, seqs)
    cpp = run_cpp_batch(harness, seqs, raws)
    assert_same(seqs, cpp, ours)

    states, transitions = coverage(ours["state"], WANDER)
    extra = branch_details(seqs, ours, WANDER)
    with capsys.disabled():
        print(f"\n{ours['state'].size} random cycles compared\n"
              + coverage_table(states, transitions, extra))
    assert sum(states.values()) >= 100_000
    assert all(states[s] >= MIN_COUNT for s in range(5)), states
    assert set(transitions) <= set(TRANSITIONS), set(transitions) - set(TRANSITIONS)
    missing = {STATE_NAMES[a] + "->" + STATE_NAMES[b]: transitions[a, b]
               for a, b in TRANSITIONS if transitions[a, b] < MIN_COUNT}
    assert not missing, missing
    assert all(v >= 100 for v in extra.values()), extra


# Scripted cycles: sonar set by group (front, left-only, right-only; rear at 5000).

def scripted(cycles: list[dict], raws=(0,)):
    """Padded (1, SCRIPT_LENGTH) inputs from cycle dicts (front/left/right/x/y/draws)."""
    assert len(cycles) <= SCRIPT_LENGTH
    cycles = cycles + [cycles[-1]] * (SCRIPT_LENGTH - len(cycles))
    sonar = np.full((SCRIPT_LENGTH, NUM_SONAR), 5000)
    for k, c in enumerate(cycles):
        sonar[k, FRONT] = c.get("front", 5000)
        sonar[k, LEFT] = c.get("left", 5000)
        sonar[k, RIGHT] = c.get("right", 5000)
    seq = {
        "sonar": sonar, "x": np.array([c.get("x", 0) for c in cycles]),
        "y": np.array([c.get("y", 0) for c in cycles]), "th": np.zeros(SCRIPT_LENGTH),
        "time": 5000 + PERIOD_MS * np.arange(SCRIPT_LENGTH),
        "draws": np.array([c.get("draws", (7, 8, 9)) for c in cycles]),
    }
    return {k: v[None] for k, v in seq.items()}


def run_both(harness, seqs, raw: int, gains=controllers.SEED_GAINS):
    state0, raws = initial_states([1], [raw])
    ours = run_ours(as_gains(**gains), state0, seqs)
    cpp = run_cpp_batch(harness, seqs, raws, None if gains is controllers.SEED_GAINS
                        else [gains[k] for k in ("p", "i", "d", "i_min", "i_max")])
    assert_same(seqs, cpp, ours)
    return {k: v[0] for k, v in cpp.items()}, {k: v[0] for k, v in ours.items()}


def test_follow_left_first_cycle_derivative_kick(harness):
    """dState starts at 0, so the first PID cycle of a wall swings by -D * reading."""
    seqs = scripted([{"left": 600}, {"left": 600}, {"left": 600}, {"left": 700},
                     {"left": 1000, "x": 40, "draws": (1, 2, 3)}, {},
                     {"right": 700}, {"right": 700}])
    for out in run_both(harness, seqs, raw=0):
        assert out["state"][:8].tolist() == [1, 1, 1, 1, 0, 0, 2, 2]
        # WANDER -> FOLLOW: heading 0; then -(P * -100 - D * (600 - 0)) = 1202 (the kick),
        # -(P * -100 - D * 0) = 2, and -(P * -200 - D * 100) = 204.
        np.testing.assert_allclose(out["delta_heading"][:4], [0, 1202, 2, 204], atol=1e-3)
        assert out["d_state"][:4].tolist() == [0, 600, 600, 700]
        # Losing the wall keeps the last heading change (204), then WANDER zeroes it.
        np.testing.assert_allclose(out["delta_heading"][4:6], [204, 0], atol=1e-3)
        assert out["rand_calls"][:6].tolist() == [0, 0, 0, 0, 1, 0]
        assert out["wander_distance"][4] == 1 % 1001 + 500 and out["start_x"][4] == 40
        # The right wall reuses the left wall's dState (700): no kick, D * (700 - 700) = 0,
        # and right following does not negate: P * -200 = -4.
        np.testing.assert_allclose(out["delta_heading"][6:8], [0, -4], atol=1e-3)
        assert out["speed"][:8].tolist() == [500] * 8


def test_obstacle_turn_sign(harness):
    """obstacleLeft = left < right when the obstacle appears; ties turn +30."""
    blocked = [({"front": 800, "left": 300, "right": 900}, -30),  # left 300 < right 800
               ({"front": 800, "left": 900, "right": 300}, 30),
               ({"front": 800, "left": 900, "right": 900}, 30)]  # 800 == 800
    cycles = []
    for c, _ in blocked:
        cycles += [c, c, {"front": 1100, "x": 11, "y": -12}, {}]
    for out in run_both(harness, scripted(cycles), raw=1000):
        for k, (_, turn) in enumerate(blocked):
            s = 4 * k
            assert out["state"][s:s + 4].tolist() == [3, 3, 0, 0]
            assert out["speed"][s:s + 4].tolist() == [500, 0, 0, 500]
            np.testing.assert_allclose(out["delta_heading"][s:s + 4], [0, turn, turn, 0])
            assert out["obstacle_left"][s] == (turn < 0)
            assert (out["start_x"][s + 2], out["start_y"][s + 2]) == (11, -12)


def test_obstacle_threshold_is_strict(harness):
    """front < 1100 is an obstacle, front == 1100 is not; left < 1000 finds a wall."""
    cycles = [{"front": 1100, "left": 1000, "right": 1000}, {"front": 1099}, {},
              {"left": 999}, {"left": 999, "front": 1099}]
    for out in run_both(harness, scripted(cycles), raw=1000):
        assert out["state"][:5].tolist() == [0, 3, 0, 1, 3]
        assert out["rand_calls"][:5].tolist() == [0, 0, 0, 0, 0]
        np.testing.assert_allclose(out["delta_heading"][4], 0)  # FOLLOW -> OBSTACLE zeroes


def test_follow_lost_wall_and_obstacle_same_cycle(harness):
    """Losing the wall redraws the wander distance even when an obstacle then takes over."""
    cycles = [{"left": 500}, {"left": 500},
              {"left": 1200, "front": 1050, "x": 5, "y": 6, "draws": (77, 4, 4)}]
    for out in run_both(harness, scripted(cycles), raw=1000):
        assert out["state"][:3].tolist() == [1, 1, 3]
        assert out["rand_calls"][2] == 1
        assert out["wander_distance"][2] == 77 + 500
        assert (out["start_x"][2], out["start_y"][2]) == (5, 6)
        assert out["speed"][2] == 0 and out["delta_heading"][2] == 0
        assert not out["obstacle_left"][2]  # left 1050 == right 1050


def test_turn_randomly_lasts_21_cycles(harness):
    """mSecSince() > 2000 at 100 ms a cycle: 21 cycles of TURN_RANDOMLY, each redrawing."""
    draws = [(k * 1000 + 3, k, 200 + k) for k in range(40)]
    w = 1000 % 1001 + 500  # initial wander distance 1500
    cycles = [{"x": w, "draws": draws[0]}, {"x": w + 1, "draws": draws[1]}]
    cycles += [{"x": -50, "y": 70, "draws": d} for d in draws[2:24]]
    for out in run_both(harness, scripted(cycles), raw=1000):
        assert out["state"][0] == WANDER  # exactly the wander distance: not farther
        assert out["state"][1] == TURN_RANDOMLY
        fired = previous_states(out["state"][None], WANDER)[0]
        assert (fired == TURN_RANDOMLY).sum() == 21
        assert out["state"][2:23].tolist() == [4] * 20 + [0]
        assert out["rand_calls"][2:23].tolist() == [2] * 20 + [3]
        angle = np.array([d[0] % 141 + 20 for d in draws[2:23]])
        sign = np.where(np.array([d[1] % 2 for d in draws[2:23]]) == 0, -1, 1)
        np.testing.assert_allclose(out["delta_heading"][2:23], sign * angle)
        assert out["speed"][1] == 500 and out["speed"][2:23].tolist() == [0] * 21
        assert out["wander_distance"][22] == draws[22][2] + 500
        assert (out["start_x"][22], out["start_y"][22]) == (-50, 70)


def test_wander_distance_is_strict_next_to_the_boundary(harness):
    """Exactly the wander distance keeps wandering; one mm^2 farther turns."""
    cycles = [{"x": 900, "y": 1200}, {"x": 1500}, {"x": 576, "y": 1385}]  # 1500^2, +0, +1
    for out in run_both(harness, scripted(cycles), raw=1000):  # wander distance 1500
        assert out["state"][:3].tolist() == [WANDER, WANDER, TURN_RANDOMLY]


def test_wander_distance_exact_boundary_pythagorean(harness):
    """217^2 + 456^2 = 505^2: exactly the wander distance, in float32 as in double."""
    seqs = scripted([{"x": 217, "y": 456}])
    state0, raws = initial_states([1], [5])  # 505 mm
    cpp = run_cpp_batch(harness, seqs, raws)
    ours = run_ours(as_gains(**controllers.SEED_GAINS), state0, seqs)
    if cpp["state"][0, 0] != WANDER or cpp["wander_distance"][0, 0] != 505:
        pytest.fail("the C++ should keep wandering at exactly its wander distance")
    assert ours["state"][0, 0] == WANDER, "ours turned at exactly the wander distance"


def _chi2(counts):
    expected = counts.sum() / len(counts)
    return float(((counts - expected) ** 2 / expected).sum())


def test_rand_is_glibcs(harness):
    """Our rand() is glibc's: the same draws, through the seed's randomBetween, as the C++
    after the same srand, and as libc itself; and uniform over the seed's ranges."""
    n, seed = 20_000, 12345
    cpp = np.array(_run_harness(harness, ["rand", str(n), str(seed)], "").split(),
                   dtype=np.int64).reshape(n, 3)
    libc = ctypes.CDLL(ctypes.util.find_library("c"))
    libc.srand(seed)
    raw = np.array([libc.rand() for _ in range(9)])
    assert cpp[:3].ravel().tolist() == (raw % np.tile([1001, 141, 2], 3)
                                        + np.tile([500, 20, 0], 3)).tolist()

    def draws(state, _):
        return crand.advance(state, 3), crand.peek(state)

    _, d = jax.lax.scan(draws, crand.seed(seed), None, length=n)
    d = np.asarray(d)
    ours = np.stack([np.asarray(random_between(d[:, 0], 500, 1500)),
                     np.asarray(random_between(d[:, 1], 20, 160)),
                     np.asarray(random_between(d[:, 2], 0, 1))], axis=1)
    np.testing.assert_array_equal(ours, cpp)
    for col, (lo, hi) in enumerate([(500, 1500), (20, 160), (0, 1)]):
        bins = hi - lo + 1
        counts = np.bincount(ours[:, col] - lo, minlength=bins)
        assert len(counts) == bins and counts.min() > 0, (lo, hi)
        assert _chi2(counts) < (bins - 1) + 6 * np.sqrt(2 * (bins - 1)), (lo, hi)


def test_same_rand_stream_as_the_cpp_with_glibc(twin_exe):
    """With srand(S) on both sides and no draws handed in: the C++ on glibc's rand() and
    our controller on its own rand() make the same draws and agree on every cycle
    (`mjxbot parity`'s harness)."""
    seqs = random_batch(seed=77)
    seeds = np.arange(BATCH) + 1
    inputs = {"sonar_mm": seqs["sonar"], "x_mm": seqs["x"], "y_mm": seqs["y"],
              "th_deg": seqs["th"], "time_ms": seqs["time"],
              "stalled": np.zeros(seqs["x"].shape, bool)}
    ours = parity.run_jax(SEED, PEOPLEBOT, controllers.SEED_GAINS, inputs, seeds)
    exe = twin_exe(SEED)
    for b in range(BATCH):
        cpp, declared = parity.run_cpp(exe, PEOPLEBOT, {k: v[b] for k, v in inputs.items()},
                                       int(seeds[b]))
        assert declared == controllers.SEED_GAINS
        mismatch = parity.first_mismatch({k: v[b] for k, v in ours.items()}, cpp)
        assert mismatch is None, f"sequence {b}: {mismatch}"
    turning = (ours["state"] == TURN_RANDOMLY).sum()
    assert turning > MIN_COUNT  # the draws were exercised
    initial = np.asarray(jax.vmap(SEED.init)(jnp.asarray(seeds, jnp.uint32))
                         .wander_distance_mm)
    # The first cycle runs WANDER, which keeps the constructor's draw.
    assert np.array_equal(ours["wander_distance"][:, 0], initial)


def test_gains_are_traced_and_match_with_working_integrator(harness):
    """New gains reuse the compiled controller, and a live PID with a clamp still matches."""
    seqs = random_batch(seed=3404)
    state0, raws = initial_states(np.arange(BATCH) + 11)
    before = TRACES["run_ours"]
    run_ours(as_gains(**controllers.SEED_GAINS), state0, seqs)
    traced = TRACES["run_ours"]
    assert traced >= 1 and traced - before <= 1
    gains = (0.05, 0.01, 1.0, -100.0, 100.0)
    ours = run_ours(as_gains(*gains), state0, seqs)
    assert TRACES["run_ours"] == traced, "new gains re-traced the controller"

    cpp = run_cpp_batch(harness, seqs, raws, gains)
    assert_same(seqs, cpp, ours)
    # The integrator is live: it sits on both clamps and in between.
    following = np.isin(ours["state"], [FOLLOW_WALL_LEFT, FOLLOW_WALL_RIGHT])
    i_state = ours["i_state"][following]
    assert (i_state == 100).sum() > MIN_COUNT and (i_state == -100).sum() > MIN_COUNT
    assert (np.abs(i_state) < 100).sum() > MIN_COUNT
    # ... and the output differs from the seed gains' on those cycles.
    seed_run = run_ours(as_gains(**controllers.SEED_GAINS), state0, seqs)
    assert not np.allclose(seed_run["delta_heading"], ours["delta_heading"])
