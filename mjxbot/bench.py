"""Throughput of the full rollout (physics, sonar, FSM, metrics) against the number of
robots, the variants of the physics settings side by side, and the baseline a user would
otherwise write: the same robot and controller stepped one at a time in C MuJoCo.

A robot-step is one MuJoCo step of one robot (``substeps`` of them per 100 ms cycle);
simulated robot-seconds per wall second are the same measure in the robots' own time.
Compilation is timed apart; each measurement is the best of ``repeats`` runs.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np

from mjxbot import controller, evaluate, provenance, sim
from mjxbot.config import PhysicsConfig
from mjxbot.maps import Map

# name -> (what changes, what we expect); each is measured against "default".
VARIANTS = {
    "default": ({}, "-"),
    "iterations=2": ({"iterations": 2}, "slightly faster: solver iterations are cheap at nv=3"),
    "iterations=4": ({"iterations": 4}, "slightly slower"),
    "ls_iterations=8": ({"ls_iterations": 8}, "slightly slower"),
    "solver=CG": ({"solver": "CG"}, "about the same: Newton's 3x3 Hessian is cheap"),
    "integrator=Euler": ({"integrator": "Euler"},
                         "a little faster; the 10 ms drive servo rings at a 20 ms step"),
    "timestep=0.01": ({"timestep": 0.01}, "0.5x: twice the steps per cycle"),
    "timestep=0.025": ({"timestep": 0.025}, "1.25x per cycle (4 steps instead of 5)"),
    "timestep=0.05": ({"timestep": 0.05}, "2.5x per cycle, softer contact"),
    "contact_walls=1": ({"contact_walls": 1}, "faster: half the box-box pairs"),
    "contact_walls=4": ({"contact_walls": 4}, "slower: twice the box-box pairs"),
    "unroll=5": ({"unroll": 5}, "a little faster: one fused cycle of 5 steps"),
    "no donation": ({"donate": False}, "same speed, more memory"),
}
# Variants that need a fresh process: (environment, expectation).
PROCESS_VARIANTS = {
    "float64 physics": ({"JAX_ENABLE_X64": "1"}, "about 2x slower on a GPU"),
    "xla_gpu_triton_gemm_any": ({"XLA_FLAGS": "--xla_gpu_triton_gemm_any=true"},
                                "MJX docs: up to 30 % on NVIDIA GPUs (matrix-heavy models)"),
}


def _batch(maps: list[Map], n: int, cfg: sim.SimConfig, seed: int = 0):
    ev = evaluate.Evaluator(maps, cfg, 1)
    map_index = jnp.asarray(np.arange(n) % len(maps), jnp.int32)
    keys = jax.vmap(sim.robot_key, in_axes=(None, 0, 0))(seed, map_index,
                                                         jnp.arange(n))
    gains = jax.tree.map(lambda v: jnp.full(n, v, jnp.float32), controller.SEED_GAINS)
    return ev, map_index, keys, gains


def measure(maps: list[Map], n: int, physics: PhysicsConfig, cycles: int, repeats: int,
            unroll: int = 1, donate: bool = True) -> dict:
    """Throughput of ``n`` robots running ``cycles`` control cycles per call."""
    cfg = sim.SimConfig(physics=physics)
    ev, map_index, keys, gains = _batch(maps, n, cfg)
    fn = sim.advance if donate else jax.jit(sim.advance_batch,
                                            static_argnames=("cfg", "unroll"))
    state = sim.start(cfg, ev.mx, ev.scenarios, map_index, keys,
                      jnp.full((n, 3), jnp.nan, jnp.float32))
    args = (cfg, ev.mx, ev.slot_ids, ev.scenarios, map_index, gains)
    began = time.perf_counter()
    compiled = fn.lower(*args, state, cycles, unroll).compile()
    compile_s = time.perf_counter() - began
    memory = compiled.memory_analysis()
    times = []
    for _ in range(repeats + 1):  # the first run warms up
        began = time.perf_counter()
        state = fn(*args, state, cycles, unroll)
        jax.block_until_ready(state.readout.qpos)
        times.append(time.perf_counter() - began)
    best = min(times[1:])
    steps = n * cycles * physics.substeps
    failed = int(np.count_nonzero(np.asarray(state.carry.metrics.failure)))
    out = {"robots": n, "cycles": cycles, "substeps": physics.substeps,
           "compile_s": compile_s, "run_s": best, "robot_steps_per_s": steps / best,
           "sim_seconds_per_s": n * cycles * sim.PERIOD_S / best, "failed_robots": failed}
    if memory is not None:
        total = (memory.argument_size_in_bytes + memory.output_size_in_bytes
                 + memory.temp_size_in_bytes - memory.alias_size_in_bytes)
        out["bytes_per_robot"] = total / n
    return out


def baseline(maps: list[Map], cycles: int) -> dict:
    """One robot in C MuJoCo through the replay path, after a warm-up (compile apart)."""
    from mjxbot import replay, world

    m = maps[0]
    scn = world.scenario(m, world.padded_wall_count(len(m.walls_mm)))
    runner = replay.Replay(sim.SimConfig(), scn, controller.SEED_GAINS, 0)
    runner.run(20)  # compiles the jitted cycle
    began = time.perf_counter()
    runner.run(cycles)
    elapsed = time.perf_counter() - began
    physics = PhysicsConfig()
    import mujoco

    model, data = runner.model, runner.data
    began = time.perf_counter()
    for _ in range(cycles * physics.substeps):
        mujoco.mj_step(model, data)
    physics_only = time.perf_counter() - began
    steps = cycles * physics.substeps
    return {"robots": 1, "cycles": cycles, "robot_steps_per_s": steps / elapsed,
            "sim_seconds_per_s": cycles * sim.PERIOD_S / elapsed,
            "mj_step_only_steps_per_s": steps / physics_only, "map": m.name}


def baseline_on_one_core(map_spec: str, cycles: int) -> dict:
    """`baseline` in a fresh CPU-only process pinned to one core."""
    code = ("import json, os; os.sched_setaffinity(0, {min(os.sched_getaffinity(0))});"
            "from mjxbot import bench, maps;"
            f"print(json.dumps(bench.baseline([maps.load_map({map_spec!r})], {cycles})))")
    env = {**os.environ, "JAX_PLATFORMS": "cpu", "XLA_FLAGS":
           "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"}
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=env, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def variant_in_process(env: dict, map_specs: str, n: int, cycles: int, repeats: int) -> dict:
    """`measure` with the default settings in a fresh process with ``env`` set."""
    code = ("import json; from mjxbot import bench, maps; from mjxbot.config import "
            "PhysicsConfig;"
            f"ms = [maps.load_map(s) for s in {map_specs.split(',')!r}];"
            f"print(json.dumps(bench.measure(ms, {n}, PhysicsConfig(), {cycles}, "
            f"{repeats})))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env={**os.environ, **env})
    if done.returncode != 0:
        return {"error": (done.stderr.strip().splitlines() or ["failed"])[-1]}
    return json.loads(done.stdout.strip().splitlines()[-1])


def device_summary() -> dict:
    return {"device": provenance.device_description(),
            "software": provenance.software_versions(), "created": provenance.now()}
