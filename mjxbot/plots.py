"""Figures (PNG): a robot's traversal of a map, coloured by FSM state."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import LineCollection

from mjxbot import controller, units
from mjxbot.maps import Map

STATE_COLOURS = ("#7f7f7f", "#1f77b4", "#2ca02c", "#d62728", "#ff7f0e")


def draw_walls(ax, m: Map) -> None:
    walls = units.mm_to_m(m.walls_mm)
    segments = walls.reshape(-1, 2, 2)
    ax.add_collection(LineCollection(segments, colors="black", linewidths=2.5))
    points = walls[(walls[:, 0] == walls[:, 2]) & (walls[:, 1] == walls[:, 3])]
    if len(points):
        ax.plot(points[:, 0], points[:, 1], "s", color="black", markersize=2)


def traversal(path: str | Path, m: Map, pose: np.ndarray, mode: np.ndarray,
              contact: np.ndarray, title: str) -> None:
    """Walls, the path coloured by the FSM state of each cycle, start, end and contacts."""
    fig, ax = plt.subplots(figsize=(9, 7.5), dpi=110)
    draw_walls(ax, m)
    xy = pose[:, :2]
    segments = np.stack([xy[:-1], xy[1:]], axis=1)
    colours = [STATE_COLOURS[int(s)] for s in mode[:-1]]
    ax.add_collection(LineCollection(segments, colors=colours, linewidths=1.4))
    ax.plot(*xy[0], "o", color="#2ca02c", markersize=10, markeredgecolor="black",
            label="start", zorder=5)
    ax.plot(*xy[-1], "s", color="#d62728", markersize=9, markeredgecolor="black",
            label="end", zorder=5)
    hits = np.flatnonzero(contact & ~np.concatenate([[False], contact[:-1]]))
    if len(hits):
        ax.plot(xy[hits, 0], xy[hits, 1], "x", color="black", markersize=9,
                markeredgewidth=2, label=f"wall contact ({len(hits)})", zorder=6)
    for state, colour in zip(controller.STATE_NAMES, STATE_COLOURS):
        ax.plot([], [], color=colour, linewidth=3, label=state)
    x0, y0, x1, y1 = (units.mm_to_m(v) for v in m.bounds_mm)
    pad = 0.05 * max(x1 - x0, y1 - y0)
    ax.set_xlim(x0 - pad, x1 + pad)
    ax.set_ylim(y0 - pad, y1 + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title, fontsize=10)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    fig.tight_layout()
    save(fig, path)


def save(fig, path: str | Path) -> None:
    """Saves a figure as PNG via a temporary file, so a reader never sees half of one."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp.png")
    fig.savefig(tmp, format="png")
    plt.close(fig)
    tmp.replace(path)
