"""Throughput of the full rollout against the number of robots, for each engine, beside
the baselines a user would otherwise have, and the variants of the settings.

A robot-cycle is one 100 ms control cycle of one robot: sonar, controller, motion model,
MuJoCo's contact check, metrics. Simulated robot-seconds per wall second are the same
measure in the robots' own time (a tenth of it). Compilation is timed apart; each
measurement is the best of ``repeats`` runs after a warm-up.

Baselines, measured in the same run:

- ``physics, one robot, one core``: C MuJoCo's per-cycle physics of one robot (setting
  the pose, ``mj_kinematics`` and ``mj_collision``, as the engines do) in a loop on one
  core: what a robot costs when MuJoCo alone runs it;
- ``physics, batch, all cores``: the same for a batch, on MuJoCo's own thread pool
  (`mujoco.batch`): the ceiling the C engine can reach on this machine;
- ``full pipeline, one robot``: `mjxbot replay`'s path (C MuJoCo, the cycle jitted for
  one robot), the simplest way to run one robot with mjxbot's model.
"""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
import time

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from mujoco import batch as mj_batch

from mjxbot import config, controllers, sim, world
from mjxbot.maps import Map
from mjxbot.robot import mjcf, models
from mjxbot.sim import engines, evaluate
from mjxbot.world import laser, sonar

ROBOTS = {"cpu": "1,8,64,512,2048", "gpu": "1,64,1024,8192,32768,131072,262144"}
VARIANT_ROBOTS = {"cpu": 512, "gpu": 32768}
# name -> (what changes, what we expect); each is measured against "default".
VARIANTS = {
    "default": ({}, "-"),
    "contact_slots=2": ({"contact_slots": 2}, "slower: twice the box-box pairs"),
    "contact_slots=8": ({"contact_slots": 8}, "slower: 4x the box-box pairs (the old default)"),
    "no sonar noise": ({"sonar_noise_mm": 0.0}, "about the same"),
}
# Variants that need a fresh process: (environment, expectation).
PROCESS_VARIANTS = {
    "xla_gpu_triton_gemm_any": ({"XLA_FLAGS": "--xla_gpu_triton_gemm_any=true"},
                                "MJX docs: up to 30 % on NVIDIA GPUs (matrix-heavy models)"),
}


def _batch(maps: list[Map], n: int, cfg: sim.SimConfig, engine: str, seed: int = 0):
    """``n`` robots with the seed gains (another controller: its defaults), spread over
    the maps, on the engine ``engine``: the engine, the gains and the robots at their
    start poses."""
    ev = evaluate.Evaluator(maps, cfg, 1, engine)
    map_index = jnp.asarray(np.arange(n) % len(maps), jnp.int32)
    keys = jax.vmap(sim.robot_key, in_axes=(None, 0, 0))(seed, map_index, jnp.arange(n))
    values = (controllers.SEED_GAINS if cfg.controller in ("seed", "fixed")
              else controllers.get(cfg.controller).defaults())
    gains = jax.tree.map(lambda v: jnp.full(n, v, jnp.float32), values)
    chosen = engines.make(engine, ev.robot, cfg, ev.world, map_index)
    return chosen, gains, chosen.start(keys, jnp.full((n, 3), jnp.nan))


def measure(maps: list[Map], n: int, cfg: sim.SimConfig, cycles: int, repeats: int,
            engine: str = "auto") -> dict:
    """Throughput of ``n`` robots running ``cycles`` control cycles per call."""
    chosen, gains, state = _batch(maps, n, cfg, engine)
    began = time.perf_counter()
    memory = chosen.memory_analysis(gains, state, cycles)
    state = chosen.advance(gains, state, 1)
    jax.block_until_ready(state.touched)
    compile_s = time.perf_counter() - began
    times = []
    for _ in range(repeats + 1):  # the first run warms up
        began = time.perf_counter()
        state = chosen.advance(gains, state, cycles)
        jax.block_until_ready(state.touched)
        times.append(time.perf_counter() - began)
    best = min(times[1:])
    failed = int(np.count_nonzero(np.asarray(state.carry.metrics.failure)))
    out = {"engine": chosen.name, "robots": n, "cycles": cycles, "compile_s": compile_s,
           "run_s": best, "robot_cycles_per_s": n * cycles / best,
           "sim_seconds_per_s": n * cycles * config.CONTROL_PERIOD_S / best,
           "failed_robots": failed}
    if memory is not None:
        total = (memory.argument_size_in_bytes + memory.output_size_in_bytes
                 + memory.temp_size_in_bytes - memory.alias_size_in_bytes)
        out["bytes_per_robot"] = total / n
    return out


def _contact_model(robot: str) -> tuple[mujoco.MjModel, np.ndarray]:
    rb = mjcf.build(models.get(robot))
    model = mujoco.MjModel.from_xml_string(mjcf.xml(rb.robot, rb.physics,
                                                    contact_sensor=True))
    return model, rb.slot_geoms


def _scene(n: int, slots: int, seed: int = 0):
    """Poses and slot boxes for ``n`` robots, about a third of them touching a box."""
    rng = np.random.default_rng(seed)
    qpos = np.c_[rng.uniform(0.0, 1.0, (n, 2)), rng.uniform(-np.pi, np.pi, n)]
    pos = np.concatenate([rng.uniform(0.0, 1.0, (n, slots, 2)),
                          np.full((n, slots, 1), mjcf.SLOT_HALF_HEIGHT_M)], axis=2)
    size = np.concatenate([rng.uniform(0.01, 0.3, (n, slots, 2)),
                           np.full((n, slots, 1), mjcf.SLOT_HALF_HEIGHT_M)], axis=2)
    return qpos, pos, size


def physics_one_core(cycles: int, robot: str = models.DEFAULT) -> dict:
    """One robot's per-cycle physics (pose, kinematics, collision) in a loop, here."""
    model, slot_ids = _contact_model(robot)
    data = mujoco.MjData(model)
    qpos, pos, size = _scene(cycles, len(slot_ids))
    began = time.perf_counter()
    for k in range(cycles):
        model.geom_pos[slot_ids] = pos[k]
        model.geom_size[slot_ids] = size[k]
        data.qpos[:] = qpos[k]
        mujoco.mj_kinematics(model, data)
        mujoco.mj_collision(model, data)
    elapsed = time.perf_counter() - began
    return {"baseline": "physics, one robot, one core", "robots": 1, "cycles": cycles,
            "robot_cycles_per_s": cycles / elapsed}


def physics_batch(n: int, cycles: int, robot: str = models.DEFAULT) -> dict:
    """The same for ``n`` robots on MuJoCo's thread pool over all cores."""
    model, slot_ids = _contact_model(robot)
    b = mj_batch.Batch(model, nsim=n, nthread=0)
    geom_pos, geom_size = b.expand("geom_pos"), b.expand("geom_size")
    qpos_field = b.bind("qpos")
    qpos, pos, size = _scene(n, len(slot_ids))
    geom_pos[:, slot_ids], geom_size[:, slot_ids] = pos, size
    b.forward(stage=mujoco.mjtStage.mjSTAGE_POS.value)
    began = time.perf_counter()
    for _ in range(cycles):
        qpos_field[:] = qpos
        b.forward(stage=mujoco.mjtStage.mjSTAGE_POS.value)
    elapsed = time.perf_counter() - began
    return {"baseline": "physics, batch, all cores", "robots": n, "cycles": cycles,
            "threads": b.nthread, "robot_cycles_per_s": n * cycles / elapsed}


def replay_one_robot(map_spec: str, cycles: int, robot: str = models.DEFAULT) -> dict:
    """One robot through `mjxbot replay`'s path, after a warm-up (compile apart)."""
    from mjxbot.sim import replay
    from mjxbot.world import load_maps

    model = models.get(robot)
    runner = replay.Replay(sim.SimConfig(robot=model), load_maps(map_spec, 0, model)[0],
                           controllers.SEED_GAINS, 0)
    runner.run(20)
    began = time.perf_counter()
    runner.run(cycles)
    elapsed = time.perf_counter() - began
    return {"baseline": "full pipeline, one robot (replay)", "robots": 1, "cycles": cycles,
            "robot_cycles_per_s": cycles / elapsed}


def on_one_core(function: str, *args) -> dict:
    """A baseline of this module run in a fresh CPU-only process pinned to one core."""
    code = ("import json, os; os.sched_setaffinity(0, {min(os.sched_getaffinity(0))});"
            "from mjxbot import bench;"
            f"print(json.dumps(bench.{function}(*{args!r})))")
    env = {**os.environ, "JAX_PLATFORMS": "cpu", "XLA_FLAGS":
           "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"}
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=env, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def variant_in_process(env: dict, map_specs: list[str], n: int, cycles: int, repeats: int,
                       engine: str, robot: str = models.DEFAULT) -> dict:
    """`measure` with the default settings in a fresh process with ``env`` set."""
    code = ("import json; from mjxbot import bench, maps, sim; from mjxbot.robot import models;"
            f"ms = [maps.load_map(s) for s in {map_specs!r}];"
            f"cfg = sim.SimConfig(robot=models.get({robot!r}));"
            f"print(json.dumps(bench.measure(ms, {n}, cfg, {cycles}, {repeats},"
            f" {engine!r})))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env={**os.environ, **env})
    if done.returncode != 0:
        lines = done.stderr.strip().splitlines() or ["failed"]
        errors = [line for line in lines if "Error" in line or "Exception" in line]
        return {"error": (errors or lines)[-1]}
    return json.loads(done.stdout.strip().splitlines()[-1])


def variants(loaded: list[Map], map_specs: list[str], n: int, cfg: sim.SimConfig,
             cycles: int, repeats: int, engine: str):
    """Each variant's row in turn, with its ratio to the default's: `VARIANTS` measured
    here, then `PROCESS_VARIANTS` each in a fresh process (a generator)."""
    default = None
    for name, (change, expected) in VARIANTS.items():
        change = dict(change)
        physics = dataclasses.replace(cfg.physics, **{k: v for k, v in change.items()
                                                      if k in ("contact_slots",)})
        noise = change.get("sonar_noise_mm", cfg.sonar_noise_mm)
        row = measure(loaded, n, cfg._replace(physics=physics, sonar_noise_mm=noise),
                      cycles, repeats, engine)
        default = default or row
        yield _variant_row(name, expected, row, default)
    for name, (env, expected) in PROCESS_VARIANTS.items():
        row = variant_in_process(env, map_specs, n, cycles, repeats, engine,
                                 models.spec_of(cfg.robot))
        yield _variant_row(name, expected, row, default)


def _variant_row(name, expected, row, default) -> dict:
    out = {"variant": name, "expected": expected, **row}
    if "robot_cycles_per_s" in row:
        out["ratio"] = row["robot_cycles_per_s"] / default["robot_cycles_per_s"]
    return out


def sensor_cost(maps: list[Map], n: int, rounds: int = 5, calls: int = 5,
                sonar_robot: str = models.DEFAULT,
                laser_robots: tuple[str, ...] = ("p3dx-sh-lms200",), seed: int = 0) -> dict:
    """One cycle's sonar of ``n`` robots of ``sonar_robot`` against the laser of ``n``
    robots of each of ``laser_robots``, at the same poses (drawn from the maps' free
    space, robots spread over the maps), noise on, in this process: each sensor's batch
    jitted and compiled first, then ``rounds`` rounds of each in turn (``calls`` calls,
    timed together). Gives each one's best wall and CPU (this process's threads) ms per
    cycle and the median over rounds of its ratio to the sonar's, both for wall and CPU
    time: the ratios are the steadier on a shared machine."""
    sonar_model = models.get(sonar_robot)
    w = jax.tree.map(jnp.asarray, world.build(maps, sonar_model))
    map_index = jnp.asarray(np.arange(n) % len(maps), jnp.int32)
    keys = jax.random.split(jax.random.key(seed), n)
    scn = world.scenario(w, map_index)
    poses = jax.vmap(lambda s, k: world.sample_start(s, k, "free"))(scn, keys)
    programs = {f"sonar {sonar_robot}": jax.jit(jax.vmap(
        lambda g, p, k: sonar.measure(w.field, g, p, k, sonar_model)))}
    for name in laser_robots:
        robot = models.get(name)
        programs[f"laser {name}"] = jax.jit(jax.vmap(
            lambda g, p, k, robot=robot: laser.scan(w.field, g, p, k, robot)[0]))
    for program in programs.values():
        jax.block_until_ready(program(scn.grid, poses, keys))
    wall = {name: [] for name in programs}
    cpu = {name: [] for name in programs}
    for _ in range(rounds):
        for name, program in programs.items():
            began, began_cpu = time.perf_counter(), time.process_time()
            for _ in range(calls):
                out = program(scn.grid, poses, keys)
            jax.block_until_ready(out)
            wall[name].append(1e3 * (time.perf_counter() - began) / calls)
            cpu[name].append(1e3 * (time.process_time() - began_cpu) / calls)
    first = next(iter(programs))
    rows = []
    for name in programs:
        rows.append({"sensor": name, "robots": n, "wall_ms": min(wall[name]),
                     "cpu_ms": min(cpu[name]),
                     "ratio_wall": float(np.median(np.array(wall[name]) / wall[first])),
                     "ratio_cpu": float(np.median(np.array(cpu[name]) / cpu[first]))})
    return {"maps": [m.name for m in maps], "rows": rows}


def cycle_cost(maps: list[Map], n: int, cfgs: dict[str, sim.SimConfig], cycles: int,
               rounds: int, engine: str = "mujoco") -> list[dict]:
    """The full pipeline of ``n`` robots for each named configuration (its controller's
    defaults), ``cycles`` cycles per call, each compiled and warmed up first, then
    ``rounds`` rounds of each in turn: each one's best robot-cycles/s and the median over
    rounds of its time per cycle over the first's, for wall and CPU time."""
    batches = {name: _batch(maps, n, cfg, engine) for name, cfg in cfgs.items()}
    states = {}
    for name, (chosen, gains, state) in batches.items():
        states[name] = chosen.advance(gains, state, cycles)
        jax.block_until_ready(states[name].touched)
    wall = {name: [] for name in cfgs}
    cpu = {name: [] for name in cfgs}
    for _ in range(rounds):
        for name, (chosen, gains, _) in batches.items():
            began, began_cpu = time.perf_counter(), time.process_time()
            states[name] = chosen.advance(gains, states[name], cycles)
            jax.block_until_ready(states[name].touched)
            wall[name].append(time.perf_counter() - began)
            cpu[name].append(time.process_time() - began_cpu)
    first = next(iter(cfgs))
    return [{"configuration": name, "robots": n, "cycles": cycles,
             "robot_cycles_per_s": n * cycles / min(wall[name]),
             "ratio_wall": float(np.median(np.array(wall[name]) / wall[first])),
             "ratio_cpu": float(np.median(np.array(cpu[name]) / cpu[first]))}
            for name in cfgs]
