"""The sonar's march (`sonar.cast`) against the plain loop (`sonar.cast_loop`), side by side.

    python scripts/bench_sonar.py --engine mujoco --robots 512 --rounds 3 --cycles 100

For each round, each implementation in turn (A B A B ...): the full pipeline of
``--cycles`` control cycles for the robots spread over the three built-in maps (best of 3
after a warm-up, compilation apart), then the sonar alone on the batch's poses. Wall time
and the process's CPU time (all threads) are both given: on a shared machine the CPU time
is the steadier of the two. Ratios are march / loop within a round.
"""

from __future__ import annotations

import argparse
import time

import jax
import jax.numpy as jnp
import numpy as np

from mjxbot import bench, config, sim, world
from mjxbot.world import load_maps, sonar


def _best(run, repeats: int = 3) -> tuple[float, float]:
    wall, cpu = np.inf, np.inf
    for _ in range(repeats):
        began, began_cpu = time.perf_counter(), time.process_time()
        run()
        wall = min(wall, time.perf_counter() - began)
        cpu = min(cpu, time.process_time() - began_cpu)
    return wall, cpu


def _round(maps, engine: str, n: int, cycles: int) -> dict:
    jax.clear_caches()
    eng, gains, state = bench._batch(maps, n, sim.SimConfig(), engine)
    box = [eng.advance(gains, state, 1)]

    def pipeline():
        box[0] = eng.advance(gains, box[0], cycles)
        jax.block_until_ready(box[0].touched)

    wall, cpu = _best(pipeline)
    pose = jnp.copy(box[0].carry.move.start)
    grids = world.scenario(eng.world, eng.map_index).grid
    field = jnp.asarray(eng.world.field)
    robot = sim.SimConfig().robot
    alone = jax.jit(jax.vmap(lambda g, p: sonar.cast(
        field, g, *sonar.transducer_poses(p, robot), 5.0)))
    jax.block_until_ready(alone(grids, pose))
    s_wall, s_cpu = _best(lambda: [jax.block_until_ready(alone(grids, pose))
                                   for _ in range(10)])
    return {"pipeline_rc_s": n * cycles / wall, "pipeline_rc_cpu_s": n * cycles / cpu,
            "sonar_ms": s_wall * 100, "sonar_cpu_ms": s_cpu * 100}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--engine", default="mujoco", choices=["mujoco", "mjx"])
    parser.add_argument("--robots", type=int, default=512)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--cycles", type=int, default=100)
    parser.add_argument("--maps", default=",".join(config.DEFAULT_MAPS))
    args = parser.parse_args()
    maps = load_maps(args.maps, 0, sim.SimConfig().robot)
    march = sonar.cast
    rows = {"loop": [], "march": []}
    try:
        for r in range(args.rounds):
            for name, impl in (("loop", sonar.cast_loop), ("march", march)):
                sonar.cast = impl  # `sonar.measure` calls it by name: retraced each round
                row = _round(maps, args.engine, args.robots, args.cycles)
                rows[name].append(row)
                print(f"round {r} {name:>5}: pipeline {row['pipeline_rc_s']:.3g} robot-cycles/s"
                      f" ({row['pipeline_rc_cpu_s']:.3g} per CPU-s), sonar alone "
                      f"{row['sonar_ms']:.2f} ms ({row['sonar_cpu_ms']:.2f} CPU-ms) a cycle",
                      flush=True)
    finally:
        sonar.cast = march
    for key in ("pipeline_rc_s", "pipeline_rc_cpu_s"):
        ratios = [m[key] / o[key] for m, o in zip(rows["march"], rows["loop"])]
        print(f"march / loop, {key}: " + " ".join(f"{v:.2f}" for v in ratios))
    for key in ("sonar_ms", "sonar_cpu_ms"):
        ratios = [o[key] / m[key] for m, o in zip(rows["march"], rows["loop"])]
        print(f"loop / march, {key}: " + " ".join(f"{v:.2f}" for v in ratios))


if __name__ == "__main__":
    main()
