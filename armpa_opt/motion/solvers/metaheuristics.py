"""The book's DE, PSO and BBO motion planners (6.3, Fig 6.6).

Each adapter runs the shared engine of :mod:`armpa_opt.optim` over the free
control-point coordinates with the book's motion settings (population 120,
100 iterations):

* DE: scale factor ``F ∈ [0.2, 0.8]``, crossover rate 0.4;
* PSO: the book gives acceleration coefficients "1.8 to 2.5" and an inertia
  range [0.5, 1.5]; we use ``c1 = 1.8`` (cognitive), ``c2 = 2.5`` (social)
  and an inertia falling linearly from 1.5 to 0.5;
* BBO: emigration ``μ ∈ [0, 1]`` (``E_r = 1``), ``λ = 1 − μ``, maximum
  mutation rate 0.1.

The initial population holds the straight leg (and, for re-planning, the
previous solution with perturbations of it); the rest is uniform in the
leg's window.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

from armpa_opt.core.checks import check_range
from armpa_opt.core.errors import ConfigError
from armpa_opt.motion.problem import LegProblem
from armpa_opt.motion.solvers.base import (
    REGISTRY,
    MotionSolver,
    MotionSolverConfig,
    RunOutcome,
    counted,
    initial_population,
)
from armpa_opt.optim import BBOConfig, DEConfig, EngineConfig, PSOConfig, minimize
from armpa_opt.optim.adapter import EngineSolver


@dataclass(frozen=True, kw_only=True)
class MotionMetaheuristicConfig(MotionSolverConfig):
    """Settings of a population-based motion planner.

    Attributes:
        engine: The engine's configuration (population, iterations, operators);
            the planners' defaults are the book's motion settings.
        seed_straight: Put the straight leg into the initial population.
        warm_spread: Perturbation size around a warm start (fraction of the box).
        warm_fraction: Share of the population seeded around a warm start.
    """

    engine: EngineConfig = field(default_factory=DEConfig)
    seed_straight: bool = True
    warm_spread: float = 0.03
    warm_fraction: float = 0.5

    def __post_init__(self) -> None:
        if not isinstance(self.engine, EngineConfig):
            raise ConfigError("engine", f"must be an engine configuration, got "
                              f"{type(self.engine).__name__}")
        check_range(self, "warm_spread", 0.0, 1.0)
        check_range(self, "warm_fraction", 0.0, 1.0)


class MetaheuristicSolver(EngineSolver, MotionSolver):
    """Runs an :mod:`armpa_opt.optim` engine over the control points."""

    stochastic: ClassVar[bool] = True
    Config = MotionMetaheuristicConfig

    def _solve(self, problem: LegProblem, rng, time_limit, x0) -> RunOutcome:
        cfg = self.config
        init = initial_population(
            problem, rng, cfg.engine.pop_size, x0, straight=cfg.seed_straight,
            spread=cfg.warm_spread, warm_fraction=cfg.warm_fraction,
        )
        fun, count = counted(problem.cost)
        trace: list[tuple[int, float]] = []

        def callback(engine) -> None:
            trace.append((int(engine.evaluations), float(engine.best_f)))

        res = minimize(
            cfg.engine, fun, problem.lower, problem.upper, rng,
            init=init if len(init) else None, time_limit=time_limit, callback=callback,
        )
        first = (min(cfg.engine.pop_size, count[0]), float(res.history[0]))
        return RunOutcome(
            x=res.x, evaluations=count[0], iterations=res.iterations,
            history=res.history, stopped=res.stopped,
            extra={
                "mean_history": tuple(res.mean_history),
                "evaluation_trace": tuple([first, *trace]),
            },
        )


@REGISTRY.register("de")
class DEMotion(MetaheuristicSolver):
    """Differential evolution motion planner (book 6.3): ``F ∈ [0.2, 0.8]``, ``CR = 0.4``."""

    engine_config = DEConfig
    engine_defaults = {"pop_size": 120, "iterations": 100, "cr": 0.4}


@REGISTRY.register("pso")
class PSOMotion(MetaheuristicSolver):
    """Particle swarm motion planner (book 6.3): ``c1 = 1.8``, ``c2 = 2.5``, inertia 1.5 → 0.5."""

    engine_config = PSOConfig
    engine_defaults = {"pop_size": 120, "iterations": 100, "c1": 1.8, "c2": 2.5,
                       "w_max": 1.5, "w_min": 0.5}


@REGISTRY.register("bbo")
class BBOMotion(MetaheuristicSolver):
    """Biogeography-based motion planner (book 6.3): ``E_r = 1`` (μ ∈ [0, 1]), ``m_max = 0.1``."""

    engine_config = BBOConfig
    engine_defaults = {"pop_size": 120, "iterations": 100, "m_max": 0.1, "mu": 1.0}


__all__ = [
    "BBOMotion",
    "DEMotion",
    "MotionMetaheuristicConfig",
    "MetaheuristicSolver",
    "PSOMotion",
]
