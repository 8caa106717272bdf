"""The tuning loop: one batched rollout per generation, a checkpoint after each, and the
final comparison of the tuned gains with the seed's on fresh seeds and long episodes.

Every generation evaluates the optimiser's candidates, its current estimate and the
reference (the controller's default parameters: for the seed controller, the seed gains)
on the same fresh seeds (start poses, rand() seeds, sonar noise), so candidates are
compared fairly and the reference gives the error scale and the coverage reference. The
final comparison sets the tuned parameters beside the report's controller with the seed
gains, on the same seeds. For ES and CMA-ES the tuned parameters are the mean, in the
search space, of the estimates over the last third of the generations (Polyak-Ruppert
averaging): each generation's fitness is noisy, so the last estimate alone carries the
last few steps' noise. Seeds depend only on the
run's seed and the generation number, so a resumed run continues exactly as an
uninterrupted one would. The final comparison is checkpointed chunk by chunk too (each
chunk's per-robot metrics in a file beside the checkpoint, `ComparisonProgress`), so a
run killed during it resumes with the chunks done and the decisions taken, and ends
with the comparison it would have made. With ``grid_offsets`` > 1 every map is tuned on
as it is and shifted within MobileSim's 20 mm grid, so that the gains cannot fit one
map's cells.
"""

from __future__ import annotations

import enum
import hashlib
import io
import json
import math
import time
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path
from typing import NamedTuple

import jax
import numpy as np
from mjxbot.tuning import objective as scoring
from mjxbot.tuning import optimizers, space
from mjxbot.tuning.settings import TuneSettings

from mjxbot import config, controllers, files, gains, metrics, provenance, sim, stats
from mjxbot.config import CONTROL_PERIOD_MS
from mjxbot.controllers import SEED_GAINS
from mjxbot.errors import InputError, SettingError, clip
from mjxbot.maps import Map, shifted
from mjxbot.maps.raster import RES_M
from mjxbot.robot import models
from mjxbot.sim import evaluate

CHECKPOINT_SCHEMA = "mjxbot-tune-checkpoint"
CHECKPOINT_VERSION = 2


class Interrupted(Exception):
    """The run was stopped; every finished generation is in the checkpoint."""

    def __init__(self, checkpoint: Path, completed: int):
        super().__init__(f"interrupted after {completed} generation(s)")
        self.checkpoint, self.completed = checkpoint, completed


def generation_seed(seed: int, generation: int) -> int:
    return int(np.random.SeedSequence([seed, 1, generation]).generate_state(1)[0] >> 1)


def evaluation_seed(seed: int, chunk: int = 0) -> int:
    """Seeds of the final comparison's chunks, from a stream the generations never use."""
    entropy = [seed, 2] if chunk == 0 else [seed, 2, chunk]
    return int(np.random.SeedSequence(entropy).generate_state(1)[0] >> 1)


def _rng(seed: int, generation: int) -> np.random.Generator:
    return np.random.default_rng([seed, 0, generation])


def grid_variants(maps: list[Map], offsets: int, seed: int) -> list[Map]:
    """Each map as it is, then shifted ``offsets - 1`` times by a random fraction of a
    20 mm cell in x and y (drawn from ``seed``)."""
    rng = np.random.default_rng([seed, 5])
    shifts = [(0.0, 0.0)] + [tuple(rng.uniform(0.0, 1000.0 * RES_M, 2))
                             for _ in range(offsets - 1)]
    return [m if (dx, dy) == (0.0, 0.0) else shifted(m, dx, dy)
            for m in maps for dx, dy in shifts]


# The fields of a generation's record that a resumed run reads (its answer, the
# comparison's fresh seeds, the learning curve).
_RECORD_NUMBERS = ("best", "median", "estimate", "reference", "estimate_follow_fraction",
                   "reference_follow_fraction")


def read_checkpoint(path: Path) -> dict:
    """A checkpoint's content, checked as far as a resumed run reads it; any problem is a
    one-line `InputError` naming the file."""
    data = files.read_json(path, "checkpoint", missing="no such checkpoint")
    if not isinstance(data, dict) or data.get("schema") != CHECKPOINT_SCHEMA:
        raise InputError(f"not an mjxbot tuning checkpoint (schema must be "
                         f"\"{CHECKPOINT_SCHEMA}\")", path)
    version = data.get("schema_version")
    if isinstance(version, bool) or version != CHECKPOINT_VERSION:
        raise InputError(f"unsupported checkpoint schema_version {clip(repr(version))} (this "
                         f"mjxbot writes {CHECKPOINT_VERSION})", path)
    for key in ("settings", "completed", "state", "history", "outputs"):
        if key not in data:
            raise InputError(f"damaged checkpoint: no '{key}'", path)
    try:
        settings = TuneSettings.from_json(data["settings"])
        settings.validate()
    except InputError as err:  # a SettingError names the setting
        field = getattr(err, "field", None)
        raise InputError(f"damaged checkpoint: settings{'.' + field if field else ''}: "
                         f"{err}", path) from None
    problem = _damage(data, settings)
    if problem:
        raise InputError(f"damaged checkpoint: {problem}", path)
    return data


def _damage(data: dict, settings: TuneSettings) -> str | None:
    """What is wrong with a checkpoint's record of the run beside its settings."""
    completed, history = data["completed"], data["history"]
    if not _whole(completed) or not 0 <= completed <= settings.generations:
        return (f"'completed' must be a whole number of generations, 0 to "
                f"{settings.generations}, got {clip(repr(completed))}")
    if not isinstance(history, list) or len(history) < completed:
        return f"'history' must list the {completed} finished generation(s)"
    ctl = controllers.get(settings.controller)
    for k, record in enumerate(history[:completed]):
        if not isinstance(record, dict):
            return f"history[{k}] must be an object"
        numbers = [record.get(name) for name in _RECORD_NUMBERS]
        if (record.get("generation") != k or not _whole(record.get("generation"))
                or not _whole(record.get("seed"))
                or not all(_real(v, finite=False) for v in numbers)):
            return (f"history[{k}] must hold its generation ({k}), seed and "
                    f"{', '.join(_RECORD_NUMBERS)}")
        estimate = record.get("estimate_gains")
        if not isinstance(estimate, dict) or set(estimate) != set(ctl.names) or not all(
                _real(v) for v in estimate.values()):
            return (f"history[{k}].estimate_gains must give the {ctl.name} controller's "
                    f"{', '.join(ctl.names)} as finite numbers")
    outputs = data["outputs"]
    if not isinstance(outputs, dict) or not all(
            isinstance(outputs.get(k), str) and outputs[k] for k in ("out", "plot")):
        return "'outputs' must name the files the run writes ('out', 'plot')"
    commands = data.get("commands", ["mjxbot tune"])
    if not isinstance(commands, list) or not commands or not all(
            isinstance(c, str) for c in commands):
        return "'commands' must list the run's command lines"
    if not _landscape_ok(data.get("landscape")):
        return "'landscape' must be null or the grid's p, d and objective"
    optimizer = make_optimizer(settings, space.Space(ctl))
    try:
        state = optimizer.load(data["state"])
    except (TypeError, ValueError, OverflowError) as err:
        return f"'state': {clip(str(err), 80)}"
    leaves = [np.asarray(leaf) for leaf in jax.tree.leaves(state)]
    if not all(np.isfinite(leaf).all() for leaf in leaves if leaf.dtype.kind == "f"):
        return "'state' holds numbers that are not finite"
    if not np.all((optimizer.estimate(state) >= 0.0) & (optimizer.estimate(state) <= 1.0)):
        return "'state': the optimiser's estimate lies outside the search space"
    return None


def _whole(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _real(value, finite: bool = True) -> bool:
    """A number (not a bool) that a float holds; ``finite``: and finite."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        return False
    try:
        return math.isfinite(value) or not finite
    except OverflowError:  # an integer of hundreds of digits
        return False


def _landscape_ok(landscape) -> bool:
    if landscape is None:
        return True
    if not isinstance(landscape, dict):
        return False
    try:
        p, d, objective = (np.asarray(landscape[k], np.float64) for k in ("p", "d",
                                                                          "objective"))
    except (KeyError, TypeError, ValueError, OverflowError):
        return False
    return p.ndim == 1 and d.ndim == 1 and objective.shape == (len(p), len(d))


def make_optimizer(settings: TuneSettings, searched: space.Space):
    """The settings' optimiser over the controller's searched parameters."""
    axes = (0, 0)
    if settings.optimizer == "grid":
        if not {"p", "d"} <= set(searched.names):
            raise SettingError("optimizer", f"the grid searches P x D, which the "
                                            f"{settings.controller} controller does not tune")
        axes = (searched.index("p"), searched.index("d"))
    return optimizers.make(settings.optimizer, settings.population, searched.dim, axes)


# The answer of an optimiser that `averages`: the last third of the generations.
AVERAGED_SHARE = 3


class Lineup(NamedTuple):
    """A generation's gain sets in batch order: the optimiser's population, then its
    estimate, then the reference (the controller's defaults), on the same seeds."""

    size: int  # the population's

    @property
    def population(self) -> slice:
        return slice(0, self.size)

    @property
    def estimate(self) -> int:
        return self.size

    @property
    def reference(self) -> int:
        return self.size + 1


class Compared(enum.IntEnum):
    """The final comparison's gain sets in batch order: the reference first."""

    seed_gains = 0  # the report's controller with the seed gains
    tuned = 1


class Sizing(NamedTuple):
    """How the final comparison was sized: its chunks' seeds, the objective ratio's
    interval over them, what stopped it (``target`` or ``time``), when it began
    (`time.perf_counter`), and the seconds its runs took and compiled."""

    seeds: list[int]
    interval: stats.Interval
    stopped_by: str
    began: float
    run_s: float
    compile_s: float


def judged(ratio: stats.Interval, target: float) -> tuple[bool, str]:
    """Whether the objective ratio (tuned over seed gains) settles the comparison, and a
    line saying so: its interval within ``target`` of it, or wholly on one side of 1."""
    width = ratio.half_width()
    if width is not None and width <= target:
        return True, f"conclusive: the interval is within +-{100 * target:g} %"
    if ratio.high is not None and ratio.high < 1.0:
        return True, "conclusive: the tuned gains are better (the interval lies below 1)"
    if ratio.low is not None and ratio.low > 1.0:
        return True, "conclusive: the tuned gains are worse (the interval lies above 1)"
    return False, ("not conclusive: the interval holds 1 and is wider than "
                   f"+-{100 * target:g} %, too few robots for the difference; for more, "
                   "raise `eval_time` or resume with it")


class TuneResult(NamedTuple):
    """What a finished run found."""

    tuned: dict[str, float]
    history: list[dict]
    landscape: dict | None  # the objective over P x D, if the optimiser shows one


class ComparisonProgress:
    """The final comparison's chunks done so far, for the checkpoint: per chunk its seed,
    timings, the decision taken after it (``stopped_by``) and a file beside the
    checkpoint with its per-robot metrics (NumPy ``.npz``, with its SHA-256), all under
    the settings and tuned gains they were made with (``made_with``)."""

    def __init__(self, checkpoint: Path, record: dict | None = None):
        self.checkpoint = Path(checkpoint)
        self.record = record if isinstance(record, dict) else None

    def chunk_path(self, index: int) -> Path:
        return self.checkpoint.with_name(f"{self.checkpoint.stem}.chunk{index}.npz")

    def resume(self, made_with: dict) -> list[tuple[dict, dict]]:
        """The chunks saved for ``made_with`` (JSON-comparable), as (per-robot metrics,
        entry), up to the first one whose file is missing or damaged; a record made with
        anything else is dropped and its files removed."""
        made_with = json.loads(json.dumps(made_with))
        record = self.record
        chunks = record.get("chunks") if record else None
        entries = chunks if isinstance(chunks, list) else []
        entries = entries[: next((k for k, e in enumerate(entries) if not _entry_ok(e)),
                                 len(entries))]
        if record is None or record.get("made_with") != made_with:
            for entry in entries:
                self._path_of(entry).unlink(missing_ok=True)
            self.record = {"made_with": made_with, "chunks": []}
            return []
        saved = []
        for entry in entries:
            chunk = self._load(entry)
            if chunk is None:
                break
            saved.append((chunk, entry))
        record["chunks"] = [entry for _, entry in saved]
        return saved

    def add(self, chunk: dict, entry: dict) -> None:
        """Writes a finished chunk's file and enters it (the checkpoint, saved next,
        names it)."""
        index = len(self.record["chunks"])
        buffer = io.BytesIO()
        np.savez(buffer, **chunk)
        data = buffer.getvalue()
        path = self.chunk_path(index)
        files.write_atomic(path, data)
        self.record["chunks"].append({**entry, "file": path.name,
                                      "sha256": hashlib.sha256(data).hexdigest()})

    def _path_of(self, entry: dict) -> Path:
        return self.checkpoint.with_name(Path(str(entry.get("file", ""))).name)

    def _load(self, entry: dict) -> dict | None:
        """A saved chunk's metrics, or None where its file is missing or not the one
        written (it is then run again, on the same seed)."""
        try:
            data = self._path_of(entry).read_bytes()
            if hashlib.sha256(data).hexdigest() != entry["sha256"]:
                return None
            with np.load(io.BytesIO(data), allow_pickle=False) as npz:
                return {k: npz[k] for k in npz.files}
        except (OSError, KeyError, TypeError, ValueError):
            return None


def _entry_ok(entry) -> bool:
    """Whether a checkpoint's chunk entry has the fields `ComparisonProgress` writes."""
    def number(v) -> bool:
        return isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v)

    return (isinstance(entry, dict) and isinstance(entry.get("seed"), int)
            and all(number(entry.get(k)) for k in ("run_s", "compile_s", "elapsed_s"))
            and entry.get("stopped_by") in (None, "target", "time")
            and isinstance(entry.get("file"), str) and isinstance(entry.get("sha256"), str))


def verify_asked(data: dict, checkpoint: Path) -> dict | None:
    """The check in MobileSim a checkpoint's run was asked for (its ``verify``), checked:
    None where none was asked; a damaged one is a one-line `InputError`."""
    asked = data.get("verify")
    if asked is None:
        return None
    fields = {"seconds": (int, float), "starts": int, "repeats": int, "logs": str}
    if (not isinstance(asked, dict)
            or not all(isinstance(asked.get(k), t) and not isinstance(asked.get(k), bool)
                       for k, t in fields.items())
            or not (np.isfinite(asked["seconds"]) and asked["seconds"] > 0
                    and asked["starts"] > 0 and asked["repeats"] > 0)
            or not all(isinstance(asked.get(k), (str, type(None)))
                       for k in ("aria", "mobilesim"))):
        raise InputError("damaged checkpoint: 'verify' must hold seconds, starts, repeats "
                         "and logs (and aria, mobilesim)", checkpoint)
    return asked


class Tuner:
    """A tuning run; `run` continues it from wherever its checkpoint left off.

    ``command`` is the command line that started the run and ``outputs`` the files it
    writes (``out``, ``plot``); both are kept in the checkpoint, so a resumed run writes
    the same files and records its original command.
    """

    def __init__(self, settings: TuneSettings, maps: list[Map], checkpoint: Path,
                 command: str, outputs: dict[str, str], engine: str = "auto"):
        settings.validate()
        self.settings, self.maps, self.checkpoint = settings, maps, Path(checkpoint)
        self.tune_maps = grid_variants(maps, settings.grid_offsets, settings.seed)
        self.controller = controllers.get(settings.controller)
        self.space = space.Space(self.controller)
        self.optimizer = make_optimizer(settings, self.space)
        self.reference = self.controller.defaults()
        self.robot = models.get(settings.robot)
        self.cfg = sim.SimConfig(physics=settings.physics, controller=settings.controller,
                                 robot=self.robot, start_mode="free")
        self.engine = engine
        self.evaluator = evaluate.Evaluator(self.tune_maps, self.cfg, settings.robots, engine)
        self.state = self.optimizer.init(self.space.encode(settings.start_values))
        self.history: list[dict] = []
        self.landscape: dict | None = None
        self.outputs = dict(outputs)
        self.commands = [command]  # the run's command, then each resume's
        self.verify: dict | None = None  # the check in MobileSim the run was asked for
        self.progress = ComparisonProgress(self.checkpoint)
        self._comparison: tuple[evaluate.Evaluator, evaluate.Evaluator | None] | None = None
        self._warming: Future | None = None

    @classmethod
    def resumed(cls, data: dict, settings: TuneSettings, maps: list[Map], checkpoint: Path,
                command: str, engine: str = "auto") -> Tuner:
        """The run saved in a checkpoint (``data`` from `read_checkpoint`), continued."""
        tuner = cls(settings, maps, checkpoint, data.get("commands", [command])[0],
                    data["outputs"], engine)
        tuner.state = tuner.optimizer.load(data["state"])
        tuner.history = list(data["history"])[: int(data["completed"])]
        tuner.landscape = data.get("landscape")
        tuner.commands = [*data.get("commands", []), command]
        tuner.verify = verify_asked(data, checkpoint)
        tuner.progress = ComparisonProgress(checkpoint, data.get("comparison"))
        return tuner

    def save(self) -> None:
        files.write_json_atomic(self.checkpoint, {
            "schema": CHECKPOINT_SCHEMA, "schema_version": CHECKPOINT_VERSION,
            "settings": self.settings.to_json(), "completed": len(self.history),
            "state": self.optimizer.dump(self.state), "history": self.history,
            "landscape": self.landscape, "outputs": self.outputs,
            "commands": self.commands, "verify": self.verify,
            "comparison": self.progress.record})

    # --- generations -------------------------------------------------------------------

    def generation(self, index: int) -> dict:
        """Evaluates one generation and updates the optimiser; returns its record."""
        began = time.perf_counter()
        asked = self.state
        population = self.optimizer.ask(_rng(self.settings.seed, index), asked)
        estimate = self.optimizer.estimate(asked)
        at = Lineup(len(population))
        candidates = self.space.decode(np.concatenate([population, estimate[None]]),
                                       self.settings.start_values)
        gain_sets = {name: np.append(v, self.reference[name])  # in `Lineup` order
                     for name, v in candidates.items()}
        seed = generation_seed(self.settings.seed, index)
        seconds = self.settings.episode_seconds(index)
        per_robot = self.evaluator.run(gain_sets, seconds, seed)
        reference_follow = float(np.mean(per_robot["follow_fraction"][at.reference]))
        scores = scoring.score(per_robot, at.reference, self.settings.objective,
                               self.settings.weights, self.settings.relative_error)
        fitness = scores["objective"][at.population]
        if self.landscape is None:
            shown = self.optimizer.landscape(asked, population, fitness)
            if shown is not None:
                self.landscape = {"p": self.space.physical(shown["p"], "p").tolist(),
                                  "d": self.space.physical(shown["d"], "d").tolist(),
                                  "objective": shown["objective"].tolist()}
        self.state = self.optimizer.tell(population, fitness, asked)
        best = int(np.argmin(fitness))
        valid = fitness < scoring.WORST
        cycles = config.cycles(seconds)
        robot_cycles = (len(population) + 2) * self.evaluator.n_robots * len(
            self.tune_maps) * cycles
        return {
            "generation": index, "seed": seed, "seconds": seconds,
            "best": float(fitness[best]),
            "mean": float(fitness[valid].mean()) if valid.any() else scoring.WORST,
            "median": float(np.median(fitness)),
            "failed_candidates": int((~valid).sum()),
            "estimate": float(scores["objective"][at.estimate]),
            "reference": float(scores["objective"][at.reference]),
            # Its wall-follow error alone (relative: 100 per error metric, by definition).
            "reference_error": float(scores["error"][at.reference]),
            "best_rmse_mm": float(scores["rmse_mm"][best]),
            "best_follow_fraction": float(scores["follow_fraction"][best]),
            "estimate_follow_fraction": float(scores["follow_fraction"][at.estimate]),
            "reference_follow_fraction": reference_follow,
            "collisions": int(scores["collisions"][at.population].sum()),
            "stuck_robots": int(scores["stuck_robots"][at.population].sum()),
            "estimate_gains": space.as_list(candidates)[at.estimate],
            "robot_cycles_per_s": robot_cycles / self.evaluator.run_s,
            "compile_s": self.evaluator.compile_s,
            "wall_s": time.perf_counter() - began,
        }

    def run(self, progress: Callable[[dict], None] | None = None) -> TuneResult:
        """Runs the generations still to do, checkpointing after each.

        Meanwhile a thread compiles the final comparison's programs (its batch has
        another shape), so that the comparison starts at once. On a 2-core CPU the two
        compilations share the cores and the first generation takes longer: the default
        tune measured 116 s against 119 s without the thread."""
        saved = len(self.history)
        if self._warming is None and saved < self.settings.generations:
            pool = ThreadPoolExecutor(1, thread_name_prefix="compile-comparison")
            self._warming = pool.submit(self._warm_comparison)
            pool.shutdown(wait=False)  # its one task done, the thread ends
        try:
            while len(self.history) < self.settings.generations:
                record = self.generation(len(self.history))
                self.history.append(record)
                self.save()
                saved = len(self.history)
                if progress is not None:
                    progress(record)
        except KeyboardInterrupt:  # wherever it lands, the checkpoint holds `saved`
            raise Interrupted(self.checkpoint, saved) from None
        return TuneResult(self.tuned_gains(), self.history, self.landscape)

    def averaged_generations(self) -> list[int]:
        """The generations whose estimates (at their start) the answer averages, with
        the final estimate: the last third, for an optimiser that `averages`."""
        if not self.optimizer.averages:
            return []
        count = -(-len(self.history) // AVERAGED_SHARE)
        return [r["generation"] for r in self.history[len(self.history) - count + 1:]]

    def tuned_gains(self) -> dict[str, float]:
        """The answer: the final estimate, or its mean with the last generations' (in
        the search space; `averaged_generations`)."""
        averaged = self.averaged_generations()
        points = [self.space.encode(r["estimate_gains"]) for r in self.history
                  if r["generation"] in averaged]
        points.append(self.optimizer.estimate(self.state))
        return self._gains_at(np.mean(points, axis=0))

    def _gains_at(self, x: np.ndarray) -> dict[str, float]:
        """The controller's parameters at one point (dim,) of the search space."""
        return space.as_list(self.space.decode(x[None], self.settings.start_values))[0]

    # --- the final comparison ----------------------------------------------------------

    def _comparison_evaluators(self) -> tuple[evaluate.Evaluator, evaluate.Evaluator | None]:
        """The tuned controller's evaluator for the final comparison and, for a controller
        other than the seed's, the seed controller's (None for the seed's: both gain sets
        then share one batch)."""
        if self._comparison is None:
            s = self.settings
            evaluator = evaluate.Evaluator(self.maps, self.cfg, s.eval_robots, self.engine)
            baseline = None if s.controller == "seed" else evaluate.Evaluator(
                self.maps, self.cfg._replace(controller="seed"), s.eval_robots, self.engine)
            self._comparison = (evaluator, baseline)
        return self._comparison

    def _warm_comparison(self) -> None:
        """Compiles the final comparison's programs by running one cycle of them."""
        evaluator, baseline = self._comparison_evaluators()
        if baseline is None:
            evaluator.run(evaluate.gain_sets_of([SEED_GAINS, self.reference]),
                          config.CONTROL_PERIOD_S, 0)
        else:
            baseline.run(evaluate.gain_sets_of([SEED_GAINS]), config.CONTROL_PERIOD_S, 0)
            evaluator.run(evaluate.gain_sets_of([self.reference]), config.CONTROL_PERIOD_S, 0)

    def compare(self, tuned: dict[str, float],
                progress: Callable[[int, int, float], None] | None = None,
                chunk_done: Callable[[dict], None] | None = None) -> dict:
        """The report's controller with the seed gains and the tuned parameters on fresh
        seeds (the same for both), ``eval_seconds`` per robot, on the maps as they are,
        sized by the interval (`_sized_chunks`); the record the gains file keeps."""
        if self._warming is not None:
            self._warming.result()  # its errors are the comparison's
        per_robot, sizing = self._sized_chunks(tuned, progress, chunk_done)
        return self._record(per_robot, sizing)

    def _chunk(self, tuned: dict[str, float], seed: int,
               progress: Callable[[int, int, float], None] | None
               ) -> tuple[dict, float, float]:
        """One chunk of the final comparison on ``seed``: per-robot metrics with axes
        (`Compared`, map, robot), and the seconds it ran and compiled."""
        s = self.settings
        evaluator, baseline = self._comparison_evaluators()
        if baseline is None:
            out = evaluator.run(evaluate.gain_sets_of([SEED_GAINS, tuned]), s.eval_seconds,
                                seed, progress)
            return out, evaluator.run_s, evaluator.compile_s
        # In `Compared` order: the seed gains on the seed controller first.
        runs = [baseline.run(evaluate.gain_sets_of([SEED_GAINS]), s.eval_seconds, seed),
                evaluator.run(evaluate.gain_sets_of([tuned]), s.eval_seconds, seed, progress)]
        out = {k: np.concatenate([r[k] for r in runs]) for k in runs[0]}
        return (out, baseline.run_s + evaluator.run_s,
                baseline.compile_s + evaluator.compile_s)

    def _sized_chunks(self, tuned: dict[str, float],
                      progress: Callable[[int, int, float], None] | None,
                      chunk_done: Callable[[dict], None] | None) -> tuple[dict, Sizing]:
        """Chunks of ``eval_robots`` robots per map (each on its own fresh seeds, the same
        for both gain sets) until the 95 % interval of the objective's ratio (tuned over
        seed gains) is within ``eval_target`` of the ratio, or until another chunk would
        end past ``eval_time`` of wall time (the first chunk always runs). Each chunk is
        checkpointed with the decision taken after it; the chunks a checkpoint holds for
        the same tuned gains and comparison settings are taken from it, not run again.
        ``chunk_done(status)`` is called after each chunk (``status['saved']``: taken from
        the checkpoint)."""
        s = self.settings
        used = {record["seed"] for record in self.history}
        evaluator, _ = self._comparison_evaluators()
        saved = self.progress.resume({
            "tuned": tuned, "maps": [m.name for m in self.maps], "engine":
            evaluator.engine_name, **{k: getattr(s, k) for k in (
                "eval_robots", "eval_seconds", "eval_target", "eval_time")}})
        chunks = [chunk for chunk, _ in saved]
        seeds = [entry["seed"] for _, entry in saved]
        run_s = sum(entry["run_s"] for _, entry in saved)
        compile_s = sum(entry["compile_s"] for _, entry in saved)
        began = time.perf_counter() - (saved[-1][1]["elapsed_s"] if saved else 0.0)
        for k, (_, entry) in enumerate(saved):
            status = self._chunk_status(chunks[: k + 1], entry["elapsed_s"],
                                        entry["stopped_by"])
            if chunk_done is not None:
                chunk_done(status | {"saved": True})
            if entry["stopped_by"]:
                return status["per_robot"], Sizing(seeds, status["objective_ratio"],
                                                   entry["stopped_by"], began, run_s,
                                                   compile_s)
        while True:
            seed = evaluation_seed(s.seed, len(chunks))
            assert seed not in used, "evaluation seeds must be fresh"
            chunk_began = time.perf_counter()
            chunk, chunk_run_s, chunk_compile_s = self._chunk(tuned, seed, progress)
            chunks.append(chunk)
            seeds.append(seed)
            run_s, compile_s = run_s + chunk_run_s, compile_s + chunk_compile_s
            chunk_s = time.perf_counter() - chunk_began
            elapsed = time.perf_counter() - began
            status = self._chunk_status(chunks, elapsed, None)
            width = status["half_width"]
            stopped = None
            if width is not None and width <= s.eval_target:
                stopped = "target"
            elif elapsed + chunk_s > s.eval_time:
                stopped = "time"
            status["stopped_by"] = stopped
            self.progress.add(chunk, {"seed": seed, "run_s": chunk_run_s,
                                      "compile_s": chunk_compile_s, "elapsed_s": elapsed,
                                      "stopped_by": stopped})
            self.save()
            if chunk_done is not None:
                chunk_done(status | {"saved": False})
            if stopped:
                return status["per_robot"], Sizing(seeds, status["objective_ratio"],
                                                   stopped, began, run_s, compile_s)

    def _chunk_status(self, chunks: list[dict], elapsed: float, stopped: str | None
                      ) -> dict:
        """The comparison after ``chunks``: their robots together and the objective
        ratio's interval over them."""
        s = self.settings
        per_robot = {k: np.concatenate([c[k] for c in chunks], axis=2) for k in chunks[0]}
        interval = scoring.ratio_interval(per_robot, s.objective, s.weights,
                                          s.relative_error)
        return {"chunks": len(chunks), "robots_per_map": len(chunks) * s.eval_robots,
                "objective_ratio": interval, "half_width": interval.half_width(),
                "elapsed_s": elapsed, "stopped_by": stopped, "per_robot": per_robot}

    def _per_map(self, per_robot: dict) -> dict:
        """Per map: both gain sets' summaries and every paired metric's ratios."""
        per_map = {}
        for m_index, m in enumerate(self.maps):
            pair = {k: v[:, m_index] for k, v in per_robot.items()}
            entry = {c.name: metrics.summarize({k: v[c] for k, v in pair.items()})
                     for c in Compared}
            summary = stats.pair_summary(pair, everything=per_robot)
            for c in Compared:
                entry[c.name] |= summary[c.name]
            entry["ratios"] = summary["ratios"]
            per_map[m.name] = entry
        return per_map

    def _record(self, per_robot: dict, sizing: Sizing) -> dict:
        """The final comparison's record (the gains file's ``evaluation``)."""
        s = self.settings
        scores = scoring.score(per_robot, Compared.seed_gains, s.objective, s.weights,
                               s.relative_error)
        width = sizing.interval.half_width()
        reason = (f"the objective ratio's 95 % interval is within +-{100 * s.eval_target:g} %"
                  if sizing.stopped_by == "target" else
                  f"the time cap of {s.eval_time:g} s (the interval is "
                  + (f"+-{100 * width:.0f} %" if width is not None else "undefined")
                  + f", the target +-{100 * s.eval_target:g} %)")
        chunks = len(sizing.seeds)
        conclusive, verdict = judged(sizing.interval, s.eval_target)
        return {"seed": sizing.seeds[0], "seeds": sizing.seeds,
                "robots_per_map": chunks * s.eval_robots,
                "chunk_robots_per_map": s.eval_robots, "chunks": chunks,
                "seconds": s.eval_seconds,
                "baseline": "the seed controller with the seed gains",
                "objective": {**{c.name: float(scores["objective"][c]) for c in Compared},
                              "ratio": sizing.interval, "half_width": width},
                "sized_by": {"stopped_by": sizing.stopped_by, "reason": reason,
                             "target_half_width": s.eval_target, "time_cap_s": s.eval_time,
                             "elapsed_s": time.perf_counter() - sizing.began,
                             "conclusive": conclusive, "verdict": verdict},
                "statistics": {"interval": "95 %, paired percentile bootstrap over robots "
                                           "(resampled within each map, jointly for both "
                                           "gain sets), widened for a small sample "
                                           "(expanded percentiles); for the means and the "
                                           "objective, each gain set's stuck rate on each "
                                           "map drawn from its Jeffreys posterior",
                               "stuck_rate": "95 % Wilson score interval"},
                "maps": self._per_map(per_robot),
                "failures": metrics.failure_report(per_robot, [m.name for m in self.maps],
                                                   ["the seed gains", "the tuned gains"]),
                "stand_ins": stats.stand_ins(per_robot),
                "run_s": sizing.run_s, "compile_s": sizing.compile_s}

    def answer(self) -> dict:
        """How the tuned parameters were formed from the search."""
        final = self._gains_at(self.optimizer.estimate(self.state))
        averaged = self.averaged_generations()
        rule = ("the optimiser's final estimate" if not averaged else
                f"the mean in the search space of the estimates at the start of "
                f"generations {averaged[0]}-{averaged[-1]} and the final estimate")
        return {"rule": rule, "averaged_generations": averaged, "final_estimate": final}

    def gains_file(self, result: TuneResult, comparison: dict) -> dict:
        """The gains file's content for the tuned gains (see `mjxbot.gains.record`)."""
        s = self.settings
        tuning = {
            **s.to_json(),
            "map_sources": {m.name: m.source for m in self.maps},
            "tuned_on": [m.name for m in self.tune_maps],
            "engine": self.evaluator.engine_name,
            "generation_seeds": [r["seed"] for r in result.history],
            "optimizer_settings": self.optimizer.settings(),
            "search_bounds": self.space.bounds(),
            "answer": self.answer(),
            "reference": self.reference,
            "history": result.history,
        }
        return gains.record(
            result.tuned, s.controller, s.robot, CONTROL_PERIOD_MS, tuning, comparison,
            provenance.stamp(), self.commands[0], self.commands[1:])
