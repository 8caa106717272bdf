"""Controllers as plug-ins: the registry, a user's own file, and what the robust
controller adds to the seed's FSM (stall recovery, capture, derivative filter)."""

from __future__ import annotations

import json
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from project_scripts import load_script
from toolcheck import program_or_skip

from mjxbot import cli, config, controllers, gains, parity
from mjxbot.controllers import (
    FOLLOW_WALL_LEFT,
    OBSTACLE_INFRONT,
    RECOVER,
    ROBUST,
    WANDER,
    Observation,
)
from mjxbot.errors import InputError
from mjxbot.export import aria_header
from mjxbot.robot import models

ROOT = Path(__file__).parent.parent
SONAR = models.builtin(models.DEFAULT).sonar
EXAMPLE = ROOT / "docs" / "examples" / "p_follower.py"


def test_builtin_controllers_are_named_once():
    from mjxbot.cli import plots

    assert tuple(controllers.BUILTIN) == config.CONTROLLER_NAMES
    assert len(plots.STATE_COLOURS) == len(controllers.STATE_NAMES)  # every state drawn
    for ctl in controllers.BUILTIN.values():
        assert ctl.check(ctl.defaults()) is None
        assert len(set(ctl.names)) == len(ctl.names)
    with pytest.raises(InputError, match="unknown controller 'magic'"):
        controllers.get("magic")


def test_a_controller_file_loads_and_bad_ones_are_refused_in_one_line(tmp_path):
    example = controllers.get(str(EXAMPLE))
    assert example.name == "p_follower" and example.names == ("p", "speed_mm_s")
    cases = {"missing.py": None, "broken.py": "def (:\n", "empty.py": "x = 1\n",
             "wrong.py": "CONTROLLER = 3\n"}
    for name, text in cases.items():
        path = tmp_path / name
        if text is not None:
            path.write_text(text)
        with pytest.raises(InputError) as err:
            controllers.get(str(path))
        assert str(err.value).startswith(str(path)) and "\n" not in str(err.value)


def test_a_user_controller_runs_from_the_command_line(capsys, tmp_path):
    out = tmp_path / "replay.json"
    code = cli.main(["replay", "--controller", str(EXAMPLE), "--map", "map2", "--seconds",
                     "3", "--json", str(out)])
    assert code == 0
    record = json.loads(out.read_text())
    assert record["controller"] == str(EXAMPLE)
    assert record["gains"] == controllers.get(str(EXAMPLE)).defaults()


def test_gains_for_another_controller_are_refused(capsys):
    assert cli.main(["replay", "--controller", "robust", "--gains", "seed", "--map",
                     "map1", "--seconds", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "robust" in err


# --- the robust controller, one cycle at a time -------------------------------------------

@jax.jit
def run(params, sonar, stalled, time_ms):
    """ROBUST over cycles with fixed odometry; per cycle: mode, speed, heading change."""
    def body(state, xs):
        s, st, t = xs
        obs = Observation(s, SONAR, jnp.float32(0), jnp.float32(0), jnp.float32(0), t, st)
        state, cmd, _ = ROBUST.step(params, state, obs)
        return state, (state.mode, cmd.speed_mm_s, cmd.delta_heading_deg)

    return jax.lax.scan(body, ROBUST.init(jnp.uint32(1)), (sonar, stalled, time_ms))[1]


def sonar_with(left=5000, right=5000, front=5000, n=1):
    """(n, 32) ranges: the left-only sonars at ``left``, the right-only at ``right``, the
    two front ones (in every sector) at ``front``."""
    s = np.full((n, 32), 5000.0, np.float32)
    s[:, [0, 1, 2]] = left  # 90, 50, 30 deg
    s[:, [5, 6, 7]] = right  # -30, -50, -90 deg
    s[:, [3, 4]] = front  # +-10 deg
    return s


def params(**changes):
    return {k: jnp.float32(v) for k, v in (ROBUST.defaults() | changes).items()}


def test_a_stalled_robot_backs_off_turns_toward_open_space_and_wanders_on():
    p = params(stall_cycles=4, backoff_ms=1000)
    n = 40
    sonar = sonar_with(left=3000, right=700, front=3000, n=n)  # more room on the left
    stalled = np.zeros(n, bool)
    stalled[:4] = True  # the wall stops it for 4 cycles; backing off is free
    mode, speed, turn = map(np.asarray, run(p, sonar, stalled, 100 * np.arange(n)))
    assert mode[2] != RECOVER and mode[3] == RECOVER  # on the 4th stalled cycle
    recovering = mode == RECOVER
    assert recovering.sum() == 11  # 1000 ms after it began (strictly more than 1000)
    assert (speed[recovering] == -200).all()  # backing off
    assert (turn[recovering] == 30.0).all()  # toward the open left
    after = np.flatnonzero(recovering)[-1] + 1
    assert mode[after] != RECOVER  # then the FSM goes on


def test_backing_off_into_something_turns_on_the_spot():
    p = params(stall_cycles=3, backoff_ms=3000)
    n = 20
    stalled = np.ones(n, bool)  # it is stalled whatever it does
    mode, speed, _ = map(np.asarray, run(p, sonar_with(n=n), stalled, 100 * np.arange(n)))
    recovering = np.flatnonzero(mode == RECOVER)
    assert speed[recovering[0]] == -200 and speed[recovering[1]] == -200
    assert (speed[recovering[3:]] == 0).all()  # 3 more stalled cycles: turning only


def test_capture_is_limited_and_has_no_derivative_kick():
    n = 6
    readings = np.array([990, 980, 970, 960, 950, 940], np.float32)
    sonar = sonar_with(n=n)
    sonar[:, [0, 1, 2]] = readings[:, None]  # a wall on the left, 1 m away and nearing
    # The filtered reading's derivative alone (angle_weight 0: no wall angle from sonars),
    # the wall followed from 1 m as the seed does (entry_mm 5000).
    mode, _, turn = map(np.asarray, run(params(angle_weight=0.0, entry_mm=5000.0), sonar,
                                        np.zeros(n, bool), 100 * np.arange(n)))
    assert mode[0] == FOLLOW_WALL_LEFT
    # First cycle of the wall: P on the clamped error only, no derivative of a jump
    # from 0 (the seed's kick would be d * 990 = 1980 deg).
    assert turn[1] == pytest.approx(-(-0.2 * 150.0))
    # Nearing at 10 mm a cycle: the derivative (on the filtered reading) opposes the turn.
    assert abs(turn[-1]) < abs(turn[1])
    seed_turn = 0.2 * (500 - 990)  # the seed's P term alone with the same gain
    assert abs(turn[1]) < abs(seed_turn) / 3


def test_a_wall_is_followed_once_the_side_sonar_sees_it():
    n = 4
    sonar = sonar_with(left=5000, n=n)
    sonar[:, 1] = 900  # the 50 deg sonar sees a wall ahead; the side one (90 deg) does not
    sonar[2:, 0] = 620  # until the robot is beside it
    mode, _, _ = map(np.asarray, run(params(entry_mm=650.0), sonar, np.zeros(n, bool),
                                     100 * np.arange(n)))
    assert mode[0] == mode[1] == WANDER and mode[2] == FOLLOW_WALL_LEFT
    seed_like, _, _ = map(np.asarray, run(params(entry_mm=5000.0), sonar, np.zeros(n, bool),
                                          100 * np.arange(n)))
    assert seed_like[0] == FOLLOW_WALL_LEFT  # as the seed: any left sonar under 1 m


def test_an_obstacle_ahead_still_stops_the_robot():
    n = 3
    sonar = sonar_with(front=800, n=n)
    mode, speed, _ = map(np.asarray, run(params(), sonar, np.zeros(n, bool),
                                         100 * np.arange(n)))
    assert mode[0] == OBSTACLE_INFRONT and speed[1] == 0
    assert WANDER not in mode[:2]


def test_a_following_robot_turns_a_corner_at_corner_mm():
    n = 2
    sonar = sonar_with(left=520, n=n)  # a wall beside on the left: followed
    sonar[1, [3, 4]] = 1000  # then a wall ahead at 1 m (the +-10 deg sonars)
    for corner, expected in ((1100.0, OBSTACLE_INFRONT), (950.0, FOLLOW_WALL_LEFT)):
        mode, speed, _ = map(np.asarray, run(params(corner_mm=corner), sonar,
                                             np.zeros(n, bool), 100 * np.arange(n)))
        assert mode[0] == FOLLOW_WALL_LEFT and mode[1] == expected
        assert speed[1] == (0 if expected == OBSTACLE_INFRONT else 500)


# --- parameters out: the gains file and the C++ header ---------------------------------------

def test_robust_gains_file_and_header_carry_every_parameter(tmp_path):
    values = ROBUST.defaults() | {"p": 0.31, "capture_mm": 123.0, "stall_cycles": 7.0}
    record = gains.record(values, "robust", "peoplebot-sh", 100, None, None,
                          {"software": {}, "device": "test", "created": "now"}, "test", [])
    path = tmp_path / "robust.json"
    gains.write(path, record)
    loaded = gains.load(path)
    assert loaded.controller == "robust" and loaded.gains == values
    header = aria_header.aria_header(loaded, "robust.json")
    for name, value in values.items():
        assert f"#define MJXBOT_{name.upper()} {float(value)!r}" in header
    program_or_skip("g++", "the header cannot be compiled into robustFollow.cpp")
    (tmp_path / "robust.h").write_text(header)
    exe = parity.compile_twin(ROBUST.twin(), tmp_path, gains_header=tmp_path / "robust.h")
    _, compiled = parity.run_cpp(exe, models.get("peoplebot-sh"), {}, 1)  # no cycles
    assert compiled == values


def test_a_robust_gains_file_missing_a_parameter_names_it(tmp_path):
    record = gains.record(ROBUST.defaults(), "robust", "peoplebot-sh", 100, None, None,
                          {"software": {}, "device": "test", "created": "now"}, "test", [])
    del record["gains"]["backoff_ms"]
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(record))
    with pytest.raises(InputError, match=r"gains\.backoff_ms is missing"):
        gains.load(path)


# --- in the simulator -------------------------------------------------------------------------

def test_robust_frees_robots_that_the_seed_leaves_wedged_on_pillars():
    """A room with single-cell pillars that the sonar rays slip past: robots driving into
    one stall. The seed keeps driving into it; the robust controller backs off."""
    from mjxbot import maps, sim
    from mjxbot.sim import evaluate

    room = maps.load_map(str(ROOT / "tests" / "data" / "pillars.mjxmap"))
    out = {}
    for name in ("seed", "robust"):
        evaluator = evaluate.Evaluator([room], sim.SimConfig(controller=name), 16)
        out[name] = evaluator.run(
            evaluate.gain_sets_of([controllers.get(name).defaults()]), 40.0, 3)
        assert not out[name]["failure"].any()
    assert out["seed"]["stuck"].sum() >= 2  # the same 16 starts and draws for both
    assert out["robust"]["stuck"].sum() == 0
    assert out["robust"]["time_in_state_s"][..., RECOVER].sum() > 0  # by recovering
    assert out["robust"]["stalled_fraction"].mean() < out["seed"]["stalled_fraction"].mean() / 4


def test_compare_controllers_runs_a_gains_file_on_a_controller_with_its_parameters():
    compare = load_script("compare_controllers")
    shipped = str(ROOT / "results" / "seed-controller.json")
    label, fixed = compare.resolve(f"fixed:{shipped}")
    assert label == f"fixed:{shipped}"
    assert fixed.controller == "fixed" and fixed.gains == gains.load(shipped).gains
    assert compare.resolve(shipped)[1].controller == "seed"
    with pytest.raises(InputError, match="not for robust"):
        compare.resolve(f"robust:{shipped}")
