"""Exact orienteering baseline as a MIP with MTZ subtour elimination (OR-Tools).

Variables: x_ab in {0, 1} per kept arc, y_i in {0, 1} per node (visited),
and Miller-Tucker-Zemlin potentials that grow along used arcs: arrival times
a_i in [0, T_nabla] (default, tighter) or visit positions u_i in [0, k-1].
The model is solved through ``pywraplp`` with SCIP (default), HiGHS or CBC.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import Any

from armpa_opt.core.errors import ConfigError, SolverUnavailableError
from armpa_opt.core.result import SolveResult, Status
from armpa_opt.core.solver import SolverConfig, Timer
from armpa_opt.mission.problem import MissionProblem
from armpa_opt.mission.solvers.arcs import ArcData, route_from_arcs
from armpa_opt.mission.solvers.base import REGISTRY, ExactMissionSolver, Routes, route_result

logger = logging.getLogger(__name__)

BACKENDS = ("SCIP", "HIGHS", "CBC")


@dataclass(frozen=True, kw_only=True)
class MIPConfig(SolverConfig):
    """Settings of the MTZ MIP.

    Attributes:
        backend: ``pywraplp`` backend: ``"SCIP"``, ``"HIGHS"`` or ``"CBC"``.
        threads: Solver threads.
        formulation: ``"time"`` (MTZ on arrival times, tighter) or ``"order"``
            (classic MTZ on visit positions).
    """

    backend: str = "SCIP"
    threads: int = 1
    formulation: str = "time"

    def __post_init__(self) -> None:
        if self.backend not in BACKENDS:
            raise ConfigError(
                "backend", f"must be one of {', '.join(BACKENDS)}, got {self.backend!r}"
            )
        if self.formulation not in ("time", "order"):
            raise ConfigError(
                "formulation", f"must be 'time' or 'order', got {self.formulation!r}"
            )
        if not isinstance(self.threads, int) or self.threads < 1:
            raise ConfigError("threads", f"must be an integer >= 1, got {self.threads!r}")


def _status_map() -> dict[int, Status]:
    from ortools.linear_solver import pywraplp

    S = pywraplp.Solver
    return {
        S.OPTIMAL: Status.OPTIMAL,
        S.FEASIBLE: Status.FEASIBLE,
        S.INFEASIBLE: Status.INFEASIBLE,
        S.UNBOUNDED: Status.ERROR,
        S.ABNORMAL: Status.NUMERICAL_ERROR,
        S.MODEL_INVALID: Status.ERROR,
        S.NOT_SOLVED: Status.TIME_LIMIT,
    }


@dataclass(frozen=True)
class _ArcModel:
    """The MIP's decision variables, and the arcs leaving and entering each node."""

    x: list[Any]
    y: dict[int, Any]
    lit: dict[tuple[int, int], Any]
    out_arcs: dict[int, list[Any]]
    in_arcs: dict[int, list[Any]]


def _new_solver(backend: str) -> Any:
    """A ``pywraplp`` solver of ``backend``, silenced."""
    from ortools.linear_solver import pywraplp

    solver = pywraplp.Solver.CreateSolver(backend)
    if solver is None:
        raise SolverUnavailableError(f"OR-Tools was built without the {backend} backend")
    if backend == "HIGHS":
        # HiGHS prints its banner on stdout even with output suppressed
        solver.SetSolverSpecificParametersAsString("output_flag=false")
    return solver


def _variables(solver: Any, data: ArcData) -> _ArcModel:
    """x_ab per kept arc and y_i per node."""
    x = [solver.BoolVar(f"x_{a}_{b}") for a, b in data.arcs]
    y = {i: solver.BoolVar(f"y_{i}") for i in data.nodes}
    out_arcs: dict[int, list] = {i: [] for i in data.nodes}
    in_arcs: dict[int, list] = {i: [] for i in data.nodes}
    for (a, b), var in zip(data.arcs, x, strict=True):
        out_arcs[a].append(var)
        in_arcs[b].append(var)
    lit = dict(zip(data.arcs, x, strict=True))
    return _ArcModel(x=x, y=y, lit=lit, out_arcs=out_arcs, in_arcs=in_arcs)


def _add_routing(solver: Any, data: ArcData, m: _ArcModel) -> None:
    """The route is one path from S to D through the visited nodes."""
    s, d = data.start, data.end
    if data.tour:
        # the tour leaves the depot at most once and comes back as often
        solver.Add(m.y[s] == 1)
        solver.Add(sum(m.out_arcs[s]) <= 1)
        solver.Add(sum(m.out_arcs[s]) == sum(m.in_arcs[s]))
    else:
        # route leaves S once and enters D once
        solver.Add(m.y[s] == 1)
        solver.Add(m.y[d] == 1)
        solver.Add(sum(m.out_arcs[s]) == 1)
        solver.Add(sum(m.in_arcs[d]) == 1)
    # flow conservation: a visited interior node is entered and left once
    for i in data.interior:
        solver.Add(sum(m.in_arcs[i]) == m.y[i])
        solver.Add(sum(m.out_arcs[i]) == m.y[i])
    # each undirected edge in at most one direction
    for (a, b), var in m.lit.items():
        if a < b and (b, a) in m.lit:
            solver.Add(var + m.lit[(b, a)] <= 1)


def _add_subtour_elimination(solver: Any, data: ArcData, m: _ArcModel, formulation: str) -> None:
    """MTZ potentials on arrival times (``"time"``) or visit positions (``"order"``)."""
    s = data.start
    # potentials only grow along used arcs; a tour's return arc into the depot is free
    arcs = [(a, b, var, float(t)) for ((a, b), var), t in
            zip(m.lit.items(), data.arc_time, strict=True) if not (data.tour and b == s)]
    # MTZ subtour elimination on arrival times a_i (time-indexed MTZ): times grow
    # along used arcs, which also bounds T_R = a_D by the budget (5-4)/(5-5). With a
    # zero-time arc a cycle would keep its times, so positions are added then too.
    if formulation == "time":
        arr = {i: solver.NumVar(0.0, data.budget, f"a_{i}") for i in data.nodes}
        solver.Add(arr[s] == 0)
        for a, b, var, t in arcs:
            big = data.budget + t
            solver.Add(arr[b] >= arr[a] + t - big * (1 - var))
    if formulation == "order" or any(t <= 0 for *_, t in arcs):
        n = len(data.nodes)
        u = {i: solver.NumVar(0.0, n - 1, f"u_{i}") for i in data.nodes}
        solver.Add(u[s] == 0)
        for a, b, var, _ in arcs:
            solver.Add(u[b] >= u[a] + 1 - n * (1 - var))


def _add_budget_and_objective(solver: Any, data: ArcData, m: _ArcModel) -> None:
    """The time budget, and W_R to maximise."""
    x, y = m.x, m.y
    # (5-4)/(5-5) budget
    solver.Add(sum(float(t) * v for t, v in zip(data.arc_time, x, strict=True)) <= data.budget)
    # W_R: edge weights and node scores
    solver.Maximize(
        sum(float(w) * v for w, v in zip(data.arc_weight, x, strict=True))
        + sum(float(sc) * y[i] for i, sc in zip(data.nodes, data.node_score, strict=True))
    )


def _solution(solver: Any, data: ArcData, m: _ArcModel, code: int) -> tuple[list | None, float]:
    """The route of the chosen arcs and the best bound (``None``, NaN without a solution)."""
    from ortools.linear_solver import pywraplp

    if code not in (pywraplp.Solver.OPTIMAL, pywraplp.Solver.FEASIBLE):
        return None, math.nan
    chosen = [arc for arc, var in m.lit.items() if var.solution_value() > 0.5]
    return route_from_arcs(data, chosen), float(solver.Objective().BestBound())


def _status(code: int, route: list | None, limited: bool) -> Status:
    """The result status of a backend code, given whether the time limit was reached."""
    from ortools.linear_solver import pywraplp

    status = _status_map().get(code, Status.ERROR)
    if status is Status.FEASIBLE and limited:
        status = Status.TIME_LIMIT
    if code == pywraplp.Solver.NOT_SOLVED and not limited:
        status = Status.ERROR
    if route is None and status.has_solution:
        status = Status.TIME_LIMIT if limited else Status.ERROR
    return status


@REGISTRY.register("milp-mip")
class MIPSolver(ExactMissionSolver):
    """MIP with MTZ subtour elimination via OR-Tools ``pywraplp`` (SCIP/HiGHS/CBC)."""

    requires = ("ortools",)
    Config = MIPConfig

    def _solve_model(self, problem: MissionProblem, data: ArcData, *, seed: int | None,
                     time_limit: float | None, timer: Timer, warm_start: Routes) -> SolveResult:
        cfg: MIPConfig = self.config  # type: ignore[assignment]
        solver = _new_solver(cfg.backend)
        model = _variables(solver, data)
        _add_routing(solver, data, model)
        _add_subtour_elimination(solver, data, model, cfg.formulation)
        _add_budget_and_objective(solver, data, model)
        solver.SetNumThreads(cfg.threads)
        if time_limit is not None:
            solver.SetTimeLimit(max(int(1000 * (time_limit - timer.elapsed())), 1))
        code = solver.Solve()
        logger.debug("%s: status %s after %.2f s", cfg.backend, code, timer.elapsed())
        route, bound = _solution(solver, data, model, code)
        limited = time_limit is not None and timer.elapsed() >= 0.95 * time_limit
        result = route_result(
            self.name,
            problem,
            route,
            status=_status(code, route, limited),
            bound=bound,
            message=f"{cfg.backend} status {code}",
        )
        if route is not None and not result.metrics["feasible"]:
            # the backend's feasibility tolerance let the route overrun T_nabla
            result = route_result(
                self.name,
                problem,
                route,
                status=Status.NUMERICAL_ERROR,
                bound=bound,
                message="route overruns the budget (tolerance)",
            )
        return result
