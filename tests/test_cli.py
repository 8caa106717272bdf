"""The command line as a user meets it: outputs, files, and one-line errors."""

import json
import os
import re
import subprocess
import sys
from importlib import metadata

import numpy as np
import pytest

from mjxbot import cli, runtime


def mjxbot(*args, cwd=None, env=None):
    """Runs ``mjxbot`` in a fresh interpreter, as a user would."""
    return subprocess.run([sys.executable, "-m", "mjxbot.cli", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=300,
                          env=None if env is None else {**os.environ, **env})


def assert_one_line_error(result, *words):
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert "Traceback" not in result.stderr
    for word in words:
        assert word in lines[0], lines[0]


def test_replay_prints_metrics_and_writes_json_and_figure(tmp_path, capsys):
    png, out = tmp_path / "map2.png", tmp_path / "map2.json"
    code = cli.main(["replay", "--map", "map2", "--seconds", "30", "--seed", "2",
                     "--plot", str(png), "--json", str(out)])
    assert code == 0
    printed = capsys.readouterr().out
    assert "rmse_mm" in printed and "follow_fraction" in printed
    record = json.loads(out.read_text())
    assert record["map"] == "map2" and record["seconds"] == 30
    assert record["metrics"]["simulated_s"] == pytest.approx(30.0)
    for name in ("rmse_mm", "settled_rmse_mm", "seed_rmse_mm", "true_rmse_mm",
                 "follow_fraction", "collisions", "min_clearance_mm"):
        assert name in record["metrics"]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000


def test_eval_prints_a_row_per_map_and_writes_json(tmp_path, capsys):
    out = tmp_path / "eval.json"
    code = cli.main(["eval", "--maps", "map1,map3", "--robots", "3", "--seconds", "5",
                     "--json", str(out)])
    assert code == 0
    rows = capsys.readouterr().out.splitlines()
    assert any(r.startswith("map1 ") for r in rows) and any(r.startswith("map3 ")
                                                            for r in rows)
    record = json.loads(out.read_text())
    assert set(record["maps"]) == {"map1", "map3"}
    for summary in record["maps"].values():
        assert summary["robots"] == 3
        for name in ("rmse_mm", "seed_rmse_mm", "follow_fraction", "collisions"):
            assert {"mean", "std", "n"} <= set(summary[name])
    assert len(record["per_robot"]["map3"]["rmse_mm"]) == 3
    assert np.isfinite(record["per_robot"]["map1"]["min_clearance_mm"]).all()


def test_eval_is_deterministic(tmp_path):
    runs = []
    for name in ("a.json", "b.json"):
        path = tmp_path / name
        assert cli.main(["eval", "--maps", "map1,map3", "--robots", "3", "--seconds", "5",
                         "--seed", "9", "--json", str(path)]) == 0
        runs.append(json.loads(path.read_text())["per_robot"])
    assert runs[0] == runs[1]


@pytest.mark.parametrize("args, words", [
    (["eval", "--robots", "zero"], ["--robots", "not a whole number"]),
    (["eval", "--robots", "0"], ["--robots", "at least 1"]),
    (["replay"], ["--map"]),
    (["replay", "--map", "map1", "--seconds", "-5"], ["--seconds"]),
    (["tune-everything"], ["invalid choice"]),
])
def test_bad_arguments_give_one_line_and_exit_2(args, words):
    assert_one_line_error(mjxbot(*args), *words)


def test_malformed_maps_name_file_and_line(tmp_path):
    bad = tmp_path / "bad.mjxmap"
    bad.write_text("mjxbot-map 1\nname: bad\nstart: 500 500 0\nwall: 0 0 4000\n")
    assert_one_line_error(mjxbot("replay", "--map", str(bad)), f"{bad}:4:", "wall needs 4")
    aria = tmp_path / "lab.map"
    aria.write_text("2D-Map\nLINES\n0 0 4000 0\n0 0 0 x\n")
    assert_one_line_error(mjxbot("eval", "--maps", str(aria)), f"{aria}:4:",
                          "not a number")
    assert_one_line_error(mjxbot("replay", "--map", "map9"), "map9", "map1, map2, map3")


def test_other_bad_inputs_give_one_line(tmp_path):
    assert_one_line_error(mjxbot("replay", "--map", "map1", "--start", "7"), "--start 7")
    assert_one_line_error(mjxbot("replay", "--map", "map1", "--seconds", "0.05"),
                          "multiple of the 0.1 s control period")
    assert_one_line_error(mjxbot("eval", "--contact-slots", "0"), "--contact-slots",
                          "at least 1")
    assert_one_line_error(mjxbot("eval", "--gains", str(tmp_path / "none.json")),
                          "no such gains file")


def test_every_subcommand_has_help_with_an_example():
    top = mjxbot("--help").stdout
    listed = re.findall(r"^    ([a-z]+)\b", top.split("COMMAND\n", 2)[-1], re.M)
    assert {"replay", "eval", "tune", "export", "bench", "maps", "mobilesim"} <= set(listed)
    for command in listed:
        result = mjxbot(command, "--help")
        assert result.returncode == 0
        assert re.search(r"^examples?:\n  mjxbot " + command, result.stdout, re.M), command


def test_maps_lists_the_built_in_maps():
    result = mjxbot("maps")
    assert result.returncode == 0
    for name in ("map1", "map2", "map3"):
        assert f"{name}: " in result.stdout


def test_float64_jax_is_refused_in_one_line():
    result = mjxbot("eval", "--maps", "map1", "--robots", "2", "--seconds", "1",
                    env={"JAX_ENABLE_X64": "1"})
    assert_one_line_error(result, "JAX_ENABLE_X64", "float32")


def test_the_commands_turn_off_xla_cpu_library_fusions_unless_the_user_chose():
    off = runtime.CPU_LIBRARY_FUSIONS_OFF
    env: dict[str, str] = {}
    assert runtime.apply_xla_options(env, "0.10.2") and env["XLA_FLAGS"] == off
    env = {"XLA_FLAGS": "--xla_dump_to=/tmp/hlo"}
    assert runtime.apply_xla_options(env, "0.10.2")
    assert env["XLA_FLAGS"] == f"--xla_dump_to=/tmp/hlo {off}"
    own = "--xla_cpu_experimental_ynn_fusion_type=LIBRARY_FUSION_TYPE_REDUCE"
    env = {"XLA_FLAGS": own}
    assert not runtime.apply_xla_options(env, "0.10.2") and env["XLA_FLAGS"] == own
    for unchecked in ("0.10.1", "0.11.2", "1.0.0rc1"):
        env = {}
        assert not runtime.apply_xla_options(env, unchecked) and "XLA_FLAGS" not in env


def test_the_installed_xla_knows_the_option_the_commands_give_it():
    # An XLA that does not know an option in XLA_FLAGS aborts the process.
    installed = metadata.version("jaxlib")
    if installed not in runtime.CHECKED_JAXLIB:
        pytest.skip(f"jaxlib {installed} is not given the option (checked: "
                    f"{', '.join(runtime.CHECKED_JAXLIB)})")
    done = subprocess.run(
        [sys.executable, "-c", "import jax.numpy as jnp; print(float(jnp.ones(3).sum()))"],
        capture_output=True, text=True, timeout=120,
        env={**os.environ, "XLA_FLAGS": runtime.CPU_LIBRARY_FUSIONS_OFF})
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "3.0"


def test_the_compilation_cache_folder_follows_the_flag_then_the_environment(tmp_path):
    home = {"HOME": str(tmp_path)}
    assert runtime.compilation_cache_dir(home) == tmp_path / ".cache" / "mjxbot" / "jax"
    assert runtime.compilation_cache_dir({**home, "XDG_CACHE_HOME": "/c"}) == \
        runtime.Path("/c/mjxbot/jax")
    assert runtime.compilation_cache_dir({**home, "JAX_COMPILATION_CACHE_DIR": "/j",
                                          "MJXBOT_CACHE_DIR": "/m"}) == runtime.Path("/m")
    assert runtime.compilation_cache_dir({**home, "MJXBOT_CACHE_DIR": "off"}) is None
    assert runtime.compilation_cache_dir(home, "OFF") is None
    assert runtime.compilation_cache_dir({"MJXBOT_CACHE_DIR": "/m"}, "/g") == \
        runtime.Path("/g")


def test_commands_keep_their_compiled_programs_and_never_fail_on_the_cache(tmp_path):
    cache = tmp_path / "cache"
    first = mjxbot("--cache", str(cache), "replay", "--map", "map1", "--seconds", "0.5")
    assert first.returncode == 0, first.stderr
    assert any(cache.iterdir())  # the replay's programs, for the next run
    blocked = tmp_path / "file"
    blocked.write_text("not a folder")
    result = mjxbot("--cache", str(blocked / "cache"), "replay", "--map", "map1",
                    "--seconds", "0.5")
    assert result.returncode == 0, result.stderr
    warning = [line for line in result.stderr.splitlines() if "warning" in line]
    assert len(warning) == 1 and "cannot be written" in warning[0]
