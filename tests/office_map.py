"""A generated ARIA map at the scale of a real office floor, for the large-map tests.

`office_map_text` draws a square floor (50 m across by default) of rooms along
corridors, with a door in every room wall, and desks, as lines (about 500); then `DATA`
points as a laser-built map has them: most along the walls (every few cm, with a few mm
of scatter), the rest on the outlines of chairs and cabinets inside the rooms, away from
the lines. It adds the cairns such maps
carry: a RobotHome in a corridor, a Dock, goals, a forbidden line and a forbidden area.
"""

from __future__ import annotations

import numpy as np

DOOR_MM = 1000.0
CORRIDOR_MM = 2000.0


def _wall_with_door(a, b, rng) -> list[tuple[float, float, float, float]]:
    """The wall from a to b (mm) as two lines either side of a door."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    length = float(np.linalg.norm(b - a))
    if length < 2.5 * DOOR_MM:
        return [(*a, *b)]
    t = rng.uniform(DOOR_MM, length - 2 * DOOR_MM) / length
    u = t + DOOR_MM / length
    return [(*a, *(a + t * (b - a))), (*(a + u * (b - a)), *b)]


def office_map_text(seed: int = 0, size_mm: float = 50_000.0, points: int = 60_000,
                    clutter: float = 0.2) -> str:
    """An ARIA .map of a ``size_mm`` square floor with about ``points`` DATA points."""
    rng = np.random.default_rng(seed)
    lines = [(0, 0, size_mm, 0), (size_mm, 0, size_mm, size_mm),
             (size_mm, size_mm, 0, size_mm), (0, size_mm, 0, 0)]
    # Blocks of rooms between corridors running along x and y.
    block = 2 * 3000.0 + CORRIDOR_MM
    edges = np.arange(CORRIDOR_MM, size_mm - block / 2, block)
    rooms = []
    for x0 in edges:
        for y0 in edges:
            x1, y1 = min(x0 + block - CORRIDOR_MM, size_mm - CORRIDOR_MM), min(
                y0 + block - CORRIDOR_MM, size_mm - CORRIDOR_MM)
            xm, ym = (x0 + x1) / 2, (y0 + y1) / 2
            for a, b in (((x0, y0), (x1, y0)), ((x1, y0), (x1, y1)), ((x1, y1), (x0, y1)),
                         ((x0, y1), (x0, y0)), ((xm, y0), (xm, y1)), ((x0, ym), (x1, ym))):
                lines += _wall_with_door(a, b, rng)
            rooms += [(x0, y0, xm, ym), (xm, y0, x1, ym), (x0, ym, xm, y1), (xm, ym, x1, y1)]
    for x0, y0, x1, y1 in rooms[::3]:  # a desk in every third room
        cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
        corners = [(cx - 600, cy - 350), (cx + 600, cy - 350), (cx + 600, cy + 350),
                   (cx - 600, cy + 350)]
        lines += [(*corners[k], *corners[(k + 1) % 4]) for k in range(4)]
    walls = np.array(lines, float)
    # Points: most along the walls, the rest on furniture outlines inside rooms.
    on_walls = int(points * (1 - clutter))
    lengths = np.hypot(walls[:, 2] - walls[:, 0], walls[:, 3] - walls[:, 1])
    pick = rng.choice(len(walls), on_walls, p=lengths / lengths.sum())
    t = rng.random(on_walls)[:, None]
    along = walls[pick, :2] + t * (walls[pick, 2:] - walls[pick, :2])
    along += rng.normal(0.0, 4.0, along.shape)
    clusters = []
    per_piece = 100
    for _ in range((points - on_walls) // per_piece):
        x0, y0, x1, y1 = rooms[rng.integers(len(rooms))]
        centre = rng.uniform([x0 + 500, y0 + 500], [x1 - 500, y1 - 500])
        half = rng.uniform(150, 400, 2)
        side = rng.integers(4, size=per_piece)
        t = rng.uniform(-1, 1, per_piece)
        outline = np.where((side % 2 == 0)[:, None],
                           np.stack([t * half[0], np.where(side == 0, -1, 1) * half[1]], 1),
                           np.stack([np.where(side == 1, -1, 1) * half[0], t * half[1]], 1))
        clusters.append(centre + outline + rng.normal(0.0, 4.0, (per_piece, 2)))
    data = np.concatenate([along, *clusters]) if clusters else along
    data = np.rint(data).astype(int)
    home = (CORRIDOR_MM / 2, size_mm / 2, 0)
    text = [
        "2D-Map",
        f"MinPos: {data[:, 0].min()} {data[:, 1].min()}",
        f"MaxPos: {data[:, 0].max()} {data[:, 1].max()}",
        f"NumPoints: {len(data)}",
        "LineMinPos: 0 0", f"LineMaxPos: {size_mm:.0f} {size_mm:.0f}",
        f"NumLines: {len(walls)}", "Resolution: 20",
        f'Cairn: RobotHome {home[0]:.0f} {home[1]:.0f} {home[2]} "" ICON "home"',
        f'Cairn: Dock {size_mm / 2:.0f} {CORRIDOR_MM / 2:.0f} 0 "" ICON "dock"',
        f'Cairn: Goal {size_mm / 2:.0f} {size_mm - CORRIDOR_MM / 2:.0f} 0 "" ICON "goal"',
        f'Cairn: ForbiddenLine 0 0 0 "" ICON "stairs" {CORRIDOR_MM / 2 - 400:.0f} 20000 '
        f"{CORRIDOR_MM / 2 + 400:.0f} 20000",
        'Cairn: ForbiddenArea 0 0 0 "" ICON "lab" 3000 3000 6000 6000',
        "LINES",
        *(" ".join(f"{v:.0f}" for v in w) for w in walls),
        "DATA",
        *(f"{x} {y}" for x, y in data),
    ]
    return "\n".join(text) + "\n"
