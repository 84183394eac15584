"""Anytime exact search: a heuristic's route as the hint of a time-limited CP-SAT run.

For networks too large to prove within the time available. The heuristic
(default ``de-ls``) runs first; its route is given to ``milp-cpsat`` as a
solution hint, and CP-SAT searches for the rest of the time limit. The result
is the better of the two routes with CP-SAT's proven upper bound, so ``gap``
says how far from optimal the route can at most be; the status is ``OPTIMAL``
when CP-SAT closed the gap, else ``TIME_LIMIT`` (or ``FEASIBLE``).

The heuristic may use at most ``heuristic_share`` of the time limit, so CP-SAT
always gets a real part of it. When CP-SAT stops without a usable bound (no
bound, or one below the route found, as after an interrupted presolve) the
reported bound is the knapsack relaxation's (:func:`knapsack_bound`), which
holds for every route; a bound below the reported objective is never returned.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from armpa_opt.core.errors import ConfigError
from armpa_opt.core.result import SolveResult, Status
from armpa_opt.core.solver import SolverConfig, Timer
from armpa_opt.mission.problem import MissionProblem
from armpa_opt.mission.solvers.base import (
    REGISTRY,
    MissionSolver,
    Routes,
    over_budget,
    route_result,
)


@dataclass(frozen=True, kw_only=True)
class AnytimeConfig(SolverConfig):
    """Settings of ``cpsat-anytime``.

    Attributes:
        heuristic: Registered solver whose route seeds CP-SAT.
        iterations: Generations of the heuristic (if it is a metaheuristic).
        time_limit: Total seconds when ``solve()`` is given no limit.
        num_workers: CP-SAT search workers.
        heuristic_share: Largest fraction of the time limit the heuristic may
            use (0 < share < 1); CP-SAT gets the rest.
    """

    heuristic: str = "de-ls"
    iterations: int = 100
    time_limit: float = 10.0
    num_workers: int = 2
    heuristic_share: float = 0.5

    def __post_init__(self) -> None:
        t = self.time_limit
        if not (isinstance(t, int | float) and math.isfinite(t) and t > 0):
            raise ConfigError("time_limit", f"must be a finite number of seconds > 0, got {t!r}")
        share = self.heuristic_share
        if not (isinstance(share, int | float) and not isinstance(share, bool) and 0 < share < 1):
            raise ConfigError("heuristic_share", f"must be a number in (0, 1), got {share!r}")
        for name in ("iterations", "num_workers"):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or v < 1:
                raise ConfigError(name, f"must be an integer >= 1, got {v!r}")


@REGISTRY.register("cpsat-anytime")
class AnytimeCPSAT(MissionSolver):
    """A heuristic route, then CP-SAT hinted with it for the rest of the time limit."""

    exact = False  # proves optimality only when the time suffices
    stochastic = True
    supports_warm_start = True
    objectives = ("orienteering",)
    requires = ("ortools",)
    Config = AnytimeConfig

    def __init__(self, config: AnytimeConfig | None = None, **overrides):
        super().__init__(config, **overrides)
        heuristic = REGISTRY.get(self.config.heuristic)
        if heuristic is type(self) or "orienteering" not in heuristic.objectives:
            raise ConfigError("heuristic", f"{self.config.heuristic!r} cannot seed {self.name!r}")

    def _solve(self, problem: MissionProblem, *, seed: int | None, time_limit: float | None,
               timer: Timer, warm_start: Routes = ()) -> SolveResult:
        cfg: AnytimeConfig = self.config  # type: ignore[assignment]
        net = problem.network
        if net.shortest_time() > net.budget:
            return over_budget(self.name, problem)
        limit = cfg.time_limit if time_limit is None else time_limit
        heuristic = REGISTRY.get(cfg.heuristic)
        overrides = {"iterations": cfg.iterations} if heuristic.stochastic else {}
        first = heuristic(**overrides).solve(
            problem, seed=seed, time_limit=cfg.heuristic_share * limit,
            warm_start=warm_start or None,
        )
        hints = warm_start
        if _has_route(first):
            hints = (tuple(first.solution), *hints)
        left = max(limit - timer.elapsed(), (1.0 - cfg.heuristic_share) * limit / 2)
        from armpa_opt.mission.solvers.cpsat import CPSATSolver

        exact = CPSATSolver(num_workers=cfg.num_workers).solve(
            MissionProblem(net), seed=seed, time_limit=left, warm_start=hints or None
        )
        # a time-limited CP-SAT run may stop before its first route (TIME_LIMIT, no route)
        candidates = [r for r in (exact, first) if _has_route(r)]
        if not candidates:
            return route_result(self.name, problem, None, status=exact.status)
        best = max(candidates, key=lambda r: r.objective)
        proven = (
            exact.status is Status.OPTIMAL
            and _has_route(exact)
            and best.objective >= exact.objective - 1e-9
        )
        status = Status.OPTIMAL if proven else exact.status
        if not status.has_solution:
            status = Status.TIME_LIMIT
        bound = exact.bound
        valid = math.isfinite(bound) and bound >= best.objective - 1e-9 * abs(bound)
        if not (exact.status.has_solution and valid):
            from armpa_opt.mission.solvers.bounds import knapsack_bound

            bound, _ = knapsack_bound(problem, time_limit=max(0.1 * limit, 0.5))
        return route_result(
            self.name,
            problem,
            best.solution,
            status=status,
            bound=bound,
            iterations=first.stats.iterations,
            evaluations=first.stats.evaluations,
            history=(*first.stats.history, best.objective),
            message=f"{cfg.heuristic}: {first.objective:.6g}; CP-SAT {exact.status.value}",
            extra={
                "heuristic": cfg.heuristic,
                "heuristic_objective": first.objective,
                "cpsat_status": exact.status.value,
            },
        )


def _has_route(result: SolveResult) -> bool:
    """The result carries a route with a finite objective."""
    return (
        result.status.has_solution
        and result.solution is not None
        and math.isfinite(result.objective)
    )
