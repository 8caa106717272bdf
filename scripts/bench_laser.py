"""The laser's cost against the sonar's, side by side in one process.

    python scripts/bench_laser.py --robots 512 --rounds 7

The sensors alone (`bench.sensor_cost`): for a batch of robots at the same poses (spread
over the maps, drawn from their free space), one cycle of the sonar of the report's
robot (the PeopleBot-SH's 24 rays) and of the laser of a robot of each laser type, noise
on, on the CPU: the best wall and CPU time of each and its ratio to the sonar's (the
median over rounds, each sensor timed in turn). Then the whole cycle (`bench.cycle_cost`,
C engine, ``--cycles`` cycles a call): the P3-DX-SH-LMS200 with the robust (sonar)
controller against the same robot with the laser controller (the laser cast every
cycle, the sonar too).
"""

from __future__ import annotations

import argparse
import json
import os

from mjxbot import config, runtime


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, default=512)
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--calls", type=int, default=5)
    parser.add_argument("--maps", default=",".join(config.DEFAULT_MAPS))
    parser.add_argument("--lasers", default="p3dx-sh-lms200,p3dx-sh-lms1xx,pioneer-lx,"
                                            "amigo-sh-tim3xx")
    parser.add_argument("--cycles", type=int, default=50,
                        help="cycles per call of the whole cycle (0: skip it)")
    parser.add_argument("--json", default=None, help="also write the rows here")
    args = parser.parse_args()
    os.environ.setdefault("JAX_PLATFORMS", "cpu")
    runtime.apply_xla_options(os.environ)  # as mjxbot's commands run

    from mjxbot import bench, maps, sim
    from mjxbot.robot import models

    loaded = [maps.load_map(name) for name in args.maps.split(",")]
    result = bench.sensor_cost(loaded, args.robots, args.rounds, args.calls,
                               laser_robots=tuple(args.lasers.split(",")))
    print(f"{args.robots} robots on {', '.join(result['maps'])}; ratios: median over "
          f"{args.rounds} rounds")
    for row in result["rows"]:
        print(f"{row['sensor']:>28}: {row['wall_ms']:7.2f} ms ({row['cpu_ms']:7.2f} CPU-ms) "
              f"a cycle; x{row['ratio_wall']:.2f} the sonar's ({row['ratio_cpu']:.2f} in "
              "CPU time)")
    if args.cycles > 0:
        robot = models.get("p3dx-sh-lms200")
        cfgs = {f"{name} controller, {robot.name}": sim.SimConfig(controller=name, robot=robot)
                for name in ("robust", "laser")}
        result["cycle"] = bench.cycle_cost(loaded, args.robots, cfgs, args.cycles,
                                           args.rounds)
        for row in result["cycle"]:
            print(f"{row['configuration']:>40}: {row['robot_cycles_per_s']:9.0f} "
                  f"robot-cycles/s; x{row['ratio_wall']:.2f} the first's time "
                  f"({row['ratio_cpu']:.2f} in CPU time)")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(result, f, indent=1)


if __name__ == "__main__":
    main()
