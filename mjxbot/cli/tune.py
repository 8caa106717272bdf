"""``mjxbot tune``: settings from the command line, the tuning loop with a progress bar,
Ctrl-C into the checkpoint, then the figures, the comparison and the gains file, and
with ``--verify`` the check in MobileSim."""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np

from mjxbot import config, controllers, gains, maps, metrics, provenance, world
from mjxbot.cli import common, options, plots, tables
from mjxbot.cli.flags import EXIT_FAILURE, EXIT_INTERRUPTED, EXIT_OK, describe
from mjxbot.errors import InputError
from mjxbot.mobilesim import verify
from mjxbot.robot import models
from mjxbot.tuning import objective as scoring
from mjxbot.tuning import settings as tune_settings
from mjxbot.tuning.tune import Interrupted, Tuner, TuneResult, read_checkpoint

EXAMPLES = """examples:
  mjxbot tune --out gains.json                 # the three built-in maps, sized for this machine
  mjxbot tune --robot p3dx --controller robust --out p3dx.json
  mjxbot tune --optimizer cmaes --generations 30 --out gains.json
  mjxbot tune --optimizer grid --population 32 --out grid.json   # 32 x 32 P x D heatmap
  mjxbot tune --maps random:64 --scale gpu --out rooms.json       # 64 procedural rooms
  mjxbot tune --resume gains.checkpoint.json   # continue an interrupted tune

Press Ctrl-C to stop: finished generations, the final comparison's finished chunks and
--verify's finished MobileSim runs are kept, and --resume goes on from them (also after
a kill or a crash)."""

# Command-line destinations of the settings (the rest are named as the settings are).
WEIGHTS = ("collision_mm", "stuck_mm", "clearance_mm_per_mm", "coverage_mm_per_percent",
           "coverage_floor", "oscillation_mm_per_deg_s")
PHYSICS = ("contact_slots",)
# The verification record of a tune run without --verify.
NOT_ASKED = {"verified": False,
             "how": "not verified in MobileSim (mjxbot tune ran without --verify)"}
PLAIN = ("robots", "generations", "seconds", "rungs", "optimizer", "population", "seed",
         "controller", "robot", "objective", "grid_offsets", "eval_robots", "eval_seconds",
         "eval_target", "eval_time")


def settings_help() -> dict[str, str]:
    """The help of the tuning settings' flags, with the settings' own defaults."""
    d = {f.name: f.default for f in dataclasses.fields(tune_settings.TuneSettings)}
    scales = tune_settings.SCALES
    return {
        "maps": f"maps to tune on (default {options.DEFAULT_MAPS}); random:N draws N "
                "procedural rooms from --seed",
        "robots": "robots per map and candidate",
        "generations": "generations to run",
        "seconds": "simulated seconds per robot in a generation",
        "rungs": "episode lengths by generation instead of --seconds, e.g. 10x10,30x4,60x2: "
                 "10 generations of 10 s, 4 of 30 s, then 60 s (short episodes to explore, "
                 "long ones to decide); --generations defaults to their total",
        "optimizer": "evolution strategy (default), CMA-ES, or P x D grid",
        "population": "candidates per generation (grid: points per axis)",
        "seed": f"random seed (default {d['seed']})",
        "objective": f"wall-follow error to minimise: one of "
                     f"{', '.join(scoring.ERROR_METRICS)} or a sum of them (default "
                     f"{tune_settings.DEFAULT_OBJECTIVE})",
        "relative_error": "count each map's error in percent of the reference's on it (the "
                          "controller's defaults; the seed gains for the seed controller; "
                          "the default), or in mm pooled over maps ('mm')",
        "grid_offsets": "copies of each map shifted within MobileSim's 20 mm grid, so gains "
                        f"cannot exploit one map's cells (default "
                        f"{d['grid_offsets']}: the map as it is)",
        "eval_robots": "robots per map in each chunk of the final comparison",
        "eval_target": "the final comparison adds chunks of robots until the 95 %% interval "
                       "of the objective's ratio is within this fraction of the ratio "
                       f"(default: {scales['cpu']['eval_target']:g} on a CPU, "
                       f"{scales['gpu']['eval_target']:g} on a GPU)",
        "eval_time": "wall-time cap of the final comparison in seconds: no chunk is started "
                     f"that would end past it (default: {scales['cpu']['eval_time']:g} on a "
                     f"CPU, {scales['gpu']['eval_time']:g} on a GPU)",
        "eval_seconds": "episode length of the final comparison (default: "
                        f"{scales['cpu']['eval_seconds']:g} on a CPU, where more robots "
                        "bound the stuck rate better than longer episodes, "
                        f"{scales['gpu']['eval_seconds']:g} on a GPU, as the report's runs)",
    }


def add_parser(sub) -> None:
    p = options.command(
        sub, "tune", "search P, I, D and the clamp over many robots; write a gains file",
        "Tune the controller's gains with an evolution strategy, CMA-ES or a grid, each "
        "generation one batched rollout; then compare the tuned gains with the seed's on "
        "fresh seeds and long episodes. Options left out take defaults sized for the "
        "device (--scale).", EXAMPLES)
    h = settings_help()
    p.add_argument("--maps", help=h["maps"])
    options.add_map_loading(p)
    p.add_argument("--robots", type=options.positive_int, help=h["robots"])
    p.add_argument("--generations", type=options.positive_int, help=h["generations"])
    p.add_argument("--seconds", type=options.positive_float, help=h["seconds"])
    p.add_argument("--rungs", metavar="SxG[,SxG]", help=h["rungs"])
    p.add_argument("--optimizer", choices=tune_settings.OPTIMIZERS, help=h["optimizer"])
    p.add_argument("--population", type=options.positive_int, help=h["population"])
    p.add_argument("--seed", type=options.seed_int, help=h["seed"])
    options.add_robot(p)
    options.add_controller(p, "seed")
    p.add_argument("--objective", metavar="METRIC[+METRIC]", help=h["objective"])
    p.add_argument("--error-scale", choices=("relative", "mm"), help=h["relative_error"])
    p.add_argument("--grid-offsets", type=options.positive_int, help=h["grid_offsets"])
    p.add_argument("--start-gains", metavar="GAINS",
                   help="where the search starts: the controller's defaults (for the seed "
                        "controller 'seed', its gains), 'defaults' or a gains file")
    p.add_argument("--eval-robots", type=options.positive_int, help=h["eval_robots"])
    p.add_argument("--eval-seconds", type=options.positive_float, help=h["eval_seconds"])
    p.add_argument("--eval-target", type=options.positive_float, metavar="FRACTION",
                   help=h["eval_target"])
    p.add_argument("--eval-time", type=options.non_negative_float, metavar="SECONDS",
                   help=h["eval_time"])
    p.add_argument("--scale", choices=("auto", "cpu", "gpu"), default="auto",
                   help="default sizes: 'cpu' finishes in minutes on a laptop, 'gpu' uses "
                        "tens of thousands of robots; auto picks by the JAX device")
    p.add_argument("--out", type=options.output_file, help="gains file (default gains.json)")
    p.add_argument("--checkpoint", type=options.output_file,
                   help="checkpoint file (default: beside --out)")
    p.add_argument("--plot", type=options.output_file,
                   help="learning-curve PNG (default: beside --out)")
    p.add_argument("--resume", metavar="CHECKPOINT",
                   help="continue the run saved in this checkpoint")
    _add_verify(p)
    _add_weights(p)
    options.add_physics(p, defaults=False)
    options.add_engine(p)


def _add_verify(p: argparse.ArgumentParser) -> None:
    check = p.add_argument_group("the check in MobileSim")
    check.add_argument("--verify", action="store_true",
                       help="after the search, run the tuned and the seed gains in "
                            "MobileSim (--verify-starts x --verify-repeats per map, all at "
                            "once) and write MobileSim's ratios beside mjxbot's into the "
                            "gains file")
    check.add_argument("--verify-seconds", type=options.positive_float,
                       default=config.REPORT_SECONDS,
                       help="robot time per MobileSim run of --verify (default "
                            f"{config.REPORT_SECONDS:g})")
    check.add_argument("--verify-starts", type=options.positive_int, default=3,
                       help="starts per map of --verify: the map's first N, then poses "
                            "drawn from free space (default 3, as mjxbot mobilesim)")
    check.add_argument("--verify-repeats", type=options.positive_int, default=2,
                       help="runs per start of --verify, each with its own rand() seed "
                            "(default 2, as mjxbot mobilesim)")
    check.add_argument("--verify-logs", metavar="DIR", type=options.output_folder,
                       help="where --verify's MobileSim logs go (default: beside --out)")
    check.add_argument("--verify-fresh", action="store_true",
                       help="run every MobileSim run of --verify again, even where "
                            "--verify-logs holds a complete log of it (by default such "
                            "a log is reused)")
    options.add_toolchain(p, "for --verify")


def _add_weights(p: argparse.ArgumentParser) -> None:
    weights = p.add_argument_group("objective weights (docs/TUNING.md)")
    w = scoring.Weights()
    number = options.non_negative_float
    weights.add_argument("--collision-mm", type=number,
                         help=f"penalty per stall, a move a wall blocked (default "
                              f"{w.collision_mm:g})")
    weights.add_argument("--stuck-mm", type=number,
                         help=f"penalty per robot that stopped moving for "
                              f"{metrics.STUCK_S:g} s or more, or stayed within "
                              f"{metrics.TRAP_RADIUS_MM / 1000:g} m of one place for "
                              f"{metrics.TRAPPED_S:g} s (default {w.stuck_mm:g})")
    weights.add_argument("--clearance-mm-per-mm", type=number,
                         help=f"penalty per mm closer than "
                              f"{scoring.CLEARANCE_REQUIRED_MM:g} mm to a wall (default "
                              f"{w.clearance_mm_per_mm:g})")
    weights.add_argument("--coverage-mm-per-percent", type=number,
                         help="penalty per point of follow fraction under the floor "
                              f"(default {w.coverage_mm_per_percent:g})")
    weights.add_argument("--coverage-floor", type=number,
                         help="share of the seed gains' follow fraction kept free of "
                              f"penalty (default {w.coverage_floor:g})")
    weights.add_argument("--oscillation-mm-per-deg-s", type=number,
                         help="penalty per deg/s of RMS heading rate (default "
                              f"{w.oscillation_mm_per_deg_s:g})")


def given(args: argparse.Namespace) -> dict:
    """The settings given on the command line (None where left out)."""
    values = {name: getattr(args, name) for name in PLAIN}
    values |= {f"weights.{name}": getattr(args, name) for name in WEIGHTS}
    values |= {f"physics.{name}": getattr(args, name) for name in PHYSICS}
    if args.maps is not None:
        values["maps"] = tuple(s.strip() for s in args.maps.split(",") if s.strip())
    if args.start_gains is not None:
        start = gains.resolve(args.start_gains, args.controller)
        gains.check_robot(start, args.robot or models.DEFAULT, bool(args.robot),
                          args.start_gains)
        values["start"] = start.gains
    if args.error_scale is not None:
        values["relative_error"] = args.error_scale == "relative"
    if args.verify and values["eval_seconds"] is None:
        # MobileSim's ratios are set beside the comparison's: episodes of the same length.
        values["eval_seconds"] = args.verify_seconds
    return values


def run(args: argparse.Namespace) -> int:
    config.cycles(args.verify_seconds, "verify_seconds")  # before the search, not after
    tuner = _tuner(args)
    try:
        result = _search(tuner)
    except Interrupted as stopped:
        if stopped.completed == 0 and not stopped.checkpoint.exists():
            sys.stderr.write("mjxbot tune: interrupted before the first generation "
                             "finished; nothing to resume\n")
        else:
            sys.stderr.write(f"mjxbot tune: interrupted; {stopped.completed} finished "
                             f"generation(s) are saved in {stopped.checkpoint}; continue "
                             f"with 'mjxbot tune --resume {stopped.checkpoint}'\n")
        return EXIT_INTERRUPTED
    _plot(tuner, result)
    try:
        comparison = _compare(tuner, result)
    except KeyboardInterrupt:
        sys.stderr.write(f"mjxbot tune: interrupted in the final comparison; all "
                         f"generations and its finished chunks are saved in "
                         f"{tuner.checkpoint}; 'mjxbot tune --resume {tuner.checkpoint}' "
                         f"goes on from them\n")
        return EXIT_INTERRUPTED
    print(tables.tune_table(comparison))
    out = Path(tuner.outputs["out"])
    content = tuner.gains_file(result, comparison)
    content["verification"] = NOT_ASKED
    gains.write(out, content)
    print(f"wrote {out}")
    if tuner.verify is not None:
        content["verification"] = _verify(args, tuner, content, out, comparison)
        gains.write(out, content)
        print(f"wrote {out} (verification: "
              f"{'verified' if content['verification']['verified'] else 'not verified'})")
    for line in comparison["failures"]:
        sys.stderr.write(f"mjxbot tune: {line}\n")
    return EXIT_FAILURE if comparison["failures"] else EXIT_OK


def _verify_options(args: argparse.Namespace, out: Path) -> dict | None:
    """The check in MobileSim that ``--verify`` asks for (None without it), as the
    checkpoint keeps it."""
    if not args.verify:
        return None
    return {"seconds": args.verify_seconds, "starts": args.verify_starts,
            "repeats": args.verify_repeats, "aria": args.aria, "mobilesim": args.mobilesim,
            "logs": str(Path(args.verify_logs or out.with_name(out.stem + "-mobilesim")))}


def _tuner(args: argparse.Namespace) -> Tuner:
    """A new run from the settings given, or the checkpoint's run resumed (with the check
    in MobileSim its first command asked for, unless ``--verify`` is given again)."""
    import jax

    scale = args.scale
    if scale == "auto":
        scale = "cpu" if jax.default_backend() == "cpu" else "gpu"
    loading = common.map_options(args)
    if args.resume:
        checkpoint = Path(args.resume)
        data = read_checkpoint(checkpoint)
        settings = tune_settings.resume(
            tune_settings.TuneSettings.from_json(data["settings"]), given(args),
            int(data["completed"]))
        loaded = resumed_maps(checkpoint, settings, loading)
        tuner = Tuner.resumed(data, settings, loaded, checkpoint, args.command_line,
                              args.engine)
        if args.verify:
            tuner.verify = _verify_options(args, Path(tuner.outputs["out"]))
            tuner.save()  # a later resume checks in MobileSim as this one asks
        chunks = len((tuner.progress.record or {}).get("chunks", []))
        print(f"resuming {checkpoint}: {len(tuner.history)} generation(s) done"
              + (f", {chunks} chunk(s) of the final comparison" if chunks else "")
              + (", then the check in MobileSim" if tuner.verify else ""), flush=True)
        return tuner
    settings = tune_settings.from_given(given(args), scale)
    out = Path(args.out or "gains.json")
    checkpoint = Path(args.checkpoint or out.with_name(out.stem + ".checkpoint.json"))
    if checkpoint.exists():
        raise InputError(f"a checkpoint is already there: continue it with "
                         f"'mjxbot tune --resume {checkpoint}', or remove it", checkpoint)
    loaded = world.load_maps(",".join(settings.maps), settings.seed,
                             models.get(settings.robot), loading)
    outputs = {"out": str(out), "plot": str(Path(args.plot or out.with_suffix(".png")))}
    tuner = Tuner(settings, loaded, checkpoint, args.command_line, outputs, args.engine)
    tuner.verify = _verify_options(args, out)
    return tuner


def resumed_maps(checkpoint: Path, settings: tune_settings.TuneSettings,
                 loading: maps.LoadOptions | None = None) -> list[maps.Map]:
    """The maps (for its robot) of a checkpoint's run; one that no longer loads is
    refused naming the checkpoint too."""
    try:
        return world.load_maps(",".join(settings.maps), settings.seed,
                               models.get(settings.robot), loading)
    except InputError as err:
        raise InputError(f"the run's maps: {err}", checkpoint) from None


def _search(tuner: Tuner) -> TuneResult:
    """The generations still to run, with a progress bar."""
    from tqdm import tqdm

    settings = tuner.settings
    n_sets = tuner.optimizer.population + 2
    searched = "a P x D grid" if settings.optimizer == "grid" else tuner.space.describe()
    print(f"tune: {settings.optimizer} over {searched} of the {settings.controller} "
          f"controller on the {settings.robot} robot; {n_sets} gain sets x "
          f"{len(tuner.tune_maps)} map(s) x {settings.robots} robots x "
          f"{settings.describe_episodes()} per generation, "
          f"{settings.generations} generations, seed {settings.seed}, on "
          f"{provenance.device_description()}", flush=True)
    bar = tqdm(total=settings.generations, initial=len(tuner.history), unit="gen",
               desc="generation", file=sys.stderr, dynamic_ncols=True)

    def progress(record):
        bar.set_postfix_str(refresh=False, s=(
            f"best {record['best']:.1f} est {record['estimate']:.1f} (seed "
            f"{record['reference']:.1f}) rmse {record['best_rmse_mm']:.1f} stalls "
            f"{record['collisions']} stuck/trapped {record['stuck_robots']} "
            f"{record['robot_cycles_per_s']:.3g} robot-cycles/s"))
        bar.update(1)

    with bar:
        return tuner.run(progress)


def _plot(tuner: Tuner, result: TuneResult) -> None:
    """The learning curve and, for the grid, the objective's landscape."""
    settings = tuner.settings
    plot = Path(tuner.outputs["plot"])
    names = ", ".join(m.name for m in tuner.maps[:4]) + ("..." if len(tuner.maps) > 4 else "")
    title = (f"{settings.robot}, {settings.controller} controller, {settings.optimizer} on "
             f"{names}: "
             f"{settings.robots} robots/map, {settings.describe_episodes()}, seed "
             f"{settings.seed}")
    reference = ("seed gains" if settings.controller in ("seed", "fixed")
                 else f"{settings.controller} defaults")
    unit = f"sum of % of the {reference}' errors" if settings.relative_error else "mm"
    plots.learning_curve(plot, result.history, title, unit, reference)
    print(f"wrote {plot}")
    if result.landscape:
        landscape = plot.with_name(plot.stem + "-landscape.png")
        plots.heatmap(landscape, np.array(result.landscape["p"]),
                      np.array(result.landscape["d"]),
                      np.array(result.landscape["objective"]),
                      {"reference": (tuner.reference["p"], tuner.reference["d"]),
                       "tuned": (result.tuned["p"], result.tuned["d"])},
                      f"objective over P x D (the rest as the start), generation 0; {title}",
                      unit)
        print(f"wrote {landscape}")


def _compare(tuner: Tuner, result: TuneResult) -> dict:
    """The final comparison, with a progress bar and a line per chunk."""
    from tqdm import tqdm

    s = tuner.settings
    print(f"tuned: {common.describe_gains(result.tuned, s.controller)}; comparing with the "
          f"seed controller and gains on fresh seeds, {s.eval_seconds:g} s episodes, chunks "
          f"of {s.eval_robots} robots/map until the objective ratio's 95 % interval is "
          f"within +-{100 * s.eval_target:g} % or {s.eval_time:g} s have passed ...",
          flush=True)
    bar = tqdm(total=config.cycles(s.eval_seconds, "eval_seconds"), unit="cycle",
               desc="final comparison", file=sys.stderr, dynamic_ncols=True)

    def chunk_done(status: dict) -> None:
        width = status["half_width"]
        bar.write(f"  {status['robots_per_map']} robots/map: objective ratio "
                  f"{tables.fmt_interval(status['objective_ratio'])}"
                  + (f" (+-{100 * width:.0f} %)" if width is not None else "")
                  + (" (from the checkpoint)" if status["saved"] else ""),
                  file=sys.stderr)
        if not status["stopped_by"]:
            bar.reset()

    with bar:
        return tuner.compare(result.tuned, lambda done, *_: bar.update(done - bar.n),
                             chunk_done)


def _verify(args: argparse.Namespace, tuner: Tuner, content: dict, out: Path,
            comparison: dict) -> dict:
    """`verify.verify` as the run asked (`verify_options`), with a progress bar; a missing
    toolchain is one line and a record saying so. Ctrl-C stops MobileSim and records the
    verification as interrupted; its finished runs' logs stay for ``--resume``."""
    from tqdm import tqdm

    asked, loaded, settings = tuner.verify, tuner.maps, tuner.settings
    logs = Path(asked["logs"])
    seconds, starts, repeats = asked["seconds"], asked["starts"], asked["repeats"]
    chosen = gains.GainsFile(dict(content["gains"]), content["controller"], content,
                             content["robot"])
    if controllers.get(chosen.controller).cpp_sources == ():
        record = verify.unavailable(f"the {chosen.controller} controller has no C++ twin "
                                    "to run in MobileSim")
        sys.stderr.write(f"mjxbot tune: {record['how']}\n")
        return record
    runs = 2 * len(loaded) * starts * repeats
    print(f"verify: {runs} MobileSim runs of {seconds:g} s at once (the tuned "
          f"and the seed gains, {starts} start(s) x {repeats} "
          f"repeat(s) per map; real time; "
          f"{'every run anew' if args.verify_fresh else 'complete logs of the same runs reused'}"
          f"); logs in {logs}", flush=True)
    bar = tqdm(total=round(runs * seconds), unit="robot-s",
               desc="MobileSim (real time)", file=sys.stderr, dynamic_ncols=True,
               mininterval=2.0)
    try:
        with bar:
            record = verify.verify(
                chosen, str(out), models.get(settings.robot), loaded, comparison, seconds,
                starts, settings.seed, logs, asked["aria"], asked["mobilesim"],
                repeats=repeats, progress=lambda done, total: bar.update(round(done) - bar.n),
                fresh=args.verify_fresh)
    except InputError as err:
        record = verify.unavailable(describe(err, args))
        sys.stderr.write(f"mjxbot tune: --verify skipped: {describe(err, args)}\n")
        return record
    except KeyboardInterrupt:
        sys.stderr.write(f"mjxbot tune: --verify interrupted; every MobileSim process it "
                         f"started is stopped; {out} holds the unverified result; "
                         f"'mjxbot tune --resume {tuner.checkpoint}' goes on with the "
                         f"runs not finished\n")
        return verify.unavailable("interrupted")
    print("\n".join(tables.verification_lines(record)))
    return record
