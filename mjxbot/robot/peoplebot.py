"""The PeopleBot-SH: every dimension and limit of the robot, in one place.

Values come from ARIA's ``peoplebot-sh.p`` parameter file (sonar table, footprint) and
MobileSim's PeopleBot model (body polygon, speed and acceleration limits). They are given
in the units of their sources (mm, degrees); `mjxbot.units` converts at the edges.
"""

from __future__ import annotations

import numpy as np

from mjxbot import units

# --- Footprint -----------------------------------------------------------------------------
# MobileSim's PeopleBot is an octagon scaled to 513 mm (length) x 425 mm (width). Stage tests
# collisions with that polygon centred on the centre of rotation (the model's 44.65 mm
# "origin" offset only moves the body drawn into the grid, which walls do not see).
LENGTH_MM = 513.0
WIDTH_MM = 425.0
BODY_OFFSET_X_MM = 0.0
# Half-extents of the octagon's flat faces: the front/back faces span +-99.4 mm in y, the
# side faces +-153.9 mm in x (Stage's octagon (+-0.12, +-0.2565), (+-0.2, +-0.12), x and y
# swapped and scaled to 513 x 425).
FACE_HALF_WIDTH_MM = 0.12 / 0.2565 * (WIDTH_MM / 2.0)
SIDE_HALF_LENGTH_MM = 0.12 / 0.2 * (LENGTH_MM / 2.0)


def footprint_polygon_mm() -> np.ndarray:
    """The octagon's 8 vertices (x, y) in the robot frame, counter-clockwise, in mm."""
    hx, hy = LENGTH_MM / 2.0, WIDTH_MM / 2.0
    fx, fy = SIDE_HALF_LENGTH_MM, FACE_HALF_WIDTH_MM
    vertices = [
        (hx, -fy), (hx, fy), (fx, hy), (-fx, hy),
        (-hx, fy), (-hx, -fy), (-fx, -hy), (fx, -hy),
    ]
    return np.array(vertices) + np.array([BODY_OFFSET_X_MM, 0.0])


# The collision shape: two boxes whose union is a cross and whose convex hull is the
# octagon, so a straight wall meets it exactly where it would meet the octagon.
def footprint_m() -> np.ndarray:
    """The robot's outline as Stage tests it: MobileSim's octagon, (1, 8, 2) in m, robot
    frame, counter-clockwise, centred on the centre of rotation."""
    return units.mm_to_m(footprint_polygon_mm())[None]


def turning_radius_m() -> float:
    """Distance from the rotation centre to the farthest point of the robot."""
    return float(np.linalg.norm(footprint_m(), axis=-1).max())


def collision_boxes_mm() -> list[tuple[float, float]]:
    """Half-extents (x, y) of the two collision boxes, both centred on the footprint."""
    return [(LENGTH_MM / 2.0, FACE_HALF_WIDTH_MM), (SIDE_HALF_LENGTH_MM, WIDTH_MM / 2.0)]


# --- Sonar ---------------------------------------------------------------------------------
# SonarUnit table of peoplebot-sh.p: (x mm, y mm, heading deg), robot frame, x forward,
# y left, heading counter-clockwise from forward. MobileSim simulates 0-23; ARIA still
# lists 24-31 and they keep their initial 5000 mm, taking part in sector queries.
SONAR_TABLE = np.array([
    (69, 136, 90), (114, 119, 50), (148, 78, 30), (166, 27, 10),
    (166, -27, -10), (148, -78, -30), (114, -119, -50), (69, -136, -90),
    (-157, -136, -90), (-203, -119, -130), (-237, -78, -150), (-255, -27, -170),
    (-255, 27, 170), (-237, 78, 150), (-203, 119, 130), (-157, 136, 90),
    (-20, 136, 90), (24, 119, 50), (58, 78, 30), (77, 27, 10),
    (77, -27, -10), (58, -78, -30), (24, -119, -50), (-20, -136, -90),
    (-191, -136, -90), (-237, -119, -130), (-271, -78, -150), (-290, -27, -170),
    (-290, 27, 170), (-271, 78, 150), (-237, 119, 130), (-191, 136, 90),
], dtype=np.float64)
NUM_SONARS = len(SONAR_TABLE)
NUM_SIMULATED_SONARS = 24
SONAR_MIN_RANGE_MM = 100.0
SONAR_MAX_RANGE_MM = 5000.0
# MobileSim's ranger noise: uniform in +-noise/2 with noise = 0.5 mm.
MOBILESIM_SONAR_NOISE_MM = 0.5
# Side transducers facing +-90 deg at the front of the ring: the "true distance" metric is
# measured from these.
LEFT_SIDE_SONAR = 0
RIGHT_SIDE_SONAR = 7

# --- Motion (MobileSim's PeopleBot after ARIA's connect-time SETA/SETRA/SETRV) -------------
MAX_TRANS_VEL_MM_S = 750.0
TRANS_ACCEL_MM_S2 = 300.0
TRANS_DECEL_MM_S2 = 300.0
MAX_ROT_VEL_RAD_S = 1.74  # 99.7 deg/s, the model's max_speed.a
MAX_ROT_VEL_DEG_S = np.rad2deg(MAX_ROT_VEL_RAD_S)
DEFAULT_ROT_VEL_DEG_S = 150.0  # SETRV: the HEAD controller's own cap
ROT_ACCEL_DEG_S2 = 100.0
ROT_DECEL_DEG_S2 = 100.0
# Stage position model constants.
HEADING_GAIN_PER_S = 1.0
HEAD_CLOSE_ENOUGH_RAD = 0.0003
HEAD_MINIMUM_SPEED_RAD_S = 0.007
ACCEL_THRESHOLD_M_S = 0.010
ROT_ACCEL_THRESHOLD_RAD_S = 0.05
MIN_SPEED_THRESHOLD = 0.009  # Stage's, for both speed (m/s) and turn rate (rad/s)
# A translation slower than this does not count as moving into a wall (Stage's test).
TRANSLATING_M_S = 0.00002
# Odometry error (peoplebot-sh's odom_error, redrawn each update, uniform in +-): the
# relative error of each update's distance and of its turn (0.0075 deg read as radians).
ODOM_ERROR_XY = 0.0075
ODOM_ERROR_TH = np.deg2rad(0.0075)

# --- Timing of ARIA + MobileSim (measured with `mjxbot mobilesim`) -------------------------
# ARIA's clock: a cycle lasts 100.36 ms on average (MobileSim's packets come every 100 ms
# of its own loop, which overshoots), which ArTime's 2 s of TURN_RANDOMLY sees.
CYCLE_MS = 100.36
# A command ARIA computes from cycle k's packet moves the robot in MobileSim's update
# after cycle k + 2 (MobileSim reads client commands after its update, which usually
# comes shortly after the packet). MobileSim's two timers drift against ARIA's cycle, and
# for stretches of a few cycles commands make the update after k + 1 instead: a regime
# entered with probability 0.05 per cycle and kept with probability 0.83 (fitted to the
# velocities logged in 36 runs of 600 s), about a quarter of the cycles.
COMMAND_LATENCY_CYCLES = 2
EARLY_REGIME_ENTER = 0.05
EARLY_REGIME_STAY = 0.83

# --- How ARIA sees MobileSim's odometry -----------------------------------------------------
# MobileSim sends the heading in whole degrees, converted to angular units with its own
# factor (0.001534 as a float) and truncated; ARIA converts back with peoplebot-sh.p's
# AngleConvFactor. Positions arrive in whole mm.
SIP_ANGLE_CONV_RAD = float(np.float32(0.001534))
ARIA_ANGLE_CONV_RAD = 0.00153

# --- Mass (MobileSim is kinematic; these only load the drive actuators) -------------------
MASS_KG = 20.0
HEIGHT_MM = 400.0
SONAR_HEIGHT_MM = 250.0
