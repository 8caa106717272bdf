"""Simulator faults: a run whose MobileSim crashes, hangs, refuses its port or never
starts is retried once on another port; one that fails twice is reported with its
output's last lines, and the verdict says how many runs it rests on and refuses to
verify on too few; complete logs of an interrupted check are reused.

The simulator, the controller, g++ and Xvfb are stand-ins (`fake_simulator`), so these
run anywhere; the last test kills a real MobileSim where one is installed.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import fake_simulator
import numpy as np
import pytest

from mjxbot import cli, gains, maps
from mjxbot.cli.flags import name_flags
from mjxbot.errors import InputError
from mjxbot.mobilesim import runner, session, tools, verify
from mjxbot.robot import models

PEOPLEBOT = models.builtin(models.DEFAULT)


@pytest.fixture
def fakes(tmp_path, monkeypatch):
    """Installs the stand-ins; ``fakes(faults)`` sets what each run's starts do and
    returns the toolchain. Timeouts are shortened to fit the fakes' 10 ms cycles, with
    room for a loaded machine's slow process starts."""
    monkeypatch.delenv(tools.HIDE, raising=False)
    for name, value in (("POLL_S", 0.05), ("START_TIMEOUT_S", 4.0),
                        ("CONNECT_TIMEOUT_S", 4.0), ("HANG_TIMEOUT_S", 2.0)):
        monkeypatch.setattr(runner, name, value)

    def install(faults: dict[str, list[str]] | None = None) -> tools.Toolchain:
        for key, value in fake_simulator.install(tmp_path / "fakes", faults).items():
            monkeypatch.setenv(key, value)
        return tools.find()

    return install


def _plan(m: maps.Map, starts: int, seconds: float = 3.0) -> session.Plan:
    return session.Plan(robot=PEOPLEBOT, maps=[m],
                        starts=[session.choose_starts(m, starts, 0, PEOPLEBOT)], repeats=1,
                        seconds=seconds, chosen=gains.resolve("seed"), gains_label="seed")


@pytest.mark.parametrize("fault, words", [
    ("crash", "exited with code -11 after"),
    ("hang", "no cycle logged for 2 s"),
    ("refuse", "client exited with code 1 after 0 cycles"),
    ("nostart", "did not open a port within 4 s"),
    ("exit", "exited with code 1 before it opened a port"),
])
def test_a_failed_run_is_retried_once_on_another_port(fakes, tmp_path, fault, words):
    toolchain = fakes({"logs/map1-s0": [fault]})
    logs = tmp_path / "logs"
    (_, statuses, _), = session.run_plans([_plan(maps.load_map("map1"), 1)],
                                            toolchain, [logs], reuse=True)
    (status,) = statuses
    assert status.error is None and status.attempts == 2, status
    assert len(status.failures) == 1 and words in status.failures[0], status.failures
    assert status.cycles == 30 and runlog_complete(status.spec.log)
    failed = logs / "failed"
    assert (failed / "map1-s0-r0.try1.mobilesim.txt").exists()
    ports = [runner.READY.search(p.read_text()) for p in
             (failed / "map1-s0-r0.try1.mobilesim.txt", logs / "map1-s0-r0.mobilesim.txt")]
    if ports[0] is not None:  # the faults that got as far as saying their port
        assert ports[0].group(1) != ports[1].group(1)
    assert not list(logs.glob("*.try1*"))  # the first attempt's files moved aside


def runlog_complete(path: Path) -> bool:
    from mjxbot.mobilesim import runlog

    return runlog.load(path).complete


COMPARISON = {"maps": {}, "stand_ins": None}  # no final comparison to set beside


def _verify(toolchain, logs: Path, fresh: bool = False) -> dict:
    m = maps.load_map("map1")
    seed = gains.resolve("seed")
    tuned = seed._replace(gains={**seed.gains, "p": 0.05}, record={"command": "a tune"})
    return verify.verify(tuned, "tuned.json", PEOPLEBOT, [m], COMPARISON, 3.0, 3, 0, logs,
                         str(toolchain.aria), str(toolchain.mobilesim), repeats=1,
                         fresh=fresh)


def test_the_verdict_rests_on_the_runs_that_finished_and_refuses_too_few(fakes, tmp_path):
    """Three pairs on map1: one run failing twice leaves two pairs, enough (two thirds);
    two such runs leave one, and the check refuses to verify."""
    toolchain = fakes({"tuned/map1-s1": ["crash", "crash"], "seed/map1-s2": ["ok"]})
    record = _verify(toolchain, tmp_path / "a")
    assert record["verified"] is True
    assert record["rests_on"]["pairs"] == 2 and record["rests_on"]["planned"] == 3
    assert record["rests_on"]["maps"]["map1"] == {"runs": 2, "planned": 3, "needed": 2,
                                                 "enough": True}
    assert "rests on 2 of 3 pairs (1 run(s) failed twice)" in record["how"]
    (failure,) = record["failed_runs"]
    assert failure.startswith("tuned/map1-s1-r0: failed 2 times; the last: MobileSim exited")
    lines = record["failed_run_lines"]["tuned/map1-s1-r0"]
    assert any("fake MobileSim: crash after 5 ticks" in line for line in lines)
    assert record["maps"]["map1"]["pairs"] == 2
    assert [r["tuned"] is None for r in record["runs"]] == [False, True, False]

    toolchain = fakes({"tuned/map1-s1": ["crash", "crash"], "seed/map1-s2": ["exit", "exit"]})
    record = _verify(toolchain, tmp_path / "b")
    assert record["verified"] is False
    assert "not verified: too few pairs on map1 1 of 3 (needs 2)" in record["how"]
    assert len(record["failed_runs"]) == 2
    from mjxbot.cli import tables

    text = "\n".join(tables.verification_lines(record))
    assert text.startswith("not verified in MobileSim") and "failed twice: seed/map1-s2" in text


def test_an_interrupted_check_goes_on_from_its_complete_logs(fakes, tmp_path):
    """A check cut short (one log incomplete, one missing) reruns only those two runs and
    ends with the record of the check that was not interrupted; --fresh reruns all."""
    toolchain = fakes()
    logs = tmp_path / "logs"
    whole = _verify(toolchain, logs)
    assert whole["verified"] and whole["reused_logs"] == 0
    cut = logs / "tuned" / "map1-s1-r0.log"
    cut.write_text("".join(cut.read_text().splitlines(keepends=True)[:20]))  # no end line
    (logs / "seed" / "map1-s0-r0.log").unlink()
    started = sorted(logs.rglob("*.start*"))
    resumed = _verify(toolchain, logs)
    assert resumed["reused_logs"] == 4
    assert len(sorted(logs.rglob("*.start*"))) == len(started) + 2  # two runs started
    for key in ("verified", "maps", "runs", "rests_on", "failed_runs"):
        assert json.dumps(resumed[key], default=str) == json.dumps(whole[key], default=str)
    again = _verify(toolchain, logs, fresh=True)
    assert again["reused_logs"] == 0
    assert len(sorted(logs.rglob("*.start*"))) == len(started) + 2 + 6
    # a log of other gains is not taken for this run's
    changed = tmp_path / "changed.log"
    text = (logs / "tuned" / "map1-s0-r0.log").read_text()
    changed.write_text(text.replace("p=0.05", "p=0.06", 1))
    notes = tuple(line[2:] for line in text.splitlines()
                  if line.startswith("# ") and ":" in line and not line.startswith(
                      ("# gains", "# columns", "# end", "# mjxbot")))
    assert session._reusable(logs / "tuned" / "map1-s0-r0.log", notes,
                             {**gains.resolve("seed").gains, "p": 0.05})
    assert not session._reusable(changed, notes, {**gains.resolve("seed").gains, "p": 0.05})


def test_mobilesim_reports_retried_and_failed_runs_and_reuses_complete_logs(
        fakes, tmp_path, capsys):
    """Three runs: one crashes once (retried), one never starts (twice): the comparison
    rests on 2 of 3, enough; the same command again reruns only the failed one."""
    fakes({"logs/map1-s0": ["crash"], "logs/map1-s1": ["exit", "exit"]})
    logs, out = tmp_path / "logs", tmp_path / "ms.json"
    command = ["mobilesim", "--maps", "map1", "--starts", "3", "--repeats", "1",
               "--seconds", "3", "--robots", "1", "--logs", str(logs), "--json", str(out)]
    assert cli.main(command) == 0
    captured = capsys.readouterr()
    assert "run map1-s0-r0 was retried on another port after: MobileSim exited" in captured.err
    assert "run map1-s1-r0 failed: failed 2 times" in captured.err
    assert "    MobileSim: MobileSim: error: could not load the map" in captured.err
    assert "the comparison rests on 2 of 3 run(s)" in captured.out
    record = json.loads(out.read_text())
    assert record["rests_on"]["runs"]["map1"] == {"runs": 2, "planned": 3, "needed": 2,
                                                 "enough": True}
    assert [r["attempts"] for r in record["runs"]] == [2, 2, 1]
    assert record["runs"][1]["error"] and record["runs"][1]["last_lines"]
    assert record["maps"]["map1"]["runs"] == 2 and record["maps"]["map1"]["rows"]

    # The same command again: the two complete logs are reused, the failed run (its
    # starts counted on from the first command's two) fails again.
    fakes({"logs/map1-s1": ["exit", "exit", "exit", "exit"]})
    assert cli.main(command) == 0
    captured = capsys.readouterr()
    assert "reused 2 complete log(s)" in captured.out
    assert "run map1-s1-r0 failed" in captured.err
    (logs / "map1-s2-r0.log").unlink()  # and its rerun fails too: 1 of 3, refused
    fakes({"logs/map1-s1": ["exit"] * 6, "logs/map1-s2": ["ok", "exit", "exit"]})
    assert cli.main(command) == 1
    captured = capsys.readouterr()
    assert "the comparison rests on 1 of 3 run(s); too few for a verdict on map1: 1 of 3 " \
           "runs finished, 2 needed" in captured.out
    assert json.loads(out.read_text())["maps"]["map1"]["rows"] == []


def _real_toolchain_or_skip() -> tools.Toolchain:
    try:
        return tools.find()
    except InputError as err:
        if os.environ.get("MJXBOT_REQUIRE_MOBILESIM") == "1":
            pytest.fail(f"MJXBOT_REQUIRE_MOBILESIM=1 but {err}")
        pytest.skip(f"no MobileSim here ({name_flags(str(err))})")


def _simulator_on_port(port: str) -> int | None:
    """The pid of the MobileSim process started with ``-p port``, if any."""
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            args = (entry / "cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        if args and args[0].endswith((b"MobileSim", b"AMRISim")) and b"-p" in args and \
                args[args.index(b"-p") + 1:args.index(b"-p") + 2] == [port.encode()]:
            return int(entry.name)
    return None


@pytest.mark.slow
def test_a_mobilesim_killed_mid_run_is_retried_and_the_verdict_stays_honest(tmp_path):
    """Two real 6 s runs; the test kills one run's MobileSim once its controller has
    logged 20 cycles. That run is retried on another port and completes; the check rests
    on both runs and says the one was retried."""
    toolchain = _real_toolchain_or_skip()
    logs, out = tmp_path / "logs", tmp_path / "ms.json"
    proc = subprocess.Popen(
        [sys.executable, "-m", "mjxbot.cli", "mobilesim", "--maps", "map1", "--starts", "1",
         "--repeats", "2", "--seconds", "6", "--robots", "1", "--aria", str(toolchain.aria),
         "--mobilesim", str(toolchain.mobilesim), "--logs", str(logs), "--json", str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    victim = logs / "map1-s0-r1.log"
    killed = None
    deadline = time.time() + 400
    while killed is None and proc.poll() is None and time.time() < deadline:
        time.sleep(0.2)
        if victim.exists() and sum(line[:1].isdigit()
                                   for line in victim.read_text().splitlines()) >= 20:
            port = runner.READY.search(victim.with_suffix(".mobilesim.txt").read_text())
            killed = _simulator_on_port(port.group(1))
            os.kill(killed, signal.SIGKILL)
    stdout, stderr = proc.communicate(timeout=300)
    assert killed is not None, stderr
    assert proc.returncode == 0, stderr
    assert "run map1-s0-r1 was retried on another port after: " in stderr
    record = json.loads(out.read_text())
    first, second = record["runs"]
    assert first["attempts"] == 1 and first["error"] is None
    assert second["attempts"] == 2 and second["error"] is None
    assert "MobileSim exited with code -9" in second["failed_attempts"][0] or \
        "client exited" in second["failed_attempts"][0]
    assert second["cycles"] == 60 and np.isfinite(second["metrics"]["follow_fraction"])
    assert record["rests_on"]["runs"]["map1"]["runs"] == 2
    assert "the comparison rests on 2 of 2 run(s)" in stdout
    tried = (logs / "failed" / "map1-s0-r1.try1.log").read_text()
    assert "# end" not in tried and sum(line[:1].isdigit() for line in tried.splitlines()) >= 20
