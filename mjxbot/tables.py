"""The text tables the commands print: eval's per-map rows, tune's seed-vs-tuned
comparison and mobilesim's MobileSim-vs-mjxbot comparison."""

from __future__ import annotations

EVAL_COLUMNS = (("rmse_mm", "rmse mm"), ("settled_rmse_mm", "settled mm"),
                ("seed_rmse_mm", "report-st mm"), ("true_rmse_mm", "true rmse mm"),
                ("follow_fraction", "follow frac"), ("collisions", "stalls"),
                ("stuck", "stuck"))


def _mean_std(stat: dict, digits: int) -> str:
    if stat["mean"] is None:
        return "n/a"
    return f"{stat['mean']:.{digits}f} ± {stat['std']:.{digits}f}"


def _digits(metric: str) -> int:
    return 3 if metric.endswith(("fraction", "stuck")) else 1


def eval_table(summaries: dict) -> str:
    """One row per map: mean +- std over robots of each metric (`metrics.summarize`)."""
    head = f"{'map':<10}{'robots':>7}" + "".join(f"{t:>15}" for _, t in EVAL_COLUMNS)
    head += f"{'min clear mm':>14}{'left map':>9}{'failed':>8}"
    rows = [head]
    for name, s in summaries.items():
        row = f"{name:<10}{s['robots']:>7}"
        for key, _ in EVAL_COLUMNS:
            row += f"{_mean_std(s[key], _digits(key)):>15}"
        low = s["min_clearance_mm"]["min"]
        row += (f"{'n/a' if low is None else f'{low:.0f}':>14}"
                f"{s['left_map_robots']:>9}{s['failed_robots']:>8}")
        rows.append(row)
    return "\n".join(rows)


TUNE_COLUMNS = (("rmse_mm", "rmse"), ("settled_rmse_mm", "settled"),
                ("seed_rmse_mm", "report-st"), ("true_rmse_mm", "true rmse"),
                ("follow_fraction", "follow"), ("collisions", "stalls"), ("stuck", "stuck"),
                ("min_clearance_mm", "min clear"))


def tune_table(comparison: dict) -> str:
    """Seed gains against tuned gains, per map: means over robots and the ratio."""
    head = f"{'map':<16}{'gains':<8}" + "".join(f"{t:>11}" for _, t in TUNE_COLUMNS)
    rows = [f"{comparison['robots_per_map']} robots per map, {comparison['seconds']:g} s "
            f"episodes, fresh seeds; means over robots (min clear: the minimum)", head]

    def shown(stat: dict, key: str) -> float | None:
        return stat["min"] if key == "min_clearance_mm" else stat["mean"]

    for name, pair in comparison["maps"].items():
        for label in ("seed_gains", "tuned"):
            row = f"{name:<16}{label.split('_')[0]:<8}"
            for key, _ in TUNE_COLUMNS:
                value = shown(pair[label][key], key)
                row += f"{'n/a' if value is None else f'{value:.3g}':>11}"
            rows.append(row)
        ratio = f"{'':<16}{'ratio':<8}"
        for key, _ in TUNE_COLUMNS:  # the ratio of the values shown above it
            seed_v, tuned_v = (shown(pair[label][key], key) for label in ("seed_gains", "tuned"))
            ok = seed_v not in (None, 0) and tuned_v is not None
            ratio += f"{f'{tuned_v / seed_v:.2f}' if ok else '-':>11}"
        rows.append(ratio)
    return "\n".join(rows)


def _stat(s: dict, digits: int) -> str:
    if s["mean"] is None:
        return "n/a"
    return f"{s['mean']:.{digits}f} ± {s['sd']:.{digits}f}"


def mobilesim_table(name: str, rows: list[dict], runs: int, robots: int) -> str:
    """A map's MobileSim-vs-mjxbot comparison (`mobilesim.compare.compare`): one line per
    metric, '!!' where flagged."""
    over = ("every run, as all on one side got stuck" if rows and rows[0]["over"] == "all"
            else "those not stuck")
    head = (f"{name}: MobileSim {runs} run(s), mjxbot {robots} robot(s), means over {over}; "
            "'!!': differs by more than max(15 %, 1.5 sd of MobileSim's runs), "
            "or a stuck count unlikely at mjxbot's rate")
    lines = [head, f"  {'metric':<24}{'MobileSim':>18}{'mjxbot':>18}{'mjxbot/MS':>11}"]
    for row in rows:
        a, b = row["mobilesim"], row["mjxbot"]
        if row["metric"] == "stuck" and a["mean"] is not None and b["mean"] is not None:
            count = f"{round(a['mean'] * a['n'])} of {a['n']}"
            rate = f"{100 * b['mean']:.1f} %"
            flag = "  !!" if row["flagged"] else ""
            lines.append(f"  {row['label']:<24}{count:>18}{rate:>18}{'-':>11}{flag}")
            continue
        digits = 4 if row["metric"] == "stalled_fraction" else _digits(row["metric"])
        ratio = ("-" if a["mean"] in (None, 0) or b["mean"] is None
                 else f"{b['mean'] / a['mean']:.2f}")
        flag = "  !!" if row["flagged"] else ""
        lines.append(f"  {row['label']:<24}{_stat(a, digits):>18}{_stat(b, digits):>18}"
                     f"{ratio:>11}{flag}")
    return "\n".join(lines)


def map_description(m, info: dict) -> list[str]:
    """``mjxbot maps --check``: what the world made of a map, one fact per line."""
    w, h = info["size_m"]
    gx, gy = info["grid_cells"]
    ix, iy = info["index_cells"]
    lines = [
        f"{m.name} ({m.source})",
        f"  {w:.1f} m x {h:.1f} m; {info['lines']} lines, {info['points']} points, "
        f"{info['starts']} start pose(s)",
        f"  Stage grid: {gx} x {gy} cells of {info['cell_mm']:.0f} mm, "
        f"{info['occupied_cells']} occupied (MobileSim's world: "
        f"{info['stage_world_m']:.1f} m square)",
        f"  contact: {info['solids']} boxes of cells; true distances: {info['surfaces']} "
        f"surfaces; index {ix} x {iy} cells of {info['index_cell_m']:g} m, at most "
        f"{info['solids_per_cell']} boxes and {info['surfaces_per_cell']} surfaces per cell",
        f"  free space: {info['free_cells']} cells of {info['free_cell_m']:.2f} m "
        "reachable from the starts",
        f"  memory: {info['bytes'] / 2**20:.1f} MiB per batch (distance field "
        f"{info['field_bytes'] / 2**20:.1f} MiB, index {info['index_bytes'] / 2**20:.1f} MiB)",
    ]
    if info["overfull_cells"]:
        lines.append(f"  warning: {info['overfull_cells']} index cell(s) list more than "
                     "the most kept; contacts there may be missed")
    if m.description:
        lines.append(f"  {m.description}")
    for note in m.notes:
        text = note.removeprefix(m.source + ":")
        line, _, rest = text.partition(": ")
        lines.append(f"  note, line {line}: {rest}" if line.isdigit()
                     else f"  note: {text.lstrip(': ')}")
    return lines
