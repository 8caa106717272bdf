"""Several processes under jax.distributed run one batch and agree with a single process."""

import json
import os
import socket
import subprocess
import sys

import jax
import pytest

from mjxbot import runtime
from mjxbot.errors import InputError

EVAL = ["eval", "--maps", "map1,map2", "--robots", "3", "--seconds", "2", "--seed", "4"]


def eval_process(out, env=None):
    # Each rank compiles for itself (not from the session's cache, tests/conftest.py): a
    # rank that found its programs compiled would wait on the other past Gloo's deadline.
    environ = {k: v for k, v in os.environ.items() if k != "JAX_COMPILATION_CACHE_DIR"}
    return subprocess.Popen([sys.executable, "-m", "mjxbot.cli", *EVAL, "--json", str(out)],
                            env={**environ, "JAX_PLATFORMS": "cpu", **(env or {})},
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("localhost", 0))
        return s.getsockname()[1]


@pytest.mark.slow
def test_two_processes_split_the_batch_and_both_get_the_single_process_results(tmp_path):
    port = free_port()
    cluster = {"MJXBOT_COORDINATOR": f"localhost:{port}", "MJXBOT_NUM_PROCESSES": "2"}
    procs = [eval_process(tmp_path / f"rank{i}.json", {**cluster, "MJXBOT_PROCESS_ID": str(i)})
             for i in range(2)]
    single = eval_process(tmp_path / "single.json")
    for proc in [*procs, single]:
        _, err = proc.communicate(timeout=400)
        assert proc.returncode == 0, err
    results = [json.loads((tmp_path / f"{name}.json").read_text())
               for name in ("rank0", "rank1", "single")]
    for r in results[:2]:
        assert r["per_robot"] == results[2]["per_robot"]
        assert r["maps"] == results[2]["maps"]
    assert sorted(results[2]["per_robot"]) == ["map1", "map2"]
    assert len(results[2]["per_robot"]["map2"]["rmse_mm"]) == 3


def test_a_half_named_cluster_is_refused():
    with pytest.raises(InputError, match="MJXBOT_PROCESS_ID"):
        runtime.start_distributed({"MJXBOT_COORDINATOR": "h:1", "MJXBOT_NUM_PROCESSES": "2"})
    with pytest.raises(InputError, match=r"outside 0\.\.1"):
        runtime.start_distributed({"MJXBOT_COORDINATOR": "h:1", "MJXBOT_NUM_PROCESSES": "2",
                                    "MJXBOT_PROCESS_ID": "2"})
    runtime.start_distributed({})  # no cluster named: nothing to join
    assert jax.process_count() == 1
