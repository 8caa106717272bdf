"""Controllers: the built-in ones by name, and a user's own from a Python file.

``get("seed")``, ``get("fixed")``, ``get("robust")``, ``get("laser")``, or
``get("path/to/file.py")``: a file that defines ``CONTROLLER``, an instance of
`Controller` (see docs/CONTROLLERS.md). A controller is named in settings by that
string, so configurations stay hashable and a run's checkpoint and gains file can name
it. A file's controller finds its C++ twin's files beside it (unless it sets
``cpp_dir``). A file is loaded once and again only when it changes (as Python keeps its
imported modules), so every lookup of a name during one run gives the same controller.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

from mjxbot.config import CONTROLLER_NAMES
from mjxbot.controllers.base import (
    FOLLOW_WALL_LEFT,
    FOLLOW_WALL_RIGHT,
    NO_SCAN,
    OBSTACLE_INFRONT,
    RECOVER,
    STATE_NAMES,
    TURN_RANDOMLY,
    WANDER,
    Command,
    Controller,
    FsmParams,
    Observation,
    Parameter,
    Params,
    Readings,
    Twin,
)
from mjxbot.controllers.laser import LASER
from mjxbot.controllers.robust import ROBUST
from mjxbot.controllers.seed import FIXED, SEED, SEED_GAINS
from mjxbot.errors import InputError

BUILTIN: dict[str, Controller] = {c.name: c for c in (SEED, FIXED, ROBUST, LASER)}
assert tuple(BUILTIN) == CONTROLLER_NAMES
# Controllers loaded from files: the file's resolved path -> (its size and time, the
# controller), reloaded once the file changes.
_LOADED: dict[Path, tuple[tuple[int, int], Controller]] = {}

__all__ = [
    "BUILTIN",
    "FIXED",
    "FOLLOW_WALL_LEFT",
    "FOLLOW_WALL_RIGHT",
    "LASER",
    "NO_SCAN",
    "OBSTACLE_INFRONT",
    "RECOVER",
    "ROBUST",
    "SEED",
    "SEED_GAINS",
    "STATE_NAMES",
    "TURN_RANDOMLY",
    "WANDER",
    "Command",
    "Controller",
    "FsmParams",
    "Observation",
    "Parameter",
    "Params",
    "Readings",
    "Twin",
    "get",
    "names",
]


def names() -> tuple[str, ...]:
    return tuple(BUILTIN)


def get(spec: str) -> Controller:
    """A built-in controller by name, or the ``CONTROLLER`` of a Python file."""
    if spec in BUILTIN:
        return BUILTIN[spec]
    if not spec.endswith(".py"):
        raise InputError(f"unknown controller '{spec}': one of {', '.join(BUILTIN)} or a "
                         ".py file defining CONTROLLER")
    path = Path(spec)
    try:
        info = path.resolve().stat()
    except OSError:
        raise InputError("no such controller file", path) from None
    version = (info.st_size, info.st_mtime_ns)
    loaded = _LOADED.get(path.resolve())
    if loaded is None or loaded[0] != version:
        loaded = _LOADED[path.resolve()] = (version, _load(path))
    return loaded[1]


def _load(path: Path) -> Controller:
    if not path.is_file():
        raise InputError("no such controller file", path)
    module_spec = importlib.util.spec_from_file_location(f"mjxbot_user_{path.stem}", path)
    module = importlib.util.module_from_spec(module_spec)
    try:
        module_spec.loader.exec_module(module)
    except Exception as err:  # a user's file: any error in it is reported in one line
        raise InputError(f"cannot load the controller: {type(err).__name__}: {err}",
                         path) from None
    found = getattr(module, "CONTROLLER", None)
    if not isinstance(found, Controller):
        raise InputError("defines no CONTROLLER (an instance of "
                         "mjxbot.controllers.Controller)", path)
    if not found.name:
        raise InputError("its CONTROLLER has no name", path)
    if found.cpp_sources and found.cpp_dir is None:
        found.cpp_dir = path.resolve().parent
    return found
