"""A tuning run's settings: their defaults (per scale where the device decides), their
checks, and which of them a resumed run may change.

`TuneSettings` is what a checkpoint and a gains file store. `from_given` builds it from
the values a user gave (None: the default for the scale); `validate` refuses settings that
cannot run, before anything is compiled; `resume` merges a saved run with values given
again. Errors are `SettingError`s naming the setting; the command line turns the name
into its flag.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from mjxbot.tuning import objective as scoring

from mjxbot import config, controllers
from mjxbot.config import PhysicsConfig
from mjxbot.errors import InputError, SettingError, clip
from mjxbot.robot import models

OPTIMIZERS = ("es", "cmaes", "grid")
DEFAULT_OPTIMIZER = OPTIMIZERS[0]
# The capture (rmse), the tracking once on a wall (settled) and the report's per-wall view
# (report-style), weighed alike: tuning on one alone trades the others away.
DEFAULT_OBJECTIVE = "rmse_mm+settled_rmse_mm+seed_rmse_mm"
# Defaults by device: "cpu" finishes in about a minute on two cores. The `TuneSettings`
# fields named here (population: "grid_population" for the grid) take their defaults from
# here. The final comparison's width comes from the rare wedged robot: a stuck rate
# measured on n robots per map is uncertain to about 2.5 / n even where none wedged, so
# its interval needs robots more than long episodes. The seed controller wedges early
# (50 of the 52 wedged in 600 s had by 120 s, docs/TUNING.md), so on a CPU the comparison runs
# chunks of 128 robots per map (768 robots: a batch at the C engine's better rate) for
# 120 s, where the report's 600 s episodes would allow 26; a GPU runs the report's
# episodes. On a GPU a chunk (2 gain sets x 4096 robots per map) is about as large a
# batch as a generation (130 x 64 per map): at 256 robots per map a chunk ran at a
# tenth of a generation's rate on an H200 (docs/BENCHMARKS.md).
SCALES: dict[str, dict[str, Any]] = {
    "cpu": {"robots": 4, "population": 16, "generations": 16, "seconds": 30.0,
            "eval_robots": 128, "eval_seconds": 120.0, "eval_target": 0.25,
            "grid_population": 10, "eval_time": 30.0},
    "gpu": {"robots": 64, "population": 128, "generations": 20, "seconds": 30.0,
            "eval_robots": 4096, "eval_seconds": config.REPORT_SECONDS, "eval_target": 0.1,
            "grid_population": 32, "eval_time": 60.0},
}
# The settings of the final comparison that take their defaults from the scale.
EVAL_SIZED = ("eval_robots", "eval_seconds", "eval_target", "eval_time")
# The most of each count a run may have (memory, and time: more is a typo), and of a seed
# (JAX's keys take 64-bit seeds).
LIMITS = {"robots": 2**24, "generations": 10**6, "population": 2**16, "eval_robots": 2**24,
          "grid_offsets": 64}
MAX_SEED = 2**63 - 1
MAX_GRID = 256  # points per axis of the grid: 65536 candidates
# What a resumed run may change: how long it runs and how it is evaluated at the end.
RESUMABLE = ("generations", *EVAL_SIZED)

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
    robot: str = models.DEFAULT  # as `mjxbot.robot.models.get` takes it
    objective: str = DEFAULT_OBJECTIVE
    relative_error: bool = True
    weights: scoring.Weights = scoring.Weights()
    grid_offsets: int = 1
    eval_robots: int = SCALES["cpu"]["eval_robots"]
    eval_seconds: float = SCALES["cpu"]["eval_seconds"]
    eval_target: float = SCALES["cpu"]["eval_target"]
    eval_time: float = SCALES["cpu"]["eval_time"]
    physics: PhysicsConfig = PhysicsConfig()
    start: dict[str, float] | None = None  # where the search starts (None: the defaults)
    # Episode lengths by generation, "SECONDSxGENERATIONS,...", e.g. "10x10,30x4,60x2"
    # (short episodes to explore, long ones to decide); the last length holds for any
    # generation beyond. "": every generation at ``seconds``.
    rungs: str = ""

    def episode_seconds(self, generation: int) -> float:
        """The episode length of a generation (0-based)."""
        lengths = rung_lengths(self.rungs)
        if not lengths:
            return self.seconds
        return lengths[min(generation, len(lengths) - 1)]

    def describe_episodes(self) -> str:
        return f"rungs {self.rungs} (s x generations)" if self.rungs else f"{self.seconds:g} s"

    @property
    def start_values(self) -> dict[str, float]:
        """Every parameter's start value: the controller's defaults, then ``start``."""
        return {**controllers.get(self.controller).defaults(), **(self.start or {})}

    def validate(self) -> None:
        """Refuses settings that cannot run, with a `SettingError` naming the setting."""
        if not self.maps:
            raise SettingError("maps", "no maps given")
        for name, most in LIMITS.items():
            if not 1 <= getattr(self, name) <= most:
                raise SettingError(name, f"must be 1 to {most}, got {getattr(self, name)}")
        if not 0 <= self.seed <= MAX_SEED:
            raise SettingError("seed", f"must be 0 to {MAX_SEED}, got {self.seed}")
        if self.optimizer == "grid" and self.population > MAX_GRID:
            raise SettingError("population", f"the grid takes 1 to {MAX_GRID} points per "
                                             f"axis, got {self.population}")
        try:
            lengths = rung_lengths(self.rungs)
        except ValueError as err:
            raise SettingError("rungs", str(err)) from None
        for seconds in lengths:
            config.cycles(seconds, "rungs")
        config.cycles(self.seconds, "seconds")
        config.cycles(self.eval_seconds, "eval_seconds")
        if self.optimizer not in OPTIMIZERS:
            raise SettingError("optimizer", f"'{self.optimizer}' is not one of "
                                            f"{', '.join(OPTIMIZERS)}")
        try:
            ctl = controllers.get(self.controller)
        except InputError as err:
            raise SettingError("controller", str(err)) from None
        try:
            robot = models.get(self.robot)
        except InputError as err:
            raise SettingError("robot", str(err)) from None
        if ctl.unfit(robot):
            raise SettingError("robot", ctl.unfit(robot))
        if self.start is not None and set(self.start) != set(ctl.names):
            raise SettingError("start", f"holds {clip(', '.join(sorted(self.start)))}, not "
                                        f"the {ctl.name} controller's {', '.join(ctl.names)}")
        if self.start is not None and ctl.check(self.start) is not None:
            raise SettingError("start", ctl.check(self.start))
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
        """Settings as `to_json` wrote them; a value of the wrong type is a `SettingError`
        naming it (a file's settings are checked here, their values by `validate`)."""
        if not isinstance(data, dict):
            raise SettingError("settings", "must be an object of the run's settings")
        known = {f.name for f in dataclasses.fields(cls)}
        for name in sorted(set(data) - known):
            raise SettingError(name, "is no setting of a tuning run")
        data = {name: _typed(name, value, _KINDS[name]) for name, value in data.items()}
        for part, kind in (("weights", scoring.Weights), ("physics", PhysicsConfig)):
            if part in data:
                fields = _PARTS[part]
                for name in sorted(set(data[part]) - set(fields)):
                    raise SettingError(f"{part}.{name}", "is no setting of a tuning run")
                data[part] = kind(**{name: _typed(f"{part}.{name}", value, fields[name])
                                     for name, value in data[part].items()})
        if "maps" in data:
            data["maps"] = tuple(data["maps"])
        missing = [f.name for f in dataclasses.fields(cls)
                   if f.name not in data and f.default is dataclasses.MISSING]
        if missing:
            raise SettingError(missing[0], "is missing")
        return cls(**data)


# The JSON kind of each setting: a whole number, a finite number, text, a flag, a list of
# names, a parameter -> number object (or null), or an object of named parts.
_KINDS = {"maps": "names", "robots": "whole", "generations": "whole", "seconds": "number",
          "optimizer": "text", "population": "whole", "seed": "whole", "controller": "text",
          "robot": "text", "objective": "text", "relative_error": "flag", "weights": "part",
          "grid_offsets": "whole", "eval_robots": "whole", "eval_seconds": "number",
          "eval_target": "number", "eval_time": "number", "physics": "part", "start": "values",
          "rungs": "text"}
_PARTS = {"weights": dict.fromkeys(scoring.Weights._fields, "number"),
          "physics": {f.name: "whole" for f in dataclasses.fields(PhysicsConfig)}}


def _typed(name: str, value, kind: str):
    """``value`` if it is of the JSON ``kind``, else a `SettingError` on ``name``."""
    def number(v) -> bool:
        return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(
            float(v) if isinstance(v, float) or abs(v) < 2**63 else math.inf)

    ok = {"whole": lambda v: isinstance(v, int) and not isinstance(v, bool) and number(v),
          "number": number, "text": lambda v: isinstance(v, str),
          "flag": lambda v: isinstance(v, bool),
          "names": lambda v: isinstance(v, list) and all(
              isinstance(n, str) and n.strip() and n.isprintable() for n in v),
          "values": lambda v: v is None or (isinstance(v, dict) and all(
              isinstance(k, str) and number(x) for k, x in v.items())),
          "part": lambda v: isinstance(v, dict)}[kind]
    if not ok(value):
        words = {"whole": "a whole number", "number": "a finite number", "text": "text",
                 "flag": "true or false", "names": "a list of names (printable text)",
                 "values": "null or an object of parameters and finite numbers",
                 "part": "an object"}[kind]
        raise SettingError(name, f"must be {words}, got {clip(repr(value), 40)}")
    return value


def rung_lengths(rungs: str) -> list[float]:
    """``"10x10,30x4"`` -> each generation's episode length (s); ValueError if malformed."""
    lengths: list[float] = []
    for part in filter(None, (p.strip() for p in rungs.split(","))):
        seconds, x, count = part.partition("x")
        try:
            seconds_value, count_value = float(seconds), int(count)
        except ValueError:
            raise ValueError(f"'{part}' is not SECONDSxGENERATIONS (e.g. 10x10)") from None
        if not (x and seconds_value > 0 and count_value > 0):
            raise ValueError(f"'{part}' needs seconds and generations above 0")
        lengths += [seconds_value] * count_value
    return lengths


def from_given(given: dict[str, Any], scale: str) -> TuneSettings:
    """Settings from the values a user gave (missing or None: the scale's default, else
    `TuneSettings`' own); ``weights.NAME`` and ``physics.NAME`` keys set those parts.
    Validated."""
    d = SCALES[scale]
    given = {k: v for k, v in given.items() if v is not None}
    optimizer = given.get("optimizer", DEFAULT_OPTIMIZER)
    sized = {k: d[k] for k in ("robots", "generations", "seconds", *EVAL_SIZED)}
    sized["population"] = d["grid_population"] if optimizer == "grid" else d["population"]
    weights = scoring.Weights(**{k.split(".", 1)[1]: v for k, v in given.items()
                                   if k.startswith("weights.")})
    physics = PhysicsConfig(**{k.split(".", 1)[1]: v for k, v in given.items()
                               if k.startswith("physics.")})
    plain = {k: v for k, v in given.items() if "." not in k}
    if plain.get("rungs"):  # their own total and last length
        try:
            lengths = rung_lengths(plain["rungs"])
        except ValueError as err:
            raise SettingError("rungs", str(err)) from None
        if lengths:
            sized["generations"], sized["seconds"] = len(lengths), lengths[-1]
    values = {"maps": config.DEFAULT_MAPS, "optimizer": optimizer, **sized, **plain}
    settings = TuneSettings(**values | {"maps": tuple(values["maps"]), "weights": weights,
                                        "physics": physics})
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
