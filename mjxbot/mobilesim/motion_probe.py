"""A robot model's motion and footprint against MobileSim's: scripted experiments driven in
MobileSim (``aria_cpp/mobilesim_motion_probe.cpp``), read back and set beside what the
model says.

The probe drives one robot through the experiments of its script in a 40 m room: top
speed, acceleration and braking (direct ``setVel``), turning in place (``setRotVel``, and
raw DHEAD packets, which show the HEAD cap), and driving at 50 mm/s into a straight wall
at six headings, forward and backward, from both of its sides, and into a corner, until
ARIA reports a stall. Its log (`parse`) holds the experiments (``# experiment`` lines:
start pose, walls, steps), one line per ARIA cycle with MobileSim's true pose, and a
``# result`` line per experiment.

`compare` measures each quantity from MobileSim's true poses (only cycles with a new
SIM_STAT: one 100 ms step of MobileSim each) and sets it beside the model's: the speed
and turn-rate limits, and for each stall the gap mjxbot's world of the probe's room (its
walls rasterised as MobileSim does, the model's footprint) leaves between the robot at
the stalled pose and the wall: it must lie within one 5 mm step and the pose's
truncation to whole mm.
"""

from __future__ import annotations

import dataclasses
import gzip
import re
import subprocess
from pathlib import Path

import numpy as np

from mjxbot import maps, world
from mjxbot.errors import InputError
from mjxbot.mobilesim import runner, tools
from mjxbot.robot.model import RobotModel

FORMAT = "mjxbot-mobilesim-motion-probe"
COLUMNS = ("cycle", "t_ms", "exp", "phase", "step", "odom_x", "odom_y", "odom_th", "true_x",
           "true_y", "true_th", "sim_stats", "vel", "rot_vel", "stall_left", "stall_right",
           "path", "cmd_vel", "rot", "cmd_rot")
PHASES = ("stop", "place", "run", "done")
CYCLE_S = 0.1  # MobileSim's step between two SIM_STAT packets
STEP_MM = 5.0  # one cycle at the experiments' 50 mm/s: a stall comes up to this early
TRUNCATION_MM = 1.5  # the true pose arrives in whole mm (each axis)
MAX_LOG_BYTES = 64 * 2**20
# Tolerances of `compare`: relative for speeds and ramps, deg/s for turn rates (the
# heading arrives in whole degrees).
SPEED_TOLERANCE = 0.01
RAMP_TOLERANCE = 0.05
TURN_TOLERANCE_DEG_S = 1.0

_EXPERIMENT = re.compile(r"experiment (\d+) (\S+): start (-?\d+) (-?\d+) (-?\d+); "
                         r"walls ([^;]*(?:;[^;]*)*?); (\S.*)$")
_RESULT = re.compile(r"result (\d+) (\S+): (done|stalled|no stall) true (-?\d+) (-?\d+) "
                     r"(-?\d+)")


@dataclasses.dataclass(frozen=True)
class Experiment:
    index: int
    name: str
    start: tuple[int, int, int]  # x mm, y mm, heading deg
    walls: tuple[tuple[int, int, int, int], ...]  # the walls it drives into, mm


@dataclasses.dataclass(frozen=True)
class MotionLog:
    """A motion-probe log: the robot it names, its experiments, their results (status
    and true pose) and one array per column."""

    source: str
    robot: str
    experiments: dict[str, Experiment]
    results: dict[str, tuple[str, tuple[int, int, int]]]
    columns: dict[str, np.ndarray]

    def steps(self, name: str, step: int) -> dict[str, np.ndarray]:
        """The cycles of one step of an experiment that carry a new SIM_STAT."""
        if name not in self.experiments:
            raise InputError(f"the log has no experiment '{name}'", self.source)
        c = self.columns
        new = np.r_[True, np.diff(c["sim_stats"]) > 0]
        keep = ((c["exp"] == self.experiments[name].index) & (c["phase"] == PHASES.index("run"))
                & (c["step"] == step) & new)
        return {k: v[keep] for k, v in c.items()}


def parse(text: str, source: str) -> MotionLog:
    """Parses a motion-probe log; problems raise `InputError` naming the line."""
    lines = text.split("\n")
    if not lines or lines[0].strip() != f"# {FORMAT} 1":
        raise InputError(f"not a motion-probe log (the first line must be '# {FORMAT} 1')",
                         source, 1)
    robot, experiments, results, rows = "", {}, {}, []
    for number, raw in enumerate(lines[1:], start=2):
        line = raw.strip()
        if line.startswith("#"):
            body = line[1:].strip()
            if body.startswith("robot:"):
                robot = body.split(":", 1)[1].strip()
            elif body.startswith("experiment "):
                found = _EXPERIMENT.match(body)
                if found is None:
                    raise InputError("malformed experiment line", source, number)
                walls = () if found.group(6) == "none" else tuple(
                    _wall(w, source, number) for w in found.group(6).split(";"))
                experiment = Experiment(int(found.group(1)), found.group(2),
                                        tuple(int(v) for v in found.group(3, 4, 5)), walls)
                experiments[experiment.name] = experiment
            elif body.startswith("result ") and "failed" not in body:
                found = _RESULT.match(body)
                if found is None:
                    raise InputError("malformed result line", source, number)
                results[found.group(2)] = (found.group(3),
                                           tuple(int(v) for v in found.group(4, 5, 6)))
            elif body.startswith("columns:") and tuple(body.split()[1:]) != COLUMNS:
                raise InputError("unexpected columns", source, number)
            continue
        if not line:
            continue
        fields = line.split()
        if len(fields) != len(COLUMNS) or fields[3] not in PHASES:
            raise InputError(f"expected {len(COLUMNS)} fields with a phase of "
                             f"{', '.join(PHASES)}", source, number)
        try:
            numbers = [float(v) for k, v in enumerate(fields) if k not in (3, 16, 18)]
        except ValueError:
            raise InputError("a field is not a number", source, number) from None
        rows.append([*numbers[:3], PHASES.index(fields[3]), *numbers[3:]])
    if not experiments or not rows:
        raise InputError("the log has no experiments or no cycles", source)
    names = [k for i, k in enumerate(COLUMNS) if i not in (16, 18)]
    table = np.array(rows, np.float64)
    return MotionLog(source, robot, experiments, results,
                     {k: table[:, i] for i, k in enumerate(names)})


def _wall(text: str, source: str, number: int) -> tuple[int, int, int, int]:
    values = text.split()
    if len(values) != 4 or not all(v.lstrip("-").isdigit() for v in values):
        raise InputError(f"a wall must be four whole numbers, got '{text}'", source, number)
    return tuple(int(v) for v in values)


def load(path: str | Path) -> MotionLog:
    """A motion-probe log from a file (gzipped where its name ends in .gz)."""
    path = Path(path)
    try:
        if path.stat().st_size > MAX_LOG_BYTES:
            raise InputError("too large for a motion-probe log", path)
        data = path.read_bytes()
        if path.suffix == ".gz":
            data = gzip.decompress(data)
        text = data.decode("utf-8")
    except FileNotFoundError:
        raise InputError("no such motion-probe log", path) from None
    except (OSError, EOFError, UnicodeDecodeError) as err:
        raise InputError(f"cannot read the motion-probe log: {err}", path) from None
    return parse(text, str(path))


# --- what MobileSim did ------------------------------------------------------------------

def _plateau_rate(q: np.ndarray) -> float:
    """The rate of ``q`` per second over its plateau: from the first cycle whose rate over
    two cycles is within 2 % of the last ten cycles' rate, to the end (a line fit)."""
    final = (q[-1] - q[-11]) / (10 * CYCLE_S)
    two = (q[2:] - q[:-2]) / (2 * CYCLE_S)
    start = min(int(np.flatnonzero(np.abs(two) >= 0.98 * abs(final))[0]) + 1, len(q) - 5)
    t = np.arange(len(q)) * CYCLE_S
    return float(np.polyfit(t[start:], q[start:], 1)[0])


def speed_profile(log: MotionLog, name: str) -> tuple[float, float, float]:
    """Top speed (mm/s) and the median acceleration and braking (mm/s^2) of a run up to
    full speed and back to rest: the second differences of the true x over the steps at
    10-90 % of the top speed. (MobileSim ramps by the wall-clock time since its last
    update, so a late update steps more; the median is the model's value.)"""
    go, stop = log.steps(name, 0), log.steps(name, 1)
    x = np.concatenate([go["true_x"], stop["true_x"]])
    n = len(go["true_x"])
    top = _plateau_rate(x[:n])
    v = np.diff(x) / CYCLE_S
    a = np.diff(v) / CYCLE_S
    inside = (v > 0.1 * top) & (v < 0.9 * top)
    both = np.flatnonzero(inside[:-1] & inside[1:])
    up, down = both[both < n - 2], both[both >= n - 1]
    return (top, float(np.median(a[up])) if len(up) else np.nan,
            float(-np.median(a[down])) if len(down) else np.nan)


def turn_rate(log: MotionLog, name: str) -> float:
    """The turn rate (deg/s) an experiment's first step settles at."""
    return _plateau_rate(np.unwrap(log.steps(name, 0)["true_th"], period=360.0))


# --- beside the model --------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class Row:
    """One quantity: MobileSim's, the model's, and whether they agree."""

    quantity: str
    mobilesim: float
    model: float
    agrees: bool
    unit: str


def compare(log: MotionLog, robot: RobotModel, room: maps.Map) -> list[Row]:
    """Every measured quantity of the log beside the model's (see the module); ``room``
    is the map the probe ran on (its ``-mjxbotWriteMap``)."""
    lim = robot.limits
    rows = []
    top, accel, decel = speed_profile(log, "speed-5000-long")
    for quantity, measured, model, tolerance in (
            ("top speed", top, lim.max_speed * 1000, SPEED_TOLERANCE),
            ("acceleration", accel, lim.accel * 1000, RAMP_TOLERANCE),
            ("braking", decel, lim.decel * 1000, RAMP_TOLERANCE)):
        rows.append(Row(quantity, measured, model,
                        bool(abs(measured - model) <= tolerance * model),
                        "mm/s" if quantity == "top speed" else "mm/s^2"))
    cap = np.rad2deg(lim.max_rot_speed)
    head = np.rad2deg(min(lim.head_rot_speed, lim.max_rot_speed))
    for quantity, name, model in (
            ("turn rate, RVEL +", "turn-rvel+1000", cap),
            ("turn rate, RVEL -", "turn-rvel-1000", -cap),
            ("turn rate, HEAD cap", "turn-raw-dhead+1000", head)):
        measured = turn_rate(log, name)
        rows.append(Row(quantity, measured, model,
                        bool(abs(measured - model) <= TURN_TOLERANCE_DEG_S), "deg/s"))
    for name, (status, (x, y, th)) in log.results.items():
        if status != "stalled":
            continue
        gap = world.start_clearance_mm(room, robot, x, y, th)
        rows.append(Row(f"gap at the stall, {name}", gap, 0.0,
                        bool(-TRUNCATION_MM <= gap <= STEP_MM + TRUNCATION_MM), "mm"))
    stalls = [n for n, e in log.experiments.items() if e.walls]
    missing = [n for n in stalls if log.results.get(n, ("",))[0] != "stalled"]
    for name in missing:
        rows.append(Row(f"gap at the stall, {name}", np.nan, 0.0, False, "mm (no stall)"))
    return rows


def describe(rows: list[Row], robot: RobotModel, simulator: str = "MobileSim") -> str:
    """The comparison as a table, one quantity a line."""
    lines = [f"{robot.name}: {simulator} against the model ({sum(r.agrees for r in rows)} "
             f"of {len(rows)} agree)",
             f"  {'quantity':<44}{simulator:>10}{'model':>10}"]
    for r in rows:
        lines.append(f"  {r.quantity:<44}{r.mobilesim:>10.1f}{r.model:>10.1f} {r.unit}"
                     + ("" if r.agrees else "   <- differs"))
    return "\n".join(lines)


def run(toolchain: tools.Toolchain, robots: list[RobotModel], logs: Path
        ) -> tuple[dict[str, Path], Path]:
    """Runs the motion probe in MobileSim for each robot, all at once (real time, about
    7 minutes); their logs by name and the room's map."""
    exe = tools.build_motion_probe(toolchain, logs / "build")
    logs.mkdir(parents=True, exist_ok=True)
    room = logs / "motion-room.map"
    written = subprocess.run([str(exe), "-mjxbotWriteMap", str(room.resolve())],
                             capture_output=True, check=False)
    if written.returncode != 0:
        raise InputError("the motion probe could not write its map", room)
    specs = [runner.RunSpec(name=f"{robot.name}-motion", map_file=room,
                            log=logs / f"{robot.name}-motion.log", cycles=1,
                            command=(str(exe), "-mjxbotLog",
                                     str((logs / f"{robot.name}-motion.log").resolve()),
                                     "-mjxbotRobot", robot.name),
                            robot=robot.name, robot_file=runner.model_file(robot),
                            hang_s=runner.PROBE_HANG_S)
             for robot in robots]
    for status in runner.run_all(toolchain, specs):
        if status.error is not None:
            raise InputError(f"the motion probe failed: {status.error}", status.spec.log)
    return {robot.name: spec.log for robot, spec in zip(robots, specs)}, room
