"""Exact orienteering baseline with CP-SAT's circuit constraint (SPEC 2.5).

Model (one Boolean per kept arc, both directions of each edge):

* ``AddCircuit`` over arcs, a self-loop literal per optional node (the node is
  skipped), and the fixed return arc D->S, so the circuit is one S-...-D route;
  a 2-cycle u->v->u is a subtour the circuit forbids, so each edge is used at
  most once in one direction. For a depot tour there is no return arc: the
  circuit runs through the depot, or the depot's own self-loop (with every
  node skipped) is the empty tour, and 2-cycles are forbidden explicitly;
* budget: sum of scaled edge times <= scaled T_nabla (5-4, 5-5 constraint);
* objective: maximise scaled edge weights plus node scores (W_R).

Times are scaled to integers by rounding *down* (a relaxation: every truly
feasible route stays feasible), so CP-SAT's bound is valid for the true problem.
If the optimal route of the relaxation overruns the true budget by the rounding,
the model is re-solved with times rounded *up* (every solution truly feasible).
Weights are exact when integral, otherwise rounded at a fine resolution and the
bound widened by the largest rounding error. True values are always recomputed
from the route.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from armpa_opt.core.errors import ConfigError
from armpa_opt.core.result import SolveResult, Status
from armpa_opt.core.solver import SolverConfig, Timer
from armpa_opt.mission.evaluate import route_time
from armpa_opt.mission.problem import MissionProblem
from armpa_opt.mission.solvers.arcs import ArcData, integer_scale, route_from_arcs
from armpa_opt.mission.solvers.base import REGISTRY, ExactMissionSolver, Routes, route_result

logger = logging.getLogger(__name__)


@dataclass(frozen=True, kw_only=True)
class CPSATConfig(SolverConfig):
    """Settings of the CP-SAT model.

    Attributes:
        num_workers: Search workers (keep <= the cores you own).
        time_resolution: Integer steps the budget is scaled to.
        weight_resolution: Integer value of the largest weight when weights are not integral.
        log: Print CP-SAT's search log.
    """

    num_workers: int = 2
    time_resolution: float = 1e7
    weight_resolution: float = 1e6
    log: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.num_workers, int) or self.num_workers < 1:
            raise ConfigError("num_workers", f"must be an integer >= 1, got {self.num_workers!r}")
        for name in ("time_resolution", "weight_resolution"):
            if not getattr(self, name) >= 1:
                raise ConfigError(name, "must be >= 1")


def _status_map() -> dict[int, Status]:
    from ortools.sat.python import cp_model

    return {
        cp_model.OPTIMAL: Status.OPTIMAL,
        cp_model.FEASIBLE: Status.FEASIBLE,
        cp_model.INFEASIBLE: Status.INFEASIBLE,
        cp_model.MODEL_INVALID: Status.ERROR,
        cp_model.UNKNOWN: Status.TIME_LIMIT,
    }


@REGISTRY.register("milp-cpsat")
class CPSATSolver(ExactMissionSolver):
    """OR-Tools CP-SAT with ``AddCircuit`` and optional nodes (proves optimality)."""

    supports_warm_start = True
    requires = ("ortools",)
    Config = CPSATConfig

    def _solve_model(self, problem: MissionProblem, data: ArcData, *, seed: int | None,
                     time_limit: float | None, timer: Timer, warm_start: Routes) -> SolveResult:
        cfg: CPSATConfig = self.config  # type: ignore[assignment]
        values = np.concatenate([data.arc_weight, data.node_score])
        w_scale = integer_scale(values, cfg.weight_resolution)
        t_scale = cfg.time_resolution / data.budget
        hint = _best_hint(problem, warm_start)
        status, chosen, bound_scaled, wall_limit_hit = _run(
            data, w_scale, t_scale, "floor", cfg, seed, time_limit, hint
        )
        message = ""
        if chosen is not None:
            route = route_from_arcs(data, chosen)
            if route is not None and route_time(problem.network, route) > data.budget:
                # rounding let the relaxation overrun the true budget: re-solve safely
                left = None if time_limit is None else max(time_limit - timer.elapsed(), 0.1)
                st2, chosen2, _, _ = _run(data, w_scale, t_scale, "ceil", cfg, seed, left, route)
                message = "re-solved with conservative time rounding"
                chosen = chosen2
                if status is Status.OPTIMAL and st2 is Status.OPTIMAL:
                    status = Status.FEASIBLE  # optimal for the safe model, bound from relaxation
                elif st2 not in (Status.OPTIMAL, Status.FEASIBLE):
                    status = st2
        rounding = 0.0 if w_scale == 1.0 else 0.5 * 2 * len(data.nodes) / w_scale
        bound = (bound_scaled / w_scale + rounding) if math.isfinite(bound_scaled) else math.nan
        route = route_from_arcs(data, chosen) if chosen is not None else None
        if status is Status.FEASIBLE and wall_limit_hit:
            status = Status.TIME_LIMIT
        if route is None and status.has_solution:
            status = Status.TIME_LIMIT if wall_limit_hit else Status.ERROR
        if status is Status.INFEASIBLE:
            bound = math.nan
        result = route_result(
            self.name, problem, route, status=status, bound=bound, message=message
        )
        if status is Status.OPTIMAL and route is not None:
            # the bound equals the optimum up to the weight rounding; report it as proven
            bound = min(bound, result.objective) if w_scale == 1.0 else bound
            result = route_result(self.name, problem, route, status=status, bound=bound)
        return result


def _best_hint(problem: MissionProblem, routes: tuple[tuple[int, ...], ...]
               ) -> list[int] | None:
    """The feasible route of highest weight among ``routes`` (None if there is none)."""
    from armpa_opt.mission.evaluate import route_metrics

    best, best_w = None, -math.inf
    for r in routes:
        m = route_metrics(problem.network, r)
        if m["feasible"] and m["weight"] > best_w:
            best, best_w = list(r), m["weight"]
    return best


def _cp_solver(cfg: CPSATConfig, seed: int | None, time_limit: float | None) -> Any:
    """A CP-SAT solver with the config's workers, the seed, the limit and the log routed."""
    from ortools.sat.python import cp_model

    solver = cp_model.CpSolver()
    solver.parameters.num_workers = cfg.num_workers
    solver.parameters.random_seed = 0 if seed is None else int(seed) % (2**31)
    solver.parameters.log_search_progress = cfg.log
    if not cfg.log and logger.isEnabledFor(logging.DEBUG):
        # the search log goes to logging, never to the terminal
        solver.parameters.log_search_progress = True
        solver.parameters.log_to_stdout = False
        solver.log_callback = logger.debug
    if time_limit is not None:
        solver.parameters.max_time_in_seconds = float(time_limit)
    return solver


def _run(
    data: ArcData,
    w_scale: float,
    t_scale: float,
    rounding: str,
    cfg: CPSATConfig,
    seed: int | None,
    time_limit: float | None,
    hint: list[int] | None,
) -> tuple[Status, list[tuple[int, int]] | None, float, bool]:
    """Build and solve one scaled model; returns status, chosen arcs, scaled bound."""
    from ortools.sat.python import cp_model

    rnd = np.floor if rounding == "floor" else np.ceil
    t_int = rnd(data.arc_time * t_scale - (1e-9 if rounding == "floor" else -1e-9))
    t_int = np.maximum(t_int, 0).astype(np.int64)
    cap = int(math.floor(data.budget * t_scale + 1e-6))
    w_int = np.round(data.arc_weight * w_scale).astype(np.int64)
    s_int = np.round(data.node_score * w_scale).astype(np.int64)

    model = cp_model.CpModel()
    x = [model.NewBoolVar(f"x_{a}_{b}") for a, b in data.arcs]
    circuit = [(a, b, lit) for (a, b), lit in zip(data.arcs, x, strict=True)]
    # optional nodes: a self-loop means the node is skipped
    skip = {i: model.NewBoolVar(f"skip_{i}") for i in data.interior}
    circuit.extend((i, i, lit) for i, lit in skip.items())
    if data.tour:
        # the circuit passes through the depot, or is empty (the depot's self-loop)
        empty = model.NewBoolVar("empty")
        circuit.append((data.start, data.start, empty))
        for lit in skip.values():
            model.AddImplication(empty, lit)
        # no 2-cycle depot-v-depot: each edge is used in one direction at most
        lit_of = dict(zip(data.arcs, x, strict=True))
        for (a, b), lit in lit_of.items():
            if a < b and (b, a) in lit_of:
                model.AddBoolOr([lit.Not(), lit_of[(b, a)].Not()])
    else:
        # fixed return arc D -> S closes the route into a circuit
        back = model.NewBoolVar("return")
        model.Add(back == 1)
        circuit.append((data.end, data.start, back))
    model.AddCircuit(circuit)
    # (5-4)/(5-5) budget: T_R <= T_nabla
    model.Add(sum(int(t) * v for t, v in zip(t_int, x, strict=True)) <= cap)
    # W_R: edge weights plus the scores of visited nodes
    fixed = 1 if data.tour else 2  # S (and D) are always on the route
    node_terms = [int(v) for v in s_int[:fixed]]
    node_terms += [
        int(s) * (1 - skip[i]) for i, s in zip(data.interior, s_int[fixed:], strict=True)
    ]
    model.Maximize(sum(int(w) * v for w, v in zip(w_int, x, strict=True)) + sum(node_terms))
    if hint:
        on = set(zip(hint[:-1], hint[1:], strict=True))
        for arc, lit in zip(data.arcs, x, strict=True):
            model.AddHint(lit, arc in on)
        for i, lit in skip.items():
            model.AddHint(lit, i not in hint)
        if data.tour:
            model.AddHint(empty, len(hint) == 1)

    solver = _cp_solver(cfg, seed, time_limit)
    code = solver.Solve(model)
    status = _status_map().get(code, Status.ERROR)
    hit_limit = time_limit is not None and solver.WallTime() >= 0.98 * time_limit
    if code == cp_model.UNKNOWN and not hit_limit:
        status = Status.ERROR
    chosen = None
    if code in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        chosen = [arc for arc, lit in zip(data.arcs, x, strict=True) if solver.Value(lit)]
    bound = solver.BestObjectiveBound()
    return status, chosen, float(bound), hit_limit
