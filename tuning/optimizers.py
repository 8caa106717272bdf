"""Optimisers over the normalised parameter space [0, 1]^dim, with one ask/tell shape.

Each optimiser is an `Optimizer` with a typed state (a NamedTuple; ES keeps optax's state
inside it) and the same calls, as evosax's strategies do:

    state = opt.init(x0)
    population = opt.ask(rng, state)             # (population, dim) points in [0, 1]
    state = opt.tell(population, fitness, state)  # lower fitness is better
    x = opt.estimate(state)                       # the current best guess

``rng`` is a ``numpy.random.Generator``; the tuner derives it from (seed, generation), so
a resumed run asks the same questions. `dump` / `load` turn a state into JSON-ready
lists and back. `landscape` gives what a generation shows of the objective over P x D
(the grid's heatmap; None for the others). ``dim`` is the number of parameters searched
(`tuning.space.Space`); the grid varies the two at ``axes`` (P and D) and holds the rest.

- `EvolutionStrategy`: antithetic Gaussian perturbations, a fitness shaping (default
  centred ranks), the gradient estimate applied by an optax transform (default Adam at
  ``learning_rate``): OpenAI-ES. Both are fields, so another shaping or transform is
  passed in, not written in.
- `CMAES`: covariance matrix adaptation (Hansen's standard update), written here: the
  problem has a few dimensions and the whole cost is the batched rollout, so a library
  would add dependencies and no speed.
- `GridSearch`: a P x D grid (the rest held at the start point) that zooms in around
  the best point each generation.
"""

from __future__ import annotations

import abc
import dataclasses
from collections.abc import Callable
from typing import Any, NamedTuple

import jax
import numpy as np
import optax


def centred_ranks(fitness: np.ndarray) -> np.ndarray:
    """Ranks scaled to [-0.5, 0.5], lowest fitness first (robust to outliers and WORST)."""
    ranks = np.empty(len(fitness))
    ranks[np.argsort(fitness, kind="stable")] = np.arange(len(fitness))
    return ranks / max(len(fitness) - 1, 1) - 0.5


def _host(tree):
    """The tree's leaves as NumPy arrays, floats as float64: a state keeps one dtype per
    leaf whatever computed it, so a state read back from JSON continues bit for bit."""
    def leaf(a):
        a = np.asarray(a)
        return a.astype(np.float64) if np.issubdtype(a.dtype, np.floating) else a

    return jax.tree.map(leaf, tree)


class Optimizer(abc.ABC):
    """What every optimiser declares (init, ask, tell, estimate) and shares: JSON round
    trips of its state and its settings (``dim`` is each optimiser's field)."""

    dim: int
    # Whether the tune's answer averages the estimates of the last generations: for an
    # optimiser whose estimate is a mean that noisy fitness keeps moving (ES, CMA-ES).
    averages = False

    @abc.abstractmethod
    def init(self, x0: np.ndarray) -> Any:
        """The state at the start point ``x0`` (dim,)."""

    @abc.abstractmethod
    def ask(self, rng: np.random.Generator, state) -> np.ndarray:
        """The points (population, dim) in [0, 1] to evaluate next."""

    @abc.abstractmethod
    def tell(self, population: np.ndarray, fitness: np.ndarray, state) -> Any:
        """The state after the points asked were evaluated (lower fitness is better)."""

    @abc.abstractmethod
    def estimate(self, state) -> np.ndarray:
        """The current best guess (dim,)."""

    def settings(self) -> dict:
        """The optimiser's settings, JSON-ready (what is passed in as code is left out)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
                if f.metadata.get("setting", True)}

    def dump(self, state) -> list:
        return [np.asarray(leaf).tolist() for leaf in jax.tree.leaves(state)]

    def load(self, data: list):
        template = self.init(np.zeros(self.dim))
        leaves = jax.tree.leaves(template)
        if len(data) != len(leaves):
            raise ValueError(f"expected {len(leaves)} state arrays, got {len(data)}")
        restored = [np.asarray(value, np.asarray(leaf).dtype).reshape(np.shape(leaf))
                    for value, leaf in zip(data, leaves)]
        return jax.tree.unflatten(jax.tree.structure(template), restored)

    def landscape(self, state, population: np.ndarray, fitness: np.ndarray):
        return None


class ESState(NamedTuple):
    mean: np.ndarray  # (dim,)
    sigma: np.ndarray  # ()
    opt_state: Any  # the optax transform's state


# The metadata of a field holding code (a function, an optax transform): not a setting.
_CODE = {"setting": False}


@dataclasses.dataclass(frozen=True)
class EvolutionStrategy(Optimizer):
    averages = True
    pairs: int = 8
    sigma: float = 0.08
    sigma_decay: float = 0.97
    sigma_min: float = 0.02
    learning_rate: float = 0.05  # Adam's, where no ``transform`` is given
    name: str = "es"
    dim: int = 4
    # fitness (population,) -> weights (population,); lower fitness is better
    shaping: Callable[[np.ndarray], np.ndarray] = dataclasses.field(
        default=centred_ranks, compare=False, metadata=_CODE)
    transform: optax.GradientTransformation | None = dataclasses.field(
        default=None, compare=False, metadata=_CODE)  # None: Adam at learning_rate

    @property
    def population(self) -> int:
        return 2 * self.pairs

    def _transform(self) -> optax.GradientTransformation:
        if self.transform is not None:
            return self.transform
        return optax.adam(self.learning_rate)

    def init(self, x0: np.ndarray) -> ESState:
        mean = np.asarray(x0, np.float64)
        return ESState(mean, np.float64(self.sigma), _host(self._transform().init(mean)))

    def ask(self, rng: np.random.Generator, state: ESState) -> np.ndarray:
        eps = rng.standard_normal((self.pairs, self.dim))
        eps = np.concatenate([eps, -eps])
        return np.clip(state.mean + state.sigma * eps, 0.0, 1.0)

    def tell(self, population: np.ndarray, fitness: np.ndarray, state: ESState) -> ESState:
        # The points as evaluated (clipped to the box) give the perturbations.
        eps = (np.asarray(population) - state.mean) / state.sigma
        grad = self.shaping(np.asarray(fitness)) @ eps / (len(fitness) * state.sigma)
        updates, opt_state = self._transform().update(grad, state.opt_state)
        mean = np.clip(state.mean + np.asarray(updates, np.float64), 0.0, 1.0)
        sigma = max(float(state.sigma) * self.sigma_decay, self.sigma_min)
        return ESState(mean, np.float64(sigma), _host(opt_state))

    def estimate(self, state: ESState) -> np.ndarray:
        return np.asarray(state.mean)


class CMAState(NamedTuple):
    mean: np.ndarray  # (dim,)
    sigma: np.ndarray  # ()
    cov: np.ndarray  # (dim, dim)
    path_c: np.ndarray  # (dim,)
    path_sigma: np.ndarray  # (dim,)
    count: np.ndarray  # () generations told


@dataclasses.dataclass(frozen=True)
class CMAES(Optimizer):
    averages = True
    population: int = 16
    sigma: float = 0.15
    name: str = "cmaes"
    dim: int = 4

    def _constants(self):
        n, lam = self.dim, self.population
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

    def init(self, x0: np.ndarray) -> CMAState:
        return CMAState(np.asarray(x0, np.float64), np.float64(self.sigma),
                        np.eye(self.dim), np.zeros(self.dim), np.zeros(self.dim),
                        np.int64(0))

    def ask(self, rng: np.random.Generator, state: CMAState) -> np.ndarray:
        eigenvalues, basis = np.linalg.eigh(np.asarray(state.cov))
        scale = np.sqrt(np.maximum(eigenvalues, 1e-20))
        z = rng.standard_normal((self.population, self.dim))
        return np.clip(state.mean + state.sigma * (z * scale) @ basis.T, 0.0, 1.0)

    def tell(self, population: np.ndarray, fitness: np.ndarray, state: CMAState
             ) -> CMAState:
        mu, w, mueff, cc, cs, c1, cmu, damps, chi_n = self._constants()
        mean, sigma = np.asarray(state.mean), float(state.sigma)
        cov, pc, ps = (np.asarray(v) for v in (state.cov, state.path_c, state.path_sigma))
        # The clipped points are what was evaluated: update from them (box repair).
        y = (np.asarray(population)[np.argsort(fitness, kind="stable")[:mu]] - mean) / sigma
        y_w = w @ y
        eigenvalues, basis = np.linalg.eigh(cov)
        inv_sqrt = basis @ np.diag(1 / np.sqrt(np.maximum(eigenvalues, 1e-20))) @ basis.T
        count = int(state.count) + 1
        ps = (1 - cs) * ps + np.sqrt(cs * (2 - cs) * mueff) * inv_sqrt @ y_w
        h_sig = (np.linalg.norm(ps) / np.sqrt(1 - (1 - cs) ** (2 * count)) / chi_n
                 < 1.4 + 2 / (self.dim + 1))
        pc = (1 - cc) * pc + h_sig * np.sqrt(cc * (2 - cc) * mueff) * y_w
        cov = ((1 - c1 - cmu) * cov
               + c1 * (np.outer(pc, pc) + (1 - h_sig) * cc * (2 - cc) * cov)
               + cmu * (y.T * w) @ y)
        new_sigma = sigma * np.exp((cs / damps) * (np.linalg.norm(ps) / chi_n - 1))
        return CMAState(np.clip(mean + sigma * y_w, 0.0, 1.0),
                        np.float64(min(new_sigma, 0.5)), (cov + cov.T) / 2, pc, ps,
                        np.int64(count))

    def estimate(self, state: CMAState) -> np.ndarray:
        return np.asarray(state.mean)


class GridState(NamedTuple):
    low: np.ndarray  # (2,) normalised P and D of the grid's corner
    high: np.ndarray  # (2,)
    x0: np.ndarray  # (dim,) the start point (all but P and D are held at it)
    best: np.ndarray  # (dim,)


@dataclasses.dataclass(frozen=True)
class GridSearch(Optimizer):
    size: int = 12
    zoom: float = 0.5
    name: str = "grid"
    dim: int = 4
    axes_index: tuple[int, int] = (0, 2)  # the dimensions of P and D

    @property
    def population(self) -> int:
        return self.size * self.size

    def init(self, x0: np.ndarray) -> GridState:
        x0 = np.asarray(x0, np.float64)
        return GridState(np.zeros(2), np.ones(2), x0, x0)

    def axes(self, state: GridState) -> tuple[np.ndarray, np.ndarray]:
        """The grid's P and D coordinates (normalised), each (size,)."""
        return tuple(np.linspace(state.low[k], state.high[k], self.size) for k in range(2))

    def ask(self, rng: np.random.Generator, state: GridState) -> np.ndarray:
        p_axis, d_axis = self.axes(state)
        p, d = np.meshgrid(p_axis, d_axis, indexing="ij")
        x = np.repeat(np.asarray(state.x0)[None], self.population, axis=0)
        x[:, self.axes_index[0]], x[:, self.axes_index[1]] = p.ravel(), d.ravel()
        return x

    def tell(self, population: np.ndarray, fitness: np.ndarray, state: GridState
             ) -> GridState:
        best = np.asarray(population)[int(np.argmin(fitness))]
        half = (np.asarray(state.high) - np.asarray(state.low)) * self.zoom / 2
        at = list(self.axes_index)
        low, high = np.clip(best[at] - half, 0, 1), np.clip(best[at] + half, 0, 1)
        return GridState(low, high, state.x0, best)

    def estimate(self, state: GridState) -> np.ndarray:
        return np.asarray(state.best)

    def landscape(self, state: GridState, population: np.ndarray, fitness: np.ndarray):
        """The objective over this generation's P x D grid (normalised axes)."""
        p_axis, d_axis = self.axes(state)
        return {"p": p_axis, "d": d_axis,
                "objective": np.asarray(fitness).reshape(len(p_axis), len(d_axis))}


def make(name: str, population: int | None = None, dim: int = 4,
         grid_axes: tuple[int, int] = (0, 2), **options) -> Optimizer:
    """An optimiser by name over ``dim`` dimensions; ``population`` is candidates per
    generation (grid: per axis, over the dimensions ``grid_axes``). ``options`` go to the
    optimiser (ES: ``shaping``, ``transform``, ...)."""
    if name == "es":
        return EvolutionStrategy(pairs=max(1, (population or 16) // 2), dim=dim, **options)
    if name == "cmaes":
        return CMAES(population=max(4, population or 16), dim=dim, **options)
    if name == "grid":
        return GridSearch(size=max(2, population or 12), dim=dim, axes_index=grid_axes,
                          **options)
    raise ValueError(f"unknown optimizer {name!r}")
