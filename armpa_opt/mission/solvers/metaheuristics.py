"""The book's metaheuristic mission planners: DE, PSO and BBO over key vectors (5.4).

Each runs the shared engine of :mod:`armpa_opt.optim` on key vectors in
[-100, 100]^k (one key per node, decoded by priority, Fig 5.2), seeded with a
population of routes within T_nabla where possible (book 5.4.1: "initialized
with feasible routes"). The fitness is C_R (5-5) for the ``book`` objective or
the penalised orienteering fitness; the result is the decoded best vector with
its metrics recomputed from the route.

Book settings (5.5): population 70, 100 iterations; DE F in [0.2, 0.8], CR 0.2;
PSO c1 = 1.5, c2 = 2, omega = (t_max - t)/t_max; BBO m_max = 0.5, mu = 0.2.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from armpa_opt.core.result import SolveResult, Status
from armpa_opt.core.rng import as_generator
from armpa_opt.core.solver import SolverConfig, Timer
from armpa_opt.mission.decode import decode, encode
from armpa_opt.mission.problem import MissionProblem
from armpa_opt.mission.solvers.base import REGISTRY, MissionSolver, Routes, route_result
from armpa_opt.optim import (
    BBOConfig,
    DEConfig,
    Engine,
    EngineConfig,
    OptimResult,
    PSOConfig,
    minimize,
)
from armpa_opt.optim.adapter import EngineSolver


@dataclass(frozen=True, kw_only=True)
class MissionMetaheuristicConfig(SolverConfig):
    """Settings of a metaheuristic mission planner.

    Attributes:
        engine: The engine's configuration (population, iterations, operators).
        feasible_init: Start from routes within T_nabla (else uniform random keys).
    """

    engine: EngineConfig = field(default_factory=DEConfig)
    feasible_init: bool = True


class _Metaheuristic(EngineSolver, MissionSolver):
    """Shared driver; subclasses fix the engine configuration class."""

    exact: ClassVar[bool] = False
    stochastic: ClassVar[bool] = True
    supports_warm_start: ClassVar[bool] = True
    Config = MissionMetaheuristicConfig

    def _solve(self, problem: MissionProblem, *, seed: int | None, time_limit: float | None,
               timer: Timer, warm_start: Routes = ()) -> SolveResult:
        cfg: MissionMetaheuristicConfig = self.config  # type: ignore[assignment]
        rng = as_generator(seed)
        pop = cfg.engine.pop_size
        init = problem.initial_keys(pop, rng) if cfg.feasible_init else None
        if warm_start:
            seeds = np.array([encode(problem.network, r, rng) for r in warm_start[:pop]])
            init = seeds if init is None else np.vstack([seeds, init])[:pop]
        remaining = None if time_limit is None else max(time_limit - timer.elapsed(), 1e-3)
        res, route, extra = self._search(problem, rng, init, remaining)
        result = route_result(
            self.name,
            problem,
            route,
            iterations=res.iterations,
            evaluations=res.evaluations,
            history=_objective_history(problem, res.history),
            message=f"stopped on {res.stopped}",
            extra=extra,
        )
        if res.stopped == "time_limit" and result.status is Status.FEASIBLE:
            result = dataclasses.replace(result, status=Status.TIME_LIMIT)
        return result

    def _search(self, problem: MissionProblem, rng: np.random.Generator, init: np.ndarray | None,
                time_limit: float | None) -> tuple[OptimResult, list[int], dict[str, Any]]:
        """Run the engine; returns its result, the route to report and extra fields."""
        res = self._run_engine(problem, rng, init, time_limit)
        return res, decode(problem.network, res.x), {}

    def _run_engine(self, problem: MissionProblem, rng: np.random.Generator,
                    init: np.ndarray | None, time_limit: float | None,
                    callback: Callable[[Engine], None] | None = None) -> OptimResult:
        """The engine's run over the key box on the problem's fitness."""
        return minimize(self.config.engine, problem.fitness, problem.lower, problem.upper,
                        rng, init=init, time_limit=time_limit, callback=callback)


def _objective_history(problem: MissionProblem, history: tuple[float, ...]) -> list[float]:
    """Best fitness per iteration in objective units (W_R, or C_R for ``book``)."""
    if problem.objective == "book":
        return list(history)
    # orienteering fitness is -(W_R + tie-break) when feasible, > 0 when over budget
    return [-f if f <= 0 else math.nan for f in history]


@REGISTRY.register("de")
class DESolver(_Metaheuristic):
    """Differential evolution (5-6 ... 5-9) over priority keys."""

    engine_config = DEConfig


@REGISTRY.register("pso")
class PSOSolver(_Metaheuristic):
    """Particle swarm optimisation (5-10) over priority keys."""

    engine_config = PSOConfig


@REGISTRY.register("bbo")
class BBOSolver(_Metaheuristic):
    """Biogeography-based optimisation (5-11 ... 5-14) over priority keys."""

    engine_config = BBOConfig
