"""A controller against its C++ twin, cycle by cycle (`mjxbot parity`).

The twin (the files, class and macro its Python declares: `Controller.twin`) is compiled
with ``aria_cpp/standin/parity_harness.cpp`` against the ARIA stand-in of that folder, and
both sides run the same random cycles: every field of an `Observation` (the robot's
tables as they are; readings, pose, clock and stall flags drawn by `random_cycles`), the
JAX side in one jitted `jax.lax.scan`, the C++ side one cycle per line of its input; a
controller that reads the laser gets the robot's laser as ARIA gives it (the bearings and
mount of `LASER_FIELDS`) and random scans as wide as it. Both
draw from glibc's ``rand()`` after the same ``srand``. Compared: the FSM state, the
command and the sector readings of every cycle, the state the twin prints beside them
(`Controller.cpp_state`), and the parameters the twin declares.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import itertools
import re
import subprocess
from collections.abc import Callable
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from mjxbot.controllers.base import ARIA_CPP, Controller, Observation, Params, Twin
from mjxbot.errors import InputError
from mjxbot.mobilesim import tools
from mjxbot.robot.model import UNREPORTED_MM, RobotModel
from mjxbot.world import laser

STANDIN = ARIA_CPP / "standin"
HARNESS = STANDIN / "parity_harness.cpp"
# What every cycle gives, on both sides: the twin's currentState, its desired velocity and
# heading change, and its leftSonar, rightSonar and frontSonar.
OUTPUTS = ("state", "speed", "delta_heading", "left", "right", "front")
# float32 (JAX) against double (C++): integers compare exactly, the rest within this.
ABSOLUTE_TOLERANCE = 1e-2
RELATIVE_TOLERANCE = 1e-5
PERIOD_MS = 100
# The Observation's fields of a controller that reads the laser (the others' are empty).
LASER_FIELDS = ("laser_mm", "laser_deg", "laser_xy_mm")
SONAR_WALL_DEG, LASER_WALL_DEG = 60.0, 90.0  # a wall is seen within up to this of it
NUMBER = re.compile(r"(?<![\w.])\d+(?:\.\d+)?(?![\w.])")  # a literal in C++ code


# --- compiling the twin ----------------------------------------------------------------------

def compile_twin(twin: Twin, build_dir: Path, gains_header: Path | None = None) -> Path:
    """The parity harness for ``twin``, compiled against the ARIA stand-in (once: the
    program is kept in ``build_dir`` under a name made of its inputs' contents)."""
    gxx = tools.which("g++")
    if gxx is None:
        raise InputError("g++ not found: the controller's C++ twin cannot be compiled "
                         "(install g++, e.g. apt-get install g++)")
    missing = [p for p in (*twin.sources, twin.header) if not p.is_file()]
    if missing:
        raise InputError("the C++ twin's file is missing", missing[0])
    flags = ["-std=c++17", "-O1", "-Wall", "-I", str(STANDIN), "-I", str(ARIA_CPP),
             *tools.twin_flags(twin)]
    if gains_header is not None:
        flags.append(f'-DMJXBOT_GAINS_HEADER="{Path(gains_header).resolve()}"')
    digest = hashlib.sha256(" ".join(flags).encode())
    headers = {*STANDIN.glob("*.h"), *ARIA_CPP.glob("*.h"), *twin.folder.glob("*.h")}
    for path in (HARNESS, *twin.sources, *sorted(headers)):
        digest.update(path.read_bytes())
    if gains_header is not None:
        digest.update(Path(gains_header).read_bytes())
    exe = Path(build_dir) / f"parity-{twin.sources[-1].stem}-{digest.hexdigest()[:12]}"
    if exe.exists():
        return exe
    exe.parent.mkdir(parents=True, exist_ok=True)
    partial = exe.with_name(f"{exe.name}.partial")
    done = subprocess.run([str(gxx), *flags, "-o", str(partial), str(HARNESS),
                           *(str(s) for s in twin.sources)],
                          capture_output=True, text=True, check=False)
    if done.returncode != 0:
        first = next((line for line in done.stderr.splitlines() if "error" in line),
                     done.stderr.strip()[-300:])
        raise InputError(f"compiling the C++ twin against the ARIA stand-in failed: {first}",
                         twin.sources[-1])
    partial.replace(exe)
    return exe


# --- random cycles -------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class Plan:
    """One sequence's shape, shared by its fields: segments of cycles, each with a
    regime of readings, a speed and a heading."""

    starts: np.ndarray  # (S,) first cycle of each segment
    regime: np.ndarray  # (T,) the regime of each cycle
    speed: np.ndarray  # (T,) mm per cycle
    heading: np.ndarray  # (T,) rad


REGIMES = ("open", "wall", "corridor", "sudden_wall", "thresholds", "chaos")
REGIME_WEIGHTS = (0.12, 0.32, 0.1, 0.1, 0.3, 0.06)


def _plan(rng: np.random.Generator, cycles: int) -> Plan:
    regime, speed, heading = (np.empty(cycles, int), np.empty(cycles), np.empty(cycles))
    starts, t = [], 0
    while t < cycles:
        kind = rng.choice(3, p=(0.7, 0.25, 0.05))  # short, medium and long runs
        length = int(rng.integers(*((1, 31), (30, 121), (120, 401))[kind]))
        starts.append(t)
        regime[t:t + length] = rng.choice(len(REGIMES), p=REGIME_WEIGHTS)
        speed[t:t + length] = 0.0 if rng.random() < 0.1 else rng.uniform(20, 150)
        heading[t:t + length] = rng.uniform(-np.pi, np.pi)
        t += length
    return Plan(np.array(starts), regime, speed, heading)


def _round(rng, n: int, marks: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """Readings where a controller's thresholds are, or one off: mostly on its
    `landmarks` (numbers in its code, then their sums), else a multiple of 50 up to
    2.5 m."""
    pools = [pool for pool in marks if len(pool)] + [50 * np.arange(51)]
    share = np.array([*[0.4, 0.45][:len(pools) - 1], 0.15])
    kind = rng.choice(len(pools), n, p=share / share.sum())
    values = np.array([rng.choice(pools[k]) for k in kind], int).reshape(n)
    return values + rng.integers(-1, 2, n)


def landmarks(twin: Twin, values: dict[str, float]) -> tuple[np.ndarray, np.ndarray]:
    """Where a controller's branches are likely to turn: the whole numbers from 10 to
    10 m in its twin's code (comments and strings left out) and among its parameters'
    values; and the sums of two of them from 100 up (``OBSTACLE_DISTANCE + 1000``)."""
    numbers = set(values.values())
    for path in (*twin.sources, twin.header):
        code = re.sub(r'//[^\n]*|/\*.*?\*/|"(?:\\.|[^"\\])*"', " ", path.read_text(),
                      flags=re.S)
        numbers.update(float(n) for n in NUMBER.findall(code))
    base = np.array(sorted(n for n in numbers if 10 <= n <= 10_000 and n == int(n)), int)
    large = base[base >= 100]
    sums = np.unique((large[:, None] + large[None]).ravel())
    return base, np.setdiff1d(sums[sums <= 10_000], base)


def _arc(rng, th_deg: np.ndarray, centre: float, widest: float = 60.0) -> np.ndarray:
    """The units facing within a random half-width of ``centre`` (deg)."""
    off = np.abs((th_deg - centre + 180.0) % 360.0 - 180.0)
    return off < rng.uniform(10.0, widest)


def _centre(rng) -> float:
    """Where something is: ahead, beside (most often), ahead to one side, or anywhere."""
    return float(rng.choice([0.0, 90.0, -90.0, 45.0, -45.0, rng.uniform(-180, 180)],
                            p=(0.2, 0.25, 0.25, 0.1, 0.1, 0.1)))


def _ranges(rng, plan: Plan, th_deg: np.ndarray, least: float, top: float, wall_deg: float,
            marks: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """(T, N) whole-mm readings of N units facing ``th_deg``, from ``least`` to ``top``
    (far: ``top``; a wall seen by the units within up to ``wall_deg`` of it): open space,
    a wall on one side that drifts nearer and farther, a corridor, a wall appearing
    ahead, round numbers on an arc of units, or noise, by the plan's segments."""
    cycles, n = len(plan.regime), len(th_deg)
    far = np.where(rng.random((cycles, n)) < 0.6, top, rng.uniform(1500, top, (cycles, n)))
    out = far.copy()
    bounds = [*plan.starts.tolist(), cycles]
    for start, end in itertools.pairwise(bounds):
        rows = slice(start, end)
        length = end - start
        regime = REGIMES[plan.regime[start]]

        def wall(centre, rows=rows, length=length):
            """A wall facing ``centre`` (deg) at a distance that drifts."""
            off = np.radians((th_deg - centre + 180.0) % 360.0 - 180.0)
            seen = _arc(rng, th_deg, centre, wall_deg)
            distance = np.abs(rng.uniform(100, 1400) + np.cumsum(
                rng.uniform(-1, 1) * rng.uniform(0, 20) + rng.normal(0, 5, length)))
            reading = distance[:, None] / np.maximum(np.cos(off), 0.2)[None]
            out[rows] = np.where(seen[None], np.minimum(reading, out[rows]), out[rows])

        if regime == "wall":
            wall(_centre(rng))
        elif regime == "corridor":
            wall(90.0)
            wall(-90.0)
        elif regime == "sudden_wall":
            appear = start + int(rng.integers(0, length))
            distance = _round(rng, 1, marks)[0] if rng.random() < 0.5 else rng.uniform(0, 1300)
            ahead = _arc(rng, th_deg, 0.0)
            out[appear:end] = np.where(ahead[None], distance, out[appear:end])
        elif regime == "thresholds":  # each cycle: ahead, and beside or anywhere
            for row in range(start, end):
                for centre in (0.0, _centre(rng)):
                    out[row, _arc(rng, th_deg, centre)] = _round(rng, 1, marks)[0]
        elif regime == "chaos":
            out[rows] = rng.uniform(0, top, (length, n))
    return np.clip(np.rint(out), least, top).astype(np.int64)


def _poses(rng, plan: Plan) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Odometry: straight runs (and stops) folded into a 5.6 m square, whole mm; the
    heading on 1/16 deg (exact in float32)."""
    step = plan.speed[:, None] * np.stack([np.cos(plan.heading), np.sin(plan.heading)], 1)
    path = rng.uniform(-2800, 2800, 2) + np.cumsum(step + rng.normal(0, 3, step.shape), 0)
    folded = np.rint(2800 - np.abs(np.mod(path + 2800, 11200) - 5600))
    th = np.degrees(plan.heading) + np.cumsum(rng.normal(0, 0.5, len(plan.heading)))
    th = np.round(((th + 180.0) % 360.0 - 180.0) * 16) / 16
    return folded[:, 0], folded[:, 1], th


def _clock(rng, cycles: int) -> np.ndarray:
    """ARIA's clock: 100 ms cycles, a tenth of them 90-110 ms, one in a hundred late by
    up to 3 s."""
    steps = np.full(cycles, PERIOD_MS)
    jitter = rng.random(cycles) < 0.1
    steps[jitter] = rng.integers(90, 111, jitter.sum())
    late = rng.random(cycles) < 0.01
    steps[late] = rng.integers(100, 3001, late.sum())
    return int(rng.integers(0, 1_000_000)) + np.cumsum(steps) - steps[0]


def _stalls(rng, plan: Plan) -> np.ndarray:
    """Bursts of stall flags (1 to 25 cycles, about one every 100 cycles), and most
    cycles of a stop."""
    cycles = len(plan.regime)
    stalled = np.zeros(cycles, bool)
    t = 0
    while t < cycles:
        t += int(rng.geometric(1 / 100))
        stalled[t:t + int(rng.integers(1, 26))] = True
        t += 25
    stopped = (plan.speed == 0) & (rng.random(cycles) < 0.7)
    return stalled | stopped


def _headings(table) -> np.ndarray:
    return np.asarray(table.th_deg, np.float64)


# How random cycles fill the Observation's fields other than tables and their readings:
# each takes (rng, plan, poses) and gives (T,) values exact in float32; and its JAX dtype.
SCALARS: dict[str, tuple[Callable, jnp.dtype]] = {
    "x_mm": (lambda rng, plan, poses: poses[0], jnp.float32),
    "y_mm": (lambda rng, plan, poses: poses[1], jnp.float32),
    "th_deg": (lambda rng, plan, poses: poses[2], jnp.float32),
    "time_ms": (lambda rng, plan, poses: _clock(rng, len(plan.regime)), jnp.int32),
    "stalled": (lambda rng, plan, poses: _stalls(rng, plan), jnp.bool_),
}


def tables(robot: RobotModel, reads_laser: bool = False) -> dict[str, object]:
    """The Observation's fields that are fixed for a robot: its tables (such as ``sonar``:
    the robot's attribute of the same name) and, for a controller that reads the laser,
    its readings' bearings and its mount as ARIA gives them (``laser_deg``,
    ``laser_xy_mm``: arrays)."""
    found = {}
    for name in Observation._fields:
        if name in SCALARS or not hasattr(robot, name):
            continue
        table = getattr(robot, name)
        if table is None:
            raise InputError(f"the {robot.name} robot has no {name}")
        found[name] = table
    if reads_laser:
        if robot.laser is None:
            raise InputError(f"the {robot.name} robot has no laser")
        found["laser_deg"] = laser.bearings_deg(robot)
        found["laser_xy_mm"] = laser.aria_mount_mm(robot.laser)
    return found


def _readings(robot: RobotModel, name: str, given: dict[str, object]):
    """For a field of readings (``<table>_mm``, ``laser_mm``): the headings (deg) of its
    units, the least and most a reading may be (the laser's: its minimum, and what a
    miss reads) and the widest half-arc a wall is seen over (the laser's, at its many
    bearings, `LASER_WALL_DEG`: wide enough for a line fit along the wall); None for any
    other field."""
    if name == "laser_mm" and "laser_deg" in given:
        return (given["laser_deg"], float(robot.laser.min_mm),
                float(laser.miss_mm(robot.laser)), LASER_WALL_DEG)
    table = given.get(name.removesuffix("_mm")) if name.endswith("_mm") else None
    if table is None:
        return None
    return (_headings(table), 0.0, float(getattr(table, "max_mm", UNREPORTED_MM)),
            SONAR_WALL_DEG)


def random_cycles(robot: RobotModel, cycles: int, seed: int,
                  marks: tuple[np.ndarray, np.ndarray] | None = None,
                  reads_laser: bool = False) -> dict[str, np.ndarray]:
    """Random values of every varying field of an `Observation` for ``cycles`` cycles
    of ``robot``: the readings of each table (``<table>_mm``: one a unit of the table,
    near and far, walls that drift and appear, readings on round numbers and on the
    ``marks`` (`landmarks`), noise) and, where ``reads_laser``, of its laser (a reading
    per bearing of its scan, within its range), and the pose, clock and stall flags of
    `SCALARS`, on one plan of segments."""
    rng = np.random.default_rng(seed)
    marks = (np.array([], int), np.array([], int)) if marks is None else marks
    plan = _plan(rng, cycles)
    poses = _poses(rng, plan)
    given = tables(robot, reads_laser)
    out = {}
    for name in Observation._fields:
        if name in given or (name in LASER_FIELDS and not reads_laser):
            continue
        field_rng = np.random.default_rng(rng.integers(2**63))
        readings = _readings(robot, name, given)
        if readings is not None:
            out[name] = _ranges(field_rng, plan, *readings, marks)
        elif name in SCALARS:
            out[name] = SCALARS[name][0](field_rng, plan, poses)
        else:
            raise InputError(f"`mjxbot parity` has no random values for the Observation "
                             f"field '{name}'")
    return out


def _dtype(name: str):
    return SCALARS[name][1] if name in SCALARS else jnp.float32  # readings: float32 mm


# --- the two sides ---------------------------------------------------------------------------

@functools.partial(jax.jit, static_argnames=("controller", "fixed"))
def _run_jax(controller: Controller, fixed: tuple, constants: dict, params: Params, srands,
             inputs):
    def one(srand, inputs):
        def body(state, cycle):
            new, command, readings = controller.step(
                params, state, Observation(**dict(fixed), **constants, **cycle))
            return new, (controller.mode(new), command.speed_mm_s,
                         command.delta_heading_deg, *readings,
                         *controller.cpp_state(new).values())

        return jax.lax.scan(body, controller.init(srand), inputs)[1]

    return jax.vmap(one)(srands, inputs)


def run_jax(controller: Controller, robot: RobotModel, params: dict[str, float],
            inputs: dict[str, np.ndarray], srands) -> dict[str, np.ndarray]:
    """Sequences of cycles ((B, T, ...) per field) through ``controller.step``, robot b's
    ``rand()`` seeded with ``srands[b]``: every output (B, T) by name, `OUTPUTS` then its
    `cpp_state`; with the laser's fields where ``inputs`` hold its readings."""
    fixed = tables(robot, "laser_mm" in inputs)
    static = tuple((k, v) for k, v in fixed.items() if not isinstance(v, np.ndarray))
    constants = {k: jnp.asarray(v) for k, v in fixed.items() if isinstance(v, np.ndarray)}
    arrays = {k: jnp.asarray(v, _dtype(k)) for k, v in inputs.items()}
    out = _run_jax(controller, static, constants,
                   {k: jnp.float32(v) for k, v in params.items()},
                   jnp.asarray(srands, jnp.uint32), arrays)
    names = [*OUTPUTS, *controller.cpp_state(controller.init(jnp.uint32(0)))]
    return {name: np.asarray(v) for name, v in zip(names, out, strict=True)}


def _table_line(name: str, table) -> str:
    """A fixed field on one line: its name, its count of values, the values (a table's:
    x, y and heading of each unit)."""
    if isinstance(table, np.ndarray):
        return f"{name} {table.size} " + " ".join(repr(float(v)) for v in table.ravel())
    return f"{name} {len(table.units)} " + " ".join(
        str(float(v)) for unit in table.units for v in unit)


def _cycle_lines(inputs: dict[str, np.ndarray]) -> list[str]:
    columns = []
    for name, values in inputs.items():
        values = np.asarray(values)
        text = values.astype(np.int64) if values.dtype == bool else values
        rows = text.reshape(len(text), -1).tolist()
        columns.append([f"{name} " + " ".join(map(str, row)) for row in rows])
    return [" ".join(parts) for parts in zip(*columns)]


def run_cpp(exe: Path, robot: RobotModel, inputs: dict[str, np.ndarray], srand: int,
            params: dict[str, float] | None = None
            ) -> tuple[dict[str, np.ndarray], dict[str, float]]:
    """One sequence of cycles ((T, ...) per field) through the compiled twin: its outputs
    (T, ...) by position (`OUTPUTS`, then its printed state as ``state_0``, ...) and the
    parameters it declares (its own, or ``params`` set by name); the robot's laser given
    where ``inputs`` hold its readings."""
    fixed = tables(robot, "laser_mm" in inputs)
    lines = [_table_line(name, table) for name, table in fixed.items()]
    lines += _cycle_lines(inputs)
    args = [str(exe), str(srand), *(f"{k}={float(v)!r}" for k, v in (params or {}).items())]
    done = subprocess.run(args, input="\n".join(lines) + "\n", capture_output=True,
                          text=True, check=False)
    if done.returncode != 0:
        last = done.stderr.strip().splitlines()[-1:] or [f"exit {done.returncode}"]
        raise InputError(f"the C++ twin failed: {last[0]}")
    out = done.stdout.splitlines()
    declared = {k: float(v) for k, v in (item.split("=") for item in out[0][2:].split())}
    rows = [line[2:].split() for line in out[1:]]
    widths = {len(r) for r in rows}
    if len(rows) != len(lines) - len(fixed) or len(widths) > 1:
        raise InputError("the C++ twin wrote a result line for not every cycle, or lines "
                         "of different lengths")
    values = np.array(rows, np.float64).reshape(len(rows), -1 if rows else len(OUTPUTS))
    names = [*OUTPUTS, *(f"state_{k}" for k in range(values.shape[1] - len(OUTPUTS)))]
    return {name: values[:, k] for k, name in enumerate(names)}, declared


# --- comparing them -------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class Mismatch:
    """Where the two sides first differ: ``cycle`` (-1: the parameters), the field, and
    both values."""

    cycle: int
    field: str
    cpp: float
    jax: float

    def __str__(self) -> str:
        where = "parameters" if self.cycle < 0 else f"cycle {self.cycle}"
        return f"{where}: {self.field}: C++ {self.cpp!r}, JAX {self.jax!r}"


def first_mismatch(jax_out: dict[str, np.ndarray], cpp_out: dict[str, np.ndarray]
                   ) -> Mismatch | None:
    """The first cycle (and the first field of it, in `OUTPUTS` then state order) where
    the sides differ, over one sequence's (T,) outputs; None where they agree."""
    names = list(jax_out)
    cpp_names = list(cpp_out)
    if len(cpp_names) != len(names):
        raise InputError(f"the C++ twin prints {len(cpp_names) - len(OUTPUTS)} state values "
                         f"after its outputs, and the controller's cpp_state names "
                         f"{len(names) - len(OUTPUTS)}: {', '.join(names[len(OUTPUTS):])}")
    first = None
    for name, cpp_name in zip(names, cpp_names):
        ours = np.asarray(jax_out[name])
        theirs = cpp_out[cpp_name]
        exact = not np.issubdtype(ours.dtype, np.floating)
        ours = ours.astype(np.float64)
        tolerance = 0.0 if exact else ABSOLUTE_TOLERANCE + RELATIVE_TOLERANCE * np.abs(ours)
        bad = np.flatnonzero(~(np.abs(ours - theirs) <= tolerance))
        if bad.size and (first is None or bad[0] < first.cycle):
            first = Mismatch(int(bad[0]), name, float(theirs[bad[0]]), float(ours[bad[0]]))
    return first


def parameter_mismatch(declared: dict[str, float], expected: dict[str, float]
                       ) -> Mismatch | None:
    """The first parameter whose value (or presence) differs between the twin's
    declaration and ``expected``."""
    for name in sorted(set(declared) | set(expected)):
        theirs, ours = declared.get(name, float("nan")), expected.get(name, float("nan"))
        if not np.isclose(theirs, ours, rtol=1e-12, atol=0.0):
            return Mismatch(-1, name, theirs, ours)
    return None


@dataclasses.dataclass(frozen=True)
class Result:
    cycles: int
    mismatch: Mismatch | None
    inputs: dict[str, np.ndarray]
    jax: dict[str, np.ndarray]
    cpp: dict[str, np.ndarray]


def check(controller: Controller, robot: RobotModel, cycles: int, seed: int,
          build_dir: Path, params: dict[str, float] | None = None,
          twin: Twin | None = None) -> Result:
    """``controller`` against its C++ twin (or ``twin``, another copy of it) on
    ``cycles`` random cycles of ``robot`` drawn with ``seed``, ``rand()`` seeded with
    ``seed`` on both sides; with ``params`` (default: the controller's defaults, which
    the twin's own must equal), set on the twin by name."""
    twin = twin or controller.twin()
    if twin is None:
        raise InputError(f"the {controller.name} controller declares no C++ twin "
                         "(cpp_sources and cpp_class)")
    problem = controller.unfit(robot)
    if problem:
        raise InputError(problem)
    exe = compile_twin(twin, build_dir)
    values = controller.defaults() if params is None else dict(params)
    inputs = random_cycles(robot, cycles, seed, landmarks(twin, values),
                           reads_laser=controller.sensor == "laser")
    cpp, declared = run_cpp(exe, robot, inputs, seed, params)
    ours = run_jax(controller, robot, values, {k: v[None] for k, v in inputs.items()},
                   [seed])
    ours = {k: v[0] for k, v in ours.items()}
    mismatch = parameter_mismatch(declared, values) or first_mismatch(ours, cpp)
    return Result(cycles, mismatch, inputs, ours, cpp)


def describe_inputs(inputs: dict[str, np.ndarray], cycle: int) -> str:
    """One cycle's inputs on one line."""
    parts = []
    for name, values in inputs.items():
        value = np.asarray(values[cycle])
        shown = value.astype(int).tolist() if value.dtype == bool else value.tolist()
        parts.append(f"{name} {shown}")
    return ", ".join(parts)
