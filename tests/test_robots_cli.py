"""Choosing the robot from the command line: ``--robot`` on the simulating commands,
``mjxbot robots``, gains files that record their robot, and the one-line refusals."""

from __future__ import annotations

import json

import pytest
from test_cli import assert_one_line_error, mjxbot

from mjxbot import cli, gains, provenance
from mjxbot.robot import models

ONE_CYCLE = ("--seconds", "0.1", "--engine", "mujoco")


def gains_file(tmp_path, robot: str):
    """The seed's gains in a file made for ``robot``."""
    path = tmp_path / f"{robot}.json"
    gains.write(path, gains.record({"p": 0.05, "i": 0.0, "d": 2.0, "i_min": -10.0,
                                    "i_max": 10.0}, "seed", robot, 100, None, None,
                                   provenance.stamp(), "test", []))
    return path


def test_robots_lists_every_model_with_its_ring_and_limits(capsys):
    assert cli.main(["robots"]) == 0
    printed = capsys.readouterr().out
    for name in models.names():
        assert any(line.startswith(name + " ") for line in printed.splitlines()), name
    p3dx = next(line for line in printed.splitlines() if line.startswith("p3dx "))
    assert "511 x 400" in p3dx and " 16 " in p3dx and "1000" in p3dx


def test_robots_describes_a_model_and_draws_it(tmp_path, capsys):
    assert cli.main(["robots", "powerbot", "--plot", str(tmp_path)]) == 0
    printed = capsys.readouterr().out
    assert "MobileSim casts 28, 4 fixed at their maximum" in printed
    assert printed.count("fixed at 5000 mm") == 4
    png = tmp_path / "powerbot.png"
    assert png.read_bytes()[:4] == b"\x89PNG" and png.stat().st_size > 30_000


def test_an_unknown_robot_is_one_line_listing_the_known_ones():
    result = mjxbot("eval", "--robot", "p4dx", "--maps", "map1", "--robots", "1", *ONE_CYCLE)
    assert_one_line_error(result, "unknown robot 'p4dx'", "p3dx", "peoplebot-sh")


def test_a_sonar_controller_on_a_robot_without_sonar_is_one_line():
    result = mjxbot("replay", "--robot", "seekurjr", "--map", "map1", *ONE_CYCLE)
    assert_one_line_error(result, "seed controller reads sonar", "seekurjr")


def test_a_laser_controller_on_a_robot_without_a_laser_is_one_line():
    result = mjxbot("eval", "--robot", "amigo", "--controller", "laser", "--maps", "map1",
                    "--robots", "1", *ONE_CYCLE)
    assert_one_line_error(result, "laser controller reads laser", "amigo")


def test_gains_for_another_robot_are_refused_unless_the_robot_is_named(tmp_path):
    made = gains_file(tmp_path, "p3dx")
    refused = mjxbot("replay", "--map", "map1", "--gains", str(made), *ONE_CYCLE)
    assert_one_line_error(refused, str(made), "p3dx", "peoplebot-sh", "--robot")
    anyway = mjxbot("replay", "--map", "map1", "--gains", str(made), "--robot",
                    "peoplebot-sh", *ONE_CYCLE)
    assert anyway.returncode == 0, anyway.stderr
    warning = [line for line in anyway.stderr.splitlines() if "warning" in line]
    assert len(warning) == 1 and "p3dx" in warning[0] and "peoplebot-sh" in warning[0]


def test_replay_runs_the_robot_named_and_says_so(tmp_path, capsys):
    out = tmp_path / "run.json"
    made = gains_file(tmp_path, "p3dx")
    assert cli.main(["replay", "--robot", "p3dx", "--map", "map2", "--gains", str(made),
                     "--seconds", "20", "--json", str(out)]) == 0
    assert "replay: p3dx on map map2" in capsys.readouterr().out
    record = json.loads(out.read_text())
    assert record["robot"] == "p3dx" and record["metrics"]["failure"] == 0
    assert record["metrics"]["simulated_s"] == pytest.approx(20.0)


def test_free_space_depends_on_the_footprint(capsys):
    counts = {}
    for robot in ("amigo", "powerbot"):
        assert cli.main(["maps", "--check", "map3", "--robot", robot]) == 0
        line = next(x for x in capsys.readouterr().out.splitlines() if "free space" in x)
        assert robot in line
        counts[robot] = int(line.split("free space: ")[1].split()[0])
    assert counts["powerbot"] < counts["amigo"]


def test_a_users_model_file_runs_from_the_command_line(tmp_path, capsys):
    model = tmp_path / "slow.inc"
    model.write_text("define slowbot p3dx ( max_speed [0.2] )\n")
    assert cli.main(["robots", f"{model}:slowbot"]) == 0
    assert "200 mm/s" in capsys.readouterr().out
    bad = tmp_path / "bad.inc"
    bad.write_text("define slowbot p3dx (\n  max_speed [0.2\n)\n")
    assert_one_line_error(mjxbot("robots", f"{bad}:slowbot"), f"{bad}:2:")
