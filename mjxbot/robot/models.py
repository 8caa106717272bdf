"""The robot models by name: MobileSim's built-in ones (`mjxbot.robot.catalog`), and a
user's own from a model file in MobileSim's syntax (``FILE:NAME``,
`mjxbot.robot.stagefile`)."""

from __future__ import annotations

import functools

from mjxbot.errors import InputError
from mjxbot.robot import catalog, model, stagefile
from mjxbot.robot.model import RobotModel

DEFAULT = "peoplebot-sh"  # the report's robot
BUILTIN_SOURCE = "MobileSim 0.9.8"


def names() -> tuple[str, ...]:
    """The built-in models' names, as MobileSim's ``-r`` takes them."""
    return tuple(catalog.MODELS)


@functools.cache
def builtin(name: str) -> RobotModel:
    """A built-in model (built once: models are immutable)."""
    spec = catalog.MODELS[name]
    return model.build(name, spec, catalog.ARIA[spec.subtype], BUILTIN_SOURCE)


def get(spec: str) -> RobotModel:
    """A built-in model by name, or ``FILE:NAME``: model NAME of a MobileSim model file
    (which may derive from the built-in models). Unknown names list the known ones."""
    if spec in catalog.MODELS:
        return builtin(spec)
    path, sep, name = spec.rpartition(":")
    if sep and path:
        return stagefile.load_model(path, name)
    raise InputError(f"unknown robot '{spec}': one of {', '.join(names())}, or FILE:NAME "
                     "for model NAME of a MobileSim model file")


def spec_of(robot: RobotModel) -> str:
    """What `get` takes to give ``robot`` again: its name, or FILE:NAME for a user's."""
    return robot.name if robot.source == BUILTIN_SOURCE else f"{robot.source}:{robot.name}"
