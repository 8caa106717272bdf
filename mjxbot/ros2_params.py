"""The ROS 2 parameter format: a gains file as a ``<node>: ros__parameters:`` YAML.

Every parameter the gains file's ``gains`` object holds is written, whatever the
controller (numbers as doubles, nested objects as nested parameter namespaces), under
``control_toolbox``'s ``PidROS`` names where they exist: ``p``, ``i``, ``d``, and the
integrator clamp as ``i_clamp_max`` / ``i_clamp_min`` (mjxbot's ``i_max`` / ``i_min``);
other names are kept as they are. The controller variant goes beside them as
``controller``. Units are the seed's (degrees of heading change per 100 ms cycle per mm),
said in the file's header comment.
"""

from __future__ import annotations

import math
import re
from typing import Any

from mjxbot import gains
from mjxbot.errors import InputError

# mjxbot's name -> control_toolbox's (PidROS parameters).
CONTROL_TOOLBOX_NAMES = {"p": "p", "i": "i", "d": "d", "i_max": "i_clamp_max",
                         "i_min": "i_clamp_min"}
# A node name, optionally with a namespace ("/robot1/wall_follower"), or ROS's "/**".
NODE_PATTERN = re.compile(r"/\*\*|/?(?:[A-Za-z_][A-Za-z0-9_]*/)*[A-Za-z_][A-Za-z0-9_]*")


def _parameter(value: Any, where: str) -> Any:
    if isinstance(value, dict):
        return {CONTROL_TOOLBOX_NAMES.get(k, k): _parameter(v, f"{where}.{k}")
                for k, v in value.items()}
    if isinstance(value, bool | str):
        return value
    if isinstance(value, int | float):
        if not math.isfinite(value):
            raise InputError(f"{where} is not finite ({value}): ROS 2 parameters must be")
        return float(value) + 0.0  # no "-0.0"; a ROS 2 double: its type is fixed once declared
    raise InputError(f"{where} is {type(value).__name__}, not a number: cannot be a ROS 2 "
                     "parameter")


def parameters(chosen: gains.GainsFile) -> dict[str, Any]:
    """The tuned parameters of a gains file, under control_toolbox's names."""
    values = chosen.record.get("gains") if chosen.record else None
    if not isinstance(values, dict):
        values = {k: float(v) for k, v in chosen.gains._asdict().items()}
    params = _parameter(values, "gains")
    params["controller"] = chosen.variant
    return params


def ros2_params_text(chosen: gains.GainsFile, node: str, source: str) -> str:
    """The ROS 2 parameter file of a gains file for node ``node``."""
    import yaml

    if not NODE_PATTERN.fullmatch(node):
        raise InputError(f"--node '{node[:40]}' is not a ROS 2 node name (letters, digits "
                         "and '_', not starting with a digit; a namespace with '/')")
    record = chosen.record or {}
    header = [
        f"# ROS 2 parameters of the {chosen.variant} wall-follower's PID, from {source}.",
        "# Names as control_toolbox's PidROS takes them (i_clamp_max/i_clamp_min: the",
        "# integrator clamp). Units: degrees of heading change per 100 ms cycle per mm of",
        "# error (i: per mm of summed error; d: per mm of change; clamps in mm).",
        f"# tuned with: {record.get('command', 'unknown')}",
        f"# created: {record.get('created', 'unknown')}",
    ]
    body = yaml.safe_dump({node: {"ros__parameters": parameters(chosen)}},
                          sort_keys=False, default_flow_style=False)
    return "\n".join(header) + "\n" + body
