"""The command line's names for the library's settings, and its errors as one line.

The library names settings (`mjxbot.errors`): a `SettingError` carries the setting whose
value is wrong, and messages name other settings as ```name```. `SETTING_FLAGS` is the
one table from a setting to the flag that sets it; `describe` and `name_flags` turn an
error or a warning into the line the user reads.
"""

from __future__ import annotations

import argparse
import re

from mjxbot.errors import SettingError

EXIT_OK = 0
EXIT_FAILURE = 1  # the run went wrong (numerical failure, I/O error)
EXIT_USAGE = 2  # bad input: arguments, map, gains or checkpoint file
EXIT_INTERRUPTED = 130  # stopped by Ctrl-C / SIGTERM after saving a checkpoint

# The flag of each setting an error can name, for every command ("weights.NAME" and
# "physics.NAME" are parts of the tuning settings).
SETTING_FLAGS = {
    "maps": "--maps", "robots": "--robots", "generations": "--generations",
    "seconds": "--seconds", "rungs": "--rungs", "optimizer": "--optimizer",
    "population": "--population",
    "seed": "--seed", "controller": "--controller", "robot": "--robot",
    "objective": "--objective",
    "relative_error": "--error-scale", "grid_offsets": "--grid-offsets",
    "eval_robots": "--eval-robots", "eval_seconds": "--eval-seconds",
    "eval_target": "--eval-target", "eval_time": "--eval-time",
    "start": "--start-gains",
    "weights.collision_mm": "--collision-mm", "weights.stuck_mm": "--stuck-mm",
    "weights.clearance_mm_per_mm": "--clearance-mm-per-mm",
    "weights.coverage_mm_per_percent": "--coverage-mm-per-percent",
    "weights.coverage_floor": "--coverage-floor",
    "weights.oscillation_mm_per_deg_s": "--oscillation-mm-per-deg-s",
    "physics.contact_slots": "--contact-slots",
    "baseline_seconds": "--baseline-seconds", "verify_seconds": "--verify-seconds",
    "engine": "--engine", "aria": "--aria", "mobilesim": "--mobilesim",
    "simulator": "--simulator", "ros_unknown": "--ros-unknown", "node": "--node",
}

_NAMED = re.compile(r"`([a-z0-9_.]+)`")


def flag(setting: str) -> str:
    """The flag of ``setting`` (the setting's own name where no flag sets it)."""
    return SETTING_FLAGS.get(setting, setting)


def name_flags(text: str) -> str:
    """``text`` with each setting named as ```name``` shown as its flag."""
    return _NAMED.sub(lambda m: SETTING_FLAGS.get(m.group(1), m.group(0)), text)


def describe(err: Exception, args: argparse.Namespace | None = None) -> str:
    """An error as the user reads it: a `SettingError` led by its flag and the value
    given to it (``--eval-seconds 0.05: ...``), every setting named shown as its flag."""
    text = name_flags(str(err))
    if not isinstance(err, SettingError):
        return text
    shown_flag = flag(err.field)
    value = getattr(args, shown_flag.lstrip("-").replace("-", "_"), None)
    shown = (f" {value:g}" if isinstance(value, float)
             else "" if value is None or value == "" else f" {value}")
    return f"{shown_flag}{shown}: {text}"
