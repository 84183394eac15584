"""Memetic mission planners: the book's DE / PSO / BBO plus a route local search.

Not in the book. The book's algorithms stay as they are under ``de``, ``pso``
and ``bbo``; these variants (``de-ls``, ``pso-ls``, ``bbo-ls``) run the same
engine and, every ``ls_every`` generations, decode the ``ls_individuals`` best
distinct routes of the population, improve them with
:func:`armpa_opt.mission.localsearch.improve` and write the improved routes
back as key vectors (Lamarckian learning: :func:`~armpa_opt.mission.decode.encode`
gives keys that decode to exactly that route; they replace the worst members).
At the end the ``ls_final`` best distinct routes are polished once more and the
best is reported. Orienteering objective only (the local search ranks routes
by W_R, then T_R).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from armpa_opt.core.errors import ConfigError
from armpa_opt.mission.decode import decode_batch, encode, routes_from_batch
from armpa_opt.mission.evaluate import orienteering_fitness
from armpa_opt.mission.localsearch import LocalSearchConfig, improve
from armpa_opt.mission.problem import MissionProblem
from armpa_opt.mission.solvers.base import REGISTRY
from armpa_opt.mission.solvers.metaheuristics import (
    BBOSolver,
    DESolver,
    MetaheuristicConfig,
    PSOSolver,
)
from armpa_opt.optim import Engine, OptimResult, minimize


@dataclass(frozen=True, kw_only=True)
class MemeticConfig(MetaheuristicConfig):
    """Settings of a memetic planner (engine settings as for the book's solver).

    Attributes:
        local_search: Moves of the route local search.
        ls_every: Generations between two rounds of local search.
        ls_individuals: Best distinct routes improved in each round.
        ls_final: Best distinct routes of the final population polished at the end.
    """

    local_search: LocalSearchConfig = field(default_factory=LocalSearchConfig)
    ls_every: int = 10
    ls_individuals: int = 3
    ls_final: int = 5

    def __post_init__(self) -> None:
        for name, lo in (("ls_every", 1), ("ls_individuals", 0), ("ls_final", 0)):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or v < lo:
                raise ConfigError(name, f"must be an integer >= {lo}, got {v!r}")


@dataclass
class _LearningState:
    """Counters of the local search over one run."""

    rounds: int = 0
    improved: int = 0
    moves: int = 0
    scans: int = 0


class _Memetic:
    """Mixin replacing the plain engine run by the memetic one."""

    objectives: ClassVar[tuple[str, ...]] = ("orienteering",)
    Config = MemeticConfig
    config: MemeticConfig

    def _search(
        self,
        problem: MissionProblem,
        rng: np.random.Generator,
        init: np.ndarray | None,
        time_limit: float | None,
    ) -> tuple[OptimResult, list[int], dict[str, Any]]:
        cfg = self.config
        state = _LearningState()

        def learn(engine: Engine) -> None:
            if engine.iteration % cfg.ls_every == 0 and cfg.ls_individuals:
                n = cfg.ls_individuals
                routes = _best_routes(problem, engine.population, engine.fitness, n)
                better = _improve_all(problem, routes, cfg.local_search, state)
                if better:
                    keys = np.array([encode(problem.network, r, rng) for r in better])
                    engine.inject(keys, problem.fitness(keys))
                state.rounds += 1

        res = minimize(
            cfg.engine,
            problem.fitness,
            problem.lower,
            problem.upper,
            rng,
            init=init,
            time_limit=time_limit,
            callback=learn,
        )
        pool = _best_routes(problem, res.population, res.fitness, max(cfg.ls_final, 1))
        polished = _improve_all(problem, pool[: cfg.ls_final], cfg.local_search, state)
        candidates = pool + polished
        route = min(candidates, key=lambda r: _route_fitness(problem, r))
        extra = dataclasses.asdict(state)
        return res, list(route), {f"ls_{k}": v for k, v in extra.items()}


def _best_routes(
    problem: MissionProblem, X: np.ndarray, f: np.ndarray, n: int
) -> list[tuple[int, ...]]:
    """The ``n`` best distinct decoded routes of a population."""
    order = np.argsort(f, kind="stable")
    routes = routes_from_batch(*decode_batch(problem.network, X[order]))
    out: list[tuple[int, ...]] = []
    for r in routes:
        if r not in out:
            out.append(r)
            if len(out) == n:
                break
    return out


def _improve_all(
    problem: MissionProblem,
    routes: list[tuple[int, ...]],
    config: LocalSearchConfig,
    state: _LearningState,
) -> list[tuple[int, ...]]:
    """Local optima of ``routes`` that differ from their start (duplicates removed)."""
    out: list[tuple[int, ...]] = []
    for r in routes:
        res = improve(problem.network, r, config)
        state.moves += res.moves
        state.scans += res.scans
        if res.moves and res.route not in out:
            out.append(res.route)
            state.improved += 1
    return out


def _route_fitness(problem: MissionProblem, route: tuple[int, ...]) -> float:
    net = problem.network
    r = np.asarray(route)
    t = float(net.time_matrix[r[:-1], r[1:]].sum())
    w = float(net.weight_matrix[r[:-1], r[1:]].sum() + net.scores[r].sum())
    return float(orienteering_fitness(np.array([t]), np.array([w]), net.budget)[0])


@REGISTRY.register("de-ls")
class DEMemetic(_Memetic, DESolver):
    """Memetic DE: the book's DE (5-6 ... 5-9) with a route local search."""



@REGISTRY.register("pso-ls")
class PSOMemetic(_Memetic, PSOSolver):
    """Memetic PSO: the book's PSO (5-10) with a route local search."""



@REGISTRY.register("bbo-ls")
class BBOMemetic(_Memetic, BBOSolver):
    """Memetic BBO: the book's BBO (5-11 ... 5-14) with a route local search."""

