"""The tuning loop: one batched rollout per generation, a checkpoint after each, and the
final comparison of the tuned gains with the seed's on fresh seeds and long episodes.

Every generation evaluates the optimiser's candidates, its current estimate and the seed
gains on the same fresh seeds (start poses, wander draws), so candidates are compared
fairly and the seed gains give the coverage reference. Seeds depend only on the run's
seed and the generation number, so a resumed run continues exactly as an uninterrupted
one would.
"""

from __future__ import annotations

import dataclasses
import json
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from mjxbot import evaluate, gains, metrics, provenance, sim
from mjxbot.config import PhysicsConfig
from mjxbot.controller import SEED_GAINS, Gains
from mjxbot.errors import InputError
from mjxbot.maps import Map
from tuning import objective as scoring
from tuning import optimizers, space

CHECKPOINT_SCHEMA = "mjxbot-tune-checkpoint"
CHECKPOINT_VERSION = 1


@dataclasses.dataclass(frozen=True)
class TuneSettings:
    """Everything that defines a tuning run (stored in checkpoints and gains files)."""

    maps: tuple[str, ...]
    robots: int
    generations: int
    seconds: float
    optimizer: str
    population: int
    seed: int
    controller: str = "seed"
    objective: str = "rmse_mm"
    weights: scoring.Weights = scoring.Weights()
    eval_robots: int = 8
    eval_seconds: float = 600.0
    physics: PhysicsConfig = PhysicsConfig()
    start: Gains = SEED_GAINS

    def to_json(self) -> dict:
        data = dataclasses.asdict(self)
        data["maps"] = list(self.maps)
        data["weights"] = self.weights._asdict()
        data["start"] = {k: float(v) for k, v in self.start._asdict().items()}
        return data

    @classmethod
    def from_json(cls, data: dict) -> TuneSettings:
        data = dict(data)
        data["maps"] = tuple(data["maps"])
        data["weights"] = scoring.Weights(**data["weights"])
        data["physics"] = PhysicsConfig(**data["physics"])
        data["start"] = Gains(**data["start"])
        return cls(**data)


class Interrupted(Exception):
    """The run was stopped; every finished generation is in the checkpoint."""

    def __init__(self, checkpoint: Path, completed: int):
        super().__init__(f"interrupted after {completed} generation(s)")
        self.checkpoint, self.completed = checkpoint, completed


def generation_seed(seed: int, generation: int) -> int:
    return int(np.random.SeedSequence([seed, 1, generation]).generate_state(1)[0] >> 1)


def evaluation_seed(seed: int) -> int:
    """Seeds of the final comparison, from a stream the generations never use."""
    return int(np.random.SeedSequence([seed, 2]).generate_state(1)[0] >> 1)


def _rng(seed: int, generation: int) -> np.random.Generator:
    return np.random.default_rng([seed, 0, generation])


class Tuner:
    """A tuning run; `run` continues it from wherever its checkpoint left off."""

    def __init__(self, settings: TuneSettings, maps: list[Map], checkpoint: Path):
        self.settings, self.maps, self.checkpoint = settings, maps, Path(checkpoint)
        try:
            scoring.error_terms(settings.objective)
        except ValueError as err:
            raise InputError(str(err)) from None
        self.optimizer = optimizers.make(settings.optimizer, settings.population)
        self.cfg = sim.SimConfig(physics=settings.physics, variant=settings.controller,
                                 start_mode="free")
        self.evaluator = evaluate.Evaluator(maps, self.cfg, settings.robots)
        self.state = self.optimizer.init(space.encode(settings.start))
        self.history: list[dict] = []
        self.landscape: dict | None = None
        self.outputs: dict[str, str] = {}  # where the run writes its files (kept on resume)
        self.commands = [provenance.command_line()]  # the run's command, then each resume

    # --- checkpoints ------------------------------------------------------------------

    def save(self) -> None:
        gains.write_json_atomic(self.checkpoint, {
            "schema": CHECKPOINT_SCHEMA, "schema_version": CHECKPOINT_VERSION,
            "settings": self.settings.to_json(), "completed": len(self.history),
            "state": optimizers.to_json(self.state), "history": self.history,
            "landscape": self.landscape, "outputs": self.outputs,
            "commands": self.commands})

    @staticmethod
    def read_checkpoint(path: Path) -> dict:
        try:
            data = json.loads(Path(path).read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise InputError("no such checkpoint", path) from None
        except (OSError, UnicodeDecodeError) as err:
            raise InputError(f"cannot read the checkpoint: {err}", path) from None
        except json.JSONDecodeError as err:
            raise InputError(f"not valid JSON: {err.msg}", path, err.lineno) from None
        if not isinstance(data, dict) or data.get("schema") != CHECKPOINT_SCHEMA:
            raise InputError(f"not an mjxbot tuning checkpoint (schema must be "
                             f"\"{CHECKPOINT_SCHEMA}\")", path)
        if data.get("schema_version") != CHECKPOINT_VERSION:
            raise InputError(f"unsupported checkpoint schema_version "
                             f"{data.get('schema_version')!r}", path)
        try:
            TuneSettings.from_json(data["settings"])
            int(data["completed"])
            optimizers.from_json(data["state"])
            list(data["history"])
        except (KeyError, TypeError, ValueError) as err:
            raise InputError(f"damaged checkpoint: {err!r}", path) from None
        return data

    def restore(self, data: dict) -> None:
        self.state = optimizers.from_json(data["state"])
        self.history = list(data["history"])[: int(data["completed"])]
        self.landscape = data.get("landscape")
        self.commands = [*data.get("commands", []), provenance.command_line()]

    # --- generations -------------------------------------------------------------------

    def generation(self, index: int) -> dict:
        """Evaluates one generation and updates the optimiser; returns its record."""
        began = time.perf_counter()
        x, aux = self.optimizer.ask(self.state, _rng(self.settings.seed, index))
        estimate = self.optimizer.estimate(self.state)
        candidates = space.decode(np.concatenate([x, estimate[None]]))
        gain_sets = Gains(*(np.append(np.asarray(v), s)
                            for v, s in zip(candidates, SEED_GAINS)))
        seed = generation_seed(self.settings.seed, index)
        per_robot = self.evaluator.run(gain_sets, self.settings.seconds, seed)
        reference_follow = float(np.mean(per_robot["follow_fraction"][-1]))
        scores = scoring.score(per_robot, reference_follow, self.settings.objective,
                               self.settings.weights)
        fitness = scores["objective"][: len(x)]
        if self.settings.optimizer == "grid" and index == 0:
            p_axis, d_axis = self.optimizer.points(self.state)
            self.landscape = {"p": space.physical(p_axis, 0).tolist(),
                              "d": space.physical(d_axis, 2).tolist(),
                              "objective": fitness.reshape(len(p_axis), -1).tolist()}
        self.state = self.optimizer.tell(self.state, aux, fitness)
        best = int(np.argmin(fitness))
        valid = fitness < scoring.WORST
        steps = (len(x) + 2) * self.evaluator.n_robots * len(self.maps) * round(
            self.settings.seconds / sim.PERIOD_S) * self.settings.physics.substeps
        return {
            "generation": index, "seed": seed,
            "best": float(fitness[best]),
            "mean": float(fitness[valid].mean()) if valid.any() else scoring.WORST,
            "median": float(np.median(fitness)),
            "failed_candidates": int((~valid).sum()),
            "estimate": float(scores["objective"][-2]),
            "reference": float(scores["objective"][-1]),
            "best_rmse_mm": float(scores["rmse_mm"][best]),
            "best_follow_fraction": float(scores["follow_fraction"][best]),
            "estimate_follow_fraction": float(scores["follow_fraction"][-2]),
            "reference_follow_fraction": reference_follow,
            "collisions": int(scores["collisions"][: len(x)].sum()),
            "estimate_gains": _gains_dict(space.as_list(candidates)[-1]),
            "robot_steps_per_s": steps / self.evaluator.run_s,
            "compile_s": self.evaluator.compile_s,
            "wall_s": time.perf_counter() - began,
        }

    def run(self, progress: Callable[[dict], None] | None = None) -> None:
        """Runs the generations still to do, checkpointing after each."""
        saved = len(self.history)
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

    def tuned_gains(self) -> Gains:
        return space.as_list(space.decode(self.optimizer.estimate(self.state)[None]))[0]

    # --- the final comparison ----------------------------------------------------------

    def compare(self, tuned: Gains,
                progress: Callable[[int, int, float], None] | None = None) -> dict:
        """Seed gains and tuned gains on fresh seeds, ``eval_seconds`` per robot."""
        s = self.settings
        evaluator = evaluate.Evaluator(self.maps, self.cfg, s.eval_robots)
        seed = evaluation_seed(s.seed)
        used = {record["seed"] for record in self.history}
        assert seed not in used, "evaluation seeds must be fresh"
        per_robot = evaluator.run(evaluate.gain_sets_of([SEED_GAINS, tuned]),
                                  s.eval_seconds, seed, progress)
        reference_follow = float(np.mean(per_robot["follow_fraction"][0]))
        scores = scoring.score(per_robot, reference_follow, s.objective, s.weights)
        per_map = {}
        for m_index, m in enumerate(self.maps):
            per_map[m.name] = {
                label: metrics.summarize({k: v[g, m_index] for k, v in per_robot.items()})
                for g, label in enumerate(("seed_gains", "tuned"))}
        failures = metrics.failure_report(per_robot, [m.name for m in self.maps],
                                          ["the seed gains", "the tuned gains"])
        return {"seed": seed, "robots_per_map": s.eval_robots, "seconds": s.eval_seconds,
                "objective": {"seed_gains": float(scores["objective"][0]),
                              "tuned": float(scores["objective"][1])},
                "maps": per_map, "failures": failures,
                "run_s": evaluator.run_s, "compile_s": evaluator.compile_s}

    def gains_record(self, tuned: Gains, comparison: dict) -> dict:
        """The gains file's content."""
        s = self.settings
        return {
            "schema": gains.SCHEMA, "schema_version": gains.SCHEMA_VERSION,
            "controller": s.controller,
            "gains": _gains_dict(tuned),
            "units": gains.UNITS,
            "setpoint_mm": self.cfg.fsm.follow_wall_distance_mm,
            "control_period_ms": round(sim.PERIOD_S * 1000),
            "fsm": self.cfg.fsm._asdict(),
            "tuning": {
                **s.to_json(),
                "map_sources": {m.name: m.source for m in self.maps},
                "generation_seeds": [r["seed"] for r in self.history],
                "optimizer_settings": dataclasses.asdict(self.optimizer),
                "search_bounds": {"low": dict(zip(space.NAMES, space.DEFAULT_BOUNDS.low)),
                                  "high": dict(zip(space.NAMES,
                                                   space.DEFAULT_BOUNDS.high))},
                "history": self.history,
            },
            "evaluation": comparison,
            "software": provenance.software_versions(),
            "device": provenance.device_description(),
            "created": provenance.now(),
            "command": self.commands[0],
            "resumed_with": self.commands[1:],
        }


def _gains_dict(g: Gains) -> dict:
    return {k: float(v) for k, v in g._asdict().items()}
