"""A robot model: what the simulation needs to know of one robot MobileSim simulates, in
the units of its sources (mm, degrees), built from a `RobotSpec` (the facts of MobileSim's
model file and ARIA's parameter file) by `build`.

Two views of the robot meet here. MobileSim's (Stage's) model file gives the body, the
motion limits, the odometry error and the transducers it casts rays from; ARIA's
parameter file for the robot's subtype gives what the controller sees: its own sonar
table (the angles of ``getClosestSonarRange``'s sectors, the positions a controller may
read), its conversion factors and its connect-time speed and acceleration settings. The
two sonar tables usually agree; where they do not (the AmigoBot's positions, the
PeopleBot's 8 listed transducers that MobileSim does not simulate), each is used where
its program uses it.

Every model is frozen and hashable, so it can be part of a jitted program's static
settings.
"""

from __future__ import annotations

import dataclasses
import math

import jax
import numpy as np

from mjxbot import units

# ARIA's ArSensorReading starts at this range; a transducer that never reports keeps it.
UNREPORTED_MM = 5000.0


@dataclasses.dataclass(frozen=True)
class Transducer:
    """One sonar transducer as MobileSim casts it: its pose on the robot (rotation centre
    frame: x forward, y left, heading counter-clockwise), its range and noise. ``cast``
    False is Stage's field of view of 0: it reads ``max_mm`` always, no ray, no noise."""

    x_mm: float
    y_mm: float
    th_deg: float
    min_mm: float
    max_mm: float
    noise_mm: float  # peak to peak: a hit reads its range + U(-0.5, 0.5) x noise
    cast: bool = True


@dataclasses.dataclass(frozen=True)
class SonarTable:
    """ARIA's sonar table (the ``SonarUnit`` lines of the robot's parameter file): x mm,
    y mm, heading deg of each transducer, as ``getSonarReading(i)->getSensorX/Y/Th``
    give them to a controller."""

    units: tuple[tuple[float, float, float], ...]

    def __len__(self) -> int:
        return len(self.units)

    @property
    def array(self) -> np.ndarray:
        """(N, 3) x mm, y mm, heading deg."""
        return np.array(self.units, np.float64).reshape(-1, 3)

    @property
    def th_deg(self) -> np.ndarray:
        return self.array[:, 2]

    def facing(self, heading_deg: float, within_deg: float) -> int | None:
        """The transducer whose heading is nearest ``heading_deg`` (and within
        ``within_deg`` of it), the front-most of those equally near, the lowest index of
        those equally far forward; None where none is within."""
        best, key = None, None
        for i, (x, _, th) in enumerate(self.units):
            off = abs((th - heading_deg + 180.0) % 360.0 - 180.0)
            if off <= within_deg and (key is None or (off, -x) < key):
                best, key = i, (off, -x)
        return best

    def side(self, side: int) -> int | None:
        """The transducer facing the robot's left (``side`` 0, +90 deg) or right (1)."""
        return self.facing(90.0 if side == 0 else -90.0, 30.0)

    def oblique(self, side: int) -> int | None:
        """The transducer facing ahead to one side (+-50 deg), not the side one."""
        found = self.facing(50.0 if side == 0 else -50.0, 20.0)
        return None if found == self.side(side) else found


# A robot's sonar table is part of what a controller reads each cycle (its observation),
# yet fixed for the robot: it goes through jit and vmap as static data, not as arrays.
jax.tree_util.register_static(SonarTable)


@dataclasses.dataclass(frozen=True)
class Laser:
    """A laser range finder as MobileSim casts it (Stage's laser model): its type, pose
    on the robot, beams, range and noise; and where ARIA's parameter file says it is."""

    kind: str  # the model file's laser type, e.g. "sicklms200"
    x_mm: float
    y_mm: float
    th_deg: float
    samples: int
    fov_deg: float
    min_mm: float
    max_mm: float
    noise_mm: float  # range noise, peak to peak, on hits only
    angle_error_rad: float  # bearing noise, peak to peak, per beam
    reverse_scan: bool
    aria_type: str = ""  # ARIA's LaserType for the subtype ("" where it lists none)
    aria_x_mm: float = 0.0
    aria_y_mm: float = 0.0
    aria_flipped: bool = False


@dataclasses.dataclass(frozen=True)
class Limits:
    """How the robot moves in MobileSim once ARIA has connected (SI: m/s, m/s^2, rad/s,
    rad/s^2): the velocity clamp, the ramps that ARIA's SETA/SETRA set, the turn rate the
    model allows and the cap that SETRV puts on HEAD commands."""

    max_speed: float  # min(the model's max_speed, ARIA's TransVelMax)
    accel: float  # 0: the speed jumps to the command (no SETA sent and a model's 0)
    decel: float
    max_rot_speed: float  # the model's max_speed.a
    head_rot_speed: float  # HEAD's cap: ARIA's RotVelMax (SETRV)
    rot_accel: float
    rot_decel: float


@dataclasses.dataclass(frozen=True)
class Odometry:
    """MobileSim's odometry error and how a pose travels to ARIA: its heading in whole
    degrees converted with MobileSim's angle factor (as float32) and read back with
    ARIA's; its position divided by MobileSim's distance factor into an accumulator of
    whole units and multiplied back by ARIA's."""

    error_xy: float  # relative error of an update's distance, drawn in +-error_xy
    error_th: float  # relative error of an update's turn (the model's value in degrees,
    # read by Stage as radians of error per radian turned)
    sip_angle_conv_rad: float
    aria_angle_conv_rad: float
    sip_dist_conv: float
    aria_dist_conv: float


@dataclasses.dataclass(frozen=True)
class RobotModel:
    """One robot as the simulation takes it (see the module)."""

    name: str
    subtype: str  # what MobileSim reports; ARIA's parameter file is params/<subtype>.p
    source: str  # where the model was read from
    length_mm: float
    width_mm: float
    body_offset_mm: tuple[float, float]  # the model's origin: where MobileSim draws the
    # body into the map other robots sense; its own collisions and sensors ignore it
    footprint_mm: tuple[tuple[float, float], ...]  # counter-clockwise, rotation centre
    ring: tuple[Transducer, ...]  # MobileSim's transducers; transducer i is ARIA's i
    sonar: SonarTable  # ARIA's table
    limits: Limits
    odometry: Odometry
    lasers: tuple[Laser, ...] = ()

    @property
    def has_sonar(self) -> bool:
        return len(self.ring) > 0

    @property
    def laser(self) -> Laser | None:
        """The laser MobileSim simulates: the model's first."""
        return self.lasers[0] if self.lasers else None

    def footprint_m(self) -> np.ndarray:
        """The outline as Stage tests it: (1, V, 2) in m, robot frame, counter-clockwise,
        centred on the centre of rotation."""
        return units.mm_to_m(np.array(self.footprint_mm, np.float64))[None]

    def turning_radius_m(self) -> float:
        """Distance from the rotation centre to the farthest point of the robot."""
        return float(np.linalg.norm(self.footprint_m(), axis=-1).max())

    def collision_boxes_mm(self) -> tuple[tuple[float, float], ...]:
        """Half-extents (x, y) of boxes centred on the rotation centre whose union lies
        inside the footprint and whose convex hull is it (MuJoCo's shape of the robot):
        one per vertex of a footprint symmetric about both axes, from its vertices in the
        first quadrant; for any other footprint, the one largest such box that fits."""
        outline = np.array(self.footprint_mm, np.float64)
        if _symmetric(outline):
            first = outline[(outline[:, 0] > 0) & (outline[:, 1] > 0)]
            return tuple(sorted(((float(x), float(y)) for x, y in first),
                                key=lambda c: (-c[0], c[1])))
        return (_inscribed_box(outline),)

    def side_point_mm(self, side: int) -> tuple[float, float]:
        """Where the true distance to the wall on one side (0 left, 1 right) is measured
        from: MobileSim's transducer facing that side, else the body's edge there."""
        index = self.sonar.side(side) if self.has_sonar else None
        if index is not None and index < len(self.ring):
            t = self.ring[index]
            return (t.x_mm, t.y_mm)
        half = max(abs(y) for _, y in self.footprint_mm)
        return (0.0, half if side == 0 else -half)


def _symmetric(polygon: np.ndarray, tolerance_mm: float = 1e-6) -> bool:
    """Whether a polygon (V, 2) is its own mirror image about both axes."""
    for flip in (np.array([1.0, -1.0]), np.array([-1.0, 1.0])):
        mirrored = polygon * flip
        gaps = np.linalg.norm(polygon[:, None, :] - mirrored[None, :, :], axis=-1)
        if gaps.min(axis=1).max() > tolerance_mm:
            return False
    return True


def _inscribed_box(polygon: np.ndarray) -> tuple[float, float]:
    """The largest-area box centred on the origin inside a convex polygon (V, 2):
    half-extents (x, y), by a search over its aspect."""
    edges = np.roll(polygon, -1, axis=0) - polygon
    normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    offsets = np.einsum("ij,ij->i", normals, polygon)  # n . p <= offset inside (ccw)
    best = (0.0, 0.0)
    for angle in np.linspace(0.01, math.pi / 2 - 0.01, 400):
        direction = np.array([math.cos(angle), math.sin(angle)])
        # The box's corners (+-a cos, +-b sin) scaled by s: largest s inside every edge.
        reach = np.abs(normals) @ direction
        scale = float(np.min(offsets[reach > 0] / reach[reach > 0]))
        box = (scale * direction[0], scale * direction[1])
        if box[0] * box[1] > best[0] * best[1]:
            best = box
    return best


# --- from the facts of a model file and a parameter file ------------------------------

@dataclasses.dataclass(frozen=True)
class SonarSpec:
    """A model file's sonar ("ranger") child: each transducer's pose (m, m, deg) and its
    view (min m, max m, field of view deg) and noise (m)."""

    poses: tuple[tuple[float, float, float], ...]
    views: tuple[tuple[float, float, float], ...]
    noise_m: tuple[float, ...]


@dataclasses.dataclass(frozen=True)
class LaserSpec:
    """A model file's laser child (m, deg, rad)."""

    kind: str
    pose: tuple[float, float, float]  # m, m, deg
    samples: int
    fov_deg: float
    range_m: tuple[float, float]
    noise_m: float
    angle_error_rad: float
    reverse_scan: bool


@dataclasses.dataclass(frozen=True)
class AriaParams:
    """What ARIA takes for a subtype once connected to MobileSim: its sonar table, its
    conversion factors, the speed and acceleration settings it sends at connect (``None``
    where it sends none) and its first laser's entry."""

    sonar: tuple[tuple[float, float, float], ...]
    angle_conv: float
    dist_conv: float
    trans_vel_max: float  # mm/s, ARIA's clamp of VEL
    rot_vel_max: float  # deg/s, sent as SETRV
    trans_accel: float | None  # mm/s^2, sent as SETA (None: not sent)
    trans_decel: float | None
    rot_accel: float | None  # deg/s^2, sent as SETRA
    rot_decel: float | None
    laser_type: str = ""
    laser_x_mm: float = 0.0
    laser_y_mm: float = 0.0
    laser_flipped: bool = False


@dataclasses.dataclass(frozen=True)
class RobotSpec:
    """The facts of one model as MobileSim's model file resolves them (m, rad/s and
    m/s^2 as Stage reads them; the odometry's angular error in degrees as written)."""

    subtype: str
    size_m: tuple[float, float]
    origin_m: tuple[float, float]  # the body's offset: where Stage draws it for others
    polygon: tuple[tuple[float, float], ...]  # as written: Stage scales it to size_m
    max_speed: tuple[float, float]  # m/s, rad/s
    accel: tuple[float, float]  # m/s^2, rad/s^2: used where ARIA sends no SETA
    decel: tuple[float, float]
    odom_error: tuple[float, float, float]  # x, y (relative), a (deg, as written)
    angle_conv: float  # MobileSim's pioneer_angleconv
    dist_conv: float  # MobileSim's pioneer_distconv
    sonar: SonarSpec | None
    lasers: tuple[LaserSpec, ...] = ()
    drive: str = "diff"


def normalize_polygon(points: np.ndarray, length: float, width: float) -> np.ndarray:
    """Stage's rescaling of a model's polygon to its size: the bounding box of the points
    stretched to exactly length x width, centred on the origin."""
    p = np.asarray(points, np.float64).reshape(-1, 2)
    lo, hi = p.min(axis=0), p.max(axis=0)
    span = np.where(hi > lo, hi - lo, 1.0)
    return np.stack([(p[:, 0] - lo[0]) / span[0] * length - length / 2.0,
                     (p[:, 1] - lo[1]) / span[1] * width - width / 2.0], axis=1)


def counter_clockwise(polygon: np.ndarray) -> np.ndarray:
    """The polygon counter-clockwise, starting from its vertex of largest x (of those,
    the smallest y)."""
    p = np.asarray(polygon, np.float64)
    area = np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1])
    if area < 0:
        p = p[::-1]
    first = min(range(len(p)), key=lambda i: (-p[i, 0], p[i, 1]))
    return np.roll(p, -first, axis=0)


def is_convex(polygon: np.ndarray) -> bool:
    """Whether a counter-clockwise polygon is convex (no reflex vertex)."""
    p = np.asarray(polygon, np.float64)
    a, b = np.roll(p, -1, axis=0) - p, np.roll(p, -2, axis=0) - np.roll(p, -1, axis=0)
    return bool(np.all(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0] >= -1e-12))


def _mm(metres: float) -> float:
    """Metres as mm, rounded to a billionth of a mm (0.069 m is 69 mm, not 69.00000000000001)."""
    return round(units.m_to_mm(float(metres)), 9)


def build(name: str, spec: RobotSpec, aria: AriaParams, source: str) -> RobotModel:
    """The model the simulation takes, from a model file's facts and the subtype's ARIA
    parameters (the connect-time settings applied as MobileSim applies them)."""
    length_mm, width_mm = (_mm(v) for v in spec.size_m)
    outline = counter_clockwise(normalize_polygon(spec.polygon, length_mm, width_mm))
    ring: tuple[Transducer, ...] = ()
    if spec.sonar is not None:
        ring = tuple(
            Transducer(_mm(x), _mm(y), th, _mm(lo),
                       _mm(hi), _mm(noise), cast=fov > 0.0)
            for (x, y, th), (lo, hi, fov), noise in zip(spec.sonar.poses, spec.sonar.views,
                                                         spec.sonar.noise_m))
    limits = Limits(
        max_speed=min(spec.max_speed[0], units.mm_to_m(aria.trans_vel_max)),
        accel=spec.accel[0] if aria.trans_accel is None else units.mm_to_m(aria.trans_accel),
        decel=spec.decel[0] if aria.trans_decel is None else units.mm_to_m(aria.trans_decel),
        max_rot_speed=spec.max_speed[1],
        head_rot_speed=units.deg_to_rad(aria.rot_vel_max),
        rot_accel=(spec.accel[1] if aria.rot_accel is None
                   else units.deg_to_rad(aria.rot_accel)),
        rot_decel=(spec.decel[1] if aria.rot_decel is None
                   else units.deg_to_rad(aria.rot_decel)))
    odometry = Odometry(
        error_xy=spec.odom_error[0], error_th=units.deg_to_rad(spec.odom_error[2]),
        sip_angle_conv_rad=float(np.float32(spec.angle_conv)),
        aria_angle_conv_rad=aria.angle_conv,
        sip_dist_conv=float(np.float32(spec.dist_conv)), aria_dist_conv=aria.dist_conv)
    lasers = tuple(
        Laser(kind=laser.kind, x_mm=_mm(laser.pose[0]),
              y_mm=_mm(laser.pose[1]), th_deg=laser.pose[2],
              samples=laser.samples, fov_deg=laser.fov_deg,
              min_mm=_mm(laser.range_m[0]), max_mm=_mm(laser.range_m[1]),
              noise_mm=_mm(laser.noise_m), angle_error_rad=laser.angle_error_rad,
              reverse_scan=laser.reverse_scan, aria_type=aria.laser_type,
              aria_x_mm=aria.laser_x_mm, aria_y_mm=aria.laser_y_mm,
              aria_flipped=aria.laser_flipped)
        for laser in spec.lasers)
    return RobotModel(
        name=name, subtype=spec.subtype, source=source, length_mm=length_mm,
        width_mm=width_mm, body_offset_mm=(_mm(spec.origin_m[0]), _mm(spec.origin_m[1])),
        footprint_mm=tuple((float(x), float(y)) for x, y in outline),
        ring=ring, sonar=SonarTable(tuple(tuple(float(v) for v in u) for u in aria.sonar)),
        limits=limits, odometry=odometry, lasers=lasers)
