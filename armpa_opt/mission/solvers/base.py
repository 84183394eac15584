"""The mission-solver registry and what every mission solver shares."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np

from armpa_opt.core.errors import ConfigError, InputError
from armpa_opt.core.registry import Registry
from armpa_opt.core.result import SolveResult, SolverStats, Status, relative_gap
from armpa_opt.core.solver import Solver, Timer
from armpa_opt.mission.evaluate import check_structure, route_metrics
from armpa_opt.mission.network import OperationNetwork
from armpa_opt.mission.problem import MissionProblem
from armpa_opt.mission.solvers.arcs import arc_data

REGISTRY: Registry[type[MissionSolver]] = Registry("mission solver")
"""All mission solvers by name (``armpa mission solve --solver NAME``)."""


Routes = tuple[tuple[int, ...], ...]
"""Routes of a warm start: node ids from S to D, each checked (:meth:`MissionSolver.solve`)."""


class MissionSolver(Solver):
    """Base of the mission solvers: problem coercion, objective check, warm starts.

    A warm start is a route (or a sequence of routes) from S to D, e.g. the
    previous plan; solvers that use one (:attr:`supports_warm_start`) seed
    their search with it. Subclasses implement :meth:`_solve`.
    """

    layer: ClassVar[str] = "mission"
    objectives: ClassVar[tuple[str, ...]] = ("orienteering", "book")

    def prepare(self, problem: MissionProblem | OperationNetwork) -> MissionProblem:
        """A :class:`MissionProblem` (a bare network means orienteering) this solver supports."""
        problem = as_problem(problem)
        if problem.objective not in self.objectives:
            raise ConfigError(
                "objective",
                f"solver {self.name!r} supports {', '.join(self.objectives)}, "
                f"not {problem.objective!r}",
            )
        return problem

    def prepare_warm_start(
        self, problem: MissionProblem, warm_start: Sequence[int] | Sequence[Sequence[int]]
    ) -> Routes:
        """Routes of a warm start, each checked to be a structurally valid S-D route."""
        try:
            items = list(warm_start)
            single = all(isinstance(n, int | np.integer) for n in items)
            routes = [items] if single else [list(r) for r in items]
            routes = [tuple(int(n) for n in r) for r in routes]
        except (TypeError, ValueError):
            raise InputError(
                "warm_start: expected a route (node ids) or a list of routes"
            ) from None
        for r in routes:
            problems = check_structure(problem.network, r)
            if problems:
                raise InputError(f"warm_start: route {list(r)} is not valid: {problems[0]}")
        return tuple(routes)

    def run(
        self,
        problem: MissionProblem,
        *,
        seed: int | None,
        time_limit: float | None,
        warm_start: Routes | None,
        timer: Timer,
    ) -> SolveResult:
        """Hand the problem and the checked warm-start routes to :meth:`_solve`."""
        return self._solve(problem, seed=seed, time_limit=time_limit, timer=timer,
                           warm_start=warm_start or ())

    def error_result(self, problem: MissionProblem, message: str) -> SolveResult:
        """An ERROR result carrying the backend's message."""
        return route_result(self.name, problem, None, status=Status.ERROR, message=message)

    def _solve(self, problem: MissionProblem, *, seed: int | None, time_limit: float | None,
               timer: Timer, warm_start: Routes = ()) -> SolveResult:
        raise NotImplementedError


class ArcModelSolver(MissionSolver):
    """Base of the deterministic orienteering models (W_R) built on the pruned arcs.

    :meth:`_solve` builds the solver's model data (:meth:`model_data`, by default
    the pruned arc view of :func:`~armpa_opt.mission.solvers.arcs.arc_data`);
    when the fastest S-D route exceeds T_nabla it returns :func:`over_budget`,
    else it hands the data to :meth:`_solve_model`, which subclasses implement.
    """

    stochastic: ClassVar[bool] = False
    objectives: ClassVar[tuple[str, ...]] = ("orienteering",)

    def model_data(self, problem: MissionProblem) -> Any:
        """The data the model is built from, or ``None`` if no route fits the budget.

        Args:
            problem: The checked problem.

        Returns:
            The network's :class:`~armpa_opt.mission.solvers.arcs.ArcData`, ``None``
            when its fastest S-D route exceeds the budget (not ``reachable``).
        """
        data = arc_data(problem.network)
        return data if data.reachable else None

    def _solve(self, problem: MissionProblem, *, seed: int | None, time_limit: float | None,
               timer: Timer, warm_start: Routes = ()) -> SolveResult:
        """The budget guard (:func:`over_budget`), then :meth:`_solve_model` on the data."""
        data = self.model_data(problem)
        if data is None:
            return over_budget(self.name, problem)
        return self._solve_model(problem, data, seed=seed, time_limit=time_limit, timer=timer,
                                 warm_start=warm_start)

    def _solve_model(self, problem: MissionProblem, data: Any, *, seed: int | None,
                     time_limit: float | None, timer: Timer, warm_start: Routes) -> SolveResult:
        """Build and solve the model of ``data`` (from :meth:`model_data`, never ``None``).

        Args:
            problem: The checked problem.
            data: What :meth:`model_data` returned.
            seed: The run's seed (``None``: the backend's default).
            time_limit: Wall-clock seconds for the whole run, or ``None``.
            timer: The run's timer (its elapsed time counts against ``time_limit``).
            warm_start: Checked warm-start routes (empty without one).

        Returns:
            The run's result.
        """
        raise NotImplementedError


class ExactMissionSolver(ArcModelSolver):
    """Base of the exact orienteering models (MILPs, CP-SAT, branch-and-cut)."""

    exact: ClassVar[bool] = True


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
