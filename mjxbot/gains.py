"""The gains file: a controller's tuned parameters and how they were obtained (versioned
JSON). This module owns the format both ways: `record` and `write` make one, `load` reads
one.

Required fields: ``schema`` ("mjxbot-gains"), ``schema_version`` (3; versions 1 and 2,
from before other robots, read as the PeopleBot-SH's), ``controller`` (a built-in
controller's name or a controller file), ``robot`` (the robot the gains are for, as
`mjxbot.robot.models.get` takes it: a model's name or FILE:NAME) and ``gains``: every
parameter of that controller by name, a finite number within the range it declares (for
the seed's PID: ``p``, ``i``, ``d``, ``i_min``, ``i_max`` in degrees of heading change per
cycle per mm of error).
Everything else (`FIELDS`) is a record of provenance (setpoint, FSM parameters, units, how
the gains were tuned, their evaluation, whether and how they were verified in
MobileSim, software, device, date, command). Files are written atomically.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path
from typing import Any, NamedTuple

from mjxbot import controllers, files
from mjxbot.errors import InputError, clip

SCHEMA = "mjxbot-gains"
SCHEMA_VERSION = 3
READS_VERSIONS = (1, 2, 3)
ROBOT_BEFORE_VERSION_3 = "peoplebot-sh"  # files from before other robots are its
FIELDS = ("schema", "schema_version", "controller", "robot", "gains", "units", "setpoint_mm",
          "control_period_ms", "fsm", "tuning", "evaluation", "verification", "software",
          "device",
          "created", "command", "resumed_with")


class GainsFile(NamedTuple):
    gains: dict[str, float]  # every parameter of the controller, by name
    controller: str  # the controller's name (`mjxbot.controllers.get`)
    record: dict[str, Any]
    robot: str | None = None  # the robot they are for (None: any, as the seed's gains)


def resolve(spec: str, controller: str | None = None) -> GainsFile:
    """``"seed"`` (the report's hand-tuned gains), ``"defaults"`` (the controller's own
    defaults) or the path of a gains file."""
    if spec in ("seed", "defaults"):
        name = controller or "seed"
        if spec == "seed" and name not in ("seed", "fixed"):
            raise InputError(f"'seed' gains are the seed PID's; the {name} controller "
                             "takes 'defaults' or a gains file")
        return GainsFile(controllers.get(name).defaults(), name, {})
    return load(spec)


def check_controller(chosen: GainsFile, name: str, source: str | Path) -> None:
    """Refuses to run ``chosen`` on controller ``name`` unless it takes the same
    parameters (the seed's gains run on ``fixed``; not on ``robust``)."""
    if controllers.get(name).names != controllers.get(chosen.controller).names:
        raise InputError(f"holds gains for the {chosen.controller} controller, not for "
                         f"{name}", source)


def check_robot(chosen: GainsFile, robot: str, explicit: bool, source: str | Path) -> None:
    """Refuses gains made for another robot than ``robot`` (as `models.get` takes it),
    unless the robot was named on purpose (``explicit``): then a warning says so."""
    if chosen.robot is None or chosen.robot == robot:
        return
    if not explicit:
        raise InputError(f"holds gains for the {chosen.robot} robot, not for {robot} (the "
                         f"default robot): give `robot` {chosen.robot}, or `robot` {robot} "
                         "to run them on it anyway", source)
    warnings.warn(f"{source}: gains tuned for the {chosen.robot} robot, run on {robot} as "
                  "`robot` asks", stacklevel=2)


def load(path: str | Path) -> GainsFile:
    """Reads and validates a gains file; any problem raises a one-line `InputError`."""
    path = Path(path)
    record = files.read_json(path, "gains file",
                             missing="no such gains file (use 'seed' for the report's gains)")
    if not isinstance(record, dict):
        raise InputError("a gains file is a JSON object", path)
    if record.get("schema") != SCHEMA:
        raise InputError(f"'schema' must be \"{SCHEMA}\" (is this a gains file?)", path)
    version = record.get("schema_version")
    if not _whole(version) or version not in READS_VERSIONS:
        raise InputError(f"unsupported schema_version {_shown(version)} (this mjxbot reads "
                         f"{', '.join(map(str, READS_VERSIONS))})", path)
    name = record.get("controller")
    if not isinstance(name, str) or not name:
        raise InputError(f"'controller' must name a controller ({', '.join(controllers.names())}"
                         f" or a .py file), got {_shown(name)}", path)
    try:
        ctl = controllers.get(name)
    except InputError as err:
        raise InputError(f"'controller': {err}", path) from None
    robot = record.get("robot", ROBOT_BEFORE_VERSION_3 if version < 3 else None)
    if not isinstance(robot, str) or not robot.strip() or not robot.isprintable():
        raise InputError(f"'robot' must name the robot the gains are for, got {_shown(robot)}",
                         path)
    values = record.get("gains")
    if not isinstance(values, dict):
        raise InputError("missing 'gains' object with " + ", ".join(ctl.names), path)
    gains = {}
    for parameter in ctl.parameters:
        value = values.get(parameter.name)
        if value is None:
            raise InputError(f"gains.{parameter.name} is missing", path)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise InputError(f"gains.{parameter.name} must be a number, got {_shown(value)}",
                             path)
        if not math.isfinite(value if isinstance(value, float) else _float(value)):
            raise InputError(f"gains.{parameter.name} is not finite ({_shown(value)})", path)
        gains[parameter.name] = float(value)
    problem = ctl.check(gains)
    if problem is not None:
        raise InputError(f"gains.{problem}", path)
    unknown = sorted(set(record) - set(FIELDS)) + sorted(
        f"gains.{k}" for k in set(values) - set(ctl.names))
    if unknown:
        warnings.warn(f"{path}: ignoring unknown field(s) {_shown(', '.join(unknown))}",
                      stacklevel=2)
    return GainsFile(gains, name, record, robot)


def _whole(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _float(value: int) -> float:
    """An integer as a float, inf where it is too large for one."""
    try:
        return float(value)
    except OverflowError:
        return math.inf


def _shown(value) -> str:
    """A value of the file quoted in a message: one line, cut short."""
    if _whole(value) and abs(value) >= 10**30:
        return f"a number of {len(str(abs(value)))} digits"
    return clip(repr(value), 60)


def record(values: dict[str, float], controller: str, robot: str, control_period_ms: int,
           tuning: dict | None, evaluation: dict | None, provenance: dict[str, Any],
           command: str, resumed_with: list[str], verification: dict | None = None) -> dict:
    """A gains file's content for ``robot`` (as `models.get` takes it). ``provenance``
    holds ``software``, ``device``, ``created``; ``verification`` says whether and how the
    gains were checked in MobileSim."""
    ctl = controllers.get(controller)
    fsm = ctl.fsm
    content = {
        "schema": SCHEMA, "schema_version": SCHEMA_VERSION, "controller": controller,
        "robot": robot, "gains": {p.name: float(values[p.name]) + 0.0 for p in ctl.parameters},
        "units": {p.name: p.unit for p in ctl.parameters},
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
