"""AMRISim as the verification simulator: finding it, its command line, and a live run
(skipped where AMRISim is not built: scripts/build_amrisim.sh DIR ARIA_DIR)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mjxbot import controllers, maps, sim, units
from mjxbot.errors import InputError
from mjxbot.mobilesim import runlog, runner, tools
from mjxbot.sim import replay

CYCLES = 18  # 1.8 s: under 0.5 m from the start, so no random turn yet


def _fake_simulator(folder: Path, name: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    exe = folder / name
    exe.write_text("#!/bin/sh\n")
    exe.chmod(0o755)
    (folder / "PioneerRobotModels.world.inc").write_text("")
    return exe


def test_amrisim_is_found_through_its_variable_and_told_by_its_name(tmp_path):
    exe = _fake_simulator(tmp_path / "amrisim", "AMRISim")
    env = {"AMRISIM": str(exe.parent), "PATH": ""}
    assert tools.find_mobilesim(None, env) == exe.resolve()
    assert tools.detect_simulator(exe) == "amrisim"
    assert tools.detect_simulator(tmp_path / "MobileSim") == "mobilesim"
    # Asked for MobileSim only, an AMRISim does not do.
    with pytest.raises(InputError, match=r"MobileSim not found .*set MOBILESIM"):
        tools.find_mobilesim(None, env, "mobilesim")
    # Given as a folder, the executable inside it is taken.
    assert tools.find_mobilesim(str(exe.parent), {}, "amrisim") == exe.resolve()


def test_the_two_simulators_get_their_own_command_lines(tmp_path):
    common = {"aria": tmp_path, "xvfb": Path("Xvfb"), "gxx": Path("g++")}
    amrisim = tools.Toolchain(mobilesim=tmp_path / "AMRISim", simulator="amrisim", **common)
    mobilesim = tools.Toolchain(mobilesim=tmp_path / "MobileSim", **common)
    a = amrisim.simulator_args(Path("m.map"), 8101)
    m = mobilesim.simulator_args(Path("m.map"), 8101)
    assert "--noninteractive" in a and "peoplebot-sh:robot" in a
    assert "--noninteractive" not in m and m[m.index("-r") + 1] == "peoplebot-sh"
    assert a[a.index("-p") + 1] == "8101" and a[a.index("-m") + 1] == "m.map"
    assert amrisim.simulator_env() == {"AMRISIM": str(tmp_path)}
    assert mobilesim.simulator_env() == {"MOBILESIM": str(tmp_path)}
    # Both say when their port is open, each in its own words.
    said = {"Ready for a client to connect on TCP port 8101.": 8101,
            'robot: Pioneer port opened. Listening on TCP port 8105... [5]': 8105}
    for text, port in said.items():
        assert int(runner.READY.search(text).group(1)) == port


def _amrisim_or_skip() -> tools.Toolchain:
    """AMRISim and ARIA where $AMRISIM and $ARIA (or /usr/local) say."""
    try:
        return tools.find(simulator="amrisim")
    except InputError as err:
        if os.environ.get("MJXBOT_REQUIRE_AMRISIM") == "1":
            pytest.fail(f"MJXBOT_REQUIRE_AMRISIM=1 but {err}")
        pytest.skip(f"no AMRISim here ({err})")


@pytest.mark.slow
def test_a_live_amrisim_run_completes_and_is_scored(tmp_path):
    toolchain = _amrisim_or_skip()
    out = tmp_path / "amrisim.json"
    done = subprocess.run(
        [sys.executable, "-m", "mjxbot.cli", "mobilesim", "--simulator", "amrisim",
         "--maps", "map1", "--starts", "1", "--repeats", "1", "--seconds", "10",
         "--robots", "2", "--aria", str(toolchain.aria), "--mobilesim",
         str(toolchain.mobilesim), "--logs", str(tmp_path / "logs"), "--json", str(out)],
        capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "AMRISim" in done.stdout
    result = json.loads(out.read_text())
    assert result["toolchain"]["simulator"] == "amrisim"
    run = result["runs"][0]
    assert run["error"] is None and 95 <= run["cycles"] <= 100
    assert 0.0 <= run["metrics"]["follow_fraction"] <= 1.0
    assert "map1" in result["maps"] and result["maps"]["map1"]["rows"]
    # AMRISim's robot and mjxbot's, from the same start with the same controller, drive
    # the same path until the first random turn (the earliest is 1 s after the start).
    logged = runlog.load(run["log"]).true_pose()[:CYCLES]
    x, y, th = run["start"]
    start = np.array([units.mm_to_m(x), units.mm_to_m(y), units.deg_to_rad(th)], np.float32)
    _, trace = replay.Replay(sim.SimConfig(), maps.load_map("map1"), controllers.SEED_GAINS,
                             0, start, srand=1).run(CYCLES)  # repeat 0's srand(1)
    ours = units.m_to_mm(trace.pose[:, :2])
    assert np.hypot(*(logged[-1, :2] - logged[0, :2])) > 200  # it moved
    assert np.abs(ours - logged[:, :2]).max() < 15.0
    heading = (units.rad_to_deg(trace.pose[:, 2]) - logged[:, 2] + 180.0) % 360.0 - 180.0
    assert np.abs(heading).max() < 2.0
