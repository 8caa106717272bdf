"""``mjxbot tune``: settings from the command line, the tuning loop with a progress bar,
Ctrl-C into the checkpoint, then the figures, the comparison and the gains file."""

from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path

import numpy as np

from mjxbot import config, controllers, gains, provenance, stats, tables
from mjxbot.cli.common import describe_gains
from mjxbot.cli.flags import EXIT_FAILURE, EXIT_INTERRUPTED, EXIT_OK, describe
from mjxbot.errors import InputError
from mjxbot.map_specs import load_maps
from tuning import settings as tune_settings
from tuning import verify
from tuning.tune import Interrupted, Tuner, read_checkpoint

# Command-line destinations of the settings (the rest are named as the settings are).
WEIGHTS = ("collision_mm", "stuck_mm", "clearance_mm_per_mm", "coverage_mm_per_percent",
           "coverage_floor", "oscillation_mm_per_deg_s")
PHYSICS = ("contact_slots",)
# The verification record of a tune run without --verify.
NOT_ASKED = {"verified": False,
             "how": "not verified in MobileSim (mjxbot tune ran without --verify)"}
PLAIN = ("robots", "generations", "seconds", "rungs", "optimizer", "population", "seed",
         "controller", "objective", "grid_offsets", "eval_robots", "eval_seconds",
         "eval_target", "eval_time")


def given(args: argparse.Namespace) -> dict:
    """The settings given on the command line (None where left out)."""
    values = {name: getattr(args, name) for name in PLAIN}
    values |= {f"weights.{name}": getattr(args, name) for name in WEIGHTS}
    values |= {f"physics.{name}": getattr(args, name) for name in PHYSICS}
    if args.maps is not None:
        values["maps"] = tuple(s.strip() for s in args.maps.split(",") if s.strip())
    if args.start_gains is not None:
        values["start"] = gains.resolve(args.start_gains, args.controller).gains
    if args.error_scale is not None:
        values["relative_error"] = args.error_scale == "relative"
    return values


def run(args: argparse.Namespace) -> int:
    import jax
    from tqdm import tqdm

    from mjxbot import plots

    scale = args.scale
    if scale == "auto":
        scale = "cpu" if jax.default_backend() == "cpu" else "gpu"
    command = provenance.command_line()
    if args.resume:
        checkpoint = Path(args.resume)
        data = read_checkpoint(checkpoint)
        settings = tune_settings.resume(
            tune_settings.TuneSettings.from_json(data["settings"]), given(args),
            int(data["completed"]))
        loaded = load_maps(",".join(settings.maps), settings.seed)
        tuner = Tuner.resumed(data, settings, loaded, checkpoint, command, args.engine)
        print(f"resuming {checkpoint}: {len(tuner.history)} generation(s) done", flush=True)
    else:
        settings = tune_settings.from_given(given(args), scale)
        out = Path(args.out)
        checkpoint = Path(args.checkpoint or out.with_name(out.stem + ".checkpoint.json"))
        if checkpoint.exists():
            raise InputError(f"a checkpoint is already there: continue it with "
                             f"'mjxbot tune --resume {checkpoint}', or remove it",
                             checkpoint)
        loaded = load_maps(",".join(settings.maps), settings.seed)
        outputs = {"out": str(out), "plot": str(Path(args.plot or out.with_suffix(".png")))}
        tuner = Tuner(settings, loaded, checkpoint, command, outputs, args.engine)
    out, plot = Path(tuner.outputs["out"]), Path(tuner.outputs["plot"])
    n_sets = tuner.optimizer.population + 2
    searched = ("a P x D grid" if settings.optimizer == "grid"
                else tuner.space.describe())
    print(f"tune: {settings.optimizer} over {searched} of the "
          f"{settings.controller} controller; {n_sets} gain sets x {len(tuner.tune_maps)} map(s) x "
          f"{settings.robots} robots x {settings.describe_episodes()} per generation, "
          f"{settings.generations} generations, seed {settings.seed}, on "
          f"{provenance.device_description()}", flush=True)

    def stop(signum, frame):
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, stop)
    bar = tqdm(total=settings.generations, initial=len(tuner.history), unit="gen",
               desc="generation", file=sys.stderr, dynamic_ncols=True)

    def progress(record):
        bar.set_postfix_str(refresh=False, s=(
            f"best {record['best']:.1f} est {record['estimate']:.1f} (seed "
            f"{record['reference']:.1f}) rmse {record['best_rmse_mm']:.1f} stalls "
            f"{record['collisions']} stuck {record['stuck_robots']} "
            f"{record['robot_cycles_per_s']:.3g} robot-cycles/s"))
        bar.update(1)

    try:
        result = tuner.run(progress)
    except Interrupted as stopped:
        bar.close()
        if stopped.completed == 0 and not stopped.checkpoint.exists():
            sys.stderr.write("mjxbot tune: interrupted before the first generation "
                             "finished; nothing to resume\n")
        else:
            sys.stderr.write(f"mjxbot tune: interrupted; {stopped.completed} finished "
                             f"generation(s) are saved in {stopped.checkpoint}; continue "
                             f"with 'mjxbot tune --resume {stopped.checkpoint}'\n")
        return EXIT_INTERRUPTED
    bar.close()
    names = ", ".join(m.name for m in loaded[:4]) + ("..." if len(loaded) > 4 else "")
    title = (f"{settings.controller} controller, {settings.optimizer} on {names}: "
             f"{settings.robots} robots/map, {settings.describe_episodes()}, seed {settings.seed}")
    reference = ("seed gains" if settings.controller in ("seed", "fixed")
                 else f"{settings.controller} defaults")
    unit = (f"sum of % of the {reference}' errors"
            if settings.relative_error else "mm")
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
    print(f"tuned: {describe_gains(result.tuned, settings.controller)}; comparing with "
          f"the seed controller and gains on fresh seeds, {settings.eval_seconds:g} s "
          f"episodes, chunks of {settings.eval_robots} robots/map until the objective "
          f"ratio's 95 % interval is within +-{100 * settings.eval_target:g} % or "
          f"{settings.eval_time:g} s have passed ...",
          flush=True)
    bar = tqdm(total=config.cycles(settings.eval_seconds, "eval_seconds"), unit="cycle",
               desc="final comparison", file=sys.stderr, dynamic_ncols=True)

    def chunk_done(status: dict) -> None:
        width = status["half_width"]
        bar.write(f"  {status['robots_per_map']} robots/map: objective ratio "
                  f"{stats.fmt_interval(status['objective_ratio'])}"
                  + (f" (+-{100 * width:.0f} %)" if width is not None else ""),
                  file=sys.stderr)
        if not status["stopped_by"]:
            bar.reset()

    try:
        comparison = tuner.compare(result.tuned, lambda done, *_: bar.update(done - bar.n),
                                   chunk_done)
    except KeyboardInterrupt:
        bar.close()
        sys.stderr.write(f"mjxbot tune: interrupted in the final comparison; all "
                         f"generations are saved in {tuner.checkpoint}; 'mjxbot tune "
                         f"--resume {tuner.checkpoint}' runs the comparison again\n")
        return EXIT_INTERRUPTED
    bar.close()
    print(tables.tune_table(comparison))
    content = tuner.gains_file(result, comparison)
    content["verification"] = NOT_ASKED
    gains.write(out, content)
    print(f"wrote {out}")
    if args.verify:
        content["verification"] = _verify(args, content, out, loaded, comparison, settings)
        gains.write(out, content)
        print(f"wrote {out} (verification: "
              f"{'verified' if content['verification']['verified'] else 'not verified'})")
    for line in comparison["failures"]:
        sys.stderr.write(f"mjxbot tune: {line}\n")
    return EXIT_FAILURE if comparison["failures"] else EXIT_OK


def _verify(args: argparse.Namespace, content: dict, out: Path, loaded: list,
            comparison: dict, settings: tune_settings.TuneSettings) -> dict:
    """`verify.verify` with a progress bar; a missing toolchain is one line and a record
    saying so. Ctrl-C stops MobileSim and records the verification as interrupted."""
    from tqdm import tqdm

    logs = Path(args.verify_logs or out.with_name(out.stem + "-mobilesim"))
    chosen = gains.GainsFile(dict(content["gains"]), content["controller"], content)
    if controllers.get(chosen.controller).cpp_source is None:
        record = verify.unavailable(f"the {chosen.controller} controller has no C++ twin "
                                    "to run in MobileSim")
        sys.stderr.write(f"mjxbot tune: {record['how']}\n")
        return record
    runs = 2 * len(loaded) * args.verify_starts * args.verify_repeats
    print(f"verify: {runs} MobileSim runs of {args.verify_seconds:g} s at once (the tuned "
          f"and the seed gains, {args.verify_starts} start(s) x {args.verify_repeats} "
          "repeat(s) per map; real time); logs "
          f"in {logs}", flush=True)
    bar = tqdm(total=round(runs * args.verify_seconds), unit="robot-s",
               desc="MobileSim (real time)", file=sys.stderr, dynamic_ncols=True,
               mininterval=2.0)
    try:
        record = verify.verify(chosen, str(out), loaded, comparison, args.verify_seconds,
                               args.verify_starts, settings.seed, logs, args.aria,
                               args.mobilesim, repeats=args.verify_repeats,
                               progress=lambda done, total: bar.update(round(done) - bar.n))
    except InputError as err:
        bar.close()
        record = verify.unavailable(describe(err, args))
        sys.stderr.write(f"mjxbot tune: --verify skipped: {describe(err, args)}\n")
        return record
    except KeyboardInterrupt:
        bar.close()
        sys.stderr.write(f"mjxbot tune: --verify interrupted; every MobileSim process it "
                         f"started is stopped; {out} holds the unverified result\n")
        return verify.unavailable("interrupted")
    bar.close()
    print("\n".join(verify.describe(record)))
    return record
