"""The ROS 2 parameter format: a gains file as a ``<node>: ros__parameters:`` YAML.

Every parameter of the gains file's controller is written, whatever the controller
(as doubles: a ROS 2 parameter keeps the type it was declared with), under
``control_toolbox``'s ``PidROS`` names where they exist: ``p``, ``i``, ``d``, and the
integrator clamp as ``i_clamp_max`` / ``i_clamp_min`` (mjxbot's ``i_max`` / ``i_min``);
other names are kept as they are. The controller's name goes beside them as
``controller``; each parameter's unit is said in the file's header comment.
"""

from __future__ import annotations

import math
import re
from typing import Any

from mjxbot import controllers, gains
from mjxbot.errors import InputError

# mjxbot's name -> control_toolbox's (PidROS parameters).
CONTROL_TOOLBOX_NAMES = {"p": "p", "i": "i", "d": "d", "i_max": "i_clamp_max",
                         "i_min": "i_clamp_min"}
# A node name, optionally with a namespace ("/robot1/wall_follower"), or ROS's "/**".
NODE_PATTERN = re.compile(r"/\*\*|/?(?:[A-Za-z_][A-Za-z0-9_]*/)*[A-Za-z_][A-Za-z0-9_]*")


def ros_name(name: str) -> str:
    """A parameter's name in the ROS 2 file."""
    return CONTROL_TOOLBOX_NAMES.get(name, name)


def parameters(chosen: gains.GainsFile) -> dict[str, Any]:
    """Every parameter of a gains file's controller, under control_toolbox's names."""
    params: dict[str, Any] = {}
    for name, value in chosen.gains.items():
        value = float(value)
        if not math.isfinite(value):
            raise InputError(f"gains.{name} is not finite ({value}): a ROS 2 parameter "
                             "must be")
        params[ros_name(name)] = value + 0.0  # no "-0.0"
    params["controller"] = chosen.controller
    return params


def _units(controller: str) -> list[str]:
    try:
        declared = controllers.get(controller).parameters
    except InputError:
        return []
    return [f"#   {ros_name(p.name)}: {p.unit}" for p in declared if p.unit]


def ros2_params_text(chosen: gains.GainsFile, node: str, source: str) -> str:
    """The ROS 2 parameter file of a gains file for node ``node``."""
    import yaml

    if not NODE_PATTERN.fullmatch(node):
        raise InputError(f"`node` '{node[:40]}' is not a ROS 2 node name (letters, digits "
                         "and '_', not starting with a digit; a namespace with '/')")
    record = chosen.record or {}
    header = [
        f"# ROS 2 parameters of mjxbot's {chosen.controller} controller, from {source}.",
        "# Names as control_toolbox's PidROS takes them where it has them (i_clamp_max,",
        "# i_clamp_min: the integrator clamp). Units (per 100 ms control cycle):",
        *_units(chosen.controller),
        f"# tuned with: {record.get('command', 'unknown')}",
        f"# created: {record.get('created', 'unknown')}",
    ]
    body = yaml.safe_dump({node: {"ros__parameters": parameters(chosen)}},
                          sort_keys=False, default_flow_style=False)
    return "\n".join(header) + "\n" + body
