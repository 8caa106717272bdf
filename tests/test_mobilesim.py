"""MobileSim in the loop: logs from real runs, MobileSim's sonar, the toolchain, a live run.

The data under ``tests/data/mobilesim`` came from the real MobileSim 0.9.8 and ARIA
(AriaCoda), through ``mjxbot mobilesim``:

- ``map1-seed-30s.log``: one 30 s run of the report's controller with the seed gains on
  map1 from its first start (``--maps map1 --starts 1 --repeats 1 --seconds 30``);
- ``map*-probe.log``: the robot placed at 60 free poses per map and the 24 ranges MobileSim
  returned there (``--probe 60``).

The live test needs ARIA, MobileSim, Xvfb and g++ (``.ci/run`` builds them from the shared
sources when it can and then sets ``MJXBOT_REQUIRE_MOBILESIM=1``, which turns the skip
into a failure).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from interrupts import MJXBOT_WITH_CTRL_C

from mjxbot import controllers, gains, maps, sim
from mjxbot.cli import tables
from mjxbot.cli.flags import name_flags
from mjxbot.errors import InputError, SettingError
from mjxbot.mobilesim import compare, probe, runlog, session, tools
from mjxbot.robot import models
from mjxbot.sim import evaluate

PEOPLEBOT = models.builtin(models.DEFAULT)

DATA = Path(__file__).parent / "data" / "mobilesim"
SHORT_LOG = DATA / "map1-seed-30s.log"


def test_a_real_log_parses_with_its_header_and_every_cycle():
    log = runlog.load(SHORT_LOG)
    assert log.complete and log.cycles == 300
    assert log.gains == controllers.SEED_GAINS
    assert log.header["map"] == "map1" and log.header["start"].startswith("5000 2000")
    np.testing.assert_array_equal(log.columns["cycle"], np.arange(300))
    pose = log.true_pose()
    assert np.ptp(pose[:, 0]) > 1000  # the robot drove more than a metre
    assert (np.abs(pose[:, 2]) <= 180).all()
    assert log.sonar_mm.shape == (300, 24) and log.sonar_mm.max() <= 5000


def test_metrics_of_a_real_log_are_the_ones_its_cycles_give():
    """The scored metrics against the same definitions computed here from the columns."""
    log = runlog.load(SHORT_LOG)
    scores = runlog.score(log, maps.load_map("map1"), PEOPLEBOT)
    c = log.columns
    mode = np.concatenate([[controllers.WANDER], c["state"][:-1]])
    side = np.where(mode == controllers.FOLLOW_WALL_LEFT, c["left"],
                    np.where(mode == controllers.FOLLOW_WALL_RIGHT, c["right"], np.inf))
    followed = side < 1000
    assert followed.sum() > 50
    error = side[followed] - 500.0
    assert float(scores["rmse_mm"]) == pytest.approx(np.sqrt(np.mean(error**2)), rel=1e-5)
    assert float(scores["follow_fraction"]) == pytest.approx(followed.mean(), abs=1e-6)
    assert float(scores["simulated_s"]) == pytest.approx(30.0)
    for name in ("settled_rmse_mm", "seed_rmse_mm", "true_rmse_mm", "min_clearance_mm"):
        assert np.isfinite(scores[name]), name
    assert not scores["stuck"] and float(scores["stalled_fraction"]) == 0.0
    # the true-pose metric measures something else than the sonar one, but not much else
    assert abs(float(scores["true_rmse_mm"]) - float(scores["rmse_mm"])) < 25


def test_cut_short_and_broken_logs(tmp_path):
    lines = SHORT_LOG.read_text().splitlines()
    cut = tmp_path / "cut.log"
    cut.write_text("\n".join(line for line in lines[:120] if not line.startswith("# end")))
    log = runlog.load(cut)
    assert not log.complete and 0 < log.cycles < 120
    broken = tmp_path / "broken.log"
    body = [n for n, line in enumerate(lines) if not line.startswith("#")]
    lines[body[5]] = lines[body[5]] + " 7"
    broken.write_text("\n".join(lines))
    with pytest.raises(InputError) as info:
        runlog.load(broken)
    assert str(info.value).startswith(f"{broken}:{body[5] + 1}: ")
    other = tmp_path / "other.log"
    other.write_text("cycle t_ms\n0 0\n")
    with pytest.raises(InputError, match=f"{other}:1: "):
        runlog.load(other)


@pytest.mark.parametrize("name", ["map1", "map2", "map3"])
def test_mjxbot_sonar_reads_what_mobilesim_read_at_the_same_poses(name):
    result = probe.agreement([maps.load_map(name)], [probe.load(DATA / f"{name}-probe.log")],
                             PEOPLEBOT)
    print(probe.describe(name, result, DATA / f"{name}-probe.log"))
    assert result["rays"] == 60 * 24 and result["echoes"] > 600
    assert result["within_1_mm"] >= 0.99


def test_missing_tools_are_named_in_one_line(tmp_path):
    with pytest.raises(SettingError, match=r"no ARIA there") as refused:
        tools.find(aria=str(tmp_path), environ={})
    assert refused.value.field == "aria"  # the command line names its flag
    with pytest.raises(InputError, match=r"ARIA not found .*set ARIA"):
        tools.find_aria(None, {"ARIA": str(tmp_path)})
    with pytest.raises(InputError, match=r"MobileSim not found .*set MOBILESIM"):
        tools.find_mobilesim(None, {"MOBILESIM": str(tmp_path), "PATH": ""})
    # a wrong --aria is named whatever else this machine lacks (Xvfb, g++, MobileSim)
    done = subprocess.run([sys.executable, "-m", "mjxbot.cli", "mobilesim", "--maps", "map1",
                           "--seconds", "1", "--aria", str(tmp_path / "none")],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "--aria" in lines[0] and "Traceback" not in done.stderr


def _fake_tools(folder: Path) -> dict[str, str]:
    """An environment where ARIA, MobileSim, g++ and Xvfb look installed (empty stand-ins)."""
    aria, bin_dir = folder / "aria", folder / "bin"
    for path in (aria / "include" / "Aria.h", aria / "lib" / "libAria.so",
                 folder / "ms" / "PioneerRobotModels.world.inc"):
        path.parent.mkdir(parents=True, exist_ok=True)
        path.touch()
    bin_dir.mkdir()
    for exe in (folder / "ms" / "MobileSim", bin_dir / "g++", bin_dir / "Xvfb"):
        exe.write_text("#!/bin/sh\n")
        exe.chmod(0o755)
    return {"ARIA": str(aria), "MOBILESIM": str(folder / "ms"), "PATH": str(bin_dir)}


@pytest.mark.parametrize("missing", ["ARIA", "MobileSim", "g++", "Xvfb"])
def test_each_missing_tool_is_the_one_named(tmp_path, missing):
    environ = _fake_tools(tmp_path)
    found = tools.find(environ=environ)
    assert found.gxx.name == "g++" and found.mobilesim_dir == tmp_path / "ms"
    if missing in ("ARIA", "MobileSim"):
        del environ[missing.upper()]
    else:
        (tmp_path / "bin" / missing).unlink()
    with pytest.raises(InputError) as info:
        tools.find(environ=environ)
    message = str(info.value)
    assert message.startswith(f"{missing} not found") and "\n" not in message
    assert tools.hidden({tools.HIDE: "1"}) and not tools.hidden(environ)


def test_hidden_tools_are_looked_for_nowhere(tmp_path):
    environ = {**_fake_tools(tmp_path), tools.HIDE: "1"}
    with pytest.raises(InputError, match=r"ARIA not found \(looked in nowhere"):
        tools.find(environ=environ)
    assert tools.which("g++", environ) is None
    given = tools.find_aria(environ["ARIA"], environ)  # what is given is still taken
    assert given == Path(environ["ARIA"]).resolve()
    with pytest.raises(InputError, match="MobileSim not found"):
        tools.find_mobilesim(None, environ)


class _Built(Exception):
    """Raised by `_RecordingEvaluator.run` with the engine the prediction was built with."""


class _RecordingEvaluator(evaluate.Evaluator):
    def run(self, *args, **kwargs):
        raise _Built(self.engine_name)


@pytest.mark.parametrize("engine", ["mjx", "mujoco"])
def test_the_prediction_runs_on_the_engine_asked_for(monkeypatch, engine):
    m = maps.load_map("map1")
    plan = session.Plan(robot=PEOPLEBOT, maps=[m], starts=[np.array(m.starts[:1], np.float64)],
                        repeats=1,
                        seconds=1.0, chosen=gains.resolve("seed"), gains_label="seed")
    monkeypatch.setattr(session.evaluate, "Evaluator", _RecordingEvaluator)
    with pytest.raises(_Built) as built:
        session.predict(plan, sim.SimConfig(start_mode="map"), 1, 0, engine=engine)
    assert str(built.value) == engine


def _toolchain_or_skip() -> tools.Toolchain:
    try:
        return tools.find()
    except InputError as err:
        if os.environ.get("MJXBOT_REQUIRE_MOBILESIM") == "1":
            pytest.fail(f"MJXBOT_REQUIRE_MOBILESIM=1 but {err}")
        pytest.skip(f"no MobileSim here ({name_flags(str(err))})")


def _children(pid: int) -> set[int]:
    """Every living descendant of ``pid`` (from /proc)."""
    parents = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            parents[int(entry.name)] = int(fields[1])
    found, frontier = set(), {pid}
    while frontier:
        frontier = {p for p, parent in parents.items() if parent in frontier} - found
        found |= frontier
    return found


def _alive(pids: set[int]) -> set[int]:
    alive = set()
    for pid in pids:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state != "Z":
            alive.add(pid)
    return alive


@pytest.mark.slow
def test_a_live_30_s_run_logs_every_cycle_and_leaves_no_process(tmp_path):
    toolchain = _toolchain_or_skip()
    out = tmp_path / "ms.json"
    args = [sys.executable, "-m", "mjxbot.cli", "mobilesim", "--maps", "map1", "--starts",
            "1", "--repeats", "1", "--seconds", "30", "--robots", "4", "--aria",
            str(toolchain.aria), "--mobilesim", str(toolchain.mobilesim), "--logs",
            str(tmp_path / "logs"), "--json", str(out)]
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    seen: set[int] = set()
    while proc.poll() is None:
        seen |= _children(proc.pid)
        time.sleep(0.5)
    stdout, stderr = proc.communicate()
    assert proc.returncode == 0, stderr
    assert "MobileSim" in stdout and "mjxbot" in stdout
    run = json.loads(out.read_text())["runs"][0]
    assert run["error"] is None and 295 <= run["cycles"] <= 300
    log = runlog.load(run["log"])
    assert np.ptp(log.true_pose()[:, 0]) > 500  # MobileSim moved the robot
    for name in ("rmse_mm", "follow_fraction", "true_rmse_mm"):
        assert np.isfinite(run["metrics"][name]), name
    assert len(seen) >= 3  # Xvfb, MobileSim and the controller at least
    assert not _alive(seen)


def test_ctrl_c_stops_every_process_it_started(tmp_path):
    toolchain = _toolchain_or_skip()
    logs = tmp_path / "logs"
    args = [*MJXBOT_WITH_CTRL_C, "mobilesim", "--maps", "map1,map2",
            "--starts", "1", "--repeats", "1", "--seconds", "120", "--aria",
            str(toolchain.aria), "--mobilesim", str(toolchain.mobilesim), "--logs", str(logs)]
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    seen: set[int] = set()
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None:
        seen |= _children(proc.pid)
        logged = sum(1 for p in logs.glob("*.log")
                     for line in p.read_text().splitlines() if line[:1].isdigit())
        if logged > 40:  # both runs under way
            break
        time.sleep(0.5)
    assert proc.poll() is None, proc.communicate()
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr
    assert len(seen) >= 4 and not _alive(seen)


def _per_run(n: int, rmse: float, stuck: np.ndarray) -> dict:
    """Metrics of ``n`` runs as `runlog.score` gives them, stuck ones ruined."""
    rng = np.random.default_rng(n)
    out = {name: rng.normal(1.0, 0.01, n) for name, _ in compare.COMPARED
           if not name.startswith("time_")}
    out["rmse_mm"] = np.where(stuck, 900.0, rng.normal(rmse, 2.0, n))
    out["stuck"] = stuck.astype(float)
    out["time_in_state_s"] = np.ones((n, len(controllers.STATE_NAMES)))
    return out


def test_comparison_leaves_stuck_runs_out_of_the_means_and_tests_their_count():
    ms = _per_run(6, 60.0, np.array([0, 0, 0, 0, 0, 1], bool))
    close = _per_run(48, 63.0, np.arange(48) % 24 == 0)  # 2 of 48 stuck
    far = _per_run(48, 75.0, np.zeros(48, bool))
    rows = {r["metric"]: r for r in compare.compare(ms, close)}
    # the stuck run's 900 mm is not in MobileSim's mean, the stuck robots' not in mjxbot's
    assert rows["rmse_mm"]["mobilesim"]["mean"] == pytest.approx(60.0, abs=3)
    assert rows["rmse_mm"]["mjxbot"]["n"] == 46 and not rows["rmse_mm"]["flagged"]
    assert not rows["stuck"]["flagged"]  # 1 of 6 at a 4 % rate: likely enough
    assert {r["metric"]: r for r in compare.compare(ms, far)}["rmse_mm"]["flagged"]
    many = _per_run(6, 60.0, np.array([1, 1, 1, 1, 0, 0], bool))
    assert {r["metric"]: r for r in compare.compare(many, close)}["stuck"]["flagged"]


def test_a_mean_that_a_few_robots_carry_is_not_flagged_against_zero():
    ms = _per_run(6, 60.0, np.zeros(6, bool))
    ms["time_in_state_s"][:, -1] = 0.0  # no MobileSim run recovered
    mj = _per_run(96, 60.0, np.zeros(96, bool))
    mj["time_in_state_s"][:, -1] = 0.0
    mj["time_in_state_s"][0, -1] = 40.0  # one robot of 96 did, for 40 s
    recover = f"time_{controllers.STATE_NAMES[-1]}_s"
    row = {r["metric"]: r for r in compare.compare(ms, mj)}[recover]
    assert row["tolerance"] > row["difference"] > 0 and not row["flagged"]
    mj["time_in_state_s"][:48, -1] = 40.0  # half of them did: that is a difference
    assert {r["metric"]: r for r in compare.compare(ms, mj)}[recover]["flagged"]


def test_comparison_where_every_run_got_stuck_is_over_all_runs():
    ms = _per_run(6, 60.0, np.ones(6, bool))
    mj = _per_run(48, 63.0, np.arange(48) % 2 == 0)
    rows = {r["metric"]: r for r in compare.compare(ms, mj)}
    assert rows["rmse_mm"]["over"] == "all"
    assert rows["rmse_mm"]["mobilesim"]["n"] == 6 and rows["rmse_mm"]["mjxbot"]["n"] == 48
    assert rows["rmse_mm"]["mobilesim"]["mean"] == pytest.approx(900.0)
    assert rows["stuck"]["flagged"]  # 6 of 6 at a 50 % rate: unlikely
    assert "means over every run" in tables.mobilesim_table("m", list(rows.values()), 6, 48)


def test_paired_ratios_of_chosen_over_baseline_runs_and_robots():
    from mjxbot.mobilesim import session

    plan = session.Plan(robot=PEOPLEBOT, maps=[maps.load_map("map1")],
                        starts=[np.zeros((3, 3))], repeats=2,
                        seconds=10.0, chosen=None, gains_label="x")
    runs = plan.runs()
    rng = np.random.default_rng(0)

    def run_scores(scale):
        return [{"rmse_mm": np.float64(scale * (60.0 + 5.0 * run.start_index)
                                       + rng.normal(0, 0.5)),
                 "follow_fraction": np.float64(0.8), "stuck": np.bool_(False),
                 "failure": np.int32(0)} for run in runs]

    baseline, chosen = run_scores(1.0), run_scores(0.5)
    chosen[1] = None  # a failed run drops its pair
    robots = {"rmse_mm": np.stack([rng.normal(60, 10, (1, 64)), rng.normal(30, 5, (1, 64))]),
              "stuck": np.zeros((2, 1, 64), bool), "failure": np.zeros((2, 1, 64), int)}
    out = session.paired_ratios(plan, runs, baseline, chosen, robots)["map1"]
    assert out["runs"] == 5 and out["robots"] == 64
    never_stuck = out["mobilesim"]["ratios"]["rmse_mm"]["moving_mean"]
    assert never_stuck.n == 5 and never_stuck.low < 0.5 < never_stuck.high
    assert never_stuck.high - never_stuck.low < 0.05
    # No run got stuck, yet five runs leave a stuck one possible: the means' interval is
    # wider, a stuck run's values taken from mjxbot's worst robot (none got stuck).
    ms = out["mobilesim"]["ratios"]["rmse_mm"]["mean"]
    assert ms.n == 5 and ms.low < never_stuck.low and ms.high > never_stuck.high
    assert out["mobilesim"]["chosen"]["stuck_rate"].n == 5
    mj = out["mjxbot"]["ratios"]["rmse_mm"]["mean"]
    assert mj.low < mj.estimate < mj.high
    text = tables.paired_ratio_table({"map1": out}, "g.json", "seed")
    assert "map1 MobileSim (5 pairs)" in text and "map1 mjxbot (64 robots)" in text


def test_eval_prints_each_mean_with_its_interval(capsys):
    from mjxbot import cli

    assert cli.main(["eval", "--maps", "map2", "--robots", "4", "--seconds", "5"]) == 0
    out = capsys.readouterr().out
    assert "mean [95 %]" in out and "never-stuck" in out
    assert "stuck" in out and " of 4 (" in out
