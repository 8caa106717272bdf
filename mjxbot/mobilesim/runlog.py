"""The controller's per-cycle log from a MobileSim run, parsed and scored.

The log (written by ``aria_cpp/mobilesim_controller.cpp``) is text: ``#`` lines first
(``mjxbot-mobilesim-log 2``, ``gains: name=value ...``, ``subtype: ...`` as ARIA
connected, ``key: value`` notes written by `mjxbot.mobilesim.runner`, ``columns: ...``),
one whitespace-separated line per cycle, and ``# end: N cycles`` once the run finished. A
log without the end line is a run that was cut short; its cycles still count. The cycle
columns end with one range per transducer of ARIA's sonar table (``sonar0`` ...); version
1 logs, of the PeopleBot-SH only, hold its 24 simulated transducers.

`records` turns a log into the `metrics.CycleRecord` that the simulator produces each
cycle, from MobileSim's own view: the FSM state each cycle started in, the controller's
sector readings, the true pose (MobileSim's SIM_STAT, map frame) for true distances and
clearance, the stall flags. `score` runs mjxbot's own metric accumulator over them.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import NamedTuple

import jax
import numpy as np

from mjxbot import controllers, metrics, units, world
from mjxbot.config import CONTROL_PERIOD_S
from mjxbot.errors import InputError
from mjxbot.maps import Map
from mjxbot.robot.model import RobotModel

FORMAT = "mjxbot-mobilesim-log"
VERSIONS = (1, 2)
COLUMNS = ("cycle", "t_ms", "odom_x", "odom_y", "odom_th", "true_x", "true_y", "true_th",
           "sim_stats", "state", "left", "right", "front", "speed", "delta_heading", "vel",
           "rot_vel", "stall_left", "stall_right")
VERSION_1_SONARS = 24  # the PeopleBot-SH's simulated transducers
MAX_SONARS = 64
MAX_LOG_BYTES = 256 * 2**20


def columns_of(sonars: int) -> tuple[str, ...]:
    """A log's columns with ``sonars`` ranges."""
    return (*COLUMNS, *(f"sonar{i}" for i in range(sonars)))


class RunLog(NamedTuple):
    """One run: its header and one array per column (cycles in order)."""

    source: str
    header: dict[str, str]
    gains: dict[str, float]  # the controller's parameters, by name
    columns: dict[str, np.ndarray]
    complete: bool  # the run reached its last cycle

    @property
    def cycles(self) -> int:
        return len(self.columns["cycle"])

    @property
    def sonar_mm(self) -> np.ndarray:
        """(T, N) the logged ranges, transducer by transducer."""
        logged = [k for k in self.columns if k.startswith("sonar")]
        return np.stack([self.columns[k] for k in logged], axis=1).reshape(self.cycles, -1)

    def true_pose(self) -> np.ndarray:
        """(T, 3) MobileSim's true pose per cycle: x mm, y mm, heading deg in (-180, 180].

        The first cycle comes before MobileSim's first SIM_STAT packet; it takes the
        pose of the first cycle that has one (the robot has not moved yet).
        """
        c = self.columns
        pose = np.stack([c["true_x"], c["true_y"], c["true_th"]], axis=1).astype(float)
        have = c["sim_stats"] > 0
        if not have.any():
            raise InputError("the log has no true pose (MobileSim sent no SIM_STAT)",
                             self.source)
        first = int(np.argmax(have))
        pose[:first] = pose[first]
        pose[:, 2] = (pose[:, 2] + 180.0) % 360.0 - 180.0
        pose[pose[:, 2] == -180.0, 2] = 180.0
        return pose


def parse(text: str, source: str) -> RunLog:
    """Parses and validates a log; problems raise `InputError` with the line."""
    lines = text.split("\n")
    first = lines[0].strip().split() if lines else []
    if (len(first) != 3 or first[:2] != ["#", FORMAT]
            or first[2] not in {str(v) for v in VERSIONS}):
        raise InputError(f"not an mjxbot MobileSim log: the first line must be "
                         f"'# {FORMAT} N' with N one of "
                         f"{', '.join(map(str, VERSIONS))}", source, 1)
    version = int(first[2])
    header: dict[str, str] = {}
    gains = None
    columns = None
    rows: list[list[float]] = []
    complete = False
    for number, raw in enumerate(lines[1:], start=2):
        line = raw.strip()
        if not line:
            continue
        if line.startswith("#"):
            key, _, value = line[1:].strip().partition(":")
            key, value = key.strip(), value.strip()
            if key == "columns":
                columns = tuple(value.split())
                sonars = len(columns) - len(COLUMNS)
                if ((version == 1 and sonars != VERSION_1_SONARS)
                        or not 0 <= sonars <= MAX_SONARS or columns != columns_of(sonars)):
                    raise InputError("unexpected columns (written by another version of "
                                     "the controller?)", source, number)
            elif key == "gains":
                gains = _parameters(value, source, number)
            elif key == "end":
                complete = True
            else:
                header[key] = value
            continue
        if columns is None:
            raise InputError("a cycle line before the '# columns:' line", source, number)
        if complete:
            raise InputError("a cycle line after '# end'", source, number)
        fields = line.split()
        if len(fields) != len(columns):
            if number == len(lines) or (number == len(lines) - 1 and not lines[-1]):
                break  # the last line of a run cut short may be incomplete
            raise InputError(f"expected {len(columns)} fields, got {len(fields)}", source,
                             number)
        try:
            row = [float(v) for v in fields]
        except ValueError:
            raise InputError("a field is not a number", source, number) from None
        if row[0] != len(rows):
            raise InputError(f"cycle {row[0]:g} out of order (expected {len(rows)})",
                             source, number)
        rows.append(row)
    if gains is None or columns is None:
        raise InputError("the log has no '# gains:' or '# columns:' line", source)
    if not rows:
        raise InputError("the log has no cycles", source)
    table = np.array(rows)
    if not np.all(np.isfinite(table)):
        raise InputError("the log holds a value that is not finite", source)
    data = {name: table[:, k] for k, name in enumerate(columns)}
    return RunLog(source, header, gains, data, complete)


SEED_NAMES = ("p", "i", "d", "i_min", "i_max")


def _parameters(text: str, source: str, number: int) -> dict[str, float]:
    """``name=value ...``, or the first format's five seed gains ``P I D I_MIN I_MAX``."""
    items = text.split()
    try:
        if items and all("=" not in item for item in items):
            if len(items) != len(SEED_NAMES):
                raise ValueError
            values = dict(zip(SEED_NAMES, map(float, items)))
        else:
            values = {k: float(v) for k, v in (item.split("=", 1) for item in items)}
    except ValueError:
        raise InputError("gains: expected name=value pairs (or the seed's five numbers)",
                         source, number) from None
    if not values or not np.all(np.isfinite(list(values.values()))):
        raise InputError("gains: expected finite numbers", source, number)
    return values


def load(path: str | Path) -> RunLog:
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_LOG_BYTES:
            raise InputError(f"is {size} bytes, too large for a log", path)
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError("no such log file", path) from None
    except (OSError, UnicodeDecodeError) as err:
        raise InputError(f"cannot read the log: {err}", path) from None
    return parse(text, str(path))


def records(log: RunLog) -> tuple[metrics.CycleRecord, np.ndarray, np.ndarray]:
    """The log's cycles as the simulator's `metrics.CycleRecord` (NumPy, leading axis:
    cycles; the fields measured from the true pose left as None), the true pose in SI,
    and each cycle's stall flag, which counts as its contact."""
    c = log.columns
    pose = log.true_pose()
    state = c["state"].astype(np.int32)
    # The log holds each cycle's state after fire(); a cycle starts in the one before.
    mode = np.concatenate([[controllers.WANDER], state[:-1]]).astype(np.int32)
    stalled = (c["stall_left"] > 0) | (c["stall_right"] > 0)
    qpos = np.stack([units.mm_to_m(pose[:, 0]), units.mm_to_m(pose[:, 1]),
                     units.deg_to_rad(pose[:, 2])], axis=1).astype(np.float32)
    f32 = np.float32
    record = metrics.CycleRecord(
        mode=mode,
        readings=controllers.Readings(c["left"].astype(f32), c["right"].astype(f32),
                                     c["front"].astype(f32)),
        true_left_mm=None, true_right_mm=None, clearance_mm=None,
        turn_rate_deg_s=c["rot_vel"].astype(f32),
        overflow=np.zeros(log.cycles, bool), failure=np.zeros(log.cycles, np.int32),
        stalled=stalled, pose=pose.astype(f32), outside=np.zeros(log.cycles, bool))
    return record, qpos, stalled


@functools.partial(jax.jit, static_argnames=("setpoint_mm", "robot"))
def _score(w: world.World, record: metrics.CycleRecord, qpos, stalled,
           setpoint_mm: float, robot: RobotModel) -> dict:
    scn = world.scenario(w, 0)

    def truth(pose):
        return world.ground_truth(world.surroundings(w, scn, pose[0], pose[1]), pose, robot)

    left, right, clearance = jax.vmap(truth)(qpos)
    outside = jax.vmap(world.outside_map, in_axes=(0, None))(qpos, scn.bounds)
    record = record._replace(true_left_mm=left, true_right_mm=right, clearance_mm=clearance,
                             outside=outside)
    return metrics.over_cycles(record, stalled, setpoint_mm, CONTROL_PERIOD_S)


def score(log: RunLog, m: Map, robot: RobotModel) -> dict:
    """mjxbot's metrics of a MobileSim run of ``robot`` on map ``m``."""
    record, qpos, stalled = records(log)
    w, _ = world.one_map(m, robot)
    out = _score(w, record, qpos, stalled,
                 setpoint_mm=controllers.FsmParams().follow_wall_distance_mm, robot=robot)
    return {k: np.asarray(v) for k, v in jax.device_get(out).items()}
