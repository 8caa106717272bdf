"""The text tables the commands print: eval's per-map rows, tune's seed-vs-tuned
comparison and mobilesim's MobileSim-vs-mjxbot comparison."""

from __future__ import annotations

from mjxbot import stats

# How every table names each metric: its label, and its header in eval's narrow columns.
METRIC_LABELS = {
    "rmse_mm": ("rmse mm", "rmse mm"),
    "settled_rmse_mm": ("settled rmse mm", "settled mm"),
    "seed_rmse_mm": ("report-style rmse mm", "report-st mm"),
    "true_rmse_mm": ("true rmse mm", "true rmse mm"),
    "follow_fraction": ("follow fraction", "follow frac"),
    "collisions": ("stalls", "stalls"),
    "stalled_fraction": ("stalled fraction", "stalled frac"),
    "stuck": ("stuck", "stuck"),
}
EVAL_COLUMNS = tuple((key, METRIC_LABELS[key][1]) for key in (
    "rmse_mm", "settled_rmse_mm", "seed_rmse_mm", "true_rmse_mm", "follow_fraction",
    "collisions", "stuck"))


def label(metric: str) -> str:
    """The label of ``metric`` in the tables (its own name where it has none)."""
    return METRIC_LABELS.get(metric, (metric,))[0]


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


def eval_intervals_table(summaries: dict) -> str:
    """Per map and metric: the mean with its 95 % interval (bootstrap over robots), the
    median and the mean over the robots that never got stuck; the stuck rate with its
    Wilson interval (`mjxbot.stats.single_summary`)."""
    lines = [f"{'map':<10}{'metric':<22}{'mean [95 %]':>26}{'median':>10}"
             f"{'never-stuck':>13}"]
    for name, s in summaries.items():
        for key, interval in s["intervals"].items():
            digits = 3 if key.endswith("fraction") else 1
            shown = "n/a" if interval["mean"] is None else (
                f"{interval['mean']:.{digits}f} [{interval['low']:.{digits}f}, "
                f"{interval['high']:.{digits}f}]")
            r = s["robust"][key]
            lines.append(f"{name:<10}{label(key):<22}{shown:>26}"
                         f"{_fixed(r['median'], digits):>10}"
                         f"{_fixed(r['moving_mean'], digits):>13}")
        lines.append(f"{name:<10}{'stuck':<22}{stats.fmt_rate(s['stuck_rate']):>26}")
    return "\n".join(lines)


def _fixed(v: float | None, digits: int) -> str:
    return "n/a" if v is None else f"{v:.{digits}f}"


def _value(v: float | None, digits: int = 3) -> str:
    return "n/a" if v is None else f"{v:.{digits}g}"


def ratio_block(title: str, entry: dict, labels: tuple[str, str],
                names: tuple[str, str]) -> list[str]:
    """One map's ratios of gain set ``labels[1]`` over ``labels[0]`` (an entry of
    `mjxbot.stats.pair_summary`, maybe with `metrics.summarize`'s added): per metric
    both means, the ratio of the means, of the medians and of the never-stuck means, each
    with its 95 % interval; then both stuck rates with their Wilson intervals."""
    a, b = (entry[gain_set] for gain_set in labels)
    lines = [f"{title:<24}{names[0] + ' mean':>12}{names[1] + ' mean':>12}"
             f"{'ratio of means [95 %]':>25}{'of medians [95 %]':>25}"
             f"{'never-stuck [95 %]':>25}"]
    for key, ratios in entry["ratios"].items():
        lines.append(f"  {label(key):<22}"
                     f"{_value(a['robust'][key]['mean']):>12}"
                     f"{_value(b['robust'][key]['mean']):>12}"
                     f"{stats.fmt_interval(ratios['mean']):>25}"
                     f"{stats.fmt_interval(ratios['median']):>25}"
                     f"{stats.fmt_interval(ratios['moving_mean']):>25}")
    lines.append(f"  {'stuck':<22}{names[0]} {stats.fmt_rate(a['stuck_rate'])}; "
                 f"{names[1]} {stats.fmt_rate(b['stuck_rate'])}")
    if a.get("min_clearance_mm", {}).get("min") is not None:
        lo_a, lo_b = a["min_clearance_mm"]["min"], b["min_clearance_mm"]["min"]
        lines.append(f"  {'min clearance mm':<22}{_value(lo_a):>12}{_value(lo_b):>12}"
                     "   (the minimum over robots)")
    return lines


# Below this many robots per map the final comparison's means can miss the rare wedged
# robot (scripts/interval_coverage.py measured it with 128).
FEW_ROBOTS = 128


def tune_table(comparison: dict) -> str:
    """Seed gains against tuned gains: the objective's ratio with its interval and how
    the comparison was sized, then per map every metric's ratios (`ratio_block`)."""
    objective = comparison["objective"]
    width = objective.get("half_width")
    sized = comparison.get("sized_by", {})
    rows = [f"final comparison: {comparison['robots_per_map']} robots per map "
            f"({comparison.get('chunks', 1)} chunk(s)), {comparison['seconds']:g} s "
            f"episodes, fresh seeds, the same for both gain sets; 95 % intervals: paired "
            "bootstrap over robots, the means' and the objective's with each gain set's "
            "stuck rate drawn from its posterior",
            f"objective (lower is better): seed gains {objective['seed_gains']:.1f}, tuned "
            f"{objective['tuned']:.1f}; ratio {stats.fmt_interval(objective.get('ratio'))}"
            + (f" (+-{100 * width:.0f} %)" if width is not None else "")]
    if sized:
        rows.append(f"stopped by {sized['reason']}")
    for name, entry in comparison["maps"].items():
        rows += ratio_block(f"{name} ({entry['seed_gains']['robots']} robots)", entry,
                            ("seed_gains", "tuned"), ("seed", "tuned"))
    if comparison["robots_per_map"] < FEW_ROBOTS:
        stuck = sum(entry[label]["stuck_rate"]["k"] for entry in comparison["maps"].values()
                    for label in ("seed_gains", "tuned"))
        rows.append(
            f"note: {stuck} of these robots got stuck. The seed controller wedges in 1-4 % "
            "of 600 s runs on the built-in maps, with errors near 400 mm; "
            f"{comparison['robots_per_map']} robots per map rarely show one, so the means' "
            "intervals are wide: they carry the stuck robots these robots may have missed. "
            "The never-stuck ratios say how the gains track, the stuck rates how often they "
            "wedge (README: How sure the figures are)")
    return "\n".join(rows)


def paired_ratio_table(ratios: dict, chosen: str, baseline: str) -> str:
    """`mobilesim.session.paired_ratios`: per map, the chosen gains over the baseline's
    in MobileSim (paired runs, t intervals) and in mjxbot (paired robots, bootstrap)."""
    lines = [f"ratios of {chosen} over {baseline}, paired over the same starts and "
             "repeats; 95 % intervals (MobileSim: Student's t over the never-stuck run "
             "pairs, the means' carrying the stuck rates' posteriors too; mjxbot: "
             "bootstrap over its robots)"]
    for name, entry in ratios.items():
        if "mobilesim" in entry:
            lines += ratio_block(f"{name} MobileSim ({entry['runs']} pairs)",
                                 entry["mobilesim"], ("baseline", "chosen"),
                                 ("base", "chosen"))
        if "mjxbot" in entry:
            lines += ratio_block(f"{name} mjxbot ({entry['robots']} robots)",
                                 entry["mjxbot"], ("baseline", "chosen"), ("base", "chosen"))
    return "\n".join(lines)


def _stat(s: dict, digits: int) -> str:
    if s["mean"] is None:
        return "n/a"
    return f"{s['mean']:.{digits}f} ± {s['sd']:.{digits}f}"


def mobilesim_table(name: str, rows: list[dict], runs: int, robots: int,
                    simulator: str = "MobileSim") -> str:
    """A map's simulator-vs-mjxbot comparison (`mobilesim.compare.compare`): one line per
    metric, '!!' where flagged. ``simulator``: MobileSim or AMRISim."""
    over = ("every run, as all on one side got stuck" if rows and rows[0]["over"] == "all"
            else "those not stuck")
    head = (f"{name}: {simulator} {runs} run(s), mjxbot {robots} robot(s), means over {over}; "
            f"'!!': differs by more than max(15 %, 1.5 sd of {simulator}'s runs, 2 se), "
            "or a stuck count unlikely at mjxbot's rate")
    lines = [head, f"  {'metric':<24}{simulator:>18}{'mjxbot':>18}{'mjxbot/sim':>11}"]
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
    """A checked map: what the world made of a map, one fact per line."""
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
