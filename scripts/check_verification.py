"""Does a fresh MobileSim check fall within a gains file's verification?

    python scripts/check_verification.py results/seed-controller.json \
        results/mobilesim-seed-controller.json

The gains file comes from `mjxbot tune --verify`; the check from `mjxbot mobilesim --gains
GAINS --baseline seed --json CHECK` (with that command's defaults the check is a rerun of
the verification: the same starts and repeats). For each map and metric it prints, as a
Markdown table, --verify's MobileSim ratio of the means (tuned over seed) with its
interval and where a rerun would fall, the check's ratio, the same for the runs that
never got stuck, and the tune's own final comparison; a check's ratio outside its rerun
interval is bold. Then it counts how many fell inside.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from mjxbot.cli.tables import fmt_interval, fmt_rerun, label

METRICS = ("settled_rmse_mm", "seed_rmse_mm", "rmse_mm", "follow_fraction")


def inside(entry: dict | None, value: float | None) -> bool | None:
    r = (entry or {}).get("rerun")
    if not r or value is None:
        return None
    return r["low"] <= value <= r["high"]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("gains", type=Path, help="a gains file written by tune --verify")
    parser.add_argument("check", type=Path, help="mjxbot mobilesim --baseline seed --json")
    args = parser.parse_args(argv)
    verification = json.loads(args.gains.read_text()).get("verification", {})
    if "maps" not in verification:
        print(f"{args.gains}: not verified in MobileSim ({verification.get('how')})",
              file=sys.stderr)
        return 2
    check = json.loads(args.check.read_text())
    if check.get("settings", {}).get("baseline") != "seed":
        print(f"{args.check}: not a check against the seed gains (--baseline seed)",
              file=sys.stderr)
        return 2
    print("| map | metric | MobileSim, --verify | a rerun | fresh | never stuck, --verify "
          "| its rerun | fresh, never stuck | mjxbot |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|")
    held = {"mean": [0, 0], "moving_mean": [0, 0]}
    stuck_lines = []
    for name, entry in verification["maps"].items():
        ours = (entry.get("mobilesim") or {}).get("ratios", {})
        theirs = (check["ratios"].get(name, {}).get("mobilesim") or {}).get("ratios", {})
        for metric in METRICS:
            cells = []
            for stat in ("mean", "moving_mean"):
                mine, fresh = ours.get(metric, {}).get(stat), theirs.get(metric, {}).get(stat)
                value = (fresh or {}).get("ratio")
                ok = inside(mine, value)
                if ok is not None:
                    held[stat][0] += ok
                    held[stat][1] += 1
                shown = "-" if value is None else f"{value:.2f}"
                cells += [fmt_interval(mine), fmt_rerun(mine),
                          shown if ok in (None, True) else f"**{shown}**"]
            mjxbot = entry["ratios"].get(metric, {}).get("mjxbot")
            print(f"| {name} | {label(metric)} | " + " | ".join(cells)
                  + f" | {fmt_interval(mjxbot)} |")
        stuck = entry["stuck"]["mobilesim"]
        fresh = check["ratios"].get(name, {}).get("mobilesim", {})
        stuck_lines.append(
            f"{name}: stuck runs, --verify seed {stuck['seed_gains']['k']} of "
            f"{stuck['seed_gains']['n']}, tuned {stuck['tuned']['k']} of {stuck['tuned']['n']}"
            f"; fresh seed {fresh['baseline']['stuck_rate']['k']} of "
            f"{fresh['baseline']['stuck_rate']['n']}, tuned {fresh['chosen']['stuck_rate']['k']}"
            f" of {fresh['chosen']['stuck_rate']['n']}")
    print()
    print("\n".join(stuck_lines))
    for stat, (k, n) in held.items():
        what = "ratios of the means" if stat == "mean" else "never-stuck ratios"
        print(f"{what}: {k} of {n} of the fresh check's within --verify's rerun intervals")
    return 0


if __name__ == "__main__":
    sys.exit(main())
