"""A tune's verification: the tuned gains and the seed gains in the real MobileSim,
from the same starts, all runs at once, and MobileSim's ratios (tuned over seed) set
beside the ratios of the tune's own final comparison in the gains file.

Each map gets ``starts`` start poses (the map's own, then poses drawn from its free
space) and ``repeats`` runs per start and gain set, each with its own rand() seed, the
same for both gain sets, so the runs pair up by start and repeat. The defaults (the
map's three starts, two repeats) are `mjxbot mobilesim`'s, so that a check a user runs
later with that command's defaults is a rerun of this one.
With a few pairs per map a bootstrap has too few distinct resamples; MobileSim's
intervals are delta-method ones with Student's t over the pairs (`mjxbot.stats.bootstrap`): one for
the ratio of MobileSim's means, and a prediction interval for the ratio that a second
check of as many runs would give (its ``rerun``), which is what a fresh check is compared
with. The means' intervals also carry the chance of stuck runs, which one check of six
runs per map seldom sees (`mjxbot.stats.stuck_aware_ratio_t`): each gain set's stuck rate
is drawn from the Jeffreys posterior of its stuck runs (half the draws of the map's runs,
half of every map's), and a stuck run's values are MobileSim's stuck runs', else the
final comparison's stuck robots' (``stand_ins``).

A run that fails is retried once; one that fails twice leaves its pair out. The check
verifies only where every map keeps enough pairs (`session.needed`: two thirds of them,
at least two), and says how many it rests on. Complete logs of the same runs are reused
(unless ``fresh``), so an interrupted check goes on where it stopped.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

from mjxbot import gains, provenance
from mjxbot.maps import Map
from mjxbot.metrics import registry
from mjxbot.robot.model import RobotModel


def unavailable(reason: str) -> dict:
    """The record of a verification that could not run (ARIA or MobileSim missing)."""
    return {"verified": False, "how": f"not verified in MobileSim: {reason}"}


def verify(chosen: gains.GainsFile, label: str, robot: RobotModel, maps: list[Map],
           comparison: dict, seconds: float, starts: int, seed: int, logs: Path,
           aria: str | None = None,
           mobilesim: str | None = None, repeats: int = 2,
           progress: Callable[[float, float], None] | None = None,
           fresh: bool = False) -> dict:
    """Runs the chosen and the seed gains in MobileSim (reusing complete logs of the same
    runs unless ``fresh``) and returns the gains file's ``verification`` record. A
    missing ARIA, MobileSim, Xvfb or g++ raises `InputError` (one line); a run that fails
    twice is listed in the record and leaves its pair out."""
    from mjxbot.mobilesim import session, tools

    toolchain = tools.find(aria, mobilesim)
    plan = session.Plan(robot=robot, maps=maps,
                        starts=[session.choose_starts(m, starts, seed, robot) for m in maps],
                        repeats=repeats, seconds=seconds, chosen=chosen, gains_label=label)
    baseline = session.Plan(robot=robot, maps=maps, starts=plan.starts, repeats=repeats,
                            seconds=seconds, chosen=gains.resolve("seed"), gains_label="seed")
    done = session.run_plans([plan, baseline], toolchain, [logs / "tuned", logs / "seed"],
                             reuse=not fresh, progress=progress)
    (runs, tuned_statuses, tuned_reused), (_, seed_statuses, seed_reused) = done
    tuned_scores = session.score_runs(plan, runs, tuned_statuses)
    seed_scores = session.score_runs(baseline, runs, seed_statuses)
    ratios = session.paired_ratios(plan, runs, seed_scores, tuned_scores, None,
                                   ("seed_gains", "tuned"), comparison.get("stand_ins"))
    per_map = {}
    for m in maps:
        entry = ratios[m.name]
        ours = comparison["maps"].get(m.name, {}).get("ratios", {})
        theirs = entry.get("mobilesim", {}).get("ratios", {})
        per_map[m.name] = {
            "pairs": entry["runs"],
            "ratios": {name: {"mobilesim": theirs.get(name, {}).get("mean"),
                              "mjxbot": ours.get(name, {}).get("mean")}
                       for name in registry.PAIRED},
            "stuck": {"mobilesim": {label: entry["mobilesim"][label]["stuck_rate"]
                                    for label in ("seed_gains", "tuned")}
                      if "mobilesim" in entry else None,
                      "mjxbot": {label: comparison["maps"][m.name][label]["stuck_rate"]
                                 for label in ("seed_gains", "tuned")}
                      if m.name in comparison["maps"] else None},
            "mobilesim": entry.get("mobilesim"),
        }
    named = [(f"{folder}/{s.spec.name}", s)
             for folder, statuses in (("tuned", tuned_statuses), ("seed", seed_statuses))
             for s in statuses]
    failed = [f"{name}: {s.error}" for name, s in named if s.error is not None]
    basis = session.rests_on(plan, runs, seed_scores, tuned_scores)
    short = [f"{name} {b['runs']} of {b['planned']} (needs {b['needed']})"
             for name, b in basis.items() if not b["enough"]]
    pairs = sum(b["runs"] for b in basis.values())
    planned = sum(b["planned"] for b in basis.values())
    n_maps = len(maps)
    return {
        "verified": not short,
        "how": (f"the tuned and the seed gains in MobileSim, {n_maps} map(s) x {starts} "
                f"start(s) x {repeats} repeat(s) x {seconds:g} s, all "
                f"{2 * n_maps * starts * repeats} runs at once; ratios tuned over seed "
                "paired by start and repeat, 95 % intervals (MobileSim: of its ratio, and "
                "as 'rerun' where a check of as many pairs would fall; Student's t over "
                "the never-stuck pairs, and for the means each gain set's stuck rate "
                "drawn from its Jeffreys posterior, in half the draws over the map's runs "
                "and in half over every map's) beside the "
                "final comparison's paired bootstrap (mjxbot)"
                + f"; rests on {pairs} of {planned} pairs"
                + (f" ({len(failed)} run(s) failed twice)" if failed else "")
                + (f"; not verified: too few pairs on {', '.join(short)}" if short else "")),
        "created": provenance.now(),
        "toolchain": {"aria": str(toolchain.aria), "mobilesim": str(toolchain.mobilesim)},
        "seconds": seconds, "starts_per_map": starts, "repeats_per_start": repeats,
        "seed": seed,
        "starts": {m.name: s.tolist() for m, s in zip(maps, plan.starts)},
        "logs": str(logs), "failed_runs": failed,
        "failed_run_lines": {name: s.tail for name, s in named if s.error is not None},
        "retried_runs": [f"{name}: {s.failures[0]}" for name, s in named
                         if s.failures and s.error is None],
        "rests_on": {"pairs": pairs, "planned": planned, "rule": session.RESTS_ON_RULE,
                     "maps": basis},
        "reused_logs": tuned_reused + seed_reused, "maps": per_map,
        "runs": _per_run(plan, runs, seed_scores, tuned_scores),
    }


def _per_run(plan, runs, seed_scores, tuned_scores) -> list[dict]:
    """Each pair's metrics (None for a run that failed), so that the intervals can be
    recomputed without the logs."""
    def metrics(score: dict | None) -> dict | None:
        if score is None:
            return None
        out = {k: float(score[k]) for k in registry.PAIRED if k in score}
        out = {k: v if math.isfinite(v) else None for k, v in out.items()}
        return out | {"stuck": bool(score["stuck"]), "trapped": bool(score["trapped"])}
    return [{"map": plan.maps[run.map_index].name, "start": run.start_index,
             "repeat": run.repeat, "seed_gains": metrics(a), "tuned": metrics(b)}
            for run, a, b in zip(runs, seed_scores, tuned_scores)]
