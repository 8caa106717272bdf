"""Unit conversions between the physics (SI: m, rad, s) and ARIA (mm, degrees, ms).

Every crossing between the two worlds goes through these functions, so that a reader can
find each conversion in one place.
"""

from __future__ import annotations

import math

MM_PER_M = 1000.0
MS_PER_S = 1000.0
DEG_PER_RAD = 180.0 / math.pi


def m_to_mm(x):
    return x * MM_PER_M


def mm_to_m(x):
    return x / MM_PER_M


def rad_to_deg(x):
    return x * DEG_PER_RAD


def deg_to_rad(x):
    return x / DEG_PER_RAD


def s_to_ms(x):
    return x * MS_PER_S


def ms_to_s(x):
    return x / MS_PER_S
