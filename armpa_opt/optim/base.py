"""Ask/tell skeleton shared by the book's population-based optimisers.

An engine minimises a cost over a box ``lower <= x <= upper``. It is driven
step-wise (``ask`` a population, ``tell`` its costs), so a harness can
interleave optimisation with simulation and warm-start from an earlier
population; :func:`minimize` is the plain loop around it.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from armpa_opt.core.checks import check_int
from armpa_opt.core.errors import InputError

CostFunction = Callable[[np.ndarray], np.ndarray]
"""Maps a population ``(pop, n)`` to costs ``(pop,)``; lower is better."""


@dataclass(frozen=True, kw_only=True)
class EngineConfig:
    """Settings common to every engine.

    Attributes:
        pop_size: Individuals per generation.
        iterations: Generations run by :func:`minimize` unless overridden.
    """

    pop_size: int = 70
    iterations: int = 100

    def __post_init__(self) -> None:
        check_int(self, "pop_size", 4)
        check_int(self, "iterations", 1)

    def build(
        self,
        lower: np.ndarray,
        upper: np.ndarray,
        rng: np.random.Generator,
        init: np.ndarray | None = None,
    ) -> Engine:
        """Create the running engine for a box and a generator."""
        raise NotImplementedError


@dataclass(frozen=True, kw_only=True)
class OptimResult:
    """Outcome of :func:`minimize`."""

    x: np.ndarray
    f: float
    history: tuple[float, ...]
    evaluations: int
    iterations: int
    population: np.ndarray
    fitness: np.ndarray
    stopped: str = "iterations"
    mean_history: tuple[float, ...] = field(default=())


class Engine:
    """State of one optimisation run; subclasses implement the operators.

    The first ``ask`` returns the initial population: the rows of ``init``
    (clipped to the box) followed by uniform random individuals. ``iteration``
    counts the generations told after the initial one; ``horizon`` is the number
    of generations the run is planned for (``config.iterations`` unless
    :func:`minimize` is given another count), which schedules such as PSO's
    inertia run over.
    """

    def __init__(
        self,
        config: EngineConfig,
        lower: np.ndarray,
        upper: np.ndarray,
        rng: np.random.Generator,
        init: np.ndarray | None = None,
    ):
        self.config = config
        self.lower = np.asarray(lower, dtype=float).ravel()
        self.upper = np.asarray(upper, dtype=float).ravel()
        if self.lower.shape != self.upper.shape or self.lower.size == 0:
            raise InputError("lower and upper bounds must be non-empty vectors of equal length")
        if not (np.all(np.isfinite(self.lower)) and np.all(np.isfinite(self.upper))):
            raise InputError("bounds must be finite")
        if np.any(self.upper < self.lower):
            raise InputError("every upper bound must be >= its lower bound")
        self.rng = rng
        self.n_var = self.lower.size
        self.iteration = 0
        self.horizon = config.iterations
        self.evaluations = 0
        self.population: np.ndarray | None = None
        self.fitness: np.ndarray | None = None
        self.best_x: np.ndarray | None = None
        self.best_f = math.inf
        self.history: list[float] = []
        self.mean_history: list[float] = []
        self._init = None if init is None else self._as_population(init)
        self._pending: np.ndarray | None = None

    # -- helpers -----------------------------------------------------------------------------
    def _as_population(self, X: np.ndarray) -> np.ndarray:
        X = np.atleast_2d(np.asarray(X, dtype=float))
        if X.shape[1] != self.n_var:
            raise InputError(f"initial population has {X.shape[1]} columns, expected {self.n_var}")
        return self.clip(X[: self.config.pop_size])

    def clip(self, X: np.ndarray) -> np.ndarray:
        """Project onto the box."""
        return np.clip(X, self.lower, self.upper)

    def random(self, k: int) -> np.ndarray:
        """``k`` uniform random points of the box."""
        return self.lower + self.rng.random((k, self.n_var)) * (self.upper - self.lower)

    def initial_population(self) -> np.ndarray:
        """Seed rows first, then uniform random rows up to ``pop_size``."""
        n = self.config.pop_size
        seeds = self._init if self._init is not None else np.empty((0, self.n_var))
        return np.vstack([seeds, self.random(n - len(seeds))])

    # -- ask / tell --------------------------------------------------------------------------
    def ask(self) -> np.ndarray:
        """Candidates to evaluate next, shape ``(k, n_var)``."""
        X = self.initial_population() if self.population is None else self._propose()
        self._pending = X
        return X.copy()

    def tell(self, X: np.ndarray, f: np.ndarray) -> None:
        """Report the costs of the candidates returned by the last ``ask``."""
        f = np.asarray(f, dtype=float).ravel()
        if self._pending is None or X.shape != self._pending.shape or f.shape != (len(X),):
            raise InputError("tell() needs the array from the last ask() and one cost per row")
        f = np.where(np.isnan(f), np.inf, f)  # a NaN cost never wins a comparison
        self.evaluations += len(f)
        if self.population is None:
            self.population, self.fitness = X.copy(), f.copy()
            self._after_init()
        else:
            self._select(X, f)
            self.iteration += 1
        i = int(np.argmin(self.fitness))
        if self.fitness[i] < self.best_f or self.best_x is None:
            self.best_f, self.best_x = float(self.fitness[i]), self.population[i].copy()
        self.history.append(self.best_f)
        finite = self.fitness[np.isfinite(self.fitness)]
        self.mean_history.append(float(finite.mean()) if finite.size else math.inf)
        self._pending = None

    def inject(self, X: np.ndarray, f: np.ndarray) -> int:
        """Put externally improved individuals into the population (memetic search).

        Each row of ``X`` (with cost ``f``) replaces the current worst member if it
        is better than that member. Costs computed outside :meth:`tell` are not
        counted in :attr:`evaluations`.

        Returns:
            The number of rows that entered the population.
        """
        if self.population is None:
            raise InputError("inject() needs a population: tell() the first generation first")
        X = self._as_population(X)
        f = np.where(np.isnan(np.asarray(f, dtype=float).ravel()), np.inf, f)
        entered = 0
        for x, fx in zip(X, f, strict=True):
            worst = int(np.argmax(self.fitness))
            if fx < self.fitness[worst]:
                self.population[worst], self.fitness[worst] = x, fx
                self._on_inject(worst)
                entered += 1
                if fx < self.best_f:
                    self.best_f, self.best_x = float(fx), x.copy()
        return entered

    def _on_inject(self, i: int) -> None:
        """Hook run when row ``i`` of the population was replaced by :meth:`inject`."""

    # -- operators (subclasses) --------------------------------------------------------------
    def _after_init(self) -> None:
        """Hook run once the initial population has costs."""

    def _propose(self) -> np.ndarray:
        raise NotImplementedError

    def _select(self, X: np.ndarray, f: np.ndarray) -> None:
        raise NotImplementedError


def minimize(
    config: EngineConfig,
    fun: CostFunction,
    lower: np.ndarray,
    upper: np.ndarray,
    rng: np.random.Generator,
    *,
    init: np.ndarray | None = None,
    iterations: int | None = None,
    time_limit: float | None = None,
    callback: Callable[[Engine], bool | None] | None = None,
) -> OptimResult:
    """Run an engine for ``iterations`` generations (or until ``time_limit`` seconds).

    Args:
        config: Engine configuration (``DEConfig``, ``PSOConfig``, ``BBOConfig``).
        fun: Vectorised cost, ``(pop, n) -> (pop,)``.
        lower: Lower bounds, shape ``(n,)``.
        upper: Upper bounds, shape ``(n,)``.
        rng: Source of all randomness of the run.
        init: Optional seed individuals for the first population (warm start).
        iterations: Generations after the initial one; defaults to ``config.iterations``.
        time_limit: Wall-clock limit in seconds, checked between generations.
        callback: Called after each generation with the engine; returning ``True`` stops.
    """
    engine = config.build(lower, upper, rng, init=init)
    n_iter = config.iterations if iterations is None else iterations
    engine.horizon = n_iter  # schedules over the run (PSO inertia) end at this generation
    t0 = time.perf_counter()
    stopped = "iterations"
    X = engine.ask()
    engine.tell(X, _evaluate(fun, X))
    for _ in range(n_iter):
        if time_limit is not None and time.perf_counter() - t0 >= time_limit:
            stopped = "time_limit"
            break
        X = engine.ask()
        engine.tell(X, _evaluate(fun, X))
        if callback is not None and callback(engine):
            stopped = "callback"
            break
    return OptimResult(
        x=engine.best_x.copy(),
        f=engine.best_f,
        history=tuple(engine.history),
        mean_history=tuple(engine.mean_history),
        evaluations=engine.evaluations,
        iterations=engine.iteration,
        population=engine.population.copy(),
        fitness=engine.fitness.copy(),
        stopped=stopped,
    )


def _evaluate(fun: CostFunction, X: np.ndarray) -> np.ndarray:
    f = np.asarray(fun(X), dtype=float)
    if f.shape != (len(X),):
        raise InputError(f"cost function returned shape {f.shape}, expected ({len(X)},)")
    return f
