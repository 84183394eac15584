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

from dataclasses import dataclass
from typing import ClassVar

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
from armpa_opt.optim.base import check_range


@dataclass(frozen=True, kw_only=True)
class MotionMetaheuristicConfig(MotionSolverConfig):
    """Settings common to the population-based motion planners.

    Attributes:
        pop_size: Population size (book: 120).
        iterations: Generations after the initial one (book: 100).
        seed_straight: Put the straight leg into the initial population.
        warm_spread: Perturbation size around a warm start (fraction of the box).
        warm_fraction: Share of the population seeded around a warm start.
    """

    pop_size: int = 120
    iterations: int = 100
    seed_straight: bool = True
    warm_spread: float = 0.03
    warm_fraction: float = 0.5

    def __post_init__(self) -> None:
        # the engine checks population, iterations and its operators' settings now,
        # so a bad setting is a ConfigError at construction, not a failed run
        if type(self).engine is not MotionMetaheuristicConfig.engine:
            self.engine()
        check_range(self, "warm_spread", 0.0, 1.0)
        check_range(self, "warm_fraction", 0.0, 1.0)

    def engine(self) -> EngineConfig:
        """The engine configuration of :mod:`armpa_opt.optim`."""
        raise NotImplementedError


class MetaheuristicSolver(MotionSolver):
    """Runs an :mod:`armpa_opt.optim` engine over the control points."""

    stochastic: ClassVar[bool] = True

    def _solve(self, problem: LegProblem, rng, time_limit, x0) -> RunOutcome:
        cfg = self.config
        init = initial_population(
            problem, rng, cfg.pop_size, x0, straight=cfg.seed_straight,
            spread=cfg.warm_spread, warm_fraction=cfg.warm_fraction,
        )
        fun, count = counted(problem.cost)
        trace: list[tuple[int, float]] = []

        def callback(engine) -> None:
            trace.append((int(engine.evaluations), float(engine.best_f)))

        res = minimize(
            cfg.engine(), fun, problem.lower, problem.upper, rng,
            init=init if len(init) else None, time_limit=time_limit, callback=callback,
        )
        first = (min(cfg.pop_size, count[0]), float(res.history[0]))
        return RunOutcome(
            x=res.x, evaluations=count[0], iterations=res.iterations,
            history=res.history, stopped=res.stopped,
            extra={
                "mean_history": tuple(res.mean_history),
                "evaluation_trace": tuple([first, *trace]),
            },
        )


@dataclass(frozen=True, kw_only=True)
class DEMotionConfig(MotionMetaheuristicConfig):
    """Book DE for motion: ``F ∈ [0.2, 0.8]``, ``CR = 0.4``."""

    f_min: float = 0.2
    f_max: float = 0.8
    cr: float = 0.4
    mutant_selection: bool = True

    def engine(self) -> DEConfig:
        return DEConfig(
            pop_size=self.pop_size, iterations=self.iterations, f_min=self.f_min,
            f_max=self.f_max, cr=self.cr, mutant_selection=self.mutant_selection,
        )


@dataclass(frozen=True, kw_only=True)
class PSOMotionConfig(MotionMetaheuristicConfig):
    """Book PSO for motion: ``c1 = 1.8``, ``c2 = 2.5``, inertia 1.5 → 0.5."""

    c1: float = 1.8
    c2: float = 2.5
    w_max: float = 1.5
    w_min: float = 0.5
    v_max_frac: float = 0.2

    def engine(self) -> PSOConfig:
        return PSOConfig(
            pop_size=self.pop_size, iterations=self.iterations, c1=self.c1, c2=self.c2,
            w_max=self.w_max, w_min=self.w_min, v_max_frac=self.v_max_frac,
        )


@dataclass(frozen=True, kw_only=True)
class BBOMotionConfig(MotionMetaheuristicConfig):
    """Book BBO for motion: ``E_r = 1`` (μ ∈ [0, 1]), ``λ = 1 − μ``, ``m_max = 0.1``."""

    m_max: float = 0.1
    mu: float = 1.0
    elites: int = 2
    mutation_scale: float = 0.02

    def engine(self) -> BBOConfig:
        return BBOConfig(
            pop_size=self.pop_size, iterations=self.iterations, m_max=self.m_max,
            mu=self.mu, elites=self.elites, mutation_scale=self.mutation_scale,
        )


@REGISTRY.register("de")
class DEMotion(MetaheuristicSolver):
    """Differential evolution motion planner (book 6.3)."""

    Config = DEMotionConfig


@REGISTRY.register("pso")
class PSOMotion(MetaheuristicSolver):
    """Particle swarm motion planner (book 6.3)."""

    Config = PSOMotionConfig


@REGISTRY.register("bbo")
class BBOMotion(MetaheuristicSolver):
    """Biogeography-based motion planner (book 6.3)."""

    Config = BBOMotionConfig


def metaheuristic_for(name: str, **overrides) -> MetaheuristicSolver:
    """One of the book's planners by engine name (``de``, ``pso``, ``bbo``)."""
    cls = {"de": DEMotion, "pso": PSOMotion, "bbo": BBOMotion}[name]
    return cls(**overrides)


__all__ = [
    "BBOMotion",
    "BBOMotionConfig",
    "DEMotion",
    "DEMotionConfig",
    "MotionMetaheuristicConfig",
    "MetaheuristicSolver",
    "PSOMotion",
    "PSOMotionConfig",
    "metaheuristic_for",
]
