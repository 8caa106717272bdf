"""The ``mjxbot`` command: parsing, the subcommands' handlers, printing and exit codes;
the work is in the library, which takes typed settings and raises domain errors.

Each subcommand is a module here with its ``add_parser`` and its ``run``. Exit codes: 0
success, 1 the run failed (e.g. numerical failure of every robot), 2 bad input
(arguments, map, gains or checkpoint file), 130 interrupted (after saving).
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import warnings
from collections.abc import Iterator, Sequence

from mjxbot import provenance, runtime
from mjxbot.cli import (
    bench,
    evaluate,
    export,
    maps,
    mobilesim,
    options,
    parity,
    replay,
    robots,
    tune,
)
from mjxbot.cli.flags import EXIT_INTERRUPTED, EXIT_OK, EXIT_USAGE, describe, name_flags
from mjxbot.errors import InputError, one_line

# In the order `mjxbot --help` lists them.
COMMANDS = {"replay": replay, "eval": evaluate, "tune": tune, "export": export,
            "bench": bench, "mobilesim": mobilesim, "parity": parity, "maps": maps,
            "robots": robots}

__all__ = ["COMMANDS", "build_parser", "main"]


def build_parser() -> options.Parser:
    parser = options.Parser(prog="mjxbot",
                            description="Tune the controllers of ARIA robots by simulating "
                                        "thousands of them at once in MuJoCo MJX, checked "
                                        "against the real MobileSim.")
    parser.add_argument("--cache", metavar="DIR|off", default=None,
                        help="where compiled programs are kept for the next run (default: "
                             f"${runtime.CACHE_VARIABLE}, else ~/.cache/mjxbot/jax); 'off' "
                             "keeps none")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for module in COMMANDS.values():
        module.add_parser(sub)
    parser.commands = sub.choices
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser().parse_args(argv)
    args.command_line = provenance.command_line("mjxbot", argv)  # what results record
    runtime.apply_xla_options(os.environ)
    with _warnings_as_lines(), _terminate_interrupts():
        try:
            import jax

            if jax.config.jax_enable_x64:
                raise InputError("JAX_ENABLE_X64 is set: mjxbot simulates in float32 "
                                 "throughout; unset it")
            cache = runtime.compilation_cache_dir(os.environ, args.cache)
            problem = runtime.enable_compilation_cache(cache)
            if problem:
                warnings.warn(problem, stacklevel=1)
            runtime.start_distributed(os.environ)
            return COMMANDS[args.command].run(args)
        except InputError as err:
            sys.stderr.write(f"mjxbot {args.command}: error: {one_line(describe(err, args))}\n")
            return EXIT_USAGE
        except KeyboardInterrupt:
            sys.stderr.write(f"mjxbot {args.command}: interrupted\n")
            return EXIT_INTERRUPTED
        except BrokenPipeError:  # the reader went away (`mjxbot maps | head`): stop quietly
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            return EXIT_OK


@contextlib.contextmanager
def _warnings_as_lines() -> Iterator[None]:
    """Warnings printed as one line each, ``mjxbot: warning: ...``, for this call only."""
    def show(message, category, filename, lineno, file=None, line=None):
        sys.stderr.write(f"mjxbot: warning: {one_line(name_flags(str(message)))}\n")

    with warnings.catch_warnings():
        warnings.showwarning = show
        yield


@contextlib.contextmanager
def _terminate_interrupts() -> Iterator[None]:
    """SIGTERM handled as Ctrl-C (saving what is finished), for this call only."""
    def stop(signum, frame):
        raise KeyboardInterrupt

    try:
        previous = signal.signal(signal.SIGTERM, stop)
    except ValueError:  # not the main thread: leave the process's handling alone
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
