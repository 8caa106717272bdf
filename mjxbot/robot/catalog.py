"""The robots MobileSim 0.9.8 simulates, as data: for each of its models (by its ``-r``
name) the facts of its model file as MobileSim resolves them, and for each robot subtype
what ARIA takes from its parameter file once connected to MobileSim. `mjxbot.robot.models`
builds a `RobotModel` from a pair.

Units are those of Stage's model file: m, deg for headings, m/s and rad/s (the angular
parts of speeds and accelerations), the odometry's angular error in degrees as written;
ARIA's in mm, mm/s and degrees. Polygons are as the model file writes them (Stage scales
each to its model's size). The models are those MobileSim can build and ARIA can drive
with its differential drive; a model MobileSim cannot build (``p3at-sh-lms200``: a syntax
error in its definition) or ARIA cannot connect to (no parameter file) is not here, and
the omnidirectional Seekur is not simulated.
"""

from mjxbot.robot.model import AriaParams, LaserSpec, RobotSpec, SonarSpec


def _ring(poses, view, noise) -> SonarSpec:
    """A sonar ring whose transducers share one view (min m, max m, fov deg) and noise."""
    return SonarSpec(poses, (view,) * len(poses), (noise,) * len(poses))


# Body outlines as written (x, y m); Stage scales each to its model's size.
OUTLINE_PEOPLEBOT_SH = (
    (-0.12, 0.2565), (0.12, 0.2565), (0.2, 0.12), (0.2, -0.12), (0.12, -0.2565),
    (-0.12, -0.2565), (-0.2, -0.12), (-0.2, 0.12),
)
OUTLINE_P3DX = (
    (-0.12, 0.2555), (0.12, 0.2555), (0.2, 0.12), (0.2, -0.12), (0.12, -0.2555),
    (-0.12, -0.2555), (-0.2, -0.12), (-0.2, 0.12),
)
OUTLINE_P3AT = (
    (-0.18, 0.313), (0.18, 0.313), (0.2525, 0.18), (0.2525, -0.18), (0.18, -0.313),
    (-0.18, -0.313), (-0.2525, -0.18), (-0.2525, 0.18),
)
OUTLINE_AMIGO = (
    (-0.1, 0.165), (0.1, 0.165), (0.1395, 0.1), (0.1395, -0.1), (0.1, -0.165),
    (-0.1, -0.165), (-0.1395, -0.1), (-0.1395, 0.1),
)
OUTLINE_POWERBOT = (
    (-0.24, 0.4555), (0.24, 0.4555), (0.34, 0.24), (0.34, -0.24), (0.24, -0.4555),
    (-0.24, -0.4555), (-0.34, -0.24), (-0.34, 0.24),
)
OUTLINE_PATROLBOT_SH = (
    (-0.13, 0.2605), (0.13, 0.2605), (0.2175, 0.13), (0.2175, -0.13), (0.13, -0.2605),
    (-0.13, -0.2605), (-0.2175, -0.13), (-0.2175, 0.13),
)
OUTLINE_PIONEER_LX = (
    (3223, -668), (2913, -1775), (2075, -2408), (-2075, -2408), (-2913, -1775),
    (-3223, -668), (-3223, 668), (-2913, 1775), (-2075, 2408), (2075, 2408), (2913, 1775),
    (3223, 668),
)
OUTLINE_SEEKURJR = (
    (-0.3, 0.4), (0.3, 0.4), (0.4, 0.3), (0.4, -0.3), (0.3, -0.4), (-0.3, -0.4),
    (-0.4, -0.3), (-0.4, 0.3),
)
OUTLINE_P2AT = (
    (-0.12, 0.313), (0.12, 0.313), (0.2525, 0.12), (0.2525, -0.12), (0.12, -0.313),
    (-0.12, -0.313), (-0.2525, -0.12), (-0.2525, 0.12),
)

# Sonar transducers as MobileSim casts them: (x m, y m, heading deg).
RING_PEOPLEBOT_SH = (
    (0.069, 0.136, 90),
    (0.114, 0.119, 50),
    (0.148, 0.078, 30),
    (0.166, 0.027, 10),
    (0.166, -0.027, -10),
    (0.148, -0.078, -30),
    (0.114, -0.119, -50),
    (0.069, -0.136, -90),
    (-0.157, -0.136, -90),
    (-0.203, -0.119, -130),
    (-0.237, -0.078, -150),
    (-0.255, -0.027, -170),
    (-0.255, 0.027, 170),
    (-0.237, 0.078, 150),
    (-0.203, 0.119, 130),
    (-0.157, 0.136, 90),
    (-0.02, 0.136, 90),
    (0.024, 0.119, 50),
    (0.058, 0.078, 30),
    (0.077, 0.027, 10),
    (0.077, -0.027, -10),
    (0.058, -0.078, -30),
    (0.024, -0.119, -50),
    (-0.02, -0.136, -90),
)
RING_P3DX = (
    (0.069, 0.136, 90),
    (0.114, 0.119, 50),
    (0.148, 0.078, 30),
    (0.166, 0.027, 10),
    (0.166, -0.027, -10),
    (0.148, -0.078, -30),
    (0.114, -0.119, -50),
    (0.069, -0.136, -90),
    (-0.157, -0.136, -90),
    (-0.203, -0.119, -130),
    (-0.237, -0.078, -150),
    (-0.255, -0.027, -170),
    (-0.255, 0.027, 170),
    (-0.237, 0.078, 150),
    (-0.203, 0.119, 130),
    (-0.157, 0.136, 90),
)
RING_P3AT = (
    (0.147, 0.136, 90),
    (0.193, 0.119, 50),
    (0.227, 0.079, 30),
    (0.245, 0.027, 10),
    (0.245, -0.027, -10),
    (0.227, -0.079, -30),
    (0.193, -0.119, -50),
    (0.147, -0.136, -90),
    (-0.144, -0.136, -90),
    (-0.189, -0.119, -130),
    (-0.223, -0.079, -150),
    (-0.241, -0.027, -170),
    (-0.241, 0.027, 170),
    (-0.223, 0.079, 150),
    (-0.189, 0.119, 130),
    (-0.144, 0.136, 90),
)
RING_P3AT_FRONTSONARONLY = (
    (0.147, 0.136, 90),
    (0.193, 0.119, 50),
    (0.227, 0.079, 30),
    (0.245, 0.027, 10),
    (0.245, -0.027, -10),
    (0.227, -0.079, -30),
    (0.193, -0.119, -50),
    (0.147, -0.136, -90),
)
RING_AMIGO = (
    (0.07, 0.1, 90),
    (0.12, 0.075, 41),
    (0.144, 0.03, 15),
    (0.144, -0.03, -15),
    (0.12, -0.075, -41),
    (0.07, -0.1, -90),
    (-0.146, -0.058, -145),
    (-0.146, 0.058, 145),
)
RING_POWERBOT = (
    (0.152, 0.278, 90),
    (0.2, 0.267, 65),
    (0.241, 0.238, 45),
    (0.274, 0.2, 35),
    (0.3, 0.153, 25),
    (0.32, 0.096, 15),
    (0.332, 0.033, 5),
    (0.333, 0, 333),
    (0.332, -0.033, -5),
    (0.32, -0.096, -15),
    (0.3, -0.153, -25),
    (0.274, -0.2, -35),
    (0.241, -0.238, -45),
    (0.2, -0.267, -65),
    (0.152, -0.278, -90),
    (0, -0.278, -90),
    (-0.298, -0.278, -90),
    (-0.347, -0.267, -115),
    (-0.388, -0.238, -135),
    (-0.42, -0.2, -145),
    (-0.447, -0.153, -155),
    (-0.467, -0.096, -165),
    (-0.478, -0.033, -175),
    (-0.478, 0, -180),
    (-0.478, 0.033, 175),
    (-0.467, 0.096, 165),
    (-0.447, 0.153, 155),
    (-0.42, 0.2, 145),
    (-0.388, 0.238, 135),
    (-0.347, 0.267, 115),
    (-0.298, 0.278, 90),
    (0, 0.278, 90),
)
RING_PATROLBOT_SH = (
    (0.083, 0.229, 90),
    (0.169, 0.202, 55),
    (0.232, 0.134, 30),
    (0.263, 0.046, 10),
    (0.263, -0.046, -10),
    (0.232, -0.134, -30),
    (0.169, -0.202, -55),
    (0.083, -0.229, -90),
    (-0.083, -0.229, -90),
    (-0.169, -0.202, -125),
    (-0.232, -0.134, -150),
    (-0.263, -0.046, -170),
    (-0.263, 0.046, 170),
    (-0.232, 0.134, 150),
    (-0.169, 0.202, 125),
    (-0.083, 0.229, 90),
)
RING_PIONEER_LX = (
    (0.331, 0.061, 10),
    (0.331, -0.061, -10),
    (-0.317, 0.09, 164),
    (-0.317, -0.09, -164),
)

# ARIA's sonar tables: params/<subtype>.p's SonarUnit lines (x mm, y mm, th deg).
ARIA_SONAR_PEOPLEBOT_SH = (
    (69, 136, 90),
    (114, 119, 50),
    (148, 78, 30),
    (166, 27, 10),
    (166, -27, -10),
    (148, -78, -30),
    (114, -119, -50),
    (69, -136, -90),
    (-157, -136, -90),
    (-203, -119, -130),
    (-237, -78, -150),
    (-255, -27, -170),
    (-255, 27, 170),
    (-237, 78, 150),
    (-203, 119, 130),
    (-157, 136, 90),
    (-20, 136, 90),
    (24, 119, 50),
    (58, 78, 30),
    (77, 27, 10),
    (77, -27, -10),
    (58, -78, -30),
    (24, -119, -50),
    (-20, -136, -90),
    (-191, -136, -90),
    (-237, -119, -130),
    (-271, -78, -150),
    (-290, -27, -170),
    (-290, 27, 170),
    (-271, 78, 150),
    (-237, 119, 130),
    (-191, 136, 90),
)
ARIA_SONAR_P3DX = (
    (69, 136, 90),
    (114, 119, 50),
    (148, 78, 30),
    (166, 27, 10),
    (166, -27, -10),
    (148, -78, -30),
    (114, -119, -50),
    (69, -136, -90),
    (-157, -136, -90),
    (-203, -119, -130),
    (-237, -78, -150),
    (-255, -27, -170),
    (-255, 27, 170),
    (-237, 78, 150),
    (-203, 119, 130),
    (-157, 136, 90),
)
ARIA_SONAR_P3AT = (
    (147, 136, 90),
    (193, 119, 50),
    (227, 79, 30),
    (245, 27, 10),
    (245, -27, -10),
    (227, -79, -30),
    (193, -119, -50),
    (147, -136, -90),
    (-144, -136, -90),
    (-189, -119, -130),
    (-223, -79, -150),
    (-241, -27, -170),
    (-241, 27, 170),
    (-223, 79, 150),
    (-189, 119, 130),
    (-144, 136, 90),
)
ARIA_SONAR_AMIGO = (
    (76, 100, 90),
    (125, 75, 41),
    (150, 30, 15),
    (150, -30, -15),
    (125, -75, -41),
    (76, -100, -90),
    (-140, -58, -145),
    (-140, 58, 145),
)
ARIA_SONAR_AMIGO_SH = (
    (70, 100, 90),
    (125, 75, 41),
    (144, 30, 15),
    (144, -30, -15),
    (120, -75, -41),
    (70, -100, -90),
    (-146, -58, -145),
    (-146, 58, 145),
)
ARIA_SONAR_POWERBOT = (
    (152, 278, 90),
    (200, 267, 65),
    (241, 238, 45),
    (274, 200, 35),
    (300, 153, 25),
    (320, 96, 15),
    (332, 33, 5),
    (0, 0, 180),
    (332, -33, -5),
    (320, -96, -15),
    (300, -153, -25),
    (274, -200, -35),
    (241, -238, -45),
    (200, -267, -65),
    (152, -278, -90),
    (0, 0, 180),
    (-298, -278, -90),
    (-347, -267, -115),
    (-388, -238, -135),
    (-420, -200, -145),
    (-447, -153, -155),
    (-467, -96, -165),
    (-478, -33, -175),
    (0, 0, 180),
    (-478, 33, 175),
    (-467, 96, 165),
    (-447, 153, 155),
    (-420, 200, 145),
    (-388, 238, 135),
    (-347, 267, 115),
    (-298, 278, 90),
    (0, 0, 0),
)
ARIA_SONAR_POWERBOT_SH = (
    (152, 278, 90),
    (200, 267, 65),
    (241, 238, 45),
    (274, 200, 35),
    (300, 153, 25),
    (320, 96, 15),
    (332, 33, 5),
    (0, 0, 180),
    (332, -33, -5),
    (320, -96, -15),
    (300, -153, -25),
    (274, -200, -35),
    (241, -238, -45),
    (200, -267, -65),
    (152, -278, -90),
    (0, 0, 180),
    (-298, -278, -90),
    (-347, -267, -115),
    (-388, -238, -135),
    (-420, -200, -145),
    (-447, -153, -155),
    (-467, -96, -165),
    (-478, -33, -175),
    (0, 0, 180),
    (-478, 33, 175),
    (-467, 96, 165),
    (-447, 153, 155),
    (-420, 200, 145),
    (-388, 238, 135),
    (-347, 267, 115),
    (-298, 278, 90),
    (0, 0, 180),
)
ARIA_SONAR_PATROLBOT_SH = (
    (83, 229, 90),
    (169, 202, 55),
    (232, 134, 30),
    (263, 46, 10),
    (263, -46, -10),
    (232, -134, -30),
    (169, -202, -55),
    (83, -229, -90),
    (-83, -229, -90),
    (-169, -202, -125),
    (-232, -134, -150),
    (-263, -46, -170),
    (-263, 46, 170),
    (-232, 134, 150),
    (-169, 202, 125),
    (-83, 229, 90),
)
ARIA_SONAR_PIONEER_LX = (
    (331, 61, 10),
    (331, -61, -10),
    (-317, 90, 164),
    (-317, -90, -164),
)

# MobileSim's models, by their -r name.
MODELS: dict[str, RobotSpec] = {
    'peoplebot-sh': RobotSpec(
        subtype='peoplebot-sh', size_m=(0.513, 0.425), origin_m=(-0.04465, 0),
        polygon=OUTLINE_PEOPLEBOT_SH,
        max_speed=(0.75, 1.74), accel=(0.3, 1.74),
        decel=(0.6, 1.74), odom_error=(0.0075, 0.0075, 0.0075),
        angle_conv=0.001534, dist_conv=1.0,
        sonar=_ring(RING_PEOPLEBOT_SH, (0.1, 5, 30), 0.0005),
        lasers=(
            LaserSpec('sicklms200', (0.021, 0, 0), 181, 180, (0, 32.767), 0.005, 0.0007, False),
        )),
    'peoplebot': RobotSpec(
        subtype='peoplebot-sh', size_m=(0.513, 0.425), origin_m=(-0.04465, 0),
        polygon=OUTLINE_PEOPLEBOT_SH,
        max_speed=(0.75, 1.74), accel=(0.3, 1.74),
        decel=(0.6, 1.74), odom_error=(0.0075, 0.0075, 0.0075),
        angle_conv=0.001534, dist_conv=1.0,
        sonar=_ring(RING_PEOPLEBOT_SH, (0.1, 5, 30), 0.0005),
        lasers=(
            LaserSpec('sicklms200', (0.021, 0, 0), 181, 180, (0, 32.767), 0.005, 0.0007, False),
        )),
    'p3dx': RobotSpec(
        subtype='p3dx', size_m=(0.511, 0.4), origin_m=(-0.04465, 0),
        polygon=OUTLINE_P3DX,
        max_speed=(1, 1.74), accel=(0.3, 1.74),
        decel=(0.6, 1.74), odom_error=(0.0075, 0.0075, 0.0075),
        angle_conv=0.001534, dist_conv=0.485,
        sonar=_ring(RING_P3DX, (0.1, 5, 30), 0.0005),
        lasers=(
            LaserSpec('sicklms200', (0, 0, 0), 181, 180, (0, 32.767), 0.005, 0.0007, False),
        )),
    'p3dx-sh': RobotSpec(
        subtype='p3dx-sh', size_m=(0.511, 0.4), origin_m=(-0.04465, 0),
        polygon=OUTLINE_P3DX,
        max_speed=(1, 1.74), accel=(0.3, 1.74),
        decel=(0.6, 1.74), odom_error=(0.0075, 0.0075, 0.0075),
        angle_conv=0.001534, dist_conv=1.0,
        sonar=_ring(RING_P3DX, (0.1, 5, 30), 0.0005),
        lasers=(
            LaserSpec('sicklms200', (0, 0, 0), 181, 180, (0, 32.767), 0.005, 0.0007, False),
        )),
    'p3dx-no-error': RobotSpec(
        subtype='p3dx', size_m=(0.511, 0.4), origin_m=(-0.04465, 0),
        polygon=OUTLINE_P3DX,
        max_speed=(1, 1.74), accel=(0.3, 1.74),
        decel=(0.6, 1.74), odom_error=(0, 0, 0),
        angle_conv=0.001534, dist_conv=0.485,
        sonar=_ring(RING_P3DX, (0.1, 5, 30), 0.0005),
        lasers=(
            LaserSpec('sicklms200', (0, 0, 0), 181, 180, (0, 32.767), 0.005, 0.0007, False),
        )),
    'p3dx-sh-lms200': RobotSpec(
        subtype='p3dx-sh', size_m=(0.511, 0.4), origin_m=(-0.04465, 0),
        polygon=OUTLINE_P3DX,
        max_speed=(1, 1.74), accel=(0.3, 1.74),
        decel=(0.6, 1.74), odom_error=(0.0075, 0.0075, 0.0075),
        angle_conv=0.001534, dist_conv=1.0,
        sonar=_ring(RING_P3DX, (0.1, 5, 30), 0.0005),
        lasers=(
            LaserSpec('sicklms200', (0.021, 0, 0), 181, 180, (0, 32.767), 0.005, 0.0007, False),
        )),
    'p3dx-sh-lms1xx': RobotSpec(
        subtype='p3dx-sh-lms1xx', size_m=(0.511, 0.4), origin_m=(-0.04465, 0),
        polygon=OUTLINE_P3DX,
        max_speed=(1, 1.74), accel=(0.3, 1.74),
        decel=(0.6, 1.74), odom_error=(0.0075, 0.0075, 0.0075),
        angle_conv=0.001534, dist_conv=1.0,
        sonar=_ring(RING_P3DX, (0.1, 5, 30), 0.0005),
        lasers=(
            LaserSpec('sicklms100', (0.055, 0, 0), 271, 270, (0.005, 20), 0.0075, 0.0007, False),
        )),
    'p3dx-sh-lms500': RobotSpec(
        subtype='p3dx-sh-lms500', size_m=(0.511, 0.4), origin_m=(-0.04465, 0),
        polygon=OUTLINE_P3DX,
        max_speed=(1, 1.74), accel=(0.3, 1.74),
        decel=(0.6, 1.74), odom_error=(0.0075, 0.0075, 0.0075),
        angle_conv=0.001534, dist_conv=1.0,
        sonar=_ring(RING_P3DX, (0.1, 5, 30), 0.0005),
        lasers=(
            LaserSpec('sicklms200', (0.021, 0, 0), 181, 180, (0, 32.767), 0.005, 0.0007, False),
        )),
    'p3at': RobotSpec(
        subtype='p3at', size_m=(0.626, 0.505), origin_m=(0, 0),
        polygon=OUTLINE_P3AT,
        max_speed=(0.6, 0.75), accel=(0.3, 1.74),
        decel=(0.6, 1.74), odom_error=(0.0075, 0.0075, 0.0075),
        angle_conv=0.001534, dist_conv=0.465,
        sonar=_ring(RING_P3AT, (0.1, 5, 30), 0.0005),
        lasers=(
            LaserSpec('sicklms200', (0.125, 0, 0), 181, 180, (0, 32.767), 0.005, 0.0007, False),
        )),
    'p3at-sh': RobotSpec(
        subtype='p3at-sh', size_m=(0.626, 0.505), origin_m=(0, 0),
        polygon=OUTLINE_P3AT,
        max_speed=(0.6, 0.75), accel=(0.3, 1.74),
        decel=(0.6, 1.74), odom_error=(0.0075, 0.0075, 0.0075),
        angle_conv=0.001534, dist_conv=1.0,
        sonar=_ring(RING_P3AT, (0.1, 5, 30), 0.0005),
        lasers=(
            LaserSpec('sicklms200', (0.125, 0, 0), 181, 180, (0, 32.767), 0.005, 0.0007, False),
        )),
    'p3at-sh-lms1xx': RobotSpec(
        subtype='p3at-sh', size_m=(0.626, 0.505), origin_m=(0, 0),
        polygon=OUTLINE_P3AT,
        max_speed=(0.6, 0.75), accel=(0.3, 1.74),
        decel=(0.6, 1.74), odom_error=(0.0075, 0.0075, 0.0075),
        angle_conv=0.001534, dist_conv=1.0,
        sonar=_ring(RING_P3AT, (0.1, 5, 30), 0.0005),
        lasers=(
            LaserSpec('sicklms100', (0.125, 0, 0), 271, 270, (0.005, 20), 0.0075, 0.0007, False),
        )),
    'p3at-sh-lms500': RobotSpec(
        subtype='p3at-sh', size_m=(0.626, 0.505), origin_m=(0, 0),
        polygon=OUTLINE_P3AT,
        max_speed=(0.6, 0.75), accel=(0.3, 1.74),
        decel=(0.6, 1.74), odom_error=(0.0075, 0.0075, 0.0075),
        angle_conv=0.001534, dist_conv=1.0,
        sonar=_ring(RING_P3AT, (0.1, 5, 30), 0.0005),
        lasers=(
            LaserSpec('sicklms200', (0.125, 0, 0), 181, 180, (0, 32.767), 0.005, 0.0007, False),
        )),
    'p3atiw-sh': RobotSpec(
        subtype='p3atiw-sh', size_m=(0.626, 0.49), origin_m=(0, 0),
        polygon=OUTLINE_P3AT,
        max_speed=(0.6, 0.75), accel=(0.3, 1.74),
        decel=(0.6, 1.74), odom_error=(0.0075, 0.0075, 0.0075),
        angle_conv=0.001534, dist_conv=1.0,
        sonar=_ring(RING_P3AT, (0.1, 5, 30), 0.0005),
        lasers=(
            LaserSpec('sicklms200', (0.125, 0, 0), 181, 180, (0, 32.767), 0.005, 0.0007, False),
        )),
    'p3at-frontsonaronly': RobotSpec(
        subtype='p3at-sh', size_m=(0.626, 0.505), origin_m=(0, 0),
        polygon=OUTLINE_P3AT,
        max_speed=(0.6, 0.75), accel=(0.3, 1.74),
        decel=(0.6, 1.74), odom_error=(0.0075, 0.0075, 0.0075),
        angle_conv=0.001534, dist_conv=1.0,
        sonar=_ring(RING_P3AT_FRONTSONARONLY, (0.1, 5, 30), 0.0005),
        lasers=()),
    'amigo': RobotSpec(
        subtype='amigo', size_m=(0.33, 0.279), origin_m=(-0.01, 0),
        polygon=OUTLINE_AMIGO,
        max_speed=(0.5, 0.87), accel=(0.3, 0.87),
        decel=(0.75, 2.5), odom_error=(0.0075, 0.0075, 0.0075),
        angle_conv=0.001534, dist_conv=0.5083,
        sonar=_ring(RING_AMIGO, (0.1, 5, 30), 0.0005),
        lasers=()),
    'amigo-sh': RobotSpec(
        subtype='amigo-sh', size_m=(0.33, 0.279), origin_m=(-0.01, 0),
        polygon=OUTLINE_AMIGO,
        max_speed=(0.75, 0.87), accel=(0.3, 0.87),
        decel=(0.75, 2.5), odom_error=(0.0075, 0.0075, 0.0075),
        angle_conv=0.001534, dist_conv=1,
        sonar=_ring(RING_AMIGO, (0.1, 5, 30), 0.0005),
        lasers=()),
    'amigo-sh-tim3xx': RobotSpec(
        subtype='amigo-sh-tim3xx', size_m=(0.33, 0.279), origin_m=(-0.01, 0),
        polygon=OUTLINE_AMIGO,
        max_speed=(0.75, 0.87), accel=(0.3, 0.87),
        decel=(0.75, 2.5), odom_error=(0.0075, 0.0075, 0.0075),
        angle_conv=0.001534, dist_conv=1,
        sonar=None,
        lasers=(
            LaserSpec('sicktim510', (0.105, 0, 0), 91, 270, (0.05, 4), 0.006, 0.0007, False),
        )),
    'powerbot': RobotSpec(
        subtype='powerbot', size_m=(0.911, 0.68), origin_m=(-0.073565, 0),
        polygon=OUTLINE_POWERBOT,
        max_speed=(2, 1.74), accel=(0.3, 1.74),
        decel=(0.6, 1.74), odom_error=(0.0075, 0.0075, 0.0075),
        angle_conv=0.001534, dist_conv=0.5813,
        sonar=SonarSpec(
            RING_POWERBOT,
            (
                (0.1, 5, 30), (0.1, 5, 30), (0.1, 5, 30), (0.1, 5, 30), (0.1, 5, 30),
                (0.1, 5, 30), (0.1, 5, 30), (5, 5, 0), (0.1, 5, 30), (0.1, 5, 30),
                (0.1, 5, 30), (0.1, 5, 30), (0.1, 5, 30), (0.1, 5, 30), (0.1, 5, 30),
                (5, 5, 0), (0.1, 5, 30), (0.1, 5, 30), (0.1, 5, 30), (0.1, 5, 30),
                (0.1, 5, 30), (0.1, 5, 30), (0.1, 5, 30), (5, 5, 0), (0.1, 5, 30),
                (0.1, 5, 30), (0.1, 5, 30), (0.1, 5, 30), (0.1, 5, 30), (0.1, 5, 30),
                (0.1, 5, 30), (5, 5, 0),
            ),
            (
                0.0005, 0.0005, 0.0005, 0.0005, 0.0005, 0.0005, 0.0005, 0.0005, 0.0005,
                0.0005, 0.0005, 0.0005, 0.0005, 0.0005, 0.0005, 0.0005, 0.0005, 0.0005,
                0.0005, 0.0005, 0.0005, 0.0005, 0.0005, 0.0005, 0.0005, 0.0005, 0.0005,
                0.0005, 0.0005, 0.0005, 0.0005, 0.0005,
            )),
        lasers=(
            LaserSpec('sicklms200', (0.251, 0, 0), 181, 180, (0, 32.767), 0.005, 0.0007, False),
        )),
    'powerbot-sh': RobotSpec(
        subtype='powerbot-sh', size_m=(0.911, 0.68), origin_m=(-0.073565, 0),
        polygon=OUTLINE_POWERBOT,
        max_speed=(2, 1.74), accel=(0.3, 1.74),
        decel=(0.6, 1.74), odom_error=(0.0075, 0.0075, 0.0075),
        angle_conv=0.001534, dist_conv=1.0,
        sonar=SonarSpec(
            RING_POWERBOT,
            (
                (0.1, 5, 30), (0.1, 5, 30), (0.1, 5, 30), (0.1, 5, 30), (0.1, 5, 30),
                (0.1, 5, 30), (0.1, 5, 30), (5, 5, 0), (0.1, 5, 30), (0.1, 5, 30),
                (0.1, 5, 30), (0.1, 5, 30), (0.1, 5, 30), (0.1, 5, 30), (0.1, 5, 30),
                (5, 5, 0), (0.1, 5, 30), (0.1, 5, 30), (0.1, 5, 30), (0.1, 5, 30),
                (0.1, 5, 30), (0.1, 5, 30), (0.1, 5, 30), (5, 5, 0), (0.1, 5, 30),
                (0.1, 5, 30), (0.1, 5, 30), (0.1, 5, 30), (0.1, 5, 30), (0.1, 5, 30),
                (0.1, 5, 30), (5, 5, 0),
            ),
            (
                0.0005, 0.0005, 0.0005, 0.0005, 0.0005, 0.0005, 0.0005, 0.0005, 0.0005,
                0.0005, 0.0005, 0.0005, 0.0005, 0.0005, 0.0005, 0.0005, 0.0005, 0.0005,
                0.0005, 0.0005, 0.0005, 0.0005, 0.0005, 0.0005, 0.0005, 0.0005, 0.0005,
                0.0005, 0.0005, 0.0005, 0.0005, 0.0005,
            )),
        lasers=(
            LaserSpec('sicklms200', (0.251, 0, 0), 181, 180, (0, 32.767), 0.005, 0.0007, True),
        )),
    'patrolbot-sh': RobotSpec(
        subtype='patrolbot-sh', size_m=(0.521, 0.435), origin_m=(0, 0),
        polygon=OUTLINE_PATROLBOT_SH,
        max_speed=(2, 3.49), accel=(0.3, 1.74),
        decel=(0.6, 1.74), odom_error=(0.0075, 0.0075, 0.0075),
        angle_conv=0.001534, dist_conv=1.0,
        sonar=_ring(RING_PATROLBOT_SH, (0.1, 5, 30), 0.0005),
        lasers=(
            LaserSpec('sicklms200', (0.037, 0, 0), 181, 180, (0, 32.767), 0.005, 0.0007, True),
        )),
    'patrolbot': RobotSpec(
        subtype='patrolbot-sh', size_m=(0.521, 0.435), origin_m=(0, 0),
        polygon=OUTLINE_PATROLBOT_SH,
        max_speed=(2, 3.49), accel=(0.3, 1.74),
        decel=(0.6, 1.74), odom_error=(0.0075, 0.0075, 0.0075),
        angle_conv=0.001534, dist_conv=1.0,
        sonar=_ring(RING_PATROLBOT_SH, (0.1, 5, 30), 0.0005),
        lasers=(
            LaserSpec('sicklms200', (0.037, 0, 0), 181, 180, (0, 32.767), 0.005, 0.0007, True),
        )),
    'mt400': RobotSpec(
        subtype='mt400', size_m=(0.521, 0.435), origin_m=(0, 0),
        polygon=OUTLINE_PATROLBOT_SH,
        max_speed=(2.2, 8.72), accel=(0.3, 1.74),
        decel=(0.6, 1.74), odom_error=(0.0075, 0.0075, 0.0075),
        angle_conv=0.001534, dist_conv=1.0,
        sonar=_ring(RING_PATROLBOT_SH, (0.1, 5, 30), 0.0005),
        lasers=(
            LaserSpec('sicklms200', (0.037, 0, 0), 181, 180, (0, 32.767), 0.005, 0.0007, True),
        )),
    'pioneer-lx': RobotSpec(
        subtype='pioneer-lx', size_m=(0.64, 0.48), origin_m=(0, 0),
        polygon=OUTLINE_PIONEER_LX,
        max_speed=(2, 3.49), accel=(0.5, 1.74),
        decel=(0.5, 1.74), odom_error=(0.0075, 0.0075, 0.0075),
        angle_conv=0.001534, dist_conv=1.0,
        sonar=_ring(RING_PIONEER_LX, (0.05, 0.5, 20), 0.0003),
        lasers=(
            LaserSpec('sicks300', (0.267, 0, 0), 540, 270, (0, 30), 0.006, 0.0007, True),
        )),
    'lx': RobotSpec(
        subtype='pioneer-lx', size_m=(0.64, 0.48), origin_m=(0, 0),
        polygon=OUTLINE_PIONEER_LX,
        max_speed=(2, 3.49), accel=(0.5, 1.74),
        decel=(0.5, 1.74), odom_error=(0.0075, 0.0075, 0.0075),
        angle_conv=0.001534, dist_conv=1.0,
        sonar=_ring(RING_PIONEER_LX, (0.05, 0.5, 20), 0.0003),
        lasers=(
            LaserSpec('sicks300', (0.267, 0, 0), 540, 270, (0, 30), 0.006, 0.0007, True),
        )),
    'seekurjr': RobotSpec(
        subtype='seekurjr', size_m=(1.2, 0.8), origin_m=(0, 0),
        polygon=OUTLINE_SEEKURJR,
        max_speed=(1.2, 1.396), accel=(0.5, 2),
        decel=(0.5, 2), odom_error=(0.0075, 0.0075, 0.0075),
        angle_conv=0.001534, dist_conv=1,
        sonar=None,
        lasers=(
            LaserSpec('sicklms100', (0.6, 0, 0), 271, 270, (0.005, 20), 0.0075, 0.0007, False),
        )),
    'p2at': RobotSpec(
        subtype='p2at', size_m=(0.626, 0.505), origin_m=(0, 0),
        polygon=OUTLINE_P2AT,
        max_speed=(0.75, 1.74), accel=(0.3, 1.74),
        decel=(0.6, 1.74), odom_error=(0.0075, 0.0075, 0.0075),
        angle_conv=0.001534, dist_conv=1.32,
        sonar=_ring(RING_P3AT, (0.1, 5, 30), 0.0005),
        lasers=(
            LaserSpec('sicklms200', (0.16, 0.007, 0), 181, 180, (0, 32.767), 0.005, 0.0007, False),
        )),
    'p2ce': RobotSpec(
        subtype='p2ce', size_m=(0.511, 0.4), origin_m=(-0.04465, 0),
        polygon=OUTLINE_P3DX,
        max_speed=(0.75, 1.74), accel=(0.3, 1.74),
        decel=(0.6, 1.74), odom_error=(0.0075, 0.0075, 0.0075),
        angle_conv=0.001534, dist_conv=0.826,
        sonar=_ring(RING_P3DX, (0.1, 5, 30), 0.0005),
        lasers=(
            LaserSpec('sicklms200', (0, 0, 0), 181, 180, (0, 32.767), 0.005, 0.0007, False),
        )),
    'p2de': RobotSpec(
        subtype='p2de', size_m=(0.511, 0.4), origin_m=(-0.04465, 0),
        polygon=OUTLINE_P3DX,
        max_speed=(0.75, 1.74), accel=(0.3, 1.74),
        decel=(0.6, 1.74), odom_error=(0.0075, 0.0075, 0.0075),
        angle_conv=0.001534, dist_conv=0.969,
        sonar=_ring(RING_P3DX, (0.1, 5, 30), 0.0005),
        lasers=(
            LaserSpec('sicklms200', (0.017, 0.008, 0), 181, 180, (0, 32.767), 0.005, 0.0007, False),
        )),
    'p2d8': RobotSpec(
        subtype='p2d8', size_m=(0.511, 0.4), origin_m=(-0.04465, 0),
        polygon=OUTLINE_P3DX,
        max_speed=(0.75, 1.74), accel=(0.3, 1.74),
        decel=(0.6, 1.74), odom_error=(0.0075, 0.0075, 0.0075),
        angle_conv=0.001534, dist_conv=1.0,
        sonar=_ring(RING_P3DX, (0.1, 5, 30), 0.0005),
        lasers=(
            LaserSpec('sicklms200', (0.018, 0, 0), 181, 180, (0, 32.767), 0.005, 0.0007, False),
        )),
}

# ARIA's parameters of each subtype MobileSim reports, as ARIA holds them once
# connected: CONFIG's values with the parameter file's non-zero ones over them; an
# acceleration is None where ARIA sends none (SettableAccsDecs false).
ARIA: dict[str, AriaParams] = {
    'peoplebot-sh': AriaParams(
        sonar=ARIA_SONAR_PEOPLEBOT_SH, angle_conv=0.00153,
        dist_conv=1, trans_vel_max=3000,
        rot_vel_max=150, trans_accel=300,
        trans_decel=300, rot_accel=100,
        rot_decel=100, laser_type='lms2xx', laser_x_mm=21,
        laser_y_mm=0, laser_flipped=False),
    'p3dx': AriaParams(
        sonar=ARIA_SONAR_P3DX, angle_conv=0.00153,
        dist_conv=0.485, trans_vel_max=3000,
        rot_vel_max=150, trans_accel=300,
        trans_decel=300, rot_accel=100,
        rot_decel=100, laser_type='lms2xx', laser_x_mm=18,
        laser_y_mm=0, laser_flipped=False),
    'p3dx-sh': AriaParams(
        sonar=ARIA_SONAR_P3DX, angle_conv=0.00153,
        dist_conv=1, trans_vel_max=3000,
        rot_vel_max=150, trans_accel=300,
        trans_decel=300, rot_accel=100,
        rot_decel=100, laser_type='lms2xx', laser_x_mm=21,
        laser_y_mm=0, laser_flipped=False),
    'p3dx-sh-lms1xx': AriaParams(
        sonar=ARIA_SONAR_P3DX, angle_conv=0.00153,
        dist_conv=1, trans_vel_max=3000,
        rot_vel_max=150, trans_accel=300,
        trans_decel=300, rot_accel=100,
        rot_decel=100, laser_type='lms1XX', laser_x_mm=55,
        laser_y_mm=0, laser_flipped=False),
    'p3dx-sh-lms500': AriaParams(
        sonar=ARIA_SONAR_P3DX, angle_conv=0.00153,
        dist_conv=1, trans_vel_max=3000,
        rot_vel_max=150, trans_accel=300,
        trans_decel=300, rot_accel=100,
        rot_decel=100, laser_type='lms5XX', laser_x_mm=21,
        laser_y_mm=0, laser_flipped=False),
    'p3at': AriaParams(
        sonar=ARIA_SONAR_P3AT, angle_conv=0.00153,
        dist_conv=0.465, trans_vel_max=3000,
        rot_vel_max=150, trans_accel=300,
        trans_decel=300, rot_accel=100,
        rot_decel=100, laser_type='lms2xx', laser_x_mm=160,
        laser_y_mm=0, laser_flipped=False),
    'p3at-sh': AriaParams(
        sonar=ARIA_SONAR_P3AT, angle_conv=0.00153,
        dist_conv=1, trans_vel_max=3000,
        rot_vel_max=150, trans_accel=300,
        trans_decel=300, rot_accel=100,
        rot_decel=100, laser_type='lms2xx', laser_x_mm=125,
        laser_y_mm=0, laser_flipped=False),
    'p3atiw-sh': AriaParams(
        sonar=ARIA_SONAR_P3AT, angle_conv=0.00153,
        dist_conv=1, trans_vel_max=3000,
        rot_vel_max=150, trans_accel=300,
        trans_decel=300, rot_accel=100,
        rot_decel=100, laser_type='lms2xx', laser_x_mm=125,
        laser_y_mm=0, laser_flipped=False),
    'amigo': AriaParams(
        sonar=ARIA_SONAR_AMIGO, angle_conv=0.00153,
        dist_conv=0.5083, trans_vel_max=3000,
        rot_vel_max=150, trans_accel=300,
        trans_decel=300, rot_accel=100,
        rot_decel=100, laser_type='', laser_x_mm=0,
        laser_y_mm=0, laser_flipped=False),
    'amigo-sh': AriaParams(
        sonar=ARIA_SONAR_AMIGO_SH, angle_conv=0.00153,
        dist_conv=1, trans_vel_max=3000,
        rot_vel_max=150, trans_accel=300,
        trans_decel=300, rot_accel=100,
        rot_decel=100, laser_type='', laser_x_mm=0,
        laser_y_mm=0, laser_flipped=False),
    'amigo-sh-tim3xx': AriaParams(
        sonar=ARIA_SONAR_AMIGO_SH, angle_conv=0.00153,
        dist_conv=1, trans_vel_max=3000,
        rot_vel_max=150, trans_accel=300,
        trans_decel=300, rot_accel=100,
        rot_decel=100, laser_type='tim5XX', laser_x_mm=110,
        laser_y_mm=0, laser_flipped=False),
    'powerbot': AriaParams(
        sonar=ARIA_SONAR_POWERBOT, angle_conv=0.00153,
        dist_conv=0.5813, trans_vel_max=3000,
        rot_vel_max=150, trans_accel=300,
        trans_decel=300, rot_accel=100,
        rot_decel=100, laser_type='lms2xx', laser_x_mm=251,
        laser_y_mm=0, laser_flipped=True),
    'powerbot-sh': AriaParams(
        sonar=ARIA_SONAR_POWERBOT_SH, angle_conv=0.00153,
        dist_conv=1, trans_vel_max=3000,
        rot_vel_max=150, trans_accel=300,
        trans_decel=300, rot_accel=100,
        rot_decel=100, laser_type='lms2xx', laser_x_mm=251,
        laser_y_mm=0, laser_flipped=True),
    'patrolbot-sh': AriaParams(
        sonar=ARIA_SONAR_PATROLBOT_SH, angle_conv=0.00153,
        dist_conv=1, trans_vel_max=3000,
        rot_vel_max=150, trans_accel=300,
        trans_decel=300, rot_accel=100,
        rot_decel=100, laser_type='lms2xx', laser_x_mm=37,
        laser_y_mm=0, laser_flipped=True),
    'mt400': AriaParams(
        sonar=ARIA_SONAR_PATROLBOT_SH, angle_conv=0.00153,
        dist_conv=1, trans_vel_max=3000,
        rot_vel_max=150, trans_accel=300,
        trans_decel=300, rot_accel=100,
        rot_decel=100, laser_type='lms2xx', laser_x_mm=37,
        laser_y_mm=0, laser_flipped=True),
    'pioneer-lx': AriaParams(
        sonar=ARIA_SONAR_PIONEER_LX, angle_conv=0.00153,
        dist_conv=1, trans_vel_max=1800,
        rot_vel_max=180, trans_accel=500,
        trans_decel=600, rot_accel=150,
        rot_decel=200, laser_type='s3series', laser_x_mm=267,
        laser_y_mm=0, laser_flipped=True),
    'seekurjr': AriaParams(
        sonar=(), angle_conv=0.00153,
        dist_conv=1, trans_vel_max=3000,
        rot_vel_max=150, trans_accel=300,
        trans_decel=300, rot_accel=100,
        rot_decel=100, laser_type='lms1XX', laser_x_mm=527,
        laser_y_mm=0, laser_flipped=False),
    'p2at': AriaParams(
        sonar=ARIA_SONAR_P3AT, angle_conv=0.00153,
        dist_conv=1.32, trans_vel_max=3000,
        rot_vel_max=150, trans_accel=300,
        trans_decel=300, rot_accel=100,
        rot_decel=100, laser_type='lms2xx', laser_x_mm=160,
        laser_y_mm=7, laser_flipped=False),
    'p2ce': AriaParams(
        sonar=ARIA_SONAR_P3DX, angle_conv=0.00153,
        dist_conv=0.826, trans_vel_max=3000,
        rot_vel_max=150, trans_accel=300,
        trans_decel=300, rot_accel=100,
        rot_decel=100, laser_type='', laser_x_mm=0,
        laser_y_mm=0, laser_flipped=False),
    'p2de': AriaParams(
        sonar=ARIA_SONAR_P3DX, angle_conv=0.00153,
        dist_conv=0.969, trans_vel_max=3000,
        rot_vel_max=150, trans_accel=300,
        trans_decel=300, rot_accel=100,
        rot_decel=100, laser_type='lms2xx', laser_x_mm=17,
        laser_y_mm=8, laser_flipped=False),
    'p2d8': AriaParams(
        sonar=ARIA_SONAR_P3DX, angle_conv=0.00153,
        dist_conv=0.485, trans_vel_max=3000,
        rot_vel_max=150, trans_accel=300,
        trans_decel=300, rot_accel=100,
        rot_decel=100, laser_type='lms2xx', laser_x_mm=18,
        laser_y_mm=0, laser_flipped=False),
}
