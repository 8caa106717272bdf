"""The text tables the commands print: eval's per-map rows, tune's seed-vs-tuned
comparison, mobilesim's MobileSim-vs-mjxbot comparison and a verification's ratios; and
how an interval or a rate is written in them."""

from __future__ import annotations

from typing import Any

from mjxbot.cli import flags
from mjxbot.metrics import registry
from mjxbot.stats import Interval, Rate

label = registry.label


def as_interval(interval: Interval | dict[str, Any] | None) -> Interval | None:
    """An interval, from its JSON form too (records read back from files)."""
    if interval is None or isinstance(interval, Interval):
        return interval
    return Interval.from_json(interval)


def fmt_interval(interval: Interval | dict[str, Any] | None, digits: int = 2) -> str:
    """'0.41 [0.35, 0.48]', or '-' where undefined."""
    interval = as_interval(interval)
    if interval is None or interval.estimate is None:
        return "-"
    if interval.low is None:
        return f"{interval.estimate:.{digits}f}"
    return (f"{interval.estimate:.{digits}f} [{interval.low:.{digits}f}, "
            f"{interval.high:.{digits}f}]")


def fmt_rerun(interval: Interval | dict[str, Any] | None) -> str:
    """An interval's rerun bounds, '[0.20, 0.33]', or '-' where it has none."""
    interval = as_interval(interval)
    rerun = None if interval is None else interval.rerun
    return "-" if rerun is None else f"[{rerun.low:.2f}, {rerun.high:.2f}]"


def as_rate(rate: Rate | dict[str, Any]) -> Rate:
    """A rate, from its JSON form too."""
    return Rate.from_json(rate) if isinstance(rate, dict) else rate


def fmt_rate(rate: Rate | dict[str, Any]) -> str:
    """'2 of 96 (2.1 %, 0.6-7.3 %)'."""
    rate = as_rate(rate)
    if not rate.n:
        return "-"
    return (f"{rate.k} of {rate.n} ({100 * rate.rate:.1f} %, "
            f"{100 * rate.low:.1f}-{100 * rate.high:.1f} %)")


def _mean_std(stat: dict, digits: int) -> str:
    if stat["mean"] is None:
        return "n/a"
    return f"{stat['mean']:.{digits}f} ± {stat['std']:.{digits}f}"


def _digits(metric: str) -> int:
    return registry.get(metric).digits if metric in registry.BY_NAME else 1


def eval_table(summaries: dict) -> str:
    """One row per map: mean +- std over robots of each metric (`metrics.summarize`)."""
    head = f"{'map':<10}{'robots':>7}" + "".join(f"{registry.get(k).column:>15}"
                                                  for k in registry.EVAL_TABLE)
    head += f"{'min clear mm':>14}{'left map':>9}{'failed':>8}"
    rows = [head]
    for name, s in summaries.items():
        row = f"{name:<10}{s['robots']:>7}"
        for key in registry.EVAL_TABLE:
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
            shown = "n/a" if interval.estimate is None else fmt_interval(interval, digits)
            r = s["robust"][key]
            lines.append(f"{name:<10}{label(key):<22}{shown:>26}"
                         f"{_fixed(r['median'], digits):>10}"
                         f"{_fixed(r['moving_mean'], digits):>13}")
        lines.append(f"{name:<10}{'stuck':<22}{fmt_rate(s['stuck_rate']):>26}")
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
                     f"{fmt_interval(ratios['mean']):>25}"
                     f"{fmt_interval(ratios['median']):>25}"
                     f"{fmt_interval(ratios['moving_mean']):>25}")
    lines.append(f"  {'stuck':<22}{names[0]} {fmt_rate(a['stuck_rate'])}; "
                 f"{names[1]} {fmt_rate(b['stuck_rate'])}")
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
            f"{objective['tuned']:.1f}; ratio {fmt_interval(objective.get('ratio'))}"
            + (f" (+-{100 * width:.0f} %)" if width is not None else "")]
    if sized:
        rows.append(f"stopped by {sized['reason']}")
        if "verdict" in sized:
            rows.append(flags.name_flags(sized["verdict"]))
    for name, entry in comparison["maps"].items():
        rows += ratio_block(f"{name} ({entry['seed_gains']['robots']} robots)", entry,
                            ("seed_gains", "tuned"), ("seed", "tuned"))
    if comparison["robots_per_map"] < FEW_ROBOTS:
        stuck = sum(as_rate(entry[label]["stuck_rate"]).k
                    for entry in comparison["maps"].values()
                    for label in ("seed_gains", "tuned"))
        rows.append(
            f"note: {stuck} of these robots got stuck. The seed controller wedges in 1-4 % "
            "of 600 s runs on the built-in maps, with errors near 400 mm; "
            f"{comparison['robots_per_map']} robots per map rarely show one, so the means' "
            "intervals are wide: they carry the stuck robots these robots may have missed. "
            "The never-stuck ratios say how the gains track, the stuck rates how often they "
            "wedge (docs/TUNING.md)")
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
        if registry.is_flag(row["metric"]) and a["mean"] is not None and b["mean"] is not None:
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


def verification_lines(record: dict) -> list[str]:
    """A verification (`mjxbot.mobilesim.verify.verify`), for the terminal: per map and
    metric MobileSim's ratio of the means (its interval, and where a rerun would fall), its
    ratio over the runs never stuck, and mjxbot's ratio of the means, each with its
    interval."""
    if not record["verified"] and "maps" not in record:
        return [record["how"]]
    verdict = "verified" if record["verified"] else "not verified"
    lines = [f"{verdict} in MobileSim: {record['how']}",
             f"{'map':<8}{'metric':<22}{'MobileSim [95 %]':>24}{'a rerun [95 %]':>16}"
             f"{'never stuck [95 %]':>24}{'mjxbot [95 %]':>24}"]
    unseen = []  # maps where no MobileSim run got stuck
    for name, entry in record["maps"].items():
        summary = (entry.get("mobilesim") or {}).get("ratios", {})
        for key, pair in entry["ratios"].items():
            moving = summary.get(key, {}).get("moving_mean")
            lines.append(f"{name:<8}{label(key):<22}"
                         f"{fmt_interval(pair['mobilesim']):>24}"
                         f"{fmt_rerun(pair['mobilesim']):>16}"
                         f"{fmt_interval(moving):>24}"
                         f"{fmt_interval(pair['mjxbot']):>24}")
        ms = entry["stuck"]["mobilesim"]
        if ms:
            seed, tuned = as_rate(ms["seed_gains"]), as_rate(ms["tuned"])
            lines.append(f"{name:<8}{'stuck runs':<22}seed {seed.k} of {seed.n}, tuned "
                         f"{tuned.k} of {tuned.n}")
            if not (seed.k or tuned.k):
                unseen.append(name)
    for failure in record.get("failed_runs", []):
        name = failure.split(": ", 1)[0]
        lines.append(f"failed twice: {failure}")
        lines += [f"    {line}" for line in record.get("failed_run_lines", {}).get(name, [])]
    if unseen:
        lines.append(f"note: no MobileSim run got stuck on {', '.join(unseen)}. A few runs "
                     "leave a stuck rate of several % possible, and one stuck run moves a "
                     "map's means several-fold, so the means' intervals allow for one; "
                     "the never-stuck ratios are the sharp ones")
    return lines


def map_description(m, info: dict, robot) -> list[str]:
    """A checked map: what the world made of a map for ``robot``, one fact per line."""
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
        f"reachable from the starts, where the {robot.name} (turning radius "
        f"{robot.turning_radius_m():.3f} m) can turn in place",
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
