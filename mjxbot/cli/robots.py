"""``mjxbot robots``: the robot models mjxbot simulates, one line each, or every fact of
the ones named; with ``--plot``, a figure of each one's footprint, sonar ring and laser."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from mjxbot.cli import options, plots
from mjxbot.cli.flags import EXIT_OK
from mjxbot.robot import models
from mjxbot.robot.model import RobotModel

EXAMPLES = """examples:
  mjxbot robots                          # every model, one line each
  mjxbot robots p3dx powerbot            # every fact of these
  mjxbot robots --plot robots/           # a PNG of each model's footprint and sonar ring
  mjxbot robots mybot.inc:mybot          # a model of your own (MobileSim's syntax)"""


def add_parser(sub) -> None:
    p = options.command(
        sub, "robots", "the robot models: footprint, sonar, laser, limits",
        "List the robots MobileSim simulates, as mjxbot models them (their -r names are "
        "what --robot takes), or describe the ones named in full.", EXAMPLES)
    p.add_argument("names", nargs="*", metavar="NAME|FILE:NAME",
                   help="models to describe in full (default: list every built-in one)")
    p.add_argument("--plot", metavar="DIR", type=options.output_folder,
                   help="write DIR/NAME.png for each model: footprint, collision boxes, "
                        "sonar axes and the laser's field of view")


def run(args: argparse.Namespace) -> int:
    chosen = [models.get(name) for name in args.names]
    if chosen:
        for robot in chosen:
            print("\n".join(describe(robot)))
    else:
        print(f"{'robot':<20}{'subtype':<16}{'L x W mm':>12}{'sonar':>7}{'mm/s':>6}"
              f"{'deg/s':>7}  laser")
        for name in models.names():
            print(line(models.builtin(name)))
        print(f"default: {models.DEFAULT}; --robot NAME takes any of these, or FILE:NAME "
              "for a model of a MobileSim model file")
    if args.plot:
        folder = Path(args.plot)  # made as the first figure is written
        for robot in chosen or [models.builtin(n) for n in models.names()]:
            out = folder / f"{robot.name}.png"
            plots.robot_model(out, robot)
            print(f"wrote {out}")
    return EXIT_OK


def line(robot: RobotModel) -> str:
    """One model in a line: subtype, size, sonar, limits and laser."""
    lim = robot.limits
    laser = robot.laser.kind if robot.laser else "-"
    return (f"{robot.name:<20}{robot.subtype:<16}"
            f"{f'{robot.length_mm:.0f} x {robot.width_mm:.0f}':>12}{len(robot.ring):>7}"
            f"{lim.max_speed * 1000:>6.0f}{np.rad2deg(lim.max_rot_speed):>7.0f}  {laser}")


def describe(robot: RobotModel) -> list[str]:
    """Every fact of a model the simulation uses, one per line."""
    lim, odo = robot.limits, robot.odometry
    casting = sum(t.cast for t in robot.ring)
    lines = [
        f"{robot.name} (subtype {robot.subtype}, from {robot.source})",
        f"  body: {robot.length_mm:.1f} x {robot.width_mm:.1f} mm, turning radius "
        f"{robot.turning_radius_m() * 1000:.1f} mm; drawn offset "
        f"{robot.body_offset_mm[0]:g}, {robot.body_offset_mm[1]:g} mm (not in collisions)",
        "  footprint (mm): " + ", ".join(f"({x:.1f}, {y:.1f})" for x, y in robot.footprint_mm),
        f"  motion: {lim.max_speed * 1000:.0f} mm/s, accel {lim.accel * 1000:.0f} and decel "
        f"{lim.decel * 1000:.0f} mm/s^2; turn {np.rad2deg(lim.max_rot_speed):.1f} deg/s "
        f"(HEAD {np.rad2deg(min(lim.head_rot_speed, lim.max_rot_speed)):.1f}), accel "
        f"{np.rad2deg(lim.rot_accel):.0f} and decel {np.rad2deg(lim.rot_decel):.0f} deg/s^2",
        f"  odometry error: +-{odo.error_xy:g} of each update's distance, "
        f"+-{odo.error_th:g} rad/rad of its turn",
        f"  sonar: ARIA's table lists {len(robot.sonar)}, MobileSim casts {casting}"
        + (f", {len(robot.ring) - casting} fixed at their maximum"
           if len(robot.ring) > casting else ""),
    ]
    for i, (x, y, th) in enumerate(robot.sonar.units):
        if i < len(robot.ring):
            t = robot.ring[i]
            how = (f"{t.min_mm:g}-{t.max_mm:g} mm, noise {t.noise_mm:g} mm" if t.cast
                   else f"fixed at {t.max_mm:g} mm")
        else:
            how = "not simulated: reads 5000 mm"
        lines.append(f"    {i:>2}: ({x:g}, {y:g}) mm, {th:g} deg; {how}")
    for laser in robot.lasers:
        lines.append(f"  laser: {laser.kind} at ({laser.x_mm:g}, {laser.y_mm:g}) mm, "
                     f"{laser.th_deg:g} deg; {laser.samples} beams over {laser.fov_deg:g} "
                     f"deg, {laser.min_mm:g}-{laser.max_mm:g} mm, noise {laser.noise_mm:g} mm"
                     + (" (simulated)" if laser is robot.laser else " (not simulated)"))
    return lines
