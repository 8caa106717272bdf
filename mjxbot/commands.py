"""What each ``mjxbot`` subcommand does, given its parsed arguments."""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
import warnings
from pathlib import Path

import numpy as np

from mjxbot import controller, evaluate, gains, maps, metrics, provenance, sim, units, world
from mjxbot.config import PhysicsConfig
from mjxbot.errors import EXIT_FAILURE, EXIT_INTERRUPTED, EXIT_OK, InputError


def load_maps(spec: str, seed: int = 0) -> list[maps.Map]:
    """Comma-separated built-in names, map files and ``random:N`` (rooms drawn from seed)."""
    from mjxbot import rooms

    names = [s.strip() for s in spec.split(",") if s.strip()]
    if not names:
        raise InputError("no maps given")
    loaded = []
    for name in names:
        loaded += rooms.rooms(name, seed) if rooms.is_spec(name) else [maps.load_map(name)]
    for m in loaded:
        for note in m.notes:
            warnings.warn(note, stacklevel=1)
        world.check_starts(m)
    seen = set()
    for m in loaded:
        if m.name in seen:
            raise InputError(f"map '{m.name}' is given twice")
        seen.add(m.name)
    return loaded


PHYSICS_OPTIONS = ("contact_slots",)


def physics_config(args: argparse.Namespace) -> PhysicsConfig:
    """The physics options given on the command line (the rest default), validated."""
    physics = PhysicsConfig(**{k: getattr(args, k) for k in PHYSICS_OPTIONS
                               if getattr(args, k) is not None})
    physics.validate()
    return physics


def sim_config(args: argparse.Namespace, variant: str, start_mode: str) -> sim.SimConfig:
    return sim.SimConfig(physics=physics_config(args), variant=variant,
                         sonar_noise_mm=args.sonar_noise_mm, start_mode=start_mode)


def resolve_gains(args: argparse.Namespace) -> tuple[gains.GainsFile, str]:
    chosen = gains.resolve(args.gains)
    return chosen, args.controller or chosen.variant


def describe_gains(g: controller.Gains) -> str:
    return (f"P={float(g.p):.4g} I={float(g.i):.4g} D={float(g.d):.4g} "
            f"clamp=[{float(g.i_min):.4g}, {float(g.i_max):.4g}]")


# --- replay ---------------------------------------------------------------------------------

def _start_pose(spec: str, m: maps.Map) -> np.ndarray | None:
    """SI start pose from ``--start`` (None: draw from free space)."""
    if spec == "free":
        return None
    if "," not in spec:
        try:
            index = int(spec)
        except ValueError:
            raise InputError(f"--start '{spec}' is not an index, 'free' or 'x,y,heading'"
                             ) from None
        if not 0 <= index < len(m.starts):
            raise InputError(f"--start {index}: map '{m.name}' has {len(m.starts)} start "
                             f"pose(s), 0..{len(m.starts) - 1}")
        x, y, th = m.starts[index]
    else:
        try:
            x, y, th = (float(v) for v in spec.split(","))
        except ValueError:
            raise InputError(f"--start '{spec}' must be x,y,heading in mm,mm,deg") from None
        if not all(np.isfinite([x, y, th])):
            raise InputError(f"--start '{spec}' must be finite numbers")
        x0, y0, x1, y1 = m.bounds_mm
        if not (x0 <= x <= x1 and y0 <= y <= y1):
            raise InputError(f"--start {spec} is outside map '{m.name}'")
        if world.start_clearance_mm(m, x, y, th) <= 0:
            raise InputError(f"--start {spec}: the robot would overlap a wall")
    return np.array([units.mm_to_m(x), units.mm_to_m(y), units.deg_to_rad(th)], np.float32)


def run_replay(args: argparse.Namespace) -> int:
    import jax

    from mjxbot import plots
    from mjxbot import replay as replay_lib

    loaded = load_maps(args.map, args.seed)
    if len(loaded) != 1:
        raise InputError(f"--map takes one map; '{args.map}' gives {len(loaded)}")
    (m,) = loaded
    chosen, variant = resolve_gains(args)
    start = _start_pose(args.start, m)
    cfg = sim_config(args, variant, "free")
    cycles = evaluate.n_cycles(args.seconds)
    runner = replay_lib.Replay(cfg, m, chosen.gains, args.seed, start)
    on_cycle = _viewer(runner) if args.viewer else None
    began = time.perf_counter()
    result, trace = runner.run(cycles, on_cycle)
    elapsed = time.perf_counter() - began
    result = {k: np.asarray(v).tolist() for k, v in jax.device_get(result).items()}

    print(f"replay: map {m.name}, {variant} controller with {describe_gains(chosen.gains)}, "
          f"{args.seconds:g} s, seed {args.seed} (C MuJoCo, {elapsed:.1f} s wall)")
    for name in metrics.METRIC_NAMES:
        print(f"  {name:18s} {_fmt(result[name], 3 if name.endswith('fraction') else 1)}")
    states = ", ".join(f"{s} {t:.1f}" for s, t in zip(controller.STATE_NAMES,
                                                        result["time_in_state_s"]))
    print(f"  time in state (s)  {states}")
    if result["overflow_cycles"]:
        warnings.warn(f"{result['overflow_cycles']} cycle(s) touched more solids than "
                      "--contact-slots; raise it", stacklevel=1)
    if args.plot:
        title = (f"{m.name}: {variant} controller, {describe_gains(chosen.gains)}, "
                 f"{args.seconds:g} s, seed {args.seed}\nrmse {_fmt(result['rmse_mm'])} mm, "
                 f"follow {result['follow_fraction']:.2f}, "
                 f"collisions {result['collisions']}")
        plots.traversal(args.plot, m, trace.pose, trace.mode, trace.stalled, title)
        print(f"wrote {args.plot}")
    if args.json:
        gains.write_json_atomic(args.json, {
            "command": provenance.command_line(), "created": provenance.now(),
            "map": m.name, "map_source": m.source, "controller": variant,
            "gains": chosen.gains._asdict(), "seconds": args.seconds, "seed": args.seed,
            "physics": "C MuJoCo", "software": provenance.software_versions(),
            "metrics": result})
        print(f"wrote {args.json}")
    if result["failure"]:
        sys.stderr.write(f"mjxbot replay: error: the robot failed at "
                         f"{result['failure_time_s']:.1f} s: "
                         f"{metrics.FAILURES[result['failure']]}\n")
        return EXIT_FAILURE
    return EXIT_OK


def _viewer(runner):
    import os

    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise InputError("--viewer needs a display (DISPLAY is not set)")
    import mujoco.viewer

    viewer = mujoco.viewer.launch_passive(runner.model, runner.data)
    clock = {"next": time.perf_counter()}

    def on_cycle(data):
        if not viewer.is_running():
            raise KeyboardInterrupt
        viewer.sync()
        clock["next"] += sim.PERIOD_S
        time.sleep(max(0.0, clock["next"] - time.perf_counter()))

    return on_cycle


def _fmt(value, decimals: int = 1) -> str:
    if value is None or (isinstance(value, float) and not np.isfinite(value)):
        return "n/a"
    return f"{value:.{decimals}f}" if isinstance(value, float) else str(value)


# --- eval -----------------------------------------------------------------------------------

def run_eval(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    loaded = load_maps(args.maps, args.seed)
    chosen, variant = resolve_gains(args)
    cfg = sim_config(args, variant, args.starts)
    cycles = evaluate.n_cycles(args.seconds)
    evaluator = evaluate.Evaluator(loaded, cfg, args.robots)
    n = args.robots * len(loaded)
    print(f"eval: {args.robots} robots x {len(loaded)} map(s), {args.seconds:g} s each, "
          f"{variant} controller with {describe_gains(chosen.gains)}, seed {args.seed}, "
          f"on {provenance.device_description()}", flush=True)
    bar = tqdm(total=cycles, unit="cycle", desc="simulating", file=sys.stderr,
               dynamic_ncols=True)

    def progress(done, total, elapsed):
        bar.set_postfix_str(f"{n * done * cfg.physics.substeps / elapsed:.3g} robot-steps/s",
                            refresh=False)
        bar.update(done - bar.n)

    per_robot = evaluator.run(evaluate.gain_sets_of([chosen.gains]), args.seconds,
                              args.seed, progress)
    bar.close()
    elapsed = evaluator.run_s
    steps = n * cycles * cfg.physics.substeps
    summaries = {}
    for i, m in enumerate(loaded):
        summaries[m.name] = metrics.summarize({k: v[0, i] for k, v in per_robot.items()})
    print(format_table(summaries))
    print(f"{steps:.3g} robot-steps in {elapsed:.1f} s ({steps / elapsed:.3g} robot-steps/s; "
          f"compile {evaluator.compile_s:.1f} s)")
    failures = metrics.failure_report(per_robot, [m.name for m in loaded],
                                      [describe_gains(chosen.gains)])
    for line in failures:
        sys.stderr.write(f"mjxbot eval: {line}\n")
    overflow = sum(s["overflow_cycles"] for s in summaries.values())
    if overflow:
        warnings.warn(f"{overflow} robot-cycle(s) touched more solids than --contact-slots; "
                      "raise it", stacklevel=1)
    if args.json:
        gains.write_json_atomic(args.json, {
            "command": provenance.command_line(), "created": provenance.now(),
            "device": provenance.device_description(),
            "software": provenance.software_versions(),
            "settings": {"robots_per_map": args.robots, "seconds": args.seconds,
                         "seed": args.seed, "starts": args.starts, "controller": variant,
                         "gains": chosen.gains._asdict(),
                         "physics": dataclasses.asdict(cfg.physics),
                         "sonar_noise_mm": args.sonar_noise_mm},
            "maps": summaries,
            "per_robot": {m.name: {k: np.asarray(v[0, i]).tolist()
                                   for k, v in per_robot.items()}
                          for i, m in enumerate(loaded)},
            "failures": failures,
            "run_s": elapsed, "compile_s": evaluator.compile_s})
        print(f"wrote {args.json}")
    return EXIT_FAILURE if failures else EXIT_OK


TABLE_COLUMNS = (("rmse_mm", "rmse mm"), ("settled_rmse_mm", "settled mm"),
                 ("seed_rmse_mm", "seed rmse mm"), ("true_rmse_mm", "true rmse mm"),
                 ("follow_fraction", "follow frac"), ("collisions", "collisions"))


def format_table(summaries: dict) -> str:
    """One row per map: mean +- std over robots of each metric."""
    head = f"{'map':<10}{'robots':>7}" + "".join(f"{t:>15}" for _, t in TABLE_COLUMNS)
    head += f"{'min clear mm':>14}{'failed':>8}"
    rows = [head]
    for name, s in summaries.items():
        row = f"{name:<10}{s['robots']:>7}"
        for key, _ in TABLE_COLUMNS:
            row += f"{_mean_std(s[key], 3 if key == 'follow_fraction' else 1):>15}"
        low = s["min_clearance_mm"]["min"]
        row += f"{'n/a' if low is None else f'{low:.0f}':>14}{s['failed_robots']:>8}"
        rows.append(row)
    return "\n".join(rows)


def _mean_std(stat: dict, digits: int) -> str:
    if stat["mean"] is None:
        return "n/a"
    return f"{stat['mean']:.{digits}f} ± {stat['std']:.{digits}f}"


# --- maps -----------------------------------------------------------------------------------

def run_maps(args: argparse.Namespace) -> int:
    if args.export:
        spec, out = args.export
        (m,) = load_maps(spec)
        gains.write_atomic(out, maps.aria_map_text(m).encode())
        print(f"wrote {out}: {m.name} as an ARIA map, {len(m.starts)} start(s) as RobotHome")
        if not args.check:
            return EXIT_OK
    names = args.check or maps.builtin_names()
    for spec in names:
        (m,) = load_maps(spec)
        g = world.geometry(m)
        x0, y0, x1, y1 = m.bounds_mm
        print(f"{m.name}: {len(m.walls_mm)} lines, {len(m.points_mm)} points, "
              f"{len(m.starts)} start(s), {(x1 - x0) / 1000:.1f} m x {(y1 - y0) / 1000:.1f} m, "
              f"{len(g.free_mm)} free cells ({m.source})")
        if m.description:
            print(f"  {m.description}")
    return EXIT_OK


# --- tune -----------------------------------------------------------------------------------

SCALES = {  # defaults by device: "cpu" finishes in minutes on two cores
    "cpu": {"robots": 4, "population": 16, "generations": 16, "seconds": 30.0,
            "eval_robots": 8, "grid_population": 10},
    "gpu": {"robots": 64, "population": 128, "generations": 20, "seconds": 30.0,
            "eval_robots": 256, "grid_population": 32},
}
TUNE_OPTIONS = ("robots", "seconds", "optimizer", "population", "seed", "controller",
                "objective", "eval_robots", "eval_seconds")
WEIGHT_OPTIONS = ("collision_mm", "clearance_mm_per_mm", "coverage_mm_per_percent",
                  "coverage_floor", "oscillation_mm_per_deg_s")


def _tune_settings(args: argparse.Namespace, scale: str):
    from tuning import objective
    from tuning.tune import TuneSettings

    d = SCALES[scale]
    optimizer = args.optimizer or "es"
    population = args.population or (d["grid_population"] if optimizer == "grid"
                                     else d["population"])
    start = gains.resolve(args.start_gains or "seed").gains
    weights = objective.Weights(**{k: getattr(args, k) for k in WEIGHT_OPTIONS
                                   if getattr(args, k) is not None})
    physics = physics_config(args)
    maps_spec = args.maps or "map1,map2,map3"
    return TuneSettings(
        maps=tuple(s.strip() for s in maps_spec.split(",") if s.strip()),
        robots=args.robots or d["robots"], generations=args.generations or d["generations"],
        seconds=args.seconds or d["seconds"], optimizer=optimizer, population=population,
        seed=args.seed or 0, controller=args.controller or "seed",
        objective=args.objective or "rmse_mm", weights=weights,
        eval_robots=args.eval_robots or d["eval_robots"],
        eval_seconds=args.eval_seconds or 600.0, physics=physics, start=start)


def _resumed_settings(args: argparse.Namespace, saved, completed: int):
    """The checkpoint's settings; options given now must agree, but --generations may
    change (not below the generations already finished)."""
    given = {k: getattr(args, k) for k in TUNE_OPTIONS if getattr(args, k) is not None}
    given |= {f"weights.{k}": getattr(args, k) for k in WEIGHT_OPTIONS
              if getattr(args, k) is not None}
    given |= {f"physics.{k}": getattr(args, k) for k in PHYSICS_OPTIONS
              if getattr(args, k) is not None}
    if args.maps is not None:
        given["maps"] = tuple(s.strip() for s in args.maps.split(",") if s.strip())
    for key, value in given.items():
        owner, _, field = key.rpartition(".")
        stored = getattr(getattr(saved, owner) if owner else saved, field)
        if value != stored:
            flag = "--" + field.replace("_", "-")
            raise InputError(f"{flag} {value} differs from the checkpoint's {stored}; "
                             "leave it out to resume the saved run")
    if args.generations is not None:
        if args.generations < completed:
            raise InputError(f"--generations {args.generations} is fewer than the "
                             f"{completed} the checkpoint has finished")
        saved = dataclasses.replace(saved, generations=args.generations)
    return saved


def run_tune(args: argparse.Namespace) -> int:
    import signal

    import jax
    from tqdm import tqdm

    from mjxbot import plots
    from tuning.tune import Interrupted, Tuner, TuneSettings

    scale = args.scale
    if scale == "auto":
        scale = "cpu" if jax.default_backend() == "cpu" else "gpu"
    if args.resume:
        data = Tuner.read_checkpoint(args.resume)
        settings = _resumed_settings(args, TuneSettings.from_json(data["settings"]),
                                     int(data["completed"]))
        checkpoint = Path(args.resume)
        saved_outputs = data.get("outputs", {})
        out = Path(args.out if args.out != "gains.json" else saved_outputs.get(
            "out", args.out))
        plot = Path(args.plot or saved_outputs.get("plot", out.with_suffix(".png")))
    else:
        settings = _tune_settings(args, scale)
        out = Path(args.out)
        checkpoint = Path(args.checkpoint or out.with_name(out.stem + ".checkpoint.json"))
        plot = Path(args.plot or out.with_suffix(".png"))
        if checkpoint.exists():
            raise InputError(f"a checkpoint is already there: continue it with "
                             f"'mjxbot tune --resume {checkpoint}', or remove it",
                             checkpoint)
    loaded = load_maps(",".join(settings.maps), settings.seed)
    tuner = Tuner(settings, loaded, checkpoint)
    tuner.outputs = {"out": str(out), "plot": str(plot)}
    if args.resume:
        tuner.restore(data)
    n_candidates = tuner.optimizer.population + 2
    print(f"tune: {settings.optimizer} over P, I, D and clamp of the {settings.controller} "
          f"controller; {n_candidates} gain sets x {len(loaded)} map(s) x {settings.robots} "
          f"robots x {settings.seconds:g} s per generation, {settings.generations} "
          f"generations, seed {settings.seed}, on {provenance.device_description()}",
          flush=True)
    if args.resume:
        print(f"resuming {checkpoint}: {len(tuner.history)} generation(s) done", flush=True)

    def stop(signum, frame):
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, stop)
    bar = tqdm(total=settings.generations, initial=len(tuner.history), unit="gen",
               desc="generation", file=sys.stderr, dynamic_ncols=True)

    def progress(record):
        bar.set_postfix_str(refresh=False, s=
            f"best {record['best']:.1f} mean {record['mean']:.1f} est {record['estimate']:.1f} "
            f"(seed {record['reference']:.1f}) rmse {record['best_rmse_mm']:.1f} "
            f"collisions {record['collisions']} "
            f"{record['robot_steps_per_s']:.3g} robot-steps/s")
        bar.update(1)

    try:
        tuner.run(progress)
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
    tuned = tuner.tuned_gains()
    names = ", ".join(m.name for m in loaded[:4]) + ("..." if len(loaded) > 4 else "")
    title = (f"{settings.controller} controller, {settings.optimizer} on {names}: "
             f"{settings.robots} robots/map, "
             f"{settings.seconds:g} s, seed {settings.seed}")
    plots.learning_curve(plot, tuner.history, title)
    print(f"wrote {plot}")
    if tuner.landscape:
        landscape = plot.with_name(plot.stem + "-landscape.png")
        plots.heatmap(landscape, np.array(tuner.landscape["p"]),
                      np.array(tuner.landscape["d"]),
                      np.array(tuner.landscape["objective"]),
                      {"seed gains": (controller.SEED_GAINS.p, controller.SEED_GAINS.d),
                       "tuned": (tuned.p, tuned.d)},
                      f"objective over P x D (I, clamp as the start), generation 0; {title}")
        print(f"wrote {landscape}")
    print(f"tuned: {describe_gains(tuned)}; comparing with the seed gains on fresh seeds, "
          f"{settings.eval_robots} robots/map x {settings.eval_seconds:g} s ...", flush=True)
    total = evaluate.n_cycles(settings.eval_seconds)
    bar = tqdm(total=total, unit="cycle", desc="final comparison", file=sys.stderr,
               dynamic_ncols=True)
    try:
        comparison = tuner.compare(tuned, lambda done, *_: bar.update(done - bar.n))
    except KeyboardInterrupt:
        bar.close()
        sys.stderr.write(f"mjxbot tune: interrupted in the final comparison; all "
                         f"generations are saved in {checkpoint}; 'mjxbot tune --resume "
                         f"{checkpoint}' runs the comparison again\n")
        return EXIT_INTERRUPTED
    bar.close()
    print(comparison_table(comparison))
    gains.write_json_atomic(out, tuner.gains_record(tuned, comparison))
    print(f"wrote {out}")
    for line in comparison["failures"]:
        sys.stderr.write(f"mjxbot tune: {line}\n")
    return EXIT_FAILURE if comparison["failures"] else EXIT_OK


COMPARISON_COLUMNS = (("rmse_mm", "rmse"), ("settled_rmse_mm", "settled"),
                      ("seed_rmse_mm", "seed rmse"), ("true_rmse_mm", "true rmse"),
                      ("follow_fraction", "follow"), ("collisions", "collisions"),
                      ("min_clearance_mm", "min clear"))


def comparison_table(comparison: dict) -> str:
    """Seed gains against tuned gains, per map: means over robots and the ratio."""
    head = f"{'map':<16}{'gains':<8}" + "".join(f"{t:>11}" for _, t in COMPARISON_COLUMNS)
    rows = [f"{comparison['robots_per_map']} robots per map, {comparison['seconds']:g} s "
            f"episodes, fresh seeds; means over robots (min clear: the minimum)", head]
    for name, pair in comparison["maps"].items():
        for label in ("seed_gains", "tuned"):
            row = f"{name:<16}{label.split('_')[0]:<8}"
            for key, _ in COMPARISON_COLUMNS:
                stat = pair[label][key]
                value = stat["min"] if key == "min_clearance_mm" else stat["mean"]
                row += f"{'n/a' if value is None else f'{value:.3g}':>11}"
            rows.append(row)
        ratio = f"{'':<16}{'ratio':<8}"
        for key, _ in COMPARISON_COLUMNS:
            seed_v, tuned_v = (pair[label][key]["mean"] for label in ("seed_gains", "tuned"))
            ok = seed_v not in (None, 0) and tuned_v is not None
            ratio += f"{f'{tuned_v / seed_v:.2f}' if ok else '-':>11}"
        rows.append(ratio)
    return "\n".join(rows)


# --- export ---------------------------------------------------------------------------------

def run_export(args: argparse.Namespace) -> int:
    from tuning import export

    chosen = gains.load(args.gains)
    out = Path(args.out or Path(args.gains).with_suffix(".h"))
    export.write_aria_header(out, chosen, Path(args.gains).name)
    print(f"wrote {out}")
    return EXIT_OK


# --- bench ----------------------------------------------------------------------------------

BENCH_ROBOTS = {"cpu": "1,8,64,512",
                "gpu": "1,64,1024,4096,16384,32768,65536,131072"}
BENCH_VARIANT_ROBOTS = {"cpu": 512, "gpu": 16384}


def _int_list(text: str, flag: str) -> list[int]:
    try:
        values = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise InputError(f"{flag} '{text}' must be whole numbers separated by commas"
                         ) from None
    if not values or min(values) < 1:
        raise InputError(f"{flag} '{text}' must list robot counts of at least 1")
    return values


def run_bench(args: argparse.Namespace) -> int:
    import jax

    from mjxbot import bench, plots

    backend = "cpu" if jax.default_backend() == "cpu" else "gpu"
    sizes = _int_list(args.robots or BENCH_ROBOTS[backend], "--robots")
    loaded = load_maps(args.maps)
    physics = physics_config(args)
    cycles = evaluate.n_cycles(args.seconds)
    result = {**bench.device_summary(), "command": provenance.command_line(),
              "settings": {"maps": [m.name for m in loaded], "seconds_per_run": args.seconds,
                           "repeats": args.repeats,
                           "physics": dataclasses.asdict(physics)}}
    print(f"bench: full rollout on {result['device']}, {args.seconds:g} s per run, best of "
          f"{args.repeats}; timestep {physics.timestep} s, solver iterations "
          f"{physics.iterations}/{physics.ls_iterations}, {physics.contact_walls} contact "
          "walls", flush=True)
    print(f"{'robots':>8}{'robot-steps/s':>15}{'sim s/s':>12}{'compile s':>11}"
          f"{'KiB/robot':>11}", flush=True)
    sweep = []
    for n in sizes:
        try:
            row = bench.measure(loaded, n, physics, cycles, args.repeats)
        except Exception as err:  # out of device memory ends the sweep, reported
            if "RESOURCE_EXHAUSTED" not in str(err) and "out of memory" not in str(err):
                raise
            sweep.append({"robots": n, "error": "out of memory"})
            print(f"{n:>8}  out of memory: the largest batch is below this", flush=True)
            break
        sweep.append(row)
        kib = row.get("bytes_per_robot", float("nan")) / 1024
        print(f"{n:>8}{row['robot_steps_per_s']:>15.3g}{row['sim_seconds_per_s']:>12.3g}"
              f"{row['compile_s']:>11.1f}{kib:>11.1f}{_failed_note(row)}", flush=True)
    result["sweep"] = sweep
    if args.baseline_seconds:
        base = bench.baseline_on_one_core(loaded[0].source if loaded[0].source.endswith(
            ".map") else loaded[0].name, evaluate.n_cycles(args.baseline_seconds))
        result["baseline"] = base
        best = max((r["robot_steps_per_s"] for r in sweep if "robot_steps_per_s" in r),
                   default=0.0)
        result["speedup"] = best / base["robot_steps_per_s"]
        print(f"baseline (C MuJoCo replay path, 1 robot, 1 core): "
              f"{base['robot_steps_per_s']:.3g} robot-steps/s "
              f"(mj_step alone {base['mj_step_only_steps_per_s']:.3g}); best batch is "
              f"{result['speedup']:.0f}x", flush=True)
    if args.variants:
        n = args.variant_robots or BENCH_VARIANT_ROBOTS[backend]
        result["variants"] = _bench_variants(bench, loaded, args.maps, n, physics, cycles,
                                             args.repeats)
    if args.json:
        gains.write_json_atomic(args.json, result)
        print(f"wrote {args.json}")
    if args.plot:
        plots.throughput(args.plot, sweep, result.get("baseline"),
                         f"mjxbot full rollout on {result['device']}")
        print(f"wrote {args.plot}")
    return EXIT_OK


def _bench_variants(bench, loaded, map_specs, n, physics, cycles, repeats) -> list[dict]:
    print(f"variants at {n} robots (ratio to default, measured in this run):", flush=True)
    rows = []
    default = None
    for name, (change, expected) in bench.VARIANTS.items():
        change = dict(change)
        unroll = change.pop("unroll", 1)
        donate = change.pop("donate", True)
        config = dataclasses.replace(physics, **change)
        row = bench.measure(loaded, n, config, cycles, repeats, unroll=unroll, donate=donate)
        default = default or row
        rows.append(_variant_row(name, expected, row, default))
    for name, (env, expected) in bench.PROCESS_VARIANTS.items():
        row = bench.variant_in_process(env, map_specs, n, cycles, repeats)
        rows.append(_variant_row(name, expected, row, default))
    return rows


def _failed_note(row: dict) -> str:
    """A bench row's robots whose physics broke, said only when there are any."""
    failed = row.get("failed_robots", 0)
    return f"  ({failed} of {row['robots']} robots failed)" if failed else ""


def _variant_row(name, expected, row, default) -> dict:
    out = {"variant": name, "expected": expected, **row}
    if "robot_steps_per_s" in row:
        out["cycles_ratio"] = (row["robot_steps_per_s"] / row["substeps"]) / (
            default["robot_steps_per_s"] / default["substeps"])
        print(f"  {name:<26}{row['robot_steps_per_s']:>12.3g} robot-steps/s  "
              f"{out['cycles_ratio']:>5.2f}x cycles/s{_failed_note(row)}  "
              f"(expected: {expected})",
              flush=True)
    else:
        print(f"  {name:<26} failed: {row.get('error')}", flush=True)
    return out


# --- mobilesim ------------------------------------------------------------------------------

def run_mobilesim(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from mjxbot.mobilesim import compare, session, tools

    loaded = load_maps(args.maps, args.seed)
    chosen = gains.resolve(args.gains)
    variant = chosen.variant
    if variant != "seed":
        raise InputError(f"--gains {args.gains} is for the '{variant}' controller; MobileSim "
                         "runs the report's (seed) controller")
    toolchain = tools.find(args.aria, args.mobilesim)
    plan = session.Plan(
        maps=loaded, starts=[session.choose_starts(m, args.starts, args.seed) for m in loaded],
        repeats=args.repeats, seconds=args.seconds, chosen=chosen, gains_label=args.gains,
        runtime_gains=args.runtime_gains)
    logs = Path(args.logs)
    n_runs = len(plan.runs())
    print(f"mobilesim: {n_runs} run(s) ({len(loaded)} map(s) x {args.starts} start(s) x "
          f"{args.repeats} repeat(s)) of {args.seconds:g} s with "
          f"{describe_gains(chosen.gains)}; MobileSim {toolchain.mobilesim}, ARIA "
          f"{toolchain.aria}; logs in {logs}", flush=True)
    bar = tqdm(total=round(n_runs * args.seconds), unit="robot-s", desc="MobileSim (real time)",
               file=sys.stderr, dynamic_ncols=True)
    try:
        runs, statuses, reused = session.run_mobilesim(
            plan, toolchain, logs, args.reuse_logs,
            lambda done, total: bar.update(round(done) - bar.n))
    except KeyboardInterrupt:
        bar.close()
        sys.stderr.write(f"mjxbot mobilesim: interrupted; every process it started is "
                         f"stopped; complete logs stay in {logs} (continue with "
                         f"--logs {logs} --reuse-logs)\n")
        return EXIT_INTERRUPTED
    bar.close()
    if reused:
        print(f"reused {reused} complete log(s) from {logs}")
    failed = [s for s in statuses if s.error is not None]
    for status in failed:
        sys.stderr.write(f"mjxbot mobilesim: run {status.spec.name} failed: {status.error}\n")
    scores = session.score_runs(plan, runs, statuses)
    cfg = sim.SimConfig(physics=physics_config(args), variant="seed", start_mode="map")
    robots = max(len(s) for s in plan.starts) * args.robots
    print(f"mjxbot prediction: {robots} robots per map ({args.robots} per start), "
          f"{args.seconds:g} s, on {provenance.device_description()}", flush=True)
    bar = tqdm(total=evaluate.n_cycles(args.seconds), unit="cycle", desc="mjxbot",
               file=sys.stderr, dynamic_ncols=True)
    predicted = session.predict(plan, cfg, args.robots, args.seed,
                                lambda done, *_: bar.update(done - bar.n))
    bar.close()
    per_map = session.report(plan, runs, scores, predicted)
    for name, entry in per_map.items():
        if entry["rows"]:
            print(compare.table(name, entry["rows"], entry["runs"], entry["robots"]))
    flagged = [(name, row["label"]) for name, entry in per_map.items()
               for row in entry["rows"] if row["flagged"]]
    print(f"{len(flagged)} flagged difference(s)" + (": " + "; ".join(
        f"{name} {label}" for name, label in flagged) if flagged else ""))
    if args.json:
        gains.write_json_atomic(args.json, {
            "command": provenance.command_line(), "created": provenance.now(),
            "settings": {"maps": [m.name for m in loaded], "gains": args.gains,
                         "gain_values": chosen.gains._asdict(), "starts": args.starts,
                         "repeats": args.repeats, "seconds": args.seconds,
                         "robots_per_start": args.robots, "seed": args.seed,
                         "runtime_gains": args.runtime_gains,
                         "physics": dataclasses.asdict(cfg.physics)},
            "toolchain": {"aria": str(toolchain.aria),
                          "mobilesim": str(toolchain.mobilesim)},
            "device": provenance.device_description(),
            "software": provenance.software_versions(),
            "starts": {m.name: s.tolist() for m, s in zip(loaded, plan.starts)},
            "runs": session.per_run_json(plan, runs, statuses, scores),
            "maps": per_map})
        print(f"wrote {args.json}")
    if args.plot:
        from mjxbot import plots

        plots.side_by_side(args.plot, loaded, session.logged_paths(plan, runs, statuses),
                           session.replayed_paths(plan, cfg, args.seed),
                           ("MobileSim (true pose)", "mjxbot (C MuJoCo replay)"),
                           f"{describe_gains(chosen.gains)}, {args.seconds:g} s per run")
        print(f"wrote {args.plot}")
    return EXIT_FAILURE if failed else EXIT_OK
