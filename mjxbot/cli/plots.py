"""Figures (PNG): traversals coloured by FSM state, maps, learning curves, throughput."""

from __future__ import annotations

import io
import textwrap
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import LineCollection

from mjxbot import controllers, files, units
from mjxbot.config import CONTROL_PERIOD_MS
from mjxbot.maps import Map

STATE_COLOURS = ("#7f7f7f", "#1f77b4", "#2ca02c", "#d62728", "#ff7f0e", "#9467bd")  # by state


def draw_walls(ax, m: Map) -> None:
    """The map's lines, and its points as dots."""
    segments = units.mm_to_m(m.walls_mm).reshape(-1, 2, 2)
    ax.add_collection(LineCollection(segments, colors="black", linewidths=2.5))
    points = units.mm_to_m(m.points_mm)
    if len(points):
        ax.plot(points[:, 0], points[:, 1], ",", color="black")


def draw_path(ax, pose: np.ndarray, mode: np.ndarray, marks: bool = True,
              linewidth: float = 1.4) -> None:
    """A path (T, 3 in m) coloured by the FSM state of each cycle, with start and end."""
    xy = pose[:, :2]
    segments = np.stack([xy[:-1], xy[1:]], axis=1)
    colours = [STATE_COLOURS[int(s)] for s in mode[:-1]]
    ax.add_collection(LineCollection(segments, colors=colours, linewidths=linewidth))
    if marks:
        ax.plot(*xy[0], "o", color="#2ca02c", markersize=9, markeredgecolor="black",
                zorder=5)
        ax.plot(*xy[-1], "s", color="#d62728", markersize=8, markeredgecolor="black",
                zorder=5)


def _frame(ax, m: Map) -> None:
    x0, y0, x1, y1 = (units.mm_to_m(v) for v in m.bounds_mm)
    pad = 0.05 * max(x1 - x0, y1 - y0)
    ax.set_xlim(x0 - pad, x1 + pad)
    ax.set_ylim(y0 - pad, y1 + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def _state_legend(ax, extra: tuple = ()) -> None:
    handles = [*extra]
    for state, colour in zip(controllers.STATE_NAMES, STATE_COLOURS):
        handles.append(ax.plot([], [], color=colour, linewidth=3, label=state)[0])
    handles.append(ax.plot([], [], "o", color="#2ca02c", markeredgecolor="black",
                           label="start")[0])
    handles.append(ax.plot([], [], "s", color="#d62728", markeredgecolor="black",
                           label="end")[0])
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8,
              frameon=False)


def traversal(path: str | Path, m: Map, pose: np.ndarray, mode: np.ndarray,
              contact: np.ndarray, title: str) -> None:
    """Walls, the path coloured by the FSM state of each cycle, start, end and contacts."""
    fig, ax = plt.subplots(figsize=(9, 7.5), dpi=110)
    draw_walls(ax, m)
    draw_path(ax, pose, mode)
    xy = pose[:, :2]
    hits = np.flatnonzero(contact & ~np.concatenate([[False], contact[:-1]]))
    extra = ()
    if len(hits):
        extra = tuple(ax.plot(xy[hits, 0], xy[hits, 1], "x", color="black", markersize=9,
                              markeredgewidth=2, label=f"wall contact ({len(hits)})",
                              zorder=6))
    _frame(ax, m)
    ax.set_title(title, fontsize=10)
    _state_legend(ax, extra)
    fig.tight_layout()
    save(fig, path)


def side_by_side(path: str | Path, maps: list[Map], left: list[list], right: list[list],
                 labels: tuple[str, str], title: str) -> None:
    """One row per map: the paths of ``left[i]`` and of ``right[i]`` (lists of (pose,
    mode)), each coloured by FSM state, in two panels."""
    fig, axes = plt.subplots(len(maps), 2, figsize=(13, 5.2 * len(maps)), dpi=100,
                             squeeze=False)
    for i, m in enumerate(maps):
        for ax, paths, label in zip(axes[i], (left[i], right[i]), labels):
            draw_walls(ax, m)
            for pose, mode in paths:
                draw_path(ax, pose, mode, linewidth=0.9)
            _frame(ax, m)
            ax.set_title(f"{m.name}: {label}, {len(paths)} run(s)", fontsize=10)
    _state_legend(axes[0, 1])
    fig.suptitle(textwrap.fill(title, 120), fontsize=11)
    fig.tight_layout()
    save(fig, path)


def map_overview(path: str | Path, m: Map, occupied: np.ndarray, origin: tuple[int, int],
                 res_m: float, free_mm: np.ndarray, title: str) -> None:
    """The map as the simulation sees it: Stage's occupied cells, the map's lines, the
    free space start poses are drawn from, and the map's own starts."""
    x0, y0, x1, y1 = m.bounds_mm
    fig, ax = plt.subplots(figsize=(9, float(np.clip(9 * (y1 - y0) / max(x1 - x0, 1), 3, 12))),
                           dpi=110)
    # One image pixel per grid cell, at most ~1500 a side (blocks: any cell occupied).
    step = max(1, int(np.ceil(max(occupied.shape) / 1500)))
    nx, ny = occupied.shape
    blocks = occupied[: nx - nx % step or None, : ny - ny % step or None]
    if step > 1:
        blocks = blocks.reshape(nx // step, step, ny // step, step).any(axis=(1, 3))
    x0, y0 = origin[0] * res_m, origin[1] * res_m
    extent = (x0, x0 + blocks.shape[0] * step * res_m, y0, y0 + blocks.shape[1] * step * res_m)
    ax.imshow(np.ma.masked_equal(blocks.T.astype(np.uint8), 0), origin="lower",
              extent=extent, cmap="Greys", vmin=0, vmax=1, interpolation="nearest")
    segments = units.mm_to_m(m.walls_mm).reshape(-1, 2, 2)
    ax.add_collection(LineCollection(segments, colors="#1f77b4", linewidths=0.8))
    free = units.mm_to_m(free_mm)
    if len(free):
        shown = free[:: max(1, len(free) // 20000)]
        ax.plot(shown[:, 0], shown[:, 1], ".", color="#2ca02c", markersize=1, alpha=0.25)
    for x, y, th in m.starts:
        ax.annotate("", xy=(units.mm_to_m(x) + 0.6 * np.cos(np.radians(th)),
                            units.mm_to_m(y) + 0.6 * np.sin(np.radians(th))),
                    xytext=(units.mm_to_m(x), units.mm_to_m(y)),
                    arrowprops={"arrowstyle": "-|>", "color": "#d62728", "lw": 2})
    handles = [ax.plot([], [], "s", color="black", label="occupied cells (sonar, contact)")[0],
               ax.plot([], [], color="#1f77b4", label="map lines")[0],
               ax.plot([], [], ".", color="#2ca02c", label="free space for starts")[0],
               ax.plot([], [], marker=r"$\rightarrow$", color="#d62728", linestyle="",
                       markersize=12, label="map's start poses")[0]]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8,
              frameon=False)
    _frame(ax, m)
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    save(fig, path)


def save(fig, path: str | Path) -> None:
    """Saves a figure as PNG, written atomically."""
    png = io.BytesIO()
    fig.savefig(png, format="png", bbox_inches="tight")
    plt.close(fig)
    files.write_atomic(path, png.getvalue())


def learning_curve(path: str | Path, history: list[dict], title: str,
                   unit: str = "mm", reference_label: str = "seed gains") -> None:
    """Per generation: the objective against the reference's on the same seeds (the
    seeds change every generation, so this ratio is the fair progress measure), the
    objective itself, and the follow fractions."""
    gen = np.array([h["generation"] for h in history])

    def series(key):
        values = np.array([h[key] for h in history], float)
        values[values >= 1e9] = np.nan  # failed candidates: off the chart
        return values

    reference = series("reference")
    fig, (ratio, absolute, follow) = plt.subplots(
        3, 1, figsize=(8, 8.5), dpi=110, sharex=True,
        gridspec_kw={"height_ratios": [2, 1.5, 1]})
    for key, label, style in (("estimate", "optimiser's estimate", "-"),
                              ("best", "best candidate", "-"),
                              ("median", "candidate median", ":")):
        ratio.plot(gen, series(key) / reference, style, marker="o", markersize=3,
                   label=label, linewidth=2 if key == "estimate" else 1)
        absolute.plot(gen, series(key), style, marker="o", markersize=3, label=label,
                      linewidth=2 if key == "estimate" else 1)
    absolute.plot(gen, reference, "--", color="black", label=reference_label)
    ratio.axhline(1.0, color="black", linestyle="--", label=reference_label)
    ratio.set_yscale("log")
    ratio.set_ylabel(f"objective / {reference_label}\n(same seeds)")
    ratio.legend(fontsize=8)
    ratio.grid(True, alpha=0.3)
    ratio.set_title(title, fontsize=10)
    if np.isfinite(reference).any():
        absolute.set_yscale("log")
    absolute.set_ylabel(f"objective\n({unit})")
    absolute.grid(True, which="both", alpha=0.3)
    follow.plot(gen, [h["estimate_follow_fraction"] for h in history], "-o", markersize=3,
                label="estimate")
    follow.plot(gen, [h["reference_follow_fraction"] for h in history], "--",
                color="black", label=reference_label)
    follow.set_ylabel("follow fraction")
    follow.set_xlabel("generation")
    follow.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
    follow.legend(fontsize=8)
    follow.grid(True, alpha=0.3)
    fig.tight_layout()
    save(fig, path)


def heatmap(path: str | Path, p: np.ndarray, d: np.ndarray, values: np.ndarray,
            marks: dict[str, tuple[float, float]], title: str, unit: str = "mm") -> None:
    """The objective over a P x D grid (log axes); ``marks`` name points to draw."""
    values = np.array(values, float)
    values[values >= 1e9] = np.nan
    fig, ax = plt.subplots(figsize=(8, 6.5), dpi=110)
    mesh = ax.pcolormesh(d, p, values, shading="nearest", cmap="viridis",
                         norm=matplotlib.colors.LogNorm())
    fig.colorbar(mesh, ax=ax, label=f"objective ({unit}); blank: failed")
    for (label, (mp, md)), marker in zip(marks.items(), ("X", "*", "o")):
        ax.plot(md, mp, marker, markersize=14, color="white", markeredgecolor="black",
                label=label)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("D (deg per cycle per mm of change)")
    ax.set_ylabel("P (deg per cycle per mm of error)")
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    save(fig, path)


def throughput(path: str | Path, sweep: list[dict], baselines: list[dict],
               title: str) -> None:
    """Robot-cycles per second against robots (log-log), one line per engine, with the
    baselines as horizontal lines."""
    fig, ax = plt.subplots(figsize=(8, 5.5), dpi=110)
    for engine in sorted({row["engine"] for row in sweep}):
        ok = [r for r in sweep if r["engine"] == engine and "robot_cycles_per_s" in r]
        ax.plot([r["robots"] for r in ok], [r["robot_cycles_per_s"] for r in ok], "-o",
                label=f"full pipeline, {engine} engine")
        for row in ok:
            ax.annotate(f"{row['robot_cycles_per_s']:.2g}",
                        (row["robots"], row["robot_cycles_per_s"]), textcoords="offset points",
                        xytext=(0, 6), fontsize=7, ha="center")
    for row, style in zip(baselines, ("--", ":", "-.")):
        robots = f"{row['robots']} robot{'s' if row['robots'] != 1 else ''}"
        ax.axhline(row["robot_cycles_per_s"], color="black", linestyle=style,
                   label=f"{row['baseline']} ({robots})")
    ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    ax.set_xlabel("robots in the batch")
    ax.set_ylabel(f"robot-cycles per second ({CONTROL_PERIOD_MS} ms of robot time each)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    save(fig, path)


def robot_model(path: str | Path, robot) -> None:
    """A robot model from above: its footprint (as Stage tests collisions), the collision
    boxes MuJoCo uses, the body's drawn offset, each sonar transducer with its axis to
    1 m or its range (dashed where ARIA lists it but MobileSim does not cast it) and the
    laser's field of view."""
    fig, ax = plt.subplots(figsize=(6.4, 6.0))
    outline = np.array(robot.footprint_mm + robot.footprint_mm[:1]) / 1000.0
    ax.fill(outline[:, 0], outline[:, 1], color="#dddddd", zorder=1)
    ax.plot(outline[:, 0], outline[:, 1], color="black", linewidth=2, label="footprint")
    for k, (hx, hy) in enumerate(robot.collision_boxes_mm()):
        box = np.array([(hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy), (hx, hy)]) / 1000.0
        ax.plot(box[:, 0], box[:, 1], ":", color="#9467bd", linewidth=1,
                label="collision boxes" if k == 0 else None)
    ox, oy = (v / 1000.0 for v in robot.body_offset_mm)
    if ox or oy:
        ax.plot(ox, oy, "+", color="#7f7f7f", markersize=10, label="body offset (drawn)")
    ax.plot(0, 0, "k+", markersize=12)
    reach = 1.0
    for i, (x, y, th) in enumerate(robot.sonar.units):
        cast = i < len(robot.ring) and robot.ring[i].cast
        a = np.deg2rad(th)
        x, y = x / 1000.0, y / 1000.0
        length = min(reach, robot.ring[i].max_mm / 1000.0) if cast else reach
        ax.plot([x, x + length * np.cos(a)], [y, y + length * np.sin(a)],
                "-" if cast else "--", color="#1f77b4" if cast else "#aaaaaa",
                linewidth=0.8, zorder=2)
        ax.annotate(str(i), (x + 0.12 * np.cos(a), y + 0.12 * np.sin(a)), fontsize=6,
                    ha="center", va="center", color="#1f77b4" if cast else "#888888")
    laser = robot.laser
    if laser is not None:
        start = np.deg2rad(laser.th_deg - laser.fov_deg / 2)
        angles = start + np.linspace(0.0, np.deg2rad(laser.fov_deg), 60)
        lx, ly = laser.x_mm / 1000.0, laser.y_mm / 1000.0
        ax.plot(np.r_[lx, lx + 0.6 * np.cos(angles), lx],
                np.r_[ly, ly + 0.6 * np.sin(angles), ly], color="#d62728", linewidth=0.8,
                alpha=0.6, label=f"laser: {laser.kind} ({laser.samples} beams)")
    ax.plot([], [], "-", color="#1f77b4", label="sonar (MobileSim casts)")
    if any(not (i < len(robot.ring) and robot.ring[i].cast) for i in range(len(robot.sonar))):
        ax.plot([], [], "--", color="#aaaaaa", label="sonar (ARIA lists, reads fixed)")
    half = max(robot.length_mm, robot.width_mm) / 2000.0 + reach
    ax.set_xlim(-half, half)
    ax.set_ylim(-half, half)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m), forward")
    ax.set_ylabel("y (m), left")
    lim = robot.limits
    ax.set_title(f"{robot.name} (subtype {robot.subtype}): {robot.length_mm:.0f} x "
                 f"{robot.width_mm:.0f} mm, {sum(t.cast for t in robot.ring)} sonars cast\n"
                 f"{lim.max_speed * 1000:.0f} mm/s, {np.rad2deg(lim.max_rot_speed):.0f} deg/s, "
                 f"accel {lim.accel * 1000:.0f} / decel {lim.decel * 1000:.0f} mm/s^2",
                 fontsize=10)
    ax.legend(loc="lower left", fontsize=7)
    ax.grid(alpha=0.3)
    save(fig, path)
