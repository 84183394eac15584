"""Peer optimisers on the same vectorised cost (scipy and pymoo), for comparison.

* ``scipy-de``: ``scipy.optimize.differential_evolution`` with
  ``vectorized=True``, ``updating='deferred'``, ``polish=False``, an explicit
  initial population of the book's size (120, straight leg included) and 100
  generations;
* ``pymoo-de``, ``pymoo-pso``: pymoo's single-objective DE and PSO on an
  ``elementwise=False`` problem, same population and generations.

The backends are imported inside the adapters.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from armpa_opt.core.checks import check_int
from armpa_opt.motion.problem import LegProblem
from armpa_opt.motion.solvers.base import (
    REGISTRY,
    MotionSolver,
    MotionSolverConfig,
    RunOutcome,
    counted,
    initial_population,
)


@dataclass(frozen=True, kw_only=True)
class PeerConfig(MotionSolverConfig):
    """Population and generations of a peer run (book motion setting: 120 × 100)."""

    pop_size: int = 120
    iterations: int = 100
    seed_straight: bool = True

    def __post_init__(self) -> None:
        check_int(self, "pop_size", 4)
        check_int(self, "iterations", 1)


def _init(problem: LegProblem, rng: np.random.Generator, cfg: PeerConfig, x0) -> np.ndarray:
    seeds = initial_population(problem, rng, cfg.pop_size, x0, straight=cfg.seed_straight)
    k = cfg.pop_size - len(seeds)
    rand = problem.lower + rng.random((k, problem.n_var)) * (problem.upper - problem.lower)
    return np.vstack([seeds, rand])


@REGISTRY.register("scipy-de")
class ScipyDE(MotionSolver):
    """``scipy.optimize.differential_evolution`` (vectorised, deferred updating)."""

    requires: ClassVar[tuple[str, ...]] = ("scipy",)
    Config = PeerConfig

    def _solve(self, problem, rng, time_limit, x0) -> RunOutcome:
        import time

        from scipy.optimize import differential_evolution

        cfg = self.config
        fun, count = counted(problem.cost)
        t0 = time.perf_counter()
        history: list[float] = []

        def callback(intermediate_result):
            history.append(float(intermediate_result.fun))
            return time_limit is not None and time.perf_counter() - t0 >= time_limit

        init = _init(problem, rng, cfg, x0)
        res = differential_evolution(
            lambda x: fun(np.asarray(x).T),  # vectorized: x has shape (n, S)
            bounds=list(zip(problem.lower, problem.upper, strict=True)),
            maxiter=cfg.iterations,
            init=init,
            vectorized=True,
            updating="deferred",
            polish=False,
            tol=0.0,
            atol=0.0,
            rng=rng,
            callback=callback,
        )
        stopped = "time_limit" if time_limit is not None and len(history) < cfg.iterations \
            and time.perf_counter() - t0 >= time_limit else "iterations"
        return RunOutcome(
            x=np.asarray(res.x), evaluations=count[0], iterations=int(res.nit),
            history=tuple(history), stopped=stopped, message=str(res.message),
        )


class _PymooPeer(MotionSolver):
    requires: ClassVar[tuple[str, ...]] = ("pymoo",)
    Config = PeerConfig

    def _algorithm(self, pop_size: int, sampling: np.ndarray):
        raise NotImplementedError

    def _solve(self, problem, rng, time_limit, x0) -> RunOutcome:
        from pymoo.core.problem import Problem
        from pymoo.optimize import minimize as pymoo_minimize
        from pymoo.termination import get_termination
        from pymoo.termination.max_time import TimeBasedTermination

        cfg = self.config
        fun, count = counted(problem.cost)

        class _PymooLeg(Problem):
            def __init__(self):
                super().__init__(n_var=problem.n_var, n_obj=1, xl=problem.lower,
                                 xu=problem.upper, elementwise=False)

            def _evaluate(self, X, out, *args, **kwargs):
                out["F"] = fun(X)[:, None]

        init = _init(problem, rng, cfg, x0)
        termination = get_termination("n_gen", cfg.iterations + 1)
        if time_limit is not None:
            from pymoo.termination.collection import TerminationCollection

            termination = TerminationCollection(termination, TimeBasedTermination(time_limit))
        seed = int(rng.integers(2**31 - 1))
        res = pymoo_minimize(
            _PymooLeg(), self._algorithm(cfg.pop_size, init), termination, seed=seed,
            verbose=False, save_history=False,
        )
        x = np.asarray(res.X, dtype=float).reshape(-1)
        n_gen = int(res.algorithm.n_gen) - 1 if res.algorithm.n_gen else 0
        stopped = "time_limit" if n_gen < cfg.iterations else "iterations"
        return RunOutcome(x=x, evaluations=count[0], iterations=n_gen, stopped=stopped)


@REGISTRY.register("pymoo-de")
class PymooDE(_PymooPeer):
    """pymoo's DE (``DE/rand/1/bin``) on the same cost."""


    def _algorithm(self, pop_size, sampling):
        from pymoo.algorithms.soo.nonconvex.de import DE

        return DE(pop_size=pop_size, sampling=sampling)


@REGISTRY.register("pymoo-pso")
class PymooPSO(_PymooPeer):
    """pymoo's PSO on the same cost."""


    def _algorithm(self, pop_size, sampling):
        from pymoo.algorithms.soo.nonconvex.pso import PSO

        return PSO(pop_size=pop_size, sampling=sampling)
