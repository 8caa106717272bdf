"""A robot the physics loses (NaN, inside a wall, flung) in `mjxbot eval` is reported with
its map, start and gains, and the replay command printed for it fails the same way.

The failure is injected: the turn rate above which a robot counts as flung is lowered
to one that a robot turning on the spot reaches, for this test's programs only (JAX's
in-memory caches are cleared before and after, so that the programs are traced with it
and others' are not).
"""

import json
import shlex

import jax
import pytest

from mjxbot import cli, metrics


@pytest.fixture
def flung_sooner(monkeypatch):
    jax.clear_caches()
    monkeypatch.setattr(metrics, "FLUNG_TURN_RAD_S", 0.8)
    yield
    jax.clear_caches()


def test_eval_reports_a_lost_robot_with_a_replay_that_reproduces_it(
        flung_sooner, capsys, tmp_path):
    out = tmp_path / "eval.json"
    assert cli.main(["eval", "--maps", "map1", "--robots", "2", "--seconds", "20",
                     "--seed", "3", "--json", str(out)]) == 1
    err = capsys.readouterr().err
    record = json.loads(out.read_text())
    lost = record["lost_robots"]
    assert lost and len(lost) == len(record["failures"])
    first = lost[0]
    assert first["failure"] == metrics.FAILURES[3] and first["gains"]["p"] == 0.02
    assert first["map"] == "map1" and len(first["start_mm_deg"]) == 3
    x, y, th = first["start_mm_deg"]
    assert (f"robot {first['robot']} on {first['map']} (from x {x:.0f} mm, y {y:.0f} mm, "
            f"heading {th:.1f} deg) with ") in err
    printed = [line.split("replay it: ", 1)[1] for line in err.splitlines()
               if "replay it: " in line]
    assert printed == [robot["replay"] for robot in lost]
    words = shlex.split(first["replay"])
    assert words[:2] == ["mjxbot", "replay"] and f"{first['map_index']},{first['robot']}" \
        in words
    assert cli.main(words[1:]) == 1  # the replay fails as the batch robot did
    replayed = capsys.readouterr().err
    assert (f"the robot failed at {first['failure_time_s']:.1f} s: "
            f"{metrics.FAILURES[3]}") in replayed
