"""A tune killed with SIGKILL in its search, in its final comparison and in its check
in MobileSim (stand-ins, `fake_simulator`), resumed each time with ``--resume``, ends with
the gains, the comparison and the verification of the run that was never killed.

The kills are placed by what the run has saved: a generation in the checkpoint, a
chunk of the final comparison in it, a complete MobileSim log of the check.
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
import pytest

from mjxbot import cli
from mjxbot.mobilesim import tools

# 2 generations on map2, in batches of 12 robots as test_tuning's (one compiled rollout);
# the final comparison stops at its third chunk (the objective ratio's interval then
# first within +-100 %), so it can be killed between chunks.
TUNE = ["tune", "--maps", "map2", "--robots", "2", "--population", "4", "--seconds", "12",
        "--eval-robots", "6", "--eval-seconds", "20", "--eval-time", "1000",
        "--eval-target", "1.0", "--scale", "cpu", "--generations", "2", "--seed", "5",
        "--verify", "--verify-seconds", "3", "--verify-starts", "2", "--verify-repeats", "1"]
# One run of the check is four times slower, so that the check can be killed while it
# runs and the others' logs are complete.
FAULTS = {"seed/map2-s1": ["slow"]}
TIMINGS = ("run_s", "compile_s", "elapsed_s", "created")


def _without_timings(value):
    if isinstance(value, dict):
        return {k: _without_timings(v) for k, v in value.items() if k not in TIMINGS}
    if isinstance(value, list):
        return [_without_timings(v) for v in value]
    return value


def _kill_when(args: list[str], env: dict, ready, what: str) -> None:
    """Starts mjxbot with ``args`` and SIGKILLs it once ``ready()`` holds."""
    proc = subprocess.Popen([sys.executable, "-m", "mjxbot.cli", *args], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 300
    while proc.poll() is None and time.time() < deadline and not ready():
        time.sleep(0.05)
    assert proc.poll() is None, f"it ended before {what}: {proc.communicate()[1][-2000:]}"
    proc.send_signal(signal.SIGKILL)
    proc.wait(30)



def _checkpoint(path: Path) -> dict:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return {}


def _complete_logs(folder: Path) -> int:
    return sum(1 for p in folder.rglob("*.log") if "# end" in p.read_text())


@pytest.mark.slow  # five processes, each compiling (from the cache) and checking
def test_a_tune_killed_anywhere_resumes_to_the_answer_of_one_never_killed(
        tmp_path, monkeypatch):
    monkeypatch.delenv(tools.HIDE, raising=False)
    env = {**os.environ, **fake_simulator.install(tmp_path / "fakes", FAULTS, tick_s=0.05)}
    env.pop(tools.HIDE, None)
    for key, value in env.items():
        monkeypatch.setenv(key, value)
    whole = tmp_path / "whole" / "g.json"
    assert cli.main([*TUNE, "--out", str(whole)]) == 0

    out = tmp_path / "killed" / "g.json"
    checkpoint = out.with_name("g.checkpoint.json")
    logs = out.with_name("g-mobilesim")
    resume = ["tune", "--resume", str(checkpoint)]
    _kill_when([*TUNE, "--out", str(out)], env,
               lambda: _checkpoint(checkpoint).get("completed", 0) >= 1, "a generation")
    assert _checkpoint(checkpoint)["completed"] == 1
    _kill_when(resume, env, lambda: len((_checkpoint(checkpoint).get("comparison") or {})
                                        .get("chunks", [])) >= 1, "a chunk")
    chunks = len(_checkpoint(checkpoint)["comparison"]["chunks"])
    assert 1 <= chunks < 3 and not out.exists()
    _kill_when(resume, env, lambda: out.exists() and _complete_logs(logs) >= 2,
               "two complete MobileSim logs")
    assert 2 <= _complete_logs(logs) < 4
    done = subprocess.run([sys.executable, "-m", "mjxbot.cli", *resume], env=env,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "(from the checkpoint)" in done.stderr  # the comparison was not run again

    expected, got = json.loads(whole.read_text()), json.loads(out.read_text())
    assert got["gains"] == expected["gains"]
    assert _without_timings(got["evaluation"]) == _without_timings(expected["evaluation"])
    assert got["evaluation"]["chunks"] == 3
    check, expected_check = got["verification"], expected["verification"]
    assert check["verified"] is expected_check["verified"] is True
    for key in ("maps", "runs", "rests_on", "failed_runs", "starts"):
        assert check[key] == expected_check[key], key
    assert check["reused_logs"] >= 2 and expected_check["reused_logs"] == 0
    assert len(got["resumed_with"]) == 3
