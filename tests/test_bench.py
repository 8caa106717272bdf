"""The benchmark and multi-device sharding (on CPU devices made by XLA's flag)."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from mjxbot import cli, config, provenance
from mjxbot.errors import InputError
from mjxbot.mobilesim import tools

SHARDED = """
import os
os.environ["XLA_FLAGS"] = "--xla_force_host_platform_device_count=4"
import json, jax, numpy as np
from mjxbot import controllers, maps, sim
from mjxbot.sim import evaluate
ev = evaluate.Evaluator([maps.load_map("map1"), maps.load_map("map3")], sim.SimConfig(), 3,
                        "mjx")
out = ev.run(evaluate.gain_sets_of([controllers.SEED_GAINS]), 3.0, 4)
print(json.dumps({"devices": len(jax.devices()),
                  "used": len(ev.sharding.device_set),
                  "per_robot": {k: np.asarray(v).tolist() for k, v in out.items()}}))
"""


@pytest.mark.slow
def test_batch_is_sharded_over_all_local_devices_with_the_same_results():
    """6 robots padded to 8 over 4 devices: every device works, results unchanged."""
    done = subprocess.run([sys.executable, "-c", SHARDED], capture_output=True, text=True,
                          check=True, env={**os.environ, "JAX_PLATFORMS": "cpu"})
    sharded = json.loads(done.stdout.strip().splitlines()[-1])
    assert sharded["devices"] == 4 and sharded["used"] == 4
    from mjxbot import controllers, maps, sim
    from mjxbot.sim import evaluate

    ev = evaluate.Evaluator([maps.load_map("map1"), maps.load_map("map3")],
                            sim.SimConfig(), 3, "mjx")
    single = ev.run(evaluate.gain_sets_of([controllers.SEED_GAINS]), 3.0, 4)
    assert set(sharded["per_robot"]) == set(single)
    for name, values in single.items():  # every metric of every robot, not only poses
        np.testing.assert_allclose(np.asarray(sharded["per_robot"][name], float),
                                   np.asarray(values, float), rtol=1e-5, atol=1e-5,
                                   equal_nan=True, err_msg=name)


@pytest.mark.slow
def test_bench_reports_throughput_baselines_and_memory(tmp_path, capsys):
    out, png = tmp_path / "bench.json", tmp_path / "bench.png"
    assert cli.main(["bench", "--robots", "1,6", "--seconds", "1", "--repeats", "1",
                     "--engine", "both", "--baseline-seconds", "2", "--json", str(out),
                     "--plot", str(png), "--mobilesim-robots", "0"]) == 0
    record = json.loads(out.read_text())
    assert [(row["engine"], row["robots"]) for row in record["sweep"]] == [
        ("mjx", 1), ("mjx", 6), ("mujoco", 1), ("mujoco", 6)]
    for row in record["sweep"]:
        assert row["compile_s"] > 0 and row["failed_robots"] == 0
        assert row["cycles"] == config.cycles(1.0) and row["run_s"] > 0
        # a robot-cycle is one control period of one robot's simulated time
        assert row["sim_seconds_per_s"] == pytest.approx(
            row["robot_cycles_per_s"] * config.CONTROL_PERIOD_S, rel=0.01)
    # MJX's compiled program reports its memory: more than the robot's state per robot
    assert all(row["bytes_per_robot"] > 1000 for row in record["sweep"]
               if row["engine"] == "mjx")
    names = [row["baseline"] for row in record["baselines"]]
    assert names == ["physics, one robot, one core", "physics, batch, all cores",
                     "full pipeline, one robot (replay)"]
    assert all(row["robot_cycles_per_s"] > 0 for row in record["baselines"])
    assert record["baselines"][1]["robots"] == 6  # the sweep's largest batch
    assert record["device"] == provenance.device_description()  # whatever runs the tests
    assert png.stat().st_size > 10_000
    printed = capsys.readouterr().out
    assert "baselines (same run):" in printed and "robot-cycles/s" in printed


@pytest.mark.slow
def test_bench_measures_mobilesim_where_present(tmp_path, capsys):
    """Where ARIA and MobileSim are found, two robots keep real time and count as about
    20 robot-cycles/s; where they are not, one line says so and the bench still runs."""
    try:
        tools.find()
        present = True
    except InputError as err:
        if os.environ.get("MJXBOT_REQUIRE_MOBILESIM") == "1":
            pytest.fail(f"MJXBOT_REQUIRE_MOBILESIM=1 but {err}")
        present = False
    out = tmp_path / "bench.json"
    assert cli.main(["bench", "--robots", "2", "--engine", "mujoco", "--seconds", "1",
                     "--repeats", "1", "--baseline-seconds", "0", "--mobilesim-robots", "2",
                     "--mobilesim-seconds", "5", "--json", str(out)]) == 0
    record = json.loads(out.read_text())["mobilesim"]
    printed = capsys.readouterr().out
    assert record["measured"] is present
    if present:
        (row,) = record["rows"]
        assert row["real_time"] and row["failed_runs"] == 0 and row["pace_min"] <= 1.01
        assert 15.0 < row["robot_cycles_per_s"] < 21.0
        assert record["real_time_robots"] == 2 and "x MobileSim on the same machine" in printed
    else:
        assert "MobileSim baseline: not measured (ARIA not found" in printed


def test_the_mjx_rollout_keeps_to_the_device():
    """Nothing in MJX's rollout would serialise a GPU: no host callbacks or transfers,
    no dynamic shapes, in the program `advance` compiles."""
    from mjxbot import bench, maps, sim

    chosen, gains, state = bench._batch([maps.load_map("map1")], 4, sim.SimConfig(), "mjx")
    text = sim.advance.lower(*chosen._args(gains), state, 3).as_text()
    assert "stablehlo.while" in text and "tensor<4x" in text  # the loop over the batch
    for host in ("callback", "outfeed", "infeed", "stablehlo.send", "stablehlo.recv"):
        assert host not in text, host
    assert "tensor<?" not in text and "x?x" not in text  # every shape static
