"""Optimisers over the normalised gain space [0, 1]^4, with an ask/tell interface.

Each optimiser keeps its state in a dict of plain arrays and numbers (so a checkpoint
is JSON) and draws its randomness from the ``numpy.random.Generator`` it is handed,
which the tuner derives from (seed, generation): a resumed run asks the same questions.

- `EvolutionStrategy`: antithetic Gaussian perturbations, centred-rank fitness shaping,
  the gradient estimate applied with optax's Adam (OpenAI-ES).
- `CMAES`: covariance matrix adaptation (Hansen's standard update), written here: the
  problem has four dimensions and the whole cost is the batched rollout, so a library
  would add dependencies and no speed.
- `GridSearch`: a P x D grid (I and clamp held at the start point) that zooms in around
  the best point each generation; generation 0 is the landscape heatmap.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import jax
import numpy as np
import optax

DIM = 4
State = dict[str, Any]


def centred_ranks(fitness: np.ndarray) -> np.ndarray:
    """Ranks scaled to [-0.5, 0.5], lowest fitness first (robust to outliers and WORST)."""
    ranks = np.empty(len(fitness))
    ranks[np.argsort(fitness, kind="stable")] = np.arange(len(fitness))
    return ranks / max(len(fitness) - 1, 1) - 0.5


@dataclasses.dataclass(frozen=True)
class EvolutionStrategy:
    pairs: int = 8
    sigma: float = 0.08
    sigma_decay: float = 0.97
    sigma_min: float = 0.02
    learning_rate: float = 0.05
    name: str = "es"

    @property
    def population(self) -> int:
        return 2 * self.pairs

    def _adam(self):
        return optax.adam(self.learning_rate)

    def init(self, x0: np.ndarray) -> State:
        opt_state = self._adam().init(np.asarray(x0, np.float64))
        return {"mean": np.asarray(x0, np.float64), "sigma": self.sigma,
                "opt_state": [np.asarray(leaf).tolist()
                              for leaf in jax.tree.leaves(opt_state)]}

    def ask(self, state: State, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        eps = rng.standard_normal((self.pairs, DIM))
        eps = np.concatenate([eps, -eps])
        return np.clip(state["mean"] + state["sigma"] * eps, 0.0, 1.0), eps

    def tell(self, state: State, eps: np.ndarray, fitness: np.ndarray) -> State:
        grad = centred_ranks(fitness) @ eps / (len(fitness) * state["sigma"])
        adam = self._adam()
        treedef = jax.tree.structure(adam.init(state["mean"]))
        opt_state = jax.tree.unflatten(treedef, [np.asarray(v) for v in state["opt_state"]])
        updates, opt_state = adam.update(grad, opt_state)
        mean = np.clip(state["mean"] + np.asarray(updates, np.float64), 0.0, 1.0)
        return {"mean": mean,
                "sigma": max(state["sigma"] * self.sigma_decay, self.sigma_min),
                "opt_state": [np.asarray(leaf).tolist() for leaf in jax.tree.leaves(opt_state)]}

    def estimate(self, state: State) -> np.ndarray:
        return np.asarray(state["mean"])


@dataclasses.dataclass(frozen=True)
class CMAES:
    population: int = 16
    sigma: float = 0.15
    name: str = "cmaes"

    def _constants(self):
        n, lam = DIM, self.population
        mu = lam // 2
        w = np.log(mu + 0.5) - np.log(np.arange(1, mu + 1))
        w /= w.sum()
        mueff = 1.0 / (w**2).sum()
        cc = (4 + mueff / n) / (n + 4 + 2 * mueff / n)
        cs = (mueff + 2) / (n + mueff + 5)
        c1 = 2 / ((n + 1.3) ** 2 + mueff)
        cmu = min(1 - c1, 2 * (mueff - 2 + 1 / mueff) / ((n + 2) ** 2 + mueff))
        damps = 1 + 2 * max(0.0, np.sqrt((mueff - 1) / (n + 1)) - 1) + cs
        chi_n = np.sqrt(n) * (1 - 1 / (4 * n) + 1 / (21 * n * n))
        return mu, w, mueff, cc, cs, c1, cmu, damps, chi_n

    def init(self, x0: np.ndarray) -> State:
        return {"mean": np.asarray(x0, np.float64), "sigma": self.sigma,
                "C": np.eye(DIM), "pc": np.zeros(DIM), "ps": np.zeros(DIM), "count": 0}

    def ask(self, state: State, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        eigenvalues, basis = np.linalg.eigh(np.asarray(state["C"]))
        scale = np.sqrt(np.maximum(eigenvalues, 1e-20))
        z = rng.standard_normal((self.population, DIM))
        x = np.clip(state["mean"] + state["sigma"] * (z * scale) @ basis.T, 0.0, 1.0)
        return x, x

    def tell(self, state: State, x: np.ndarray, fitness: np.ndarray) -> State:
        mu, w, mueff, cc, cs, c1, cmu, damps, chi_n = self._constants()
        mean, sigma = np.asarray(state["mean"]), state["sigma"]
        C, pc, ps = (np.asarray(state[k]) for k in ("C", "pc", "ps"))
        # The clipped points are what was evaluated: update from them (box repair).
        y = (x[np.argsort(fitness, kind="stable")[:mu]] - mean) / sigma
        y_w = w @ y
        eigenvalues, basis = np.linalg.eigh(C)
        inv_sqrt = basis @ np.diag(1 / np.sqrt(np.maximum(eigenvalues, 1e-20))) @ basis.T
        count = state["count"] + 1
        ps = (1 - cs) * ps + np.sqrt(cs * (2 - cs) * mueff) * inv_sqrt @ y_w
        h_sig = (np.linalg.norm(ps) / np.sqrt(1 - (1 - cs) ** (2 * count)) / chi_n
                 < 1.4 + 2 / (DIM + 1))
        pc = (1 - cc) * pc + h_sig * np.sqrt(cc * (2 - cc) * mueff) * y_w
        C = ((1 - c1 - cmu) * C + c1 * (np.outer(pc, pc) + (1 - h_sig) * cc * (2 - cc) * C)
             + cmu * (y.T * w) @ y)
        new_sigma = sigma * np.exp((cs / damps) * (np.linalg.norm(ps) / chi_n - 1))
        return {"mean": np.clip(mean + sigma * y_w, 0.0, 1.0),
                "sigma": float(min(new_sigma, 0.5)), "C": (C + C.T) / 2, "pc": pc, "ps": ps,
                "count": count}

    def estimate(self, state: State) -> np.ndarray:
        return np.asarray(state["mean"])


@dataclasses.dataclass(frozen=True)
class GridSearch:
    size: int = 12
    zoom: float = 0.5
    name: str = "grid"

    @property
    def population(self) -> int:
        return self.size * self.size

    def init(self, x0: np.ndarray) -> State:
        x0 = np.asarray(x0, np.float64)
        return {"low": np.zeros(2), "high": np.ones(2), "x0": x0, "best": x0}

    def points(self, state: State) -> tuple[np.ndarray, np.ndarray]:
        """The grid's P and D coordinates (normalised), each (size,)."""
        low, high = np.asarray(state["low"]), np.asarray(state["high"])
        axes = [np.linspace(low[k], high[k], self.size) for k in range(2)]
        return axes[0], axes[1]

    def ask(self, state: State, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        p_axis, d_axis = self.points(state)
        p, d = np.meshgrid(p_axis, d_axis, indexing="ij")
        x = np.repeat(np.asarray(state["x0"])[None], self.population, axis=0)
        x[:, 0], x[:, 2] = p.ravel(), d.ravel()
        return x, x

    def tell(self, state: State, x: np.ndarray, fitness: np.ndarray) -> State:
        best = x[int(np.argmin(fitness))]
        centre = best[[0, 2]]
        half = (np.asarray(state["high"]) - np.asarray(state["low"])) * self.zoom / 2
        low, high = np.clip(centre - half, 0, 1), np.clip(centre + half, 0, 1)
        return {**state, "low": low, "high": high, "best": best}

    def estimate(self, state: State) -> np.ndarray:
        return np.asarray(state["best"])


def make(name: str, population: int | None = None) -> EvolutionStrategy | CMAES | GridSearch:
    """An optimiser by name; ``population`` is candidates per generation (grid: per axis)."""
    if name == "es":
        return EvolutionStrategy(pairs=max(1, (population or 16) // 2))
    if name == "cmaes":
        return CMAES(population=max(4, population or 16))
    if name == "grid":
        return GridSearch(size=max(2, population or 12))
    raise ValueError(f"unknown optimizer {name!r}")


def to_json(state: State) -> dict:
    return {k: (np.asarray(v).tolist() if isinstance(v, np.ndarray) else v)
            for k, v in state.items()}


def from_json(data: dict) -> State:
    return {k: (np.asarray(v, np.float64) if isinstance(v, list) and k != "opt_state"
                else v) for k, v in data.items()}
