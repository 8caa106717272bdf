"""``mjxbot maps``: list the built-in maps, check map files and draw what mjxbot made of
them, and write a map as an ARIA ``.map`` or a ROS ``map_server`` pair."""

from __future__ import annotations

import argparse
from pathlib import Path

from mjxbot import files, maps, units, world
from mjxbot.cli import common, options, plots, tables
from mjxbot.cli.flags import EXIT_OK, name_flags
from mjxbot.maps import raster, rosmap
from mjxbot.robot.model import RobotModel

EXAMPLES = """examples:
  mjxbot maps                    # list the built-in maps
  mjxbot maps --check my_lab.map # validate a map file and describe it
  mjxbot maps --check my_lab.map --plot my_lab.png   # and draw what mjxbot made of it
  mjxbot maps --check my_lab.map --robot powerbot    # free space for a larger robot
  mjxbot maps --export map1 map1.map   # write a map as an ARIA .map for MobileSim
  mjxbot maps --check office.yaml --plot office.png   # a ROS map_server map
  mjxbot maps --export office.yaml office.map   # a ROS map as an ARIA map for MobileSim
  mjxbot maps --export map1 map1.yaml  # any map as a map_server pair (map1.yaml, map1.pgm)"""


def add_parser(sub) -> None:
    p = options.command(sub, "maps", "list the built-in maps or check a map file",
                        "List the built-in maps, or validate map files and describe them.",
                        EXAMPLES)
    p.add_argument("--check", metavar="MAP", nargs="+", help="map names or files to validate")
    p.add_argument("--plot", metavar="PATH.png", type=options.output_file,
                   help="with --check: draw what the simulation made of the map (one figure "
                        "per map, named after it when there are several)")
    p.add_argument("--export", metavar=("MAP", "FILE.map|FILE.yaml"), nargs=2,
                   help="write MAP as an ARIA .map (its starts as RobotHome cairns, headings "
                        "as MobileSim reads them; a ROS map's cells as LINES and DATA), or, "
                        "to a .yaml, as a ROS map_server pair (YAML and PGM of its 20 mm "
                        "grid)")
    options.add_map_loading(p)
    options.add_robot(p)


def run(args: argparse.Namespace) -> int:
    loading = common.map_options(args)
    robot = common.robot(args)
    names = args.check or ([] if args.export else maps.builtin_names())
    # Every map named loaded first: a bad one is refused before anything is written.
    loaded = [m for spec in names for m in world.load_maps(spec, 0, robot, loading)]
    if args.export:
        for out in rosmap.ros_map_files(args.export[1]) if rosmap.is_ros_map(
                args.export[1]) else [args.export[1]]:
            options.check_output(out, "--export")
        export(*args.export, loading, robot)
        if not args.check:
            return EXIT_OK
    for m in loaded:
        if args.check:
            check(m, robot, args.plot, several=len(loaded) > 1)
        else:
            x0, y0, x1, y1 = m.bounds_mm
            print(f"{m.name}: {m.description} ({(x1 - x0) / 1000:.1f} m x "
                  f"{(y1 - y0) / 1000:.1f} m, {len(m.starts)} start(s))")
    return EXIT_OK


def export(spec: str, out: str, loading: maps.LoadOptions, robot: RobotModel) -> None:
    """Writes map ``spec`` to ``out``: a ROS pair for a .yaml, else an ARIA .map (its
    starts checked for ``robot``)."""
    (m,) = world.load_maps(spec, 0, robot, loading)
    if rosmap.is_ros_map(out):
        yaml_path, pgm_path = rosmap.write_ros_map(m, out)
        print(f"wrote {yaml_path} and {pgm_path}: {m.name} as a ROS map_server map "
              f"(its {units.m_to_mm(raster.RES_M):.0f} mm grid)")
    else:
        aria = rosmap.as_aria_map(m)
        files.write_atomic(out, maps.aria_map_text(aria).encode())
        print(f"wrote {out}: {m.name} as an ARIA map ({len(aria.walls_mm)} lines, "
              f"{len(aria.points_mm)} points), {len(m.starts)} start(s) as RobotHome")


def check(m: maps.Map, robot: RobotModel, plot: str | None, several: bool) -> None:
    """Prints what the world made of ``m`` for ``robot``; draws it to ``plot`` (named
    after the map where ``several`` are checked)."""
    g = world.map_geometry(m, robot)
    info = world.summary(m, g)
    print(name_flags("\n".join(tables.map_description(m, info, robot))))
    if plot:
        out = Path(plot)
        if several:
            out = out.with_name(f"{out.stem}-{m.name}{out.suffix}")
        plots.map_overview(out, m, g.grid.occupied, g.grid.origin, g.grid.res, g.free_mm,
                           f"{m.name} for the {robot.name}: {info['lines']} lines, "
                           f"{info['points']} points, "
                           f"{info['occupied_cells']} occupied cells of "
                           f"{info['cell_mm']:.0f} mm")
        print(f"wrote {out}")
