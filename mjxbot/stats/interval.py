"""The results of the statistics: an estimate with its interval, and a rate of events
with its interval; both written to JSON as plain objects."""

from __future__ import annotations

import dataclasses
from typing import Any


@dataclasses.dataclass(frozen=True)
class Rerun:
    """Where the estimate of a second check of as many pairs would fall (95 %)."""

    low: float | None
    high: float | None
    pairs: int

    def to_json(self) -> dict[str, Any]:
        return {"low": self.low, "high": self.high, "pairs": self.pairs}


@dataclasses.dataclass(frozen=True)
class Interval:
    """An estimate with its 95 % interval: a ratio between two gain sets' statistics
    (``kind`` "ratio") or a mean (``kind`` "mean"). ``estimate`` is None where it is
    undefined; ``low`` and ``high`` are None where the interval is; ``n`` counts the
    values (or pairs) it rests on."""

    estimate: float | None
    low: float | None = None
    high: float | None = None
    n: int = 0
    rerun: Rerun | None = None
    kind: str = "ratio"

    def __post_init__(self):
        if self.kind not in ("ratio", "mean"):
            raise ValueError(f"kind must be 'ratio' or 'mean', got {self.kind!r}")

    @property
    def bounded(self) -> bool:
        """Whether both the estimate and its interval are defined."""
        return self.estimate is not None and self.low is not None

    def half_width(self) -> float | None:
        """The half-width relative to the estimate (0.05: +-5 %); None where undefined."""
        if self.low is None or not self.estimate:
            return None
        return (self.high - self.low) / 2.0 / abs(self.estimate)

    def to_json(self) -> dict[str, Any]:
        out = {self.kind: self.estimate, "low": self.low, "high": self.high, "n": self.n}
        if self.rerun is not None:
            out["rerun"] = self.rerun.to_json()
        return out

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> Interval:
        """The interval `to_json` wrote (a ratio's or a mean's)."""
        kind = "ratio" if "ratio" in data else "mean"
        rerun = data.get("rerun")
        return cls(data[kind], data.get("low"), data.get("high"), int(data.get("n", 0)),
                   None if rerun is None else Rerun(rerun["low"], rerun["high"],
                                                    int(rerun["pairs"])), kind)


@dataclasses.dataclass(frozen=True)
class Rate:
    """``k`` events (stuck robots, say) of ``n``, their share and its 95 % interval
    (Wilson's); None where ``n`` is 0."""

    k: int
    n: int
    rate: float | None
    low: float | None
    high: float | None

    def to_json(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> Rate:
        return cls(int(data["k"]), int(data["n"]), data["rate"], data["low"], data["high"])
