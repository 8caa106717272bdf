"""The laser's cost against the sonar's, side by side in one process (`bench.sensor_cost`).

    python scripts/bench_laser.py --robots 512 --rounds 7

For a batch of robots at the same poses (spread over the maps, drawn from their free
space), one cycle of the sonar of the report's robot (the PeopleBot-SH's 24 rays) and of
the laser of a robot of each laser type, noise on, on the CPU: the best wall and CPU time
of each and its ratio to the sonar's (the median over rounds, each sensor timed in turn).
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
    parser.add_argument("--json", default=None, help="also write the rows here")
    args = parser.parse_args()
    os.environ.setdefault("JAX_PLATFORMS", "cpu")
    runtime.apply_xla_options(os.environ)  # as mjxbot's commands run

    from mjxbot import bench, maps

    loaded = [maps.load_map(name) for name in args.maps.split(",")]
    result = bench.sensor_cost(loaded, args.robots, args.rounds, args.calls,
                               laser_robots=tuple(args.lasers.split(",")))
    print(f"{args.robots} robots on {', '.join(result['maps'])}; ratios: median over "
          f"{args.rounds} rounds")
    for row in result["rows"]:
        print(f"{row['sensor']:>28}: {row['wall_ms']:7.2f} ms ({row['cpu_ms']:7.2f} CPU-ms) "
              f"a cycle; x{row['ratio_wall']:.2f} the sonar's ({row['ratio_cpu']:.2f} in "
              "CPU time)")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(result, f, indent=1)


if __name__ == "__main__":
    main()
