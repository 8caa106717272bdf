"""``mjxbot mobilesim``: the MobileSim runs with a progress bar, their scores, mjxbot's
prediction, the comparison table, the JSON and the figure; or, with ``--probe``, the
sonar of MobileSim against mjxbot's at poses drawn from free space."""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np

from mjxbot import config, controllers, files, gains, maps, provenance, sim, world
from mjxbot.cli import common, options, plots, tables
from mjxbot.cli.flags import EXIT_FAILURE, EXIT_INTERRUPTED, EXIT_OK
from mjxbot.errors import InputError
from mjxbot.mobilesim import compare, motion_probe, probe, session, tools
from mjxbot.robot import models
from mjxbot.robot.model import RobotModel
from mjxbot.sim import engines

EXAMPLES = """examples:
  mjxbot mobilesim --maps map1 --seconds 60 --repeats 1     # a quick look
  mjxbot mobilesim --robot p3dx --gains results/p3dx/robust-controller.json
  mjxbot mobilesim --maps map1,map2,map3 --gains results/seed-controller.json \\
      --starts 3 --repeats 2 --seconds 600 --json ms.json --plot ms.png
  mjxbot mobilesim --gains gains.json --logs ms-logs --fresh   # rerun every run
  mjxbot mobilesim --simulator amrisim --mobilesim /opt/amrisim/AMRISim/AMRISim --maps map1

Needs ARIA, MobileSim (or AMRISim), Xvfb and g++ (docs/MOBILESIM.md). Runs are real time
and run in parallel: 600 s takes about 10 minutes however many runs there are. A run
whose simulator crashes, hangs or does not start is retried once on another port. Ctrl-C
stops them; finished logs stay, and the same command again reuses them."""


def add_parser(sub) -> None:
    p = options.command(
        sub, "mobilesim", "run the report's controller in the real MobileSim; compare",
        "Build the report's C++ controller against ARIA with the given gains, run it in "
        "MobileSim (headless, in parallel, real time) on each map, start and repeat, score "
        "the logged cycles with mjxbot's metrics, and set mjxbot's prediction for the same "
        "maps, starts and gains beside them.", EXAMPLES)
    p.add_argument("--maps", default=options.DEFAULT_MAPS,
                   help="comma-separated maps (default: the three built-in maps)")
    options.add_map_loading(p)
    options.add_robot(p)
    p.add_argument("--gains", default=None,
                   help="'seed' (the report's), 'defaults' or a gains file (default: seed "
                        "for the seed controller, else defaults)")
    options.add_controller(p, "the gains file's, else seed")
    p.add_argument("--baseline", metavar="GAINS",
                   help="also run these gains ('seed' or a gains file) from the same starts "
                        "and repeats, all at once, and give the ratios of --gains over "
                        "them, paired run by run, with 95 %% intervals")
    p.add_argument("--starts", type=options.positive_int, default=3,
                   help="start poses per map: the map's first N, then poses drawn from "
                        "free space (default 3)")
    p.add_argument("--repeats", type=options.positive_int, default=2,
                   help="runs per start, each with its own rand() seed (default 2)")
    p.add_argument("--seconds", type=options.positive_float, default=config.REPORT_SECONDS,
                   help=f"robot time per run (default {config.REPORT_SECONDS:g}, as in the "
                        "report)")
    p.add_argument("--robots", type=options.positive_int, default=32,
                   help="mjxbot robots per start for the prediction (default 32)")
    p.add_argument("--seed", type=options.seed_int, default=0,
                   help="seed of the prediction's random draws and of free starts")
    options.add_toolchain(p)
    p.add_argument("--simulator", choices=("auto", "mobilesim", "amrisim"), default="auto",
                   help="which simulator --mobilesim is, and which to look for (default "
                        "auto: told by the executable's name; MobileSim looked for first)")
    p.add_argument("--logs", metavar="DIR", type=options.output_folder,
                   default="mobilesim-logs",
                   help="where runs' maps, logs and the built controller go (default "
                        "mobilesim-logs)")
    reuse = p.add_mutually_exclusive_group()
    reuse.add_argument("--fresh", action="store_true",
                       help="run every run again, even where --logs holds a complete log "
                            "of it (by default such a log is reused, so an interrupted "
                            "check goes on where it stopped)")
    reuse.add_argument("--reuse-logs", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--runtime-gains", action="store_true",
                   help="pass the gains on the controller's command line instead of "
                        "compiling in the exported ARIA header")
    p.add_argument("--probe", type=options.positive_int, metavar="N",
                   help="instead: place the robot at N poses per map and compare "
                        "MobileSim's sonar ranges (every one of ARIA's table) with "
                        "mjxbot's")
    p.add_argument("--motion-probe", action="store_true",
                   help="instead: drive the robot through the motion probe's experiments "
                        "(top speed, ramps, turn rates, stalls against walls at several "
                        "headings) and set MobileSim's figures beside the model's")
    p.add_argument("--json", metavar="PATH", type=options.output_file,
                   help="write runs, metrics and comparison")
    p.add_argument("--plot", metavar="PATH.png", type=options.output_file,
                   help="draw MobileSim's true paths beside mjxbot's (C MuJoCo replays)")
    options.add_physics(p)
    options.add_engine(p)


def run(args: argparse.Namespace) -> int:
    if args.motion_probe:
        robot = common.robot(args)
        toolchain = tools.find(args.aria, args.mobilesim, simulator=args.simulator)
        return _motion_probe(toolchain, args, Path(args.logs), robot)
    if args.probe:
        robot = common.robot(args)
        loaded = world.load_maps(args.maps, args.seed, robot, common.map_options(args))
        toolchain = tools.find(args.aria, args.mobilesim, simulator=args.simulator)
        return _probe(toolchain, loaded, args, Path(args.logs), robot)
    chosen, controller, robot = common.resolve_gains(args)
    loaded = world.load_maps(args.maps, args.seed, robot, common.map_options(args))
    config.cycles(args.seconds)  # every flag checked before MobileSim runs in real time
    physics, engine = common.physics_config(args), engines.resolve(args.engine)
    logs = Path(args.logs)
    plans, folders = _plans(args, loaded, logs, chosen, controller, robot)
    toolchain = tools.find(args.aria, args.mobilesim, simulator=args.simulator)
    plan, chosen = plans[0], plans[0].chosen
    try:
        done = _run_simulator(args, toolchain, plans, folders)
    except KeyboardInterrupt:
        sys.stderr.write(f"mjxbot mobilesim: interrupted; every process it started is "
                         f"stopped; complete logs stay in {logs} (the same command again "
                         f"reuses them)\n")
        return EXIT_INTERRUPTED
    runs, statuses, _ = done[0]
    _print_faults([s for _, st, _ in done for s in st])
    scores = session.score_runs(plan, runs, statuses)
    cfg = sim.SimConfig(physics=physics, controller=chosen.controller, robot=robot,
                        start_mode="map")
    both = _predict(args, plans, cfg, engine)
    predicted = {k: v[0] for k, v in both.items()}
    baseline_scores = ratios = None
    basis = {"runs": session.rests_on(plan, runs, scores), "rule": session.RESTS_ON_RULE}
    if args.baseline:
        baseline_scores = session.score_runs(plans[1], *done[1][:2])
        basis["baseline_runs"] = session.rests_on(plans[1], runs, baseline_scores)
        basis["pairs"] = session.rests_on(plan, runs, baseline_scores, scores)
        ratios = session.paired_ratios(plan, runs, baseline_scores, scores,
                                       {k: v[::-1] for k, v in both.items()})
        for name, entry in ratios.items():
            if not basis["pairs"][name]["enough"]:
                entry.pop("mobilesim", None)  # too few pairs for MobileSim's ratios
    per_map = session.report(plan, runs, scores, predicted)
    _print_report(per_map, ratios, args, toolchain.simulator_name)
    short = _print_basis(basis)
    if args.json:
        files.write_json_atomic(args.json, {
            **provenance.stamp(), "command": args.command_line,
            "settings": {"robot": models.spec_of(robot), "maps": [m.name for m in loaded],
                         "controller": chosen.controller,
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
            "rests_on": basis, "maps": per_map, "ratios": ratios,
            "baseline_runs": None if not args.baseline else session.per_run_json(
                plans[1], *done[1][:2], baseline_scores)})
        print(f"wrote {args.json}")
    if args.plot:
        plots.side_by_side(args.plot, loaded, session.logged_paths(plan, runs, statuses),
                           session.replayed_paths(plan, cfg, args.seed),
                           (f"{toolchain.simulator_name} (true pose)",
                            "mjxbot (C MuJoCo replay)"),
                           f"{chosen.controller}: "
                           f"{common.describe_gains(chosen.gains, chosen.controller)}, "
                           f"{args.seconds:g} s per run")
        print(f"wrote {args.plot}")
    return EXIT_FAILURE if short else EXIT_OK


def _print_faults(statuses: list) -> None:
    """One line per run that was retried, and per run that failed twice with its output's
    last lines."""
    for status in statuses:
        if status.error is not None:
            sys.stderr.write(f"mjxbot mobilesim: run {status.spec.name} failed: "
                             f"{status.error}\n"
                             + "".join(f"    {line}\n" for line in status.tail))
        elif status.failures:
            sys.stderr.write(f"mjxbot mobilesim: run {status.spec.name} was retried on "
                             f"another port after: {status.failures[0]}\n")


def _print_basis(basis: dict) -> list[str]:
    """How many runs the comparison rests on, per map where too few finished; returns
    those maps' lines."""
    short = []
    for what, per_map in basis.items():
        if what == "rule":
            continue
        for name, entry in per_map.items():
            if not entry["enough"]:
                short.append(f"{name}: {entry['runs']} of {entry['planned']} "
                             f"{'pairs' if what == 'pairs' else what.replace('_', ' ')} "
                             f"finished, {entry['needed']} needed")
    done = sum(e["runs"] for e in basis["runs"].values())
    planned = sum(e["planned"] for e in basis["runs"].values())
    print(f"the comparison rests on {done} of {planned} run(s)"
          + ("" if not short else "; too few for a verdict on " + "; ".join(short)))
    return short


def _plans(args: argparse.Namespace, loaded: list, logs: Path, chosen: gains.GainsFile,
           controller: str, robot: RobotModel) -> tuple[list[session.Plan], list[Path]]:
    """The chosen gains' runs and, with ``--baseline``, the baseline's from the same
    starts; and the folders their logs go to."""
    if controllers.get(controller).cpp_sources == ():
        raise InputError(f"the {controller} controller has no C++ twin in mjxbot/aria_cpp/, "
                         "so it cannot run in MobileSim")
    chosen = chosen._replace(controller=controller)
    plan = session.Plan(
        robot=robot, maps=loaded,
        starts=[session.choose_starts(m, args.starts, args.seed, robot) for m in loaded],
        repeats=args.repeats, seconds=args.seconds, chosen=chosen,
        gains_label=args.gains or ("seed" if controller in ("seed", "fixed") else "defaults"),
        runtime_gains=args.runtime_gains)
    plans, folders = [plan], [logs]
    if args.baseline:
        baseline = gains.resolve(args.baseline)
        gains.check_robot(baseline, models.spec_of(robot), bool(args.robot), args.baseline)
        if controllers.get(baseline.controller).cpp_sources == ():
            raise InputError(f"--baseline {args.baseline} is for the {baseline.controller} "
                             "controller, which has no C++ twin to run in MobileSim")
        plans.append(dataclasses.replace(plan, chosen=baseline, gains_label=args.baseline))
        folders.append(logs / "baseline")
    return plans, folders


def _run_simulator(args, toolchain, plans: list[session.Plan], folders: list[Path]):
    """Every plan's runs at once in the simulator, with a progress bar in robot-seconds."""
    from tqdm import tqdm

    plan, chosen = plans[0], plans[0].chosen
    n_runs = len(plan.runs()) * len(plans)
    against = (f", and {common.describe_gains(plans[1].chosen.gains, plans[1].chosen.controller)}"
               f" ({args.baseline}) from the same starts" if args.baseline else "")
    print(f"mobilesim: {n_runs} run(s) ({len(plan.maps)} map(s) x {args.starts} start(s) x "
          f"{args.repeats} repeat(s) x {len(plans)} gain set(s)) of {args.seconds:g} s of "
          f"the {plan.robot.name} robot with the {chosen.controller} controller, "
          f"{common.describe_gains(chosen.gains, chosen.controller)}{against}; "
          f"{toolchain.simulator_name} {toolchain.mobilesim}, ARIA {toolchain.aria}; logs in "
          f"{folders[0]}", flush=True)
    bar = tqdm(total=round(n_runs * args.seconds), unit="robot-s",
               desc=f"{toolchain.simulator_name} (real time)", file=sys.stderr,
               dynamic_ncols=True, mininterval=2.0)
    with bar:
        done = session.run_plans(plans, toolchain, folders, not args.fresh,
                                 lambda done, total: bar.update(round(done) - bar.n))
    reused = sum(r for _, _, r in done)
    if reused:
        print(f"reused {reused} complete log(s) from {folders[0]}")
    return done


def _predict(args, plans: list[session.Plan], cfg: sim.SimConfig, engine: str) -> dict:
    """mjxbot's robots from the same starts with every plan's gains: per-robot metrics
    with axes (gain set, map, robot)."""
    plan, chosen = plans[0], plans[0].chosen
    robots = max(len(s) for s in plan.starts) * args.robots
    print(f"mjxbot prediction: {robots} robots per map ({args.robots} per start), "
          f"{args.seconds:g} s, {engine} engine on {provenance.device_description()}",
          flush=True)
    with common.cycle_bar(config.cycles(args.seconds), robots * len(plan.maps),
                          "mjxbot") as tick:
        if len(plans) == 1 or plans[1].chosen.controller == chosen.controller:
            return session.predict_gain_sets(plan, [p.chosen.gains for p in plans], cfg,
                                             args.robots, args.seed, tick, engine)
        # another controller: its own batch, on the same robots (seeds)
        own = session.predict_gain_sets(plan, [chosen.gains], cfg, args.robots, args.seed,
                                        tick, engine)
        other = session.predict_gain_sets(
            plans[1], [plans[1].chosen.gains],
            cfg._replace(controller=plans[1].chosen.controller), args.robots, args.seed,
            engine=engine)
    return {k: np.concatenate([own[k], other[k]]) for k in own}


def _print_report(per_map: dict, ratios: dict | None, args, simulator: str) -> None:
    for name, entry in per_map.items():
        if entry["rows"]:
            print(tables.mobilesim_table(name, entry["rows"], entry["runs"],
                                         entry["robots"], simulator))
    flagged = [(name, row["label"]) for name, entry in per_map.items()
               for row in entry["rows"] if row["flagged"]]
    print(f"{len(flagged)} flagged difference(s)" + (": " + "; ".join(
        f"{name} {label}" for name, label in flagged) if flagged else ""))
    if ratios is not None:
        print(tables.paired_ratio_table(ratios, args.gains, args.baseline))


def _probe(toolchain, loaded, args, logs: Path, robot: RobotModel) -> int:
    print(f"mobilesim probe: the {robot.name} robot at {args.probe} pose(s) per map drawn "
          f"from free space; {toolchain.simulator_name} {toolchain.mobilesim}; logs in "
          f"{logs}", flush=True)
    try:
        done = probe.run(toolchain, loaded, args.probe, args.seed, logs, robot)
    except KeyboardInterrupt:
        sys.stderr.write("mjxbot mobilesim: interrupted; every process it started is "
                         "stopped\n")
        return EXIT_INTERRUPTED
    for m, log in done:
        print(probe.describe(m.name, probe.agreement([m], [probe.load(log)], robot), log,
                             toolchain.simulator_name))
    return EXIT_OK


def _motion_probe(toolchain, args, logs: Path, robot: RobotModel) -> int:
    print(f"mobilesim motion probe: the {robot.name} robot, about 7 minutes of real time; "
          f"{toolchain.simulator_name} {toolchain.mobilesim}; logs in {logs}", flush=True)
    try:
        found, room = motion_probe.run(toolchain, [robot], logs)
    except KeyboardInterrupt:
        sys.stderr.write("mjxbot mobilesim: interrupted; every process it started is "
                         "stopped\n")
        return EXIT_INTERRUPTED
    rows = motion_probe.compare(motion_probe.load(found[robot.name]), robot,
                                maps.load_map(room))
    print(motion_probe.describe(rows, robot, toolchain.simulator_name))
    return EXIT_OK if all(r.agrees for r in rows) else EXIT_FAILURE
