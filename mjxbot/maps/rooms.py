"""Procedural rooms (the map spec ``random:N``): walls with kinks, cut corners and obstacles.

Room ``i`` of seed ``s`` is always the same room. Each is a 6-12 m x 5-9 m room whose
sides bend slightly (up to 6 deg) part way along, with up to two corners cut by angled
walls and up to three rectangular obstacles (some turned), at least 1.3 m from the walls
and each other so that the robot can pass everywhere; a room is written in mjxbot's map
format and validated like any map file.
"""

from __future__ import annotations

import re
from collections.abc import Callable

import numpy as np

from mjxbot.errors import InputError
from mjxbot.maps.common import Map
from mjxbot.maps.mjxmap import parse_mjxmap

PATTERN = re.compile(r"random:(\d+)")
MAX_ROOMS = 4096
PASSAGE_MM = 1300.0


def is_spec(spec: str) -> bool:
    return spec.startswith("random:")


def rooms(spec: str, seed: int, accept: Callable[[Map], bool] | None = None) -> list[Map]:
    """The rooms of a ``random:N`` spec; ``accept`` says whether a drawn room will do (a
    room is redrawn until it does)."""
    match = PATTERN.fullmatch(spec)
    if not match or not 1 <= int(match.group(1)) <= MAX_ROOMS:
        raise InputError(f"'{spec}': random maps are given as random:N with N in "
                         f"1..{MAX_ROOMS}")
    return [room(seed, i, accept) for i in range(int(match.group(1)))]


def room(seed: int, index: int, accept: Callable[[Map], bool] | None = None) -> Map:
    """Room ``index`` of ``seed``: the first draw that parses and that ``accept`` takes
    (`mjxbot.world.load_maps` takes those whose starts are clear, with room to turn)."""
    rng = np.random.default_rng([seed, 3, index])
    for _ in range(50):
        text = _room_text(rng, f"random-{seed}-{index}")
        try:
            m = parse_mjxmap(text, f"random:{seed}:{index}")
        except InputError:
            continue  # an unlucky draw: draw again
        if accept is None or accept(m):
            return m
    raise InputError(f"could not draw room {index} of seed {seed}")


def _outline(rng, width, height) -> list[tuple[float, float]]:
    corners = [(0.0, 0.0), (width, 0.0), (width, height), (0.0, height)]
    cut = rng.choice(4, size=rng.integers(0, 3), replace=False)
    points = []
    for k, (cx, cy) in enumerate(corners):
        if k in cut:  # an angled wall across the corner
            prev, nxt = np.array(corners[k - 1]), np.array(corners[(k + 1) % 4])
            here = np.array([cx, cy])
            a = here + (prev - here) / np.linalg.norm(prev - here) * rng.uniform(600, 2000)
            b = here + (nxt - here) / np.linalg.norm(nxt - here) * rng.uniform(600, 2000)
            points += [tuple(a), tuple(b)]
        else:
            points.append((cx, cy))
    outline = []
    for k, a in enumerate(points):  # bend each side slightly part way along
        b = points[(k + 1) % len(points)]
        outline.append(a)
        length = np.hypot(b[0] - a[0], b[1] - a[1])
        if length > 3000 and rng.random() < 0.7:
            t = rng.uniform(0.3, 0.7)
            normal = np.array([b[1] - a[1], a[0] - b[0]]) / length
            kink = np.tan(np.deg2rad(rng.uniform(-6, 6))) * t * length
            outline.append(tuple(np.array(a) + t * (np.array(b) - np.array(a))
                                 + kink * normal))
    return outline


def _inside(polygon, x, y) -> bool:
    """Even-odd rule: is (x, y) inside the closed polygon?"""
    inside = False
    for (x1, y1), (x2, y2) in zip(polygon, polygon[1:] + polygon[:1]):
        if (y1 > y) != (y2 > y) and x < x1 + (y - y1) * (x2 - x1) / (y2 - y1):
            inside = not inside
    return inside


def _room_text(rng, name: str) -> str:
    width, height = rng.uniform(6000, 12000), rng.uniform(5000, 9000)
    outline = _outline(rng, width, height)
    walls = [(*outline[k], *outline[(k + 1) % len(outline)]) for k in range(len(outline))]
    boxes: list[tuple[float, float, float]] = []  # centre x, y, circumradius
    for _ in range(rng.integers(0, 4)):
        w, h = rng.uniform(600, 2500), rng.uniform(600, 2000)
        angle = rng.choice([0.0, rng.uniform(-np.pi, np.pi)])
        r = np.hypot(w, h) / 2
        margin = r + PASSAGE_MM + 300
        if width - 2 * margin <= 0 or height - 2 * margin <= 0:
            continue
        cx, cy = rng.uniform(margin, width - margin), rng.uniform(margin, height - margin)
        if any(np.hypot(cx - x, cy - y) < r + rb + PASSAGE_MM for x, y, rb in boxes):
            continue
        boxes.append((cx, cy, r))
        c, s = np.cos(angle), np.sin(angle)
        corners = [(cx + c * x - s * y, cy + s * x + c * y)
                   for x, y in ((-w / 2, -h / 2), (w / 2, -h / 2), (w / 2, h / 2),
                                (-w / 2, h / 2))]
        walls += [(*corners[k], *corners[(k + 1) % 4]) for k in range(4)]
    starts = []
    while len(starts) < 3:
        x, y = rng.uniform(1000, width - 1000), rng.uniform(1000, height - 1000)
        clear = all(np.hypot(x - bx, y - by) > br + 700 for bx, by, br in boxes)
        if clear and _inside(outline, x, y):
            starts.append((x, y, rng.uniform(-180, 180)))
    lines = ["mjxbot-map 1", f"name: {name}",
             f"description: A procedural room of about {width / 1000:.1f} m x "
             f"{height / 1000:.1f} m with {len(boxes)} obstacle(s)."]
    lines += [f"start: {x:.0f} {y:.0f} {th:.0f}" for x, y, th in starts]
    lines += ["wall: " + " ".join(f"{v:.0f}" for v in w) for w in walls]
    return "\n".join(lines) + "\n"
