"""A MobileSim comparison: maps x starts x repeats in MobileSim, the same maps, starts and
gains predicted by the MJX batch, and the two set side by side.

Each run's map is written as an ARIA ``.map`` whose first RobotHome is the run's start;
the controller is built once per gains file, with the gains compiled in through the
exported ARIA header (the path users take), or passed at run time. Repeat ``r`` seeds the
controller's ``rand()`` with ``srand(r + 1)``: repeat 0 is the report's default seed.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from collections.abc import Callable
from pathlib import Path

import jax
import numpy as np

from mjxbot import config, controllers, files, gains, maps, sim, units, world
from mjxbot.config import CONTROL_PERIOD_S
from mjxbot.errors import InputError
from mjxbot.export import aria_header
from mjxbot.maps import rosmap
from mjxbot.metrics import registry
from mjxbot.mobilesim import compare, runlog, runner, tools
from mjxbot.robot import models
from mjxbot.robot.model import RobotModel
from mjxbot.sim import evaluate


@dataclasses.dataclass(frozen=True)
class Run:
    """One MobileSim run: a map, one of its starts, one repeat."""

    map_index: int
    start_index: int
    repeat: int
    start: tuple[float, float, float]  # x mm, y mm, heading deg

    def name(self, m: maps.Map) -> str:
        return f"{m.name}-s{self.start_index}-r{self.repeat}"


@dataclasses.dataclass(frozen=True)
class Plan:
    robot: RobotModel
    maps: list[maps.Map]
    starts: list[np.ndarray]  # per map: (S, 3) x mm, y mm, heading deg
    repeats: int
    seconds: float
    chosen: gains.GainsFile
    gains_label: str  # 'seed' or the gains file's path
    runtime_gains: bool = False

    @property
    def cycles(self) -> int:
        return config.cycles(self.seconds)

    def runs(self) -> list[Run]:
        return [Run(i, k, r, tuple(float(v) for v in pose))
                for i, starts in enumerate(self.starts)
                for k, pose in enumerate(starts) for r in range(self.repeats)]


def choose_starts(m: maps.Map, n: int, seed: int, robot: RobotModel) -> np.ndarray:
    """The map's first ``n`` start poses, then poses drawn from its free space for
    ``robot`` (seeded), in whole millimetres (as ARIA's map stores them)."""
    chosen = [tuple(p) for p in m.starts[:n]]
    if len(chosen) < n:
        _, scn = world.one_map(m, robot)
        keys = jax.random.split(jax.random.key(seed), n - len(chosen))
        drawn = np.asarray(jax.vmap(lambda k: world.sample_start(scn, k, "free"))(keys))
        chosen += [(units.m_to_mm(x), units.m_to_mm(y), units.rad_to_deg(th))
                   for x, y, th in drawn]
    starts = np.array(chosen, np.float64)
    starts[:, :2] = np.rint(starts[:, :2])
    return starts


def _spec_notes(plan: Plan, run: Run) -> tuple[str, ...]:
    m = plan.maps[run.map_index]
    x, y, th = run.start
    return (f"run: {run.name(m)}", f"robot: {models.spec_of(plan.robot)}", f"map: {m.name}",
            f"map_source: {m.source}",
            f"start: {x:.0f} {y:.0f} {th:.6f}", f"start_index: {run.start_index}",
            f"repeat: {run.repeat}", f"srand: {run.repeat + 1}",
            f"controller: {plan.chosen.controller}", f"gains_label: {plan.gains_label}",
            f"cycles: {plan.cycles}")


def _reusable(log_path: Path, notes: tuple[str, ...], expected: dict[str, float]) -> bool:
    """A complete log of the same run (map, start, repeat, controller, gains, length)."""
    try:
        log = runlog.load(log_path)
    except InputError:
        return False
    wanted = dict(note.split(": ", 1) for note in notes)
    return (log.complete and all(log.header.get(k) == v for k, v in wanted.items())
            and set(log.gains) == set(expected)
            and all(np.isclose(log.gains[k], v, rtol=1e-12, atol=0.0)
                    for k, v in expected.items()))


def needed(planned: int) -> int:
    """How many of ``planned`` runs (or pairs) of a map a verdict on them needs: two
    thirds, and at least two (all of them, where fewer are planned)."""
    return min(planned, max(2, -(-2 * planned // 3)))


RESTS_ON_RULE = ("a map's verdict needs two thirds of its planned runs (pairs, where two "
                 "gain sets are compared), and at least two, to have finished")


def rests_on(plan: Plan, runs: list[Run], *scored: list[dict | None]) -> dict:
    """Per map: how many of its runs finished (with several score lists, the pairs whose
    runs all finished), of how many planned, how many a verdict `needed`, and whether
    that is enough."""
    out = {}
    for i, m in enumerate(plan.maps):
        mine = [k for k, run in enumerate(runs) if run.map_index == i]
        done = sum(all(s[k] is not None for s in scored) for k in mine)
        out[m.name] = {"runs": done, "planned": len(mine), "needed": needed(len(mine)),
                       "enough": done >= needed(len(mine))}
    return out


def _prepare(plan: Plan, toolchain: tools.Toolchain, logs: Path, reuse: bool):
    """The controller built, each run's map written and its spec made; complete logs of
    the same runs (the same map, start, repeat, robot, controller, gains, length and
    simulator) marked done (with ``reuse``). Returns (specs, statuses, to do, reused)."""
    logs.mkdir(parents=True, exist_ok=True)
    ctl = controllers.get(plan.chosen.controller)
    header = None
    # A controller without a header of its own (a user's) takes a gains file at run time.
    at_run_time = plan.runtime_gains or (plan.chosen.record and not ctl.writes_header)
    if plan.chosen.record and not at_run_time:
        header = logs / f"tuned_{ctl.name}.h"
        files.write_atomic(header, aria_header.aria_header(plan.chosen, plan.gains_label)
                           .encode())
    controller = tools.build_controller(toolchain, logs / "build", ctl.twin(), header)
    expected = {k: float(v) for k, v in plan.chosen.gains.items()}
    runtime = expected if at_run_time else None
    specs, statuses, todo = [], [], []
    reused = 0
    for run in plan.runs():
        m = plan.maps[run.map_index]
        map_file = logs / f"{m.name}-s{run.start_index}.map"
        starts = np.array([run.start])
        text = maps.aria_map_text(rosmap.as_aria_map(m), starts).encode()
        files.write_atomic(map_file, text)
        notes = (*_spec_notes(plan, run),
                 f"map_digest: {hashlib.sha256(text).hexdigest()[:16]}",
                 f"simulator: {toolchain.simulator} {toolchain.mobilesim}")
        log = logs / f"{run.name(m)}.log"
        spec = runner.RunSpec(
            name=run.name(m), map_file=map_file, log=log, cycles=plan.cycles,
            command=runner.controller_command(controller, log, plan.cycles,
                                              srand=run.repeat + 1, gains=runtime,
                                              notes=notes),
            robot=plan.robot.name, robot_file=runner.model_file(plan.robot))
        specs.append(spec)
        if reuse and _reusable(spec.log, notes, expected):
            statuses.append(runner.RunStatus(spec, cycles=plan.cycles, done=True))
            reused += 1
        else:
            statuses.append(None)
            todo.append(len(specs) - 1)
    return specs, statuses, todo, reused


def run_plans(plans: list[Plan], toolchain: tools.Toolchain, logs: list[Path], reuse: bool,
              progress: Callable[[float, float], None] | None = None
              ) -> list[tuple[list[Run], list[runner.RunStatus], int]]:
    """Runs in MobileSim every run of every plan not already logged (with ``reuse``), all
    at once; plan ``k`` logs into ``logs[k]``.

    Returns per plan its runs, their statuses and how many were reused. A run that fails
    is retried once (`runner.run_all`). Ctrl-C stops the runs in flight
    (KeyboardInterrupt is re-raised); complete logs stay for a later ``reuse``.
    """
    prepared = [_prepare(plan, toolchain, folder, reuse) for plan, folder in zip(plans, logs)]
    todo = [(k, i) for k, (_, _, to_do, _) in enumerate(prepared) for i in to_do]
    if todo:
        seconds = [plan.cycles * CONTROL_PERIOD_S for plan in plans]
        base = sum(reused * s for (_, _, _, reused), s in zip(prepared, seconds))
        total = sum(len(specs) * s for (specs, _, _, _), s in zip(prepared, seconds))
        done = runner.run_all(toolchain, [prepared[k][0][i] for k, i in todo],
                              None if progress is None else
                              (lambda robot_s: progress(base + robot_s, total)))
        for (k, i), status in zip(todo, done):
            prepared[k][1][i] = status
    return [(plan.runs(), statuses, reused)
            for plan, (_, statuses, _, reused) in zip(plans, prepared)]


def run_mobilesim(plan: Plan, toolchain: tools.Toolchain, logs: Path, reuse: bool,
                  progress: Callable[[float, float], None] | None = None
                  ) -> tuple[list[Run], list[runner.RunStatus], int]:
    """Runs in MobileSim every run of the plan not already logged (with ``reuse``).

    Returns the runs, their statuses and how many were reused. Ctrl-C stops the runs in
    flight (KeyboardInterrupt is re-raised); complete logs stay for a later ``reuse``.
    """
    return run_plans([plan], toolchain, [logs], reuse, progress)[0]


def score_runs(plan: Plan, runs: list[Run], statuses: list[runner.RunStatus]
               ) -> list[dict | None]:
    """mjxbot's metrics of each complete MobileSim log (None for runs that failed)."""
    scores = []
    for run, status in zip(runs, statuses):
        if status.error is not None:
            scores.append(None)
            continue
        log = runlog.load(status.spec.log)
        scores.append(runlog.score(log, plan.maps[run.map_index], plan.robot))
    return scores


def predict(plan: Plan, cfg: sim.SimConfig, robots_per_start: int, seed: int,
            progress=None, engine: str = "auto") -> dict:
    """The batch on the plan's maps, gains and starts, run by ``engine``:
    ``robots_per_start`` robots at each start (their random draws differ). Per-robot
    metrics, axes (map, robot)."""
    out = predict_gain_sets(plan, [plan.chosen.gains], cfg, robots_per_start, seed,
                            progress, engine)
    return {k: v[0] for k, v in out.items()}


def predict_gain_sets(plan: Plan, gain_list: list, cfg: sim.SimConfig,
                      robots_per_start: int, seed: int, progress=None,
                      engine: str = "auto") -> dict:
    """`predict` for several gain sets in one batch, on the same robots (starts, seeds
    and draws); axes (gain set, map, robot)."""
    n_starts = max(len(s) for s in plan.starts)
    robots = n_starts * robots_per_start
    poses = np.zeros((len(plan.maps), robots, 3), np.float32)
    for i, starts in enumerate(plan.starts):
        pick = starts[np.arange(robots) % len(starts)]
        poses[i] = np.stack([units.mm_to_m(pick[:, 0]), units.mm_to_m(pick[:, 1]),
                             units.deg_to_rad(pick[:, 2])], axis=1)
    # Robot j at a start seeds rand() as repeat j does in MobileSim: srand(j + 1).
    srands = np.arange(robots) // n_starts + 1
    evaluator = evaluate.Evaluator(plan.maps, cfg, robots, engine)
    return evaluator.run(evaluate.gain_sets_of(list(gain_list)), plan.seconds, seed,
                         progress, starts=poses, srands=srands)


def paired_ratios(plan: Plan, runs: list[Run], baseline_scores: list[dict | None],
                  chosen_scores: list[dict | None], predicted: dict | None,
                  labels: tuple[str, str] = ("baseline", "chosen"),
                  fallbacks: dict[str, float] | None = None) -> dict:
    """Per map: the chosen gains' MobileSim runs over the baseline gains' runs from the
    same starts and repeats (paired; `mjxbot.stats.pair_summary` with t intervals, the
    stuck rates partly pooled over every map's runs), and, with ``predicted`` (axes (2, map,
    robot): baseline, chosen), mjxbot's ratios over its paired robots (bootstrap
    intervals). Where no MobileSim run got stuck, a stuck run's values are taken from
    ``fallbacks``, else from ``predicted``'s stuck robots (`mjxbot.stats.stand_ins`)."""
    from mjxbot import stats

    paired = [(run.map_index, a, b) for run, a, b in zip(runs, baseline_scores, chosen_scores)
              if a is not None and b is not None]
    keys = ([k for k in paired[0][1] if k in registry.PAIRED or k in ("stuck", "failure")]
            if paired else [])

    def stacked(pairs: list) -> dict:
        return {k: np.stack([np.stack([np.asarray(a[k]) for _, a, _ in pairs]),
                             np.stack([np.asarray(b[k]) for _, _, b in pairs])])
                for k in keys}

    everything = stacked(paired) if paired else None
    if fallbacks is None and predicted is not None:
        fallbacks = stats.stand_ins(predicted)
    out = {}
    for i, m in enumerate(plan.maps):
        pairs = [p for p in paired if p[0] == i]
        entry: dict = {"runs": len(pairs)}
        if pairs:
            entry["mobilesim"] = stats.pair_summary(stacked(pairs), labels, few=True,
                                                    everything=everything,
                                                    fallbacks=fallbacks)
        if predicted is not None:
            entry["mjxbot"] = stats.pair_summary({k: v[:, i] for k, v in predicted.items()},
                                                 labels, everything=predicted)
            entry["robots"] = int(np.shape(predicted["failure"])[2])
        out[m.name] = entry
    return out


def report(plan: Plan, runs: list[Run], scores: list[dict | None], predicted: dict
           ) -> dict:
    """Per map: MobileSim's runs and mjxbot's robots, compared metric by metric, where
    enough runs finished (`rests_on`; else no rows)."""
    per_map = {}
    basis = rests_on(plan, runs, scores)
    for i, m in enumerate(plan.maps):
        done = [s for run, s in zip(runs, scores) if run.map_index == i and s is not None]
        robots = {k: v[i] for k, v in predicted.items()}
        enough = basis[m.name]["enough"] and done
        rows = compare.compare(compare.stack_runs(done), robots) if enough else []
        per_map[m.name] = {**basis[m.name], "robots": int(np.size(robots["failure"])),
                           "failed_robots": int(np.count_nonzero(robots["failure"])),
                           "rows": rows}
    return per_map


def per_run_json(plan: Plan, runs, statuses, scores) -> list[dict]:
    out = []
    for run, status, score in zip(runs, statuses, scores):
        out.append({
            "name": run.name(plan.maps[run.map_index]), "map": plan.maps[run.map_index].name,
            "start_index": run.start_index, "start": list(run.start), "repeat": run.repeat,
            "log": str(status.spec.log), "cycles": status.cycles, "error": status.error,
            "attempts": status.attempts, "failed_attempts": status.failures,
            "last_lines": status.tail if status.error is not None else [],
            "metrics": None if score is None else json.loads(json.dumps(
                {k: np.asarray(v).tolist() for k, v in score.items()}))})
    return out


def logged_paths(plan: Plan, runs: list[Run], statuses: list[runner.RunStatus]
                 ) -> list[list[tuple[np.ndarray, np.ndarray]]]:
    """Per map: (true pose (T, 3) in m and rad, FSM state per cycle) of each logged run."""
    out: list[list] = [[] for _ in plan.maps]
    for run, status in zip(runs, statuses):
        if status.error is not None:
            continue
        record, qpos, _ = runlog.records(runlog.load(status.spec.log))
        out[run.map_index].append((qpos, record.mode))
    return out


def replayed_paths(plan: Plan, cfg: sim.SimConfig, seed: int
                   ) -> list[list[tuple[np.ndarray, np.ndarray]]]:
    """Per map: one C MuJoCo replay from each start, as (pose, FSM state per cycle)."""
    from mjxbot.sim import replay

    out = []
    for i, m in enumerate(plan.maps):
        paths = []
        for k, (x, y, th) in enumerate(plan.starts[i]):
            start = np.array([units.mm_to_m(x), units.mm_to_m(y), units.deg_to_rad(th)],
                             np.float32)
            runner_ = replay.Replay(cfg, m, plan.chosen.gains, seed, start, i, k)
            _, trace = runner_.run(plan.cycles)
            paths.append((trace.pose, trace.mode))
        out.append(paths)
    return out

