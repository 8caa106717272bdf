"""A tuning run's settings: what they mean, their defaults per scale, their checks, and
which of them a resumed run may change.

`TuneSettings` is what a checkpoint and a gains file store. `from_given` builds it from
the values a user gave (None: the default for the scale); `validate` refuses settings that
cannot run, before anything is compiled; `resume` merges a saved run with values given
again. Errors are `SettingError`s naming the setting; the command line turns the name
into its flag.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from mjxbot import config, controllers
from mjxbot.config import PhysicsConfig
from mjxbot.errors import InputError, SettingError
from tuning import objective as scoring

OPTIMIZERS = ("es", "cmaes", "grid")
DEFAULT_MAPS = ("map1", "map2", "map3")
# The capture (rmse), the tracking once on a wall (settled) and the report's per-wall view
# (report-style), weighed alike: tuning on one alone trades the others away.
DEFAULT_OBJECTIVE = "rmse_mm+settled_rmse_mm+seed_rmse_mm"
# Defaults by device: "cpu" finishes in minutes on two cores.
SCALES: dict[str, dict[str, Any]] = {
    "cpu": {"robots": 4, "population": 16, "generations": 16, "seconds": 30.0,
            "eval_robots": 8, "grid_population": 10, "eval_time": 20.0},
    "gpu": {"robots": 64, "population": 128, "generations": 20, "seconds": 30.0,
            "eval_robots": 256, "grid_population": 32, "eval_time": 600.0},
}
# What a resumed run may change: how long it runs and how it is evaluated at the end.
RESUMABLE = ("generations", "eval_robots", "eval_seconds", "eval_target", "eval_time")

HELP = {
    "maps": "maps to tune on (default map1,map2,map3); random:N draws N procedural rooms "
            "from --seed",
    "robots": "robots per map and candidate",
    "generations": "generations to run",
    "seconds": "simulated seconds per robot in a generation",
    "optimizer": "evolution strategy (default), CMA-ES, or P x D grid",
    "population": "candidates per generation (grid: points per axis)",
    "seed": "random seed (default 0)",
    "controller": "controller to tune: a built-in name or a .py file (default seed)",
    "objective": "wall-follow error to minimise: one of rmse_mm, true_rmse_mm, "
                 "settled_rmse_mm, seed_rmse_mm or a sum of them (default "
                 "rmse_mm+settled_rmse_mm+seed_rmse_mm)",
    "relative_error": "count each map's error in percent of the reference's on it (the "
                      "controller's defaults; the seed gains for the seed controller; the "
                      "default), or in mm pooled over maps ('mm')",
    "grid_offsets": "copies of each map shifted within MobileSim's 20 mm grid, so gains "
                    "cannot exploit one map's cells (default 1: the map as it is)",
    "eval_robots": "robots per map in each chunk of the final comparison",
    "eval_target": "the final comparison adds chunks of robots until the 95 %% interval of "
                   "the objective's ratio is within this fraction of the ratio (default "
                   "0.05: +-5 %%)",
    "eval_time": "wall-time cap of the final comparison in seconds: no chunk is started "
                   "that would end past it (default: 20 on a CPU, 600 on a GPU)",
    "eval_seconds": "episode length of the final comparison (default 600)",
}


@dataclasses.dataclass(frozen=True)
class TuneSettings:
    """Everything that defines a tuning run (stored in checkpoints and gains files)."""

    maps: tuple[str, ...]
    robots: int
    generations: int
    seconds: float
    optimizer: str
    population: int
    seed: int = 0
    controller: str = "seed"
    objective: str = DEFAULT_OBJECTIVE
    relative_error: bool = True
    weights: scoring.Weights = scoring.Weights()
    grid_offsets: int = 1
    eval_robots: int = 8
    eval_seconds: float = 600.0
    eval_target: float = 0.05
    eval_time: float = 20.0
    physics: PhysicsConfig = PhysicsConfig()
    start: dict[str, float] | None = None  # where the search starts (None: the defaults)

    @property
    def start_values(self) -> dict[str, float]:
        """Every parameter's start value: the controller's defaults, then ``start``."""
        return {**controllers.get(self.controller).defaults(), **(self.start or {})}

    def validate(self) -> None:
        """Refuses settings that cannot run, with a `SettingError` naming the setting."""
        if not self.maps:
            raise SettingError("maps", "no maps given")
        for name in ("robots", "generations", "population", "eval_robots", "grid_offsets"):
            if getattr(self, name) < 1:
                raise SettingError(name, f"must be at least 1, got {getattr(self, name)}")
        config.cycles(self.seconds, "seconds")
        config.cycles(self.eval_seconds, "eval_seconds")
        if self.optimizer not in OPTIMIZERS:
            raise SettingError("optimizer", f"'{self.optimizer}' is not one of "
                                            f"{', '.join(OPTIMIZERS)}")
        try:
            ctl = controllers.get(self.controller)
        except InputError as err:
            raise SettingError("controller", str(err)) from None
        if self.start is not None and set(self.start) != set(ctl.names):
            raise SettingError("start", f"holds {', '.join(sorted(self.start))}, not the "
                                        f"{ctl.name} controller's {', '.join(ctl.names)}")
        try:
            scoring.error_terms(self.objective)
        except ValueError as err:
            raise SettingError("objective", str(err)) from None
        for name, value in self.weights._asdict().items():
            if not value >= 0.0:
                raise SettingError(f"weights.{name}", f"must be at least 0, got {value}")
        if not self.eval_target > 0.0:
            raise SettingError("eval_target", f"must be above 0, got {self.eval_target}")
        if not self.eval_time >= 0.0:
            raise SettingError("eval_time", f"must be at least 0, got {self.eval_time}")
        self.physics.validate()

    def to_json(self) -> dict:
        data = dataclasses.asdict(self)
        data["maps"] = list(self.maps)
        data["weights"] = self.weights._asdict()
        data["start"] = (None if self.start is None
                         else {k: float(v) for k, v in self.start.items()})
        return data

    @classmethod
    def from_json(cls, data: dict) -> TuneSettings:
        data = dict(data)
        data["maps"] = tuple(data["maps"])
        data["weights"] = scoring.Weights(**data["weights"])
        data["physics"] = PhysicsConfig(**data["physics"])
        return cls(**data)


def from_given(given: dict[str, Any], scale: str) -> TuneSettings:
    """Settings from the values a user gave (missing or None: the scale's default);
    ``weights.NAME`` and ``physics.NAME`` keys set those parts. Validated."""
    d = SCALES[scale]
    given = {k: v for k, v in given.items() if v is not None}
    optimizer = given.get("optimizer", "es")
    population = given.get("population",
                           d["grid_population"] if optimizer == "grid" else d["population"])
    weights = scoring.Weights(**{k.split(".", 1)[1]: v for k, v in given.items()
                                   if k.startswith("weights.")})
    physics = PhysicsConfig(**{k.split(".", 1)[1]: v for k, v in given.items()
                               if k.startswith("physics.")})
    settings = TuneSettings(
        maps=tuple(given.get("maps", DEFAULT_MAPS)), robots=given.get("robots", d["robots"]),
        generations=given.get("generations", d["generations"]),
        seconds=given.get("seconds", d["seconds"]), optimizer=optimizer,
        population=population, seed=given.get("seed", 0),
        controller=given.get("controller", "seed"),
        objective=given.get("objective", DEFAULT_OBJECTIVE),
        relative_error=given.get("relative_error", True), weights=weights,
        grid_offsets=given.get("grid_offsets", 1),
        eval_robots=given.get("eval_robots", d["eval_robots"]),
        eval_seconds=given.get("eval_seconds", 600.0),
        eval_target=given.get("eval_target", 0.05),
        eval_time=given.get("eval_time", d["eval_time"]), physics=physics,
        start=given.get("start"))
    settings.validate()
    return settings


def _value(settings: TuneSettings, key: str):
    owner, _, name = key.rpartition(".")
    return getattr(getattr(settings, owner) if owner else settings, name)


def resume(saved: TuneSettings, given: dict[str, Any], completed: int) -> TuneSettings:
    """The saved run's settings with the values given again: those in `RESUMABLE` may
    change (``generations`` not below the ``completed`` ones); any other must agree."""
    given = {k: v for k, v in given.items() if v is not None}
    changes = {}
    for key, value in given.items():
        if key in RESUMABLE:
            changes[key] = value
        elif value != _value(saved, key):
            raise SettingError(key, f"{value} differs from the checkpoint's "
                                    f"{_value(saved, key)}; leave it out to resume the "
                                    "saved run")
    if changes.get("generations", completed) < completed:
        raise SettingError("generations", f"{changes['generations']} is fewer than the "
                                          f"{completed} the checkpoint has finished")
    settings = dataclasses.replace(saved, **changes)
    settings.validate()
    return settings
