"""What each ``mjxbot`` subcommand does, given its parsed arguments."""

from __future__ import annotations

import argparse
import sys
import time
import warnings

import numpy as np

from mjxbot import controller, evaluate, gains, maps, metrics, provenance, robot, sim, units, world
from mjxbot.errors import EXIT_FAILURE, EXIT_OK, InputError


def load_maps(spec: str) -> list[maps.Map]:
    names = [s.strip() for s in spec.split(",") if s.strip()]
    if not names:
        raise InputError("no maps given")
    loaded = [maps.load_map(name) for name in names]
    for m in loaded:
        for note in m.notes:
            warnings.warn(note, stacklevel=1)
    seen = set()
    for m in loaded:
        if m.name in seen:
            raise InputError(f"map '{m.name}' is given twice")
        seen.add(m.name)
    return loaded


def sim_config(args: argparse.Namespace, variant: str, start_mode: str) -> sim.SimConfig:
    physics = robot.PhysicsConfig(timestep=args.timestep, iterations=args.iterations,
                                  ls_iterations=args.ls_iterations,
                                  contact_walls=args.contact_walls)
    physics.validate()
    return sim.SimConfig(physics=physics, variant=variant,
                         sonar_noise_mm=args.sonar_noise_mm, start_mode=start_mode)


def resolve_gains(args: argparse.Namespace) -> tuple[gains.GainsFile, str]:
    chosen = gains.resolve(args.gains)
    return chosen, args.controller or chosen.variant


def describe_gains(g: controller.Gains) -> str:
    return (f"P={float(g.p):.4g} I={float(g.i):.4g} D={float(g.d):.4g} "
            f"clamp=[{float(g.i_min):.4g}, {float(g.i_max):.4g}]")


def failure_lines(per_robot: dict, map_names: list[str], gain_sets: list[str]) -> list[str]:
    """One line per failed robot: which robot, map and gains, when and why."""
    failure = np.asarray(per_robot["failure"])
    when = np.asarray(per_robot["failure_time_s"])
    lines = []
    for g, m, r in zip(*np.nonzero(failure)):
        lines.append(f"robot {r} on {map_names[m]} with {gain_sets[g]} failed at "
                     f"{when[g, m, r]:.1f} s: {metrics.FAILURES[failure[g, m, r]]}")
    return lines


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

    (m,) = load_maps(args.map)
    chosen, variant = resolve_gains(args)
    start = _start_pose(args.start, m)
    cfg = sim_config(args, variant, "free")
    cycles = evaluate.n_cycles(args.seconds)
    scn = world.scenario(m, world.padded_wall_count(len(m.walls_mm)))
    runner = replay_lib.Replay(cfg, scn, chosen.gains, args.seed, start)
    on_cycle = _viewer(runner) if args.viewer else None
    began = time.perf_counter()
    result, trace = runner.run(cycles, on_cycle)
    elapsed = time.perf_counter() - began
    result = {k: np.asarray(v).tolist() for k, v in jax.device_get(result).items()}

    print(f"replay: map {m.name}, {variant} controller with {describe_gains(chosen.gains)}, "
          f"{args.seconds:g} s, seed {args.seed} (C MuJoCo, {elapsed:.1f} s wall)")
    for name in metrics.METRIC_NAMES:
        print(f"  {name:18s} {_fmt(result[name])}")
    states = ", ".join(f"{s} {t:.1f}" for s, t in zip(controller.STATE_NAMES,
                                                        result["time_in_state_s"]))
    print(f"  time in state (s)  {states}")
    if result["overflow_cycles"]:
        warnings.warn(f"{result['overflow_cycles']} cycle(s) had more walls within reach "
                      "than --contact-walls; raise it", stacklevel=1)
    if args.plot:
        title = (f"{m.name}: {variant} controller, {describe_gains(chosen.gains)}, "
                 f"{args.seconds:g} s, seed {args.seed}\nrmse {_fmt(result['rmse_mm'])} mm, "
                 f"follow {result['follow_fraction']:.2f}, "
                 f"collisions {result['collisions']}")
        plots.traversal(args.plot, m, trace.pose, trace.mode, trace.contact, title)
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


def _fmt(value) -> str:
    if value is None or (isinstance(value, float) and not np.isfinite(value)):
        return "n/a"
    return f"{value:.1f}" if isinstance(value, float) else str(value)


# --- eval -----------------------------------------------------------------------------------

def run_eval(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    loaded = load_maps(args.maps)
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
        bar.update(done - bar.n)
        bar.set_postfix_str(f"{n * done * cfg.physics.substeps / elapsed:.3g} robot-steps/s")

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
    failures = failure_lines(per_robot, [m.name for m in loaded], [describe_gains(chosen.gains)])
    for line in failures:
        sys.stderr.write(f"mjxbot eval: {line}\n")
    overflow = sum(s["overflow_cycles"] for s in summaries.values())
    if overflow:
        warnings.warn(f"{overflow} robot-cycle(s) had more walls within reach than "
                      "--contact-walls; raise it", stacklevel=1)
    if args.json:
        gains.write_json_atomic(args.json, {
            "command": provenance.command_line(), "created": provenance.now(),
            "device": provenance.device_description(),
            "software": provenance.software_versions(),
            "settings": {"robots_per_map": args.robots, "seconds": args.seconds,
                         "seed": args.seed, "starts": args.starts, "controller": variant,
                         "gains": chosen.gains._asdict(),
                         "physics": {"timestep": cfg.physics.timestep,
                                     "iterations": cfg.physics.iterations,
                                     "ls_iterations": cfg.physics.ls_iterations,
                                     "contact_walls": cfg.physics.contact_walls},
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
    names = args.check or maps.builtin_names()
    for spec in names:
        (m,) = load_maps(spec)
        x0, y0, x1, y1 = m.bounds_mm
        print(f"{m.name}: {len(m.walls_mm)} walls, {len(m.starts)} start(s), "
              f"{(x1 - x0) / 1000:.1f} m x {(y1 - y0) / 1000:.1f} m, "
              f"{len(m.free_mm)} free cells ({m.source})")
        if m.description:
            print(f"  {m.description}")
    return EXIT_OK
