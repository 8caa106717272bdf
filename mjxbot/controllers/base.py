"""What every controller shares: its parameters, the cycle's inputs and outputs, and the
FSM vocabulary of the seed (states, sectors, thresholds) in ARIA's units (mm, deg, ms).

A controller is a `Controller`: it declares its parameters (`Parameter`: name, default,
the range a gains file may hold, the range the optimiser searches and on which scale),
builds its state (`init`) and runs one 100 ms cycle as a pure function of pytrees
(`step`): parameters, state and an `Observation` in, the next state, a `Command` and the
sector `Readings` out. Parameters are a dict of arrays (one value per robot in a batch),
traced, so new values never recompile. `mode` says which FSM state a controller's state
is in, for the metrics; `header` writes its parameters as an ARIA C++ header, and
`twin` says where its C++ twin is (`Twin`), where it has one.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from mjxbot.controllers import crand
from mjxbot.errors import InputError
from mjxbot.robot import aria
from mjxbot.robot.model import RobotModel, SonarTable

# The FSM states of the seed, and the one more that a controller may add (RECOVER: backing
# off after a stall). Every controller reports its state as one of these.
WANDER, FOLLOW_WALL_LEFT, FOLLOW_WALL_RIGHT, OBSTACLE_INFRONT, TURN_RANDOMLY, RECOVER = range(6)
STATE_NAMES = ("WANDER", "FOLLOW_WALL_LEFT", "FOLLOW_WALL_RIGHT", "OBSTACLE_INFRONT",
               "TURN_RANDOMLY", "RECOVER")
RAND_MAX = crand.RAND_MAX  # glibc's: the draws are raw rand() values in [0, RAND_MAX]

Params = dict[str, Any]  # parameter name -> value (a float, or an array over robots)
# Where the built-in controllers' C++ twins are.
ARIA_CPP = Path(__file__).resolve().parent.parent / "aria_cpp"


@dataclasses.dataclass(frozen=True)
class Twin:
    """A controller's C++ twin: its ``sources``, the ``header`` that declares its ARIA
    action class ``cls`` (the last source's name with ``.h``), and a macro its programs
    are compiled with (``define``, or None)."""

    sources: tuple[Path, ...]
    cls: str
    define: str | None = None

    @property
    def header(self) -> Path:
        return self.sources[-1].with_suffix(".h")

    @property
    def folder(self) -> Path:
        return self.sources[-1].parent


@dataclasses.dataclass(frozen=True)
class Parameter:
    """One number a controller reads.

    ``valid``: the values a gains file may hold; ``search``: the range the optimiser
    explores (None: not tuned, kept at its value), on a ``"log"`` or ``"linear"`` scale.
    """

    name: str
    default: float
    valid: tuple[float, float]
    search: tuple[float, float] | None = None
    scale: str = "log"
    unit: str = ""

    @property
    def tuned(self) -> bool:
        return self.search is not None

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name.isidentifier():
            raise ValueError(f"parameter name {self.name!r} is not a name")
        numbers = (self.default, *self.valid, *(self.search or ()))
        if not all(isinstance(v, int | float) and math.isfinite(v) for v in numbers):
            raise ValueError(f"{self.name}: default, valid and search must be finite numbers")
        low, high = self.valid
        if not low <= self.default <= high:
            raise ValueError(f"{self.name}: default {self.default} outside {self.valid}")
        if self.scale not in ("log", "linear"):
            raise ValueError(f"{self.name}: scale must be 'log' or 'linear'")
        if self.search is not None:
            s_low, s_high = self.search
            if not (low <= s_low < s_high <= high) or (self.scale == "log" and s_low <= 0):
                raise ValueError(f"{self.name}: search range {self.search} is not inside "
                                 f"{self.valid} (and positive on a log scale)")


class FsmParams(NamedTuple):
    """The seed's thresholds and sectors (header #defines and literals of ``fire``)."""

    full_speed_mm_s: float = 500.0
    obstacle_distance_mm: float = 100.0
    obstacle_lookahead_mm: float = 1000.0  # the "+ 1000" added to OBSTACLE_DISTANCE
    find_wall_distance_mm: float = 1000.0
    follow_wall_distance_mm: float = 500.0
    avoid_turn_deg: float = 30.0
    wander_min_mm: int = 500
    wander_max_mm: int = 1500
    turn_min_deg: int = 20
    turn_max_deg: int = 160
    turn_duration_ms: int = 2000
    left_sector: tuple[float, float] = (-20.0, 100.0)
    right_sector: tuple[float, float] = (-100.0, 20.0)
    front_sector: tuple[float, float] = (-20.0, 20.0)


NO_SCAN = np.zeros(0, np.float32)
NO_MOUNT = np.zeros(2, np.float32)


class Observation(NamedTuple):
    """What a controller reads in one cycle (ARIA's view of the robot)."""

    sonar_mm: jnp.ndarray  # (N,) latest range of every transducer, whole mm
    sonar: SonarTable  # ARIA's sonar table: each transducer's x, y (mm) and heading (deg)
    x_mm: jnp.ndarray  # odometric pose
    y_mm: jnp.ndarray
    th_deg: jnp.ndarray
    time_ms: jnp.ndarray  # int32, the cycle's time stamp
    stalled: jnp.ndarray  # bool: ARIA's isLeftMotorStalled() || isRightMotorStalled()
    # The laser's scan as ARIA's ArLaser holds it (getRawReadings()), for a controller
    # that reads the laser (`Controller.sensor`); empty for the others:
    laser_mm: jnp.ndarray = NO_SCAN  # (N,) each reading's range, whole mm (a miss: max)
    laser_deg: jnp.ndarray = NO_SCAN  # (N,) its bearing, ARIA's label (deg, from the
    #                                    laser's heading, first to last)
    laser_xy_mm: jnp.ndarray = NO_MOUNT  # (2,) the laser on the robot, as ARIA's
    #                                       parameter file puts it (getSensorPositionX/Y)


class Command(NamedTuple):
    """The action's desired state: ``setVel(speed)`` and ``setDeltaHeading(delta)``."""

    speed_mm_s: jnp.ndarray  # int32
    delta_heading_deg: jnp.ndarray


class Readings(NamedTuple):
    """The three sector readings of a cycle (mm; -1 for an empty sector)."""

    left: jnp.ndarray
    right: jnp.ndarray
    front: jnp.ndarray


class Draws(NamedTuple):
    """The next three raw ``rand()`` values, in [0, RAND_MAX], in the order a cycle's
    calls take them."""

    first: jnp.ndarray  # int32
    second: jnp.ndarray  # int32
    third: jnp.ndarray  # int32


def draws(rand: crand.State) -> Draws:
    """The next three ``rand()`` values (not yet consumed)."""
    first, second, third = crand.peek(rand)
    return Draws(first, second, third)


def random_between(raw, low, high):
    """The seed's ``rand() % (max - min + 1) + min`` on a raw draw."""
    return raw % (high - low + 1) + low


def read_sectors(obs: Observation, params: FsmParams) -> Readings:
    """``getClosestSonarRange`` for the seed's left, right and front sectors, over the
    robot's sonar table."""
    th = jnp.asarray(obs.sonar.th_deg, obs.sonar_mm.dtype)

    def sector(bounds):
        return aria.closest_sonar_range(obs.sonar_mm, th, bounds[0], bounds[1])

    return Readings(sector(params.left_sector), sector(params.right_sector),
                    sector(params.front_sector))


def where_tree(condition, if_true, if_false):
    """``jnp.where`` over two pytrees of the same structure."""
    return jax.tree.map(lambda a, b: jnp.where(condition, a, b), if_true, if_false)


class Controller:
    """A controller: its name, parameters, state and one pure cycle (see the module)."""

    name: str = ""
    parameters: tuple[Parameter, ...] = ()
    fsm: FsmParams = FsmParams()
    # Its C++ twin (see `twin`): its files, in ``cpp_dir`` (None: mjxbot/aria_cpp/; a
    # controller loaded from a file: that file's folder), the ArAction class its header
    # declares and a macro its programs are compiled with.
    cpp_sources: tuple[str, ...] = ()
    cpp_class: str = ""
    cpp_define: str | None = None
    cpp_dir: Path | None = None
    sensor: str = "sonar"  # what it reads: a robot without one cannot run it

    # --- parameters --------------------------------------------------------------------

    def parameter(self, name: str) -> Parameter:
        for p in self.parameters:
            if p.name == name:
                return p
        raise KeyError(name)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parameters)

    def defaults(self) -> dict[str, float]:
        return {p.name: float(p.default) for p in self.parameters}

    def derive(self, values: dict[str, float]) -> dict[str, float]:
        """A point the optimiser proposes, completed: parameters that it does not search
        but that follow from those it does (default: none do)."""
        return dict(values)

    def check(self, values: dict[str, float]) -> str | None:
        """What is wrong with a full set of values (None: nothing)."""
        for p in self.parameters:
            v = values[p.name]
            if not math.isfinite(v):
                return f"{p.name} is not finite ({v})"
            if not p.valid[0] <= v <= p.valid[1]:
                return f"{p.name} = {v} is outside [{p.valid[0]:g}, {p.valid[1]:g}]"
        return None

    def describe(self, values: dict[str, float]) -> str:
        """The values on one line."""
        return " ".join(f"{name}={float(values[name]) + 0.0:.4g}" for name in self.names)

    def unfit(self, robot: RobotModel) -> str | None:
        """Why the controller cannot run on ``robot`` (None: it can): it lacks the
        sensor the controller reads."""
        missing = ((self.sensor == "sonar" and not robot.has_sonar)
                   or (self.sensor == "laser" and robot.laser is None))
        if missing:
            return (f"the {self.name} controller reads {self.sensor}, and the {robot.name} "
                    "robot has none")
        return None

    # --- the cycle ----------------------------------------------------------------------

    def init(self, srand, dtype=jnp.float32):
        """The state before the first cycle, its ``rand()`` seeded with ``srand``."""
        raise NotImplementedError

    def step(self, params: Params, state, obs: Observation):
        """One cycle: ``(next state, Command, Readings)``."""
        raise NotImplementedError

    def mode(self, state) -> jnp.ndarray:
        """The FSM state (one of `STATE_NAMES`) that ``state`` is in."""
        return state.mode

    def cpp_state(self, state) -> dict[str, jnp.ndarray]:
        """The parts of ``state`` that the C++ twin's ``printState`` writes, by name, in
        its order (default: none), for `mjxbot parity` to compare beside the outputs."""
        return {}

    # --- the C++ twin -------------------------------------------------------------------

    def twin(self) -> Twin | None:
        """Where its C++ twin is (None: it has none)."""
        if not self.cpp_sources:
            return None
        if not self.cpp_class:
            raise InputError(f"the {self.name} controller names its C++ twin's files "
                             "(cpp_sources) but not its ArAction class (cpp_class)")
        folder = ARIA_CPP if self.cpp_dir is None else Path(self.cpp_dir)
        return Twin(tuple(folder / name for name in self.cpp_sources), self.cpp_class,
                    self.cpp_define)

    # --- export -------------------------------------------------------------------------

    def header(self, values: dict[str, float], notes: dict[str, str]) -> str:
        """The parameters as an ARIA C++ header (constants, and how to use them)."""
        raise NotImplementedError(f"the {self.name} controller has no C++ header")

    @property
    def writes_header(self) -> bool:
        """Whether it has a `header` of its own."""
        return type(self).header is not Controller.header

    def __repr__(self) -> str:
        return f"<controller {self.name}>"
