"""The search space: the parameters a controller marks as tuned, each on its declared log
or linear scale, normalised to [0, 1].

Optimisers work on x in [0, 1]^dim; `Space.decode` maps x to physical values within the
search ranges (so every candidate is valid), holds the parameters not searched at the
run's start values and completes them as the controller derives them (the seed's
``i_min = -i_max``); `Space.encode` maps values back. A start value outside its search
range (the seed's I = 0 and clamp = 0 sit below their log ranges) encodes to the nearest
bound, where the term is all but inert.
"""

from __future__ import annotations

import numpy as np

from mjxbot.controllers import Controller, Parameter


def _to_unit(p: Parameter, value):
    low, high = p.search
    value = np.clip(np.asarray(value, np.float64), low, high)
    if p.scale == "log":
        return (np.log(value) - np.log(low)) / (np.log(high) - np.log(low))
    return (value - low) / (high - low)


def _from_unit(p: Parameter, x):
    low, high = p.search
    x = np.clip(np.asarray(x, np.float64), 0.0, 1.0)
    if p.scale == "log":
        return np.exp(np.log(low) + x * (np.log(high) - np.log(low)))
    return low + x * (high - low)


class Space:
    """A controller's tuned parameters as the unit box."""

    def __init__(self, controller: Controller):
        self.controller = controller
        self.searched: tuple[Parameter, ...] = tuple(
            p for p in controller.parameters if p.tuned)
        self.names = tuple(p.name for p in self.searched)

    @property
    def dim(self) -> int:
        return len(self.searched)

    def describe(self) -> str:
        """What a generation varies, for people."""
        return ", ".join(self.names)

    def index(self, name: str) -> int:
        return self.names.index(name)

    def decode(self, x: np.ndarray, start: dict[str, float]) -> dict[str, np.ndarray]:
        """Normalised points (n, dim) to parameter sets: a dict of (n,) arrays."""
        x = np.atleast_2d(np.asarray(x, np.float64))
        values = {name: np.full(len(x), float(v)) for name, v in start.items()}
        for k, p in enumerate(self.searched):
            values[p.name] = _from_unit(p, x[:, k])
        return self.controller.derive(values)

    def physical(self, x: np.ndarray, name: str) -> np.ndarray:
        """Physical values of normalised coordinates along parameter ``name``."""
        return _from_unit(self.searched[self.index(name)], x)

    def encode(self, values: dict[str, float]) -> np.ndarray:
        """A parameter set to the normalised point nearest it."""
        return np.array([float(_to_unit(p, values[p.name])) for p in self.searched])

    def bounds(self) -> dict[str, dict[str, float | str]]:
        """The search ranges, for the record."""
        return {p.name: {"low": p.search[0], "high": p.search[1], "scale": p.scale}
                for p in self.searched}


def as_list(values: dict[str, np.ndarray]) -> list[dict[str, float]]:
    """A dict of (n,) arrays as n parameter sets."""
    n = len(next(iter(values.values())))
    return [{name: float(np.asarray(v)[k]) for name, v in values.items()} for k in range(n)]
