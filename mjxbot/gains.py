"""The gains file: tuned PID gains and how they were obtained (versioned JSON). This
module owns the format both ways: `record` and `write` make one, `load` reads one.

Required fields: ``schema`` ("mjxbot-gains"), ``schema_version``, ``controller`` (a
controller variant) and ``gains`` with finite numbers ``p``, ``i``, ``d``, ``i_min``,
``i_max`` in the seed's units (degrees of heading change per cycle per mm of error).
Everything else (`FIELDS`) is a record of provenance (setpoint, FSM parameters, how the
gains were tuned, their evaluation, whether and how they were verified in MobileSim,
software, device, date, command). Files are written atomically.
"""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path
from typing import Any, NamedTuple

from mjxbot import controller, files
from mjxbot.errors import InputError

SCHEMA = "mjxbot-gains"
SCHEMA_VERSION = 1
GAIN_FIELDS = ("p", "i", "d", "i_min", "i_max")
# Gains beyond these make no physical sense for a 100 ms heading loop on mm errors.
GAIN_BOUNDS = {"p": (0.0, 10.0), "i": (0.0, 10.0), "d": (0.0, 100.0),
               "i_min": (-1e6, 0.0), "i_max": (0.0, 1e6)}
UNITS = {
    "p": "deg of heading change per cycle per mm of error",
    "i": "deg of heading change per cycle per mm of accumulated error",
    "d": "deg of heading change per cycle per mm of change in the reading",
    "i_min": "mm (integrator clamp)",
    "i_max": "mm (integrator clamp)",
}
FIELDS = ("schema", "schema_version", "controller", "gains", "units", "setpoint_mm",
          "control_period_ms", "fsm", "tuning", "evaluation", "verification", "software",
          "device",
          "created", "command", "resumed_with")


class GainsFile(NamedTuple):
    gains: controller.Gains
    variant: str
    record: dict[str, Any]


def resolve(spec: str) -> GainsFile:
    """``"seed"`` (the report's hand-tuned gains) or the path of a gains file."""
    if spec == "seed":
        return GainsFile(controller.SEED_GAINS, "seed", {})
    return load(spec)


def load(path: str | Path) -> GainsFile:
    """Reads and validates a gains file; any problem raises a one-line `InputError`."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError("no such gains file (use 'seed' for the report's gains)",
                         path) from None
    except (OSError, UnicodeDecodeError) as err:
        raise InputError(f"cannot read the gains file: {err}", path) from None
    try:
        record = json.loads(text)
    except json.JSONDecodeError as err:
        raise InputError(f"not valid JSON: {err.msg}", path, err.lineno) from None
    if not isinstance(record, dict):
        raise InputError("a gains file is a JSON object", path)
    if record.get("schema") != SCHEMA:
        raise InputError(f"'schema' must be \"{SCHEMA}\" (is this a gains file?)", path)
    version = record.get("schema_version")
    if version != SCHEMA_VERSION:
        raise InputError(f"unsupported schema_version {version!r} (this mjxbot reads "
                         f"{SCHEMA_VERSION})", path)
    variant = record.get("controller")
    if variant not in controller.VARIANTS:
        raise InputError(f"'controller' must be one of {', '.join(controller.VARIANTS)}, "
                         f"got {variant!r}", path)
    values = record.get("gains")
    if not isinstance(values, dict):
        raise InputError("missing 'gains' object with " + ", ".join(GAIN_FIELDS), path)
    gains = {}
    for name in GAIN_FIELDS:
        value = values.get(name)
        if value is None:
            raise InputError(f"gains.{name} is missing", path)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise InputError(f"gains.{name} must be a number, got {value!r}", path)
        if not math.isfinite(value):
            raise InputError(f"gains.{name} is not finite ({value})", path)
        low, high = GAIN_BOUNDS[name]
        if not low <= value <= high:
            raise InputError(f"gains.{name} = {value} is outside [{low:g}, {high:g}]", path)
        gains[name] = float(value)
    if gains["i_min"] > gains["i_max"]:
        raise InputError("gains.i_min is greater than gains.i_max", path)
    unknown = sorted(set(record) - set(FIELDS)) + sorted(
        f"gains.{k}" for k in set(values) - set(GAIN_FIELDS))
    if unknown:
        warnings.warn(f"{path}: ignoring unknown field(s) {', '.join(unknown)}",
                      stacklevel=2)
    return GainsFile(controller.Gains(**gains), variant, record)


def record(g: controller.Gains, variant: str, fsm: controller.FsmParams,
           control_period_ms: int, tuning: dict | None, evaluation: dict | None,
           provenance: dict[str, Any], command: str, resumed_with: list[str],
           verification: dict | None = None) -> dict:
    """A gains file's content. ``provenance`` holds ``software``, ``device``, ``created``;
    ``verification`` says whether and how the gains were checked in MobileSim."""
    content = {
        "schema": SCHEMA, "schema_version": SCHEMA_VERSION, "controller": variant,
        "gains": {k: float(v) for k, v in g._asdict().items()}, "units": UNITS,
        "setpoint_mm": fsm.follow_wall_distance_mm, "control_period_ms": control_period_ms,
        "fsm": fsm._asdict(), "tuning": tuning, "evaluation": evaluation,
        "verification": verification, "software": provenance["software"],
        "device": provenance["device"],
        "created": provenance["created"], "command": command, "resumed_with": resumed_with,
    }
    assert tuple(content) == FIELDS
    return content


def write(path: str | Path, content: dict) -> None:
    """Writes a gains file (atomically)."""
    files.write_json_atomic(path, content)
