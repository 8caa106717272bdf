"""``mjxbot mobilesim``: the MobileSim runs with a progress bar, their scores, mjxbot's
prediction, the comparison table, the JSON and the figure; or, with ``--probe``, the
sonar of MobileSim against mjxbot's at poses drawn from free space."""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np

from mjxbot import config, controllers, engines, files, gains, provenance, sim, tables
from mjxbot.cli.common import describe_gains, physics_config, resolve_gains
from mjxbot.cli.flags import EXIT_FAILURE, EXIT_INTERRUPTED, EXIT_OK
from mjxbot.errors import InputError
from mjxbot.map_specs import load_maps


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from mjxbot.mobilesim import compare, probe, session, tools

    loaded = load_maps(args.maps, args.seed)
    toolchain = tools.find(args.aria, args.mobilesim,
                           simulator=getattr(args, "simulator", None))
    logs = Path(args.logs)
    if args.probe:
        return _probe(toolchain, loaded, args, logs, probe)
    chosen, controller = resolve_gains(args)
    if controllers.get(controller).cpp_source is None:
        raise InputError(f"the {controller} controller has no C++ twin in mjxbot/aria_cpp/, "
                         "so it cannot run in MobileSim")
    chosen = chosen._replace(controller=controller)
    plan = session.Plan(
        maps=loaded, starts=[session.choose_starts(m, args.starts, args.seed) for m in loaded],
        repeats=args.repeats, seconds=args.seconds, chosen=chosen,
        gains_label=args.gains or ("seed" if controller in ("seed", "fixed") else "defaults"),
        runtime_gains=args.runtime_gains)
    plans, folders = [plan], [logs]
    if args.baseline:
        baseline = gains.resolve(args.baseline)
        if controllers.get(baseline.controller).cpp_source is None:
            raise InputError(f"--baseline {args.baseline} is for the {baseline.controller} "
                             "controller, which has no C++ twin to run in MobileSim")
        plans.append(dataclasses.replace(plan, chosen=baseline, gains_label=args.baseline))
        folders.append(logs / "baseline")
    n_runs = len(plan.runs()) * len(plans)
    against = (f", and {describe_gains(plans[1].chosen.gains, plans[1].chosen.controller)} "
               f"({args.baseline}) from the "
               "same starts" if args.baseline else "")
    print(f"mobilesim: {n_runs} run(s) ({len(loaded)} map(s) x {args.starts} start(s) x "
          f"{args.repeats} repeat(s) x {len(plans)} gain set(s)) of {args.seconds:g} s with "
          f"the {controller} controller, {describe_gains(chosen.gains, controller)}"
          f"{against}; {toolchain.simulator_name} {toolchain.mobilesim}, ARIA "
          f"{toolchain.aria}; logs in {logs}", flush=True)
    bar = tqdm(total=round(n_runs * args.seconds), unit="robot-s",
               desc=f"{toolchain.simulator_name} (real time)", file=sys.stderr,
               dynamic_ncols=True, mininterval=2.0)
    try:
        done = session.run_plans(plans, toolchain, folders, args.reuse_logs,
                                 lambda done, total: bar.update(round(done) - bar.n))
    except KeyboardInterrupt:
        bar.close()
        sys.stderr.write(f"mjxbot mobilesim: interrupted; every process it started is "
                         f"stopped; complete logs stay in {logs} (continue with "
                         f"--logs {logs} --reuse-logs)\n")
        return EXIT_INTERRUPTED
    bar.close()
    runs, statuses, _ = done[0]
    reused = sum(r for _, _, r in done)
    if reused:
        print(f"reused {reused} complete log(s) from {logs}")
    failed = [s for _, st, _ in done for s in st if s.error is not None]
    for status in failed:
        sys.stderr.write(f"mjxbot mobilesim: run {status.spec.name} failed: {status.error}\n")
    scores = session.score_runs(plan, runs, statuses)
    cfg = sim.SimConfig(physics=physics_config(args), controller=controller,
                        start_mode="map")
    robots = max(len(s) for s in plan.starts) * args.robots
    engine = engines.resolve(args.engine)
    print(f"mjxbot prediction: {robots} robots per map ({args.robots} per start), "
          f"{args.seconds:g} s, {engine} engine on {provenance.device_description()}",
          flush=True)
    bar = tqdm(total=config.cycles(args.seconds), unit="cycle", desc="mjxbot",
               file=sys.stderr, dynamic_ncols=True, mininterval=2.0)
    tick = lambda done, *_: bar.update(done - bar.n)  # noqa: E731
    if len(plans) == 1 or plans[1].chosen.controller == controller:
        both = session.predict_gain_sets(plan, [p.chosen.gains for p in plans], cfg,
                                         args.robots, args.seed, tick, engine)
    else:  # another controller: its own batch, on the same robots (seeds)
        own = session.predict_gain_sets(plan, [chosen.gains], cfg, args.robots, args.seed,
                                        tick, engine)
        other = session.predict_gain_sets(
            plans[1], [plans[1].chosen.gains],
            cfg._replace(controller=plans[1].chosen.controller), args.robots, args.seed,
            engine=engine)
        both = {k: np.concatenate([own[k], other[k]]) for k in own}
    bar.close()
    predicted = {k: v[0] for k, v in both.items()}
    ratios = None
    if args.baseline:
        baseline_scores = session.score_runs(plans[1], *done[1][:2])
        ratios = session.paired_ratios(plan, runs, baseline_scores, scores,
                                       {k: v[::-1] for k, v in both.items()})
    per_map = session.report(plan, runs, scores, predicted)
    for name, entry in per_map.items():
        if entry["rows"]:
            print(tables.mobilesim_table(name, entry["rows"], entry["runs"],
                                         entry["robots"], toolchain.simulator_name))
    flagged = [(name, row["label"]) for name, entry in per_map.items()
               for row in entry["rows"] if row["flagged"]]
    print(f"{len(flagged)} flagged difference(s)" + (": " + "; ".join(
        f"{name} {label}" for name, label in flagged) if flagged else ""))
    if ratios is not None:
        print(tables.paired_ratio_table(ratios, args.gains, args.baseline))
    if args.json:
        files.write_json_atomic(args.json, {
            **provenance.stamp(), "command": provenance.command_line(),
            "settings": {"maps": [m.name for m in loaded], "controller": controller,
                         "gains": args.gains, "gain_values": chosen.gains,
                         "baseline": args.baseline, "starts": args.starts,
                         "repeats": args.repeats, "seconds": args.seconds,
                         "robots_per_start": args.robots, "seed": args.seed,
                         "runtime_gains": args.runtime_gains, "engine": engine,
                         "physics": dataclasses.asdict(cfg.physics)},
            "toolchain": {"aria": str(toolchain.aria),
                          "mobilesim": str(toolchain.mobilesim),
                          "simulator": toolchain.simulator},
            "starts": {m.name: s.tolist() for m, s in zip(loaded, plan.starts)},
            "runs": session.per_run_json(plan, runs, statuses, scores),
            "tolerance": {"relative": compare.RELATIVE_TOLERANCE,
                          "mobilesim_sd": compare.SD_TOLERANCE,
                          "standard_error": compare.SE_TOLERANCE},
            "maps": per_map, "ratios": ratios,
            "baseline_runs": None if not args.baseline else session.per_run_json(
                plans[1], *done[1][:2], baseline_scores)})
        print(f"wrote {args.json}")
    if args.plot:
        from mjxbot import plots

        plots.side_by_side(args.plot, loaded, session.logged_paths(plan, runs, statuses),
                           session.replayed_paths(plan, cfg, args.seed),
                           (f"{toolchain.simulator_name} (true pose)",
                            "mjxbot (C MuJoCo replay)"),
                           f"{controller}: {describe_gains(chosen.gains, controller)}, "
                           f"{args.seconds:g} s per run")
        print(f"wrote {args.plot}")
    return EXIT_FAILURE if failed else EXIT_OK


def _probe(toolchain, loaded, args, logs: Path, probe) -> int:
    print(f"mobilesim probe: {args.probe} pose(s) per map drawn from free space; "
          f"{toolchain.simulator_name} {toolchain.mobilesim}; logs in {logs}", flush=True)
    try:
        done = probe.run(toolchain, loaded, args.probe, args.seed, logs)
    except KeyboardInterrupt:
        sys.stderr.write("mjxbot mobilesim: interrupted; every process it started is "
                         "stopped\n")
        return EXIT_INTERRUPTED
    for m, log in done:
        print(probe.describe(m.name, probe.agreement(m, probe.load(log)), log,
                             toolchain.simulator_name))
    return EXIT_OK
