"""The mission-solver registry and what every mission solver shares."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, ClassVar

from armpa_opt.core.errors import ConfigError
from armpa_opt.core.registry import Registry
from armpa_opt.core.result import SolveResult, SolverStats, Status, relative_gap
from armpa_opt.core.solver import Solver, Timer
from armpa_opt.mission.evaluate import route_metrics
from armpa_opt.mission.network import OperationNetwork
from armpa_opt.mission.problem import MissionProblem

REGISTRY: Registry[type[MissionSolver]] = Registry("mission solver")
"""All mission solvers by name (``armpa mission solve --solver NAME``)."""


class MissionSolver(Solver):
    """Base of the mission solvers: problem coercion, objective check, timing.

    Subclasses implement :meth:`_solve`; :meth:`solve` wraps it with the checks
    and the timer every solver needs.
    """

    layer: ClassVar[str] = "mission"
    objectives: ClassVar[tuple[str, ...]] = ("orienteering", "book")

    def solve(
        self,
        problem: MissionProblem | OperationNetwork,
        *,
        seed: int | None = None,
        time_limit: float | None = None,
    ) -> SolveResult:
        """Plan a route.

        Args:
            problem: A :class:`MissionProblem` (a bare network means the orienteering
                objective).
            seed: Seed of every random choice (stochastic solvers).
            time_limit: Wall-clock limit in seconds, or ``None``.

        Returns:
            The result; ``solution`` is the route as a tuple of node ids.

        Raises:
            ConfigError: If the solver does not support the problem's objective or the
                time limit is not positive.
            SolverUnavailableError: If a required backend is missing.
        """
        problem = as_problem(problem)
        if problem.objective not in self.objectives:
            raise ConfigError(
                "objective",
                f"solver {self.name!r} supports {', '.join(self.objectives)}, "
                f"not {problem.objective!r}",
            )
        if time_limit is not None and not (math.isfinite(time_limit) and time_limit > 0):
            raise ConfigError("time_limit", f"must be > 0 seconds, got {time_limit!r}")
        self.check_available()
        with Timer() as timer:
            result = self._solve(problem, seed=seed, time_limit=time_limit, timer=timer)
        stats = result.stats
        fixed = SolverStats(
            wall_time=timer.wall,
            cpu_time=timer.cpu,
            iterations=stats.iterations,
            evaluations=stats.evaluations,
            history=stats.history,
        )
        return _replace(result, stats=fixed)

    def _solve(
        self,
        problem: MissionProblem,
        *,
        seed: int | None,
        time_limit: float | None,
        timer: Timer,
    ) -> SolveResult:
        raise NotImplementedError


def as_problem(problem: MissionProblem | OperationNetwork) -> MissionProblem:
    """Wrap a bare network as an orienteering problem."""
    if isinstance(problem, OperationNetwork):
        return MissionProblem(problem)
    if not isinstance(problem, MissionProblem):
        raise ConfigError("problem", f"expected a MissionProblem, got {type(problem).__name__}")
    return problem


def over_budget(solver: str, problem: MissionProblem) -> SolveResult:
    """The INFEASIBLE result of a network whose fastest S-D route exceeds T_nabla."""
    return route_result(
        solver,
        problem,
        None,
        status=Status.INFEASIBLE,
        message="the fastest S-D route exceeds the budget",
    )


def route_result(
    solver: str,
    problem: MissionProblem,
    route: Sequence[int] | None,
    *,
    status: Status | None = None,
    bound: float = math.nan,
    iterations: int = 0,
    evaluations: int = 0,
    history: Sequence[float] = (),
    message: str = "",
    extra: dict[str, Any] | None = None,
) -> SolveResult:
    """A result for ``route`` with metrics recomputed from the route itself.

    Without an explicit ``status`` the route's feasibility decides between
    ``FEASIBLE`` and ``INFEASIBLE``. The gap is computed against ``bound``.
    """
    stats = SolverStats(
        iterations=iterations, evaluations=evaluations, history=tuple(float(h) for h in history)
    )
    if route is None:
        return SolveResult(
            solver=solver,
            status=status or Status.INFEASIBLE,
            sense=problem.sense,
            bound=bound,
            stats=stats,
            message=message,
            extra=extra or {},
        )
    route = tuple(int(n) for n in route)
    metrics = route_metrics(problem.network, route, problem.phi)
    if status is None:
        status = Status.FEASIBLE if metrics["feasible"] else Status.INFEASIBLE
    objective = problem.objective_value(metrics)
    return SolveResult(
        solver=solver,
        status=status,
        objective=objective,
        sense=problem.sense,
        solution=route,
        metrics=metrics,
        bound=bound,
        gap=relative_gap(objective, bound),
        stats=stats,
        message=message,
        extra=extra or {},
    )


def _replace(result: SolveResult, **changes: Any) -> SolveResult:
    from dataclasses import replace

    return replace(result, **changes)
