"""``mjxbot export``: a gains file as an ARIA C++ header or a ROS 2 parameter file."""

from __future__ import annotations

import argparse
from pathlib import Path

from mjxbot import files, gains
from mjxbot.cli import options
from mjxbot.cli.flags import EXIT_OK
from mjxbot.export import aria_header, ros2_params

EXAMPLES = """examples:
  mjxbot export --gains gains.json --format aria-header --out tuned_gains.h
  mjxbot export --gains gains.json --format ros2-params --node wall_follower --out pid.yaml"""


def add_parser(sub) -> None:
    p = options.command(
        sub, "export", "write a gains file in another form (ARIA C++ header, ROS 2 params)",
        "Turn a gains file into a C++ header for the report's ARIA controller, or a ROS 2 "
        "parameter file.", EXAMPLES)
    p.add_argument("--gains", required=True, help="the gains file")
    p.add_argument("--format", choices=("aria-header", "ros2-params"), default="aria-header",
                   help="aria-header (default): a C++ header; ros2-params: a ROS 2 parameter "
                        "YAML '<node>: ros__parameters:' with every tuned parameter "
                        "(control_toolbox's names: p, i, d, i_clamp_max, i_clamp_min)")
    p.add_argument("--node", default="wall_follower",
                   help="with ros2-params: the node's name (default wall_follower)")
    p.add_argument("--out", type=options.output_file,
                   help="output file (default: the gains file's name, .h or .yaml)")


def run(args: argparse.Namespace) -> int:
    chosen = gains.load(args.gains)
    source = Path(args.gains).name
    if args.format == "ros2-params":
        out = Path(args.out or Path(args.gains).with_suffix(".yaml"))
        options.check_output(out, "--out")
        files.write_text_atomic(out, ros2_params.ros2_params_text(chosen, args.node, source))
        print(f"wrote {out}: ROS 2 parameters of node {args.node}")
        return EXIT_OK
    out = Path(args.out or Path(args.gains).with_suffix(".h"))
    options.check_output(out, "--out")
    aria_header.write_aria_header(out, chosen, source)
    print(f"wrote {out}")
    return EXIT_OK
