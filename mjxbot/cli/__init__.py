"""The ``mjxbot`` command: parsing, the subcommands' handlers, printing and exit codes;
the work is in the library, which takes typed settings and raises domain errors.

Exit codes: 0 success, 1 the run failed (e.g. numerical failure of every robot),
2 bad input (arguments, map, gains or checkpoint file), 130 interrupted (after saving).
"""

from __future__ import annotations

import importlib
import os
import sys
import warnings
from collections.abc import Sequence

from mjxbot.cli.flags import (
    EXIT_INTERRUPTED,
    EXIT_OK,
    EXIT_USAGE,
    SETTING_FLAGS,
    describe,
    name_flags,
)
from mjxbot.cli.parser import build_parser
from mjxbot.errors import InputError

__all__ = ["SETTING_FLAGS", "build_parser", "main"]

# Where each subcommand's work is done.
COMMANDS = {"replay": "mjxbot.cli.commands:run_replay", "eval": "mjxbot.cli.commands:run_eval",
            "maps": "mjxbot.cli.commands:run_maps", "export": "mjxbot.cli.commands:run_export",
            "tune": "mjxbot.cli.tune:run", "bench": "mjxbot.cli.bench:run",
            "mobilesim": "mjxbot.cli.mobilesim:run"}


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    args = parser.parse_args(argv)
    from mjxbot import provenance, xla_options

    xla_options.apply(os.environ)
    provenance.set_command_line(argv)
    warnings.showwarning = _print_warning
    try:
        if getattr(args, "ros_unknown", None):
            from mjxbot import maps_ros

            maps_ros.set_unknown(args.ros_unknown)
        import jax

        if jax.config.jax_enable_x64:
            raise InputError("JAX_ENABLE_X64 is set: mjxbot simulates in float32 "
                             "throughout; unset it")
        from mjxbot import evaluate

        evaluate.start_distributed(os.environ)
        module, function = COMMANDS[args.command].split(":")
        return getattr(importlib.import_module(module), function)(args)
    except InputError as err:
        sys.stderr.write(f"mjxbot {args.command}: error: {describe(err, args)}\n")
        return EXIT_USAGE
    except KeyboardInterrupt:
        sys.stderr.write(f"mjxbot {args.command}: interrupted\n")
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # the reader went away (`mjxbot maps | head`): stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_OK


def _print_warning(message, category, filename, lineno, file=None, line=None):
    sys.stderr.write(f"mjxbot: warning: {name_flags(str(message))}\n")
