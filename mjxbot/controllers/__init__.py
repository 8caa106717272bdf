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
import sys
import traceback
from pathlib import Path

import numpy as np

from mjxbot import files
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
from mjxbot.errors import InputError, clip, warnings_held

BUILTIN: dict[str, Controller] = {c.name: c for c in (SEED, FIXED, ROBUST, LASER)}
assert tuple(BUILTIN) == CONTROLLER_NAMES
# Controllers loaded from files: the file's resolved path -> (its size and time, the
# controller), reloaded once the file changes.
_LOADED: dict[Path, tuple[tuple[int, int], Controller]] = {}
MAX_FILE_BYTES = 256 * 2**10  # a controller file: thousands of lines (each traced)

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
        raise InputError(f"unknown controller '{clip(spec)}': one of {', '.join(BUILTIN)} "
                         "or a .py file defining CONTROLLER")
    path = Path(spec)
    try:
        info = path.resolve().stat()
    except (OSError, ValueError, RuntimeError):  # ValueError: a NUL; RuntimeError: a loop
        raise InputError("no such controller file", path) from None
    version = (info.st_size, info.st_mtime_ns)
    loaded = _LOADED.get(path.resolve())
    if loaded is None or loaded[0] != version:
        loaded = _LOADED[path.resolve()] = (version, _load(path))
    return loaded[1]


def _load(path: Path) -> Controller:
    """The ``CONTROLLER`` of a file, checked: its attributes, and one cycle traced (no
    computation) on the default robot, so that a broken file is refused now, in one line
    naming its line, rather than in the middle of a compilation."""
    source = files.read_bytes(path, "controller file", MAX_FILE_BYTES,
                              missing="no such controller file")
    module_spec = importlib.util.spec_from_file_location(f"mjxbot_user_{path.stem}", path)
    module = importlib.util.module_from_spec(module_spec)
    sys.modules[module_spec.name] = module  # as an import would (dataclasses look it up)
    with warnings_held():  # e.g. a SyntaxWarning: shown only if the file loads and runs
        try:
            exec(compile(source, str(path), "exec", dont_inherit=True), module.__dict__)
        except (Exception, SystemExit) as err:  # a user's file: any error in it is one line
            del sys.modules[module_spec.name]
            raise InputError(f"cannot load the controller: {_why(err)}", path,
                             _line_in(err, path)) from None
        found = getattr(module, "CONTROLLER", None)
        if not isinstance(found, Controller):
            raise InputError("defines no CONTROLLER (an instance of "
                             "mjxbot.controllers.Controller)", path)
        _check(found, path)
        if found.cpp_sources and found.cpp_dir is None:
            found.cpp_dir = path.resolve().parent
        _trace(found, path)
    return found


def _why(err: BaseException) -> str:
    text = err.msg if isinstance(err, SyntaxError) else str(err)
    return clip(f"{type(err).__name__}: {text}" if text else type(err).__name__, 200)


def _line_in(err: BaseException, path: Path) -> int | None:
    """The line of the file where ``err`` arose (the innermost of its frames there)."""
    if isinstance(err, SyntaxError) and err.filename == str(path) and err.lineno:
        return err.lineno
    lines = [frame.lineno for frame in traceback.extract_tb(err.__traceback__)
             if frame.filename == str(path)]
    return lines[-1] if lines else None


def _check(found: Controller, path: Path) -> None:
    """The attributes the simulator and the tuner read, of the types they take."""
    if not isinstance(found.name, str) or not found.name or not found.name.isprintable():
        raise InputError(f"its CONTROLLER's name must be a word, got {clip(repr(found.name))}",
                         path)
    parameters = found.parameters
    if not isinstance(parameters, tuple | list) or not all(
            isinstance(p, Parameter) for p in parameters):
        raise InputError("its CONTROLLER's parameters must be a tuple of "
                         "mjxbot.controllers.Parameter", path)
    names = [p.name for p in parameters]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise InputError(f"its CONTROLLER declares parameter {clip(twice[0])} twice", path)
    for attribute, kind in (("fsm", FsmParams), ("sensor", str), ("cpp_sources", tuple)):
        if not isinstance(getattr(found, attribute), kind):
            raise InputError(f"its CONTROLLER's {attribute} must be a {kind.__name__}", path)


def _trace(found: Controller, path: Path) -> None:
    """``init``, ``mode`` and ``step`` traced for one robot: ``step`` must give the next
    state (as ``init``'s: the rollout carries it), a `Command` and `Readings` of scalars."""
    import jax
    import jax.numpy as jnp

    from mjxbot.robot import models

    robot = models.builtin(models.DEFAULT)
    obs = Observation(sonar_mm=jnp.zeros(len(robot.sonar), jnp.float32), sonar=robot.sonar,
                      x_mm=jnp.float32(0), y_mm=jnp.float32(0), th_deg=jnp.float32(0),
                      time_ms=jnp.int32(0), stalled=jnp.bool_(False))
    if found.sensor == "laser":  # a scan of a SICK LMS200's 181 readings
        obs = obs._replace(laser_mm=jnp.zeros(181, jnp.float32),
                           laser_deg=jnp.linspace(-90.0, 90.0, 181, dtype=jnp.float32),
                           laser_xy_mm=jnp.zeros(2, jnp.float32))
    params = {p.name: jnp.float32(p.default) for p in found.parameters}

    def cycle(params):
        state = found.init(jnp.uint32(1))
        return state, found.mode(state), found.step(params, state, obs)

    try:
        state, mode, out = jax.eval_shape(cycle, params)
    except Exception as err:
        raise InputError(f"its CONTROLLER cannot run a cycle: {_why(err)}", path,
                         _line_in(err, path)) from None
    problem = None
    if not (isinstance(out, tuple) and len(out) == 3):
        problem = "step must return (state, Command, Readings)"
    elif not isinstance(out[1], Command) or not isinstance(out[2], Readings):
        problem = "step must return a Command and a Readings after the state"
    elif _shapes(out[0]) != _shapes(state):
        problem = "step must return a state like init's (the same arrays, shapes and types)"
    elif any(np.shape(v) != () for v in (*out[1], *out[2], mode)):
        problem = "mode and the Command's and Readings' fields must be scalars for one robot"
    if problem is not None:
        raise InputError(f"its CONTROLLER's {problem}", path)


def _shapes(tree):
    import jax

    leaves, structure = jax.tree.flatten(tree)
    return structure, [(np.shape(v), np.dtype(getattr(v, "dtype", type(v)))) for v in leaves]
