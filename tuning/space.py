"""The search space: P, I, D and the integrator clamp, on log scales normalised to [0, 1].

Optimisers work on x in [0, 1]^4; `decode` maps x to physical gains within the bounds
(so every candidate is physical) and `encode` maps gains back. The clamp is symmetric:
``i_min = -clamp``, ``i_max = +clamp``. The seed's I = 0 and clamp = 0 sit below the log
ranges; they encode to the lower bounds, where the integrator is all but inert.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from mjxbot import controller

NAMES = ("p", "i", "d", "clamp")


class Bounds(NamedTuple):
    low: np.ndarray  # (4,) physical lower bounds of p, i, d, clamp
    high: np.ndarray


DEFAULT_BOUNDS = Bounds(low=np.array([1e-3, 1e-6, 1e-2, 1.0]),
                        high=np.array([3.0, 0.1, 30.0, 1e5]))


def decode(x: np.ndarray, bounds: Bounds = DEFAULT_BOUNDS) -> controller.Gains:
    """Normalised points (..., 4) to gains with (...)-shaped fields."""
    x = np.clip(np.asarray(x, np.float64), 0.0, 1.0)
    log_low, log_high = np.log(bounds.low), np.log(bounds.high)
    values = np.exp(log_low + x * (log_high - log_low))
    p, i, d, clamp = np.moveaxis(values, -1, 0)
    return controller.Gains(p=p, i=i, d=d, i_min=-clamp, i_max=clamp)


def physical(x: np.ndarray, index: int, bounds: Bounds = DEFAULT_BOUNDS) -> np.ndarray:
    """Physical values of normalised coordinates along dimension ``index``."""
    log_low, log_high = np.log(bounds.low[index]), np.log(bounds.high[index])
    return np.exp(log_low + np.clip(x, 0.0, 1.0) * (log_high - log_low))


def encode(gains: controller.Gains, bounds: Bounds = DEFAULT_BOUNDS) -> np.ndarray:
    """Gains to the normalised point nearest them (values below a bound go to it)."""
    clamp = max(abs(float(gains.i_min)), abs(float(gains.i_max)))
    values = np.array([float(gains.p), float(gains.i), float(gains.d), clamp])
    values = np.clip(values, bounds.low, bounds.high)
    log_low, log_high = np.log(bounds.low), np.log(bounds.high)
    return (np.log(values) - log_low) / (log_high - log_low)


def as_list(gains: controller.Gains) -> list[controller.Gains]:
    """A `Gains` of (n,) arrays as n single gain sets."""
    return [controller.Gains(*(float(np.asarray(v)[k]) for v in gains))
            for k in range(np.asarray(gains.p).shape[0])]
