"""Brute-force enumeration of every simple S-D route (or depot tour): exact for any objective.

Only for tiny networks (at most ``max_nodes`` nodes with edges, 12 by default):
the number of simple paths grows exponentially. Both objectives are optimised
over the routes within T_nabla: W_R (ties: larger T_R) or C_R (5-5).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import networkx as nx
import numpy as np

from armpa_opt.core.errors import ConfigError, InputError
from armpa_opt.core.result import SolveResult, Status
from armpa_opt.core.solver import SolverConfig, Timer
from armpa_opt.mission.evaluate import batch_metrics
from armpa_opt.mission.problem import MissionProblem
from armpa_opt.mission.solvers.base import REGISTRY, MissionSolver, Routes, route_result


@dataclass(frozen=True, kw_only=True)
class BruteForceConfig(SolverConfig):
    """Settings of the enumeration.

    Attributes:
        max_nodes: Largest number of nodes with edges accepted.
    """

    max_nodes: int = 12

    def __post_init__(self) -> None:
        if not isinstance(self.max_nodes, int) or not 2 <= self.max_nodes <= 20:
            raise ConfigError(
                "max_nodes", f"must be an integer in [2, 20], got {self.max_nodes!r}"
            )


def all_routes(
    problem: MissionProblem, timer: Timer | None = None, time_limit: float | None = None
) -> tuple[list[list[int]], bool]:
    """Every simple S-D path of the network, and whether the enumeration finished.

    With a time limit the enumeration stops when it is reached; the routes
    found so far are returned with ``False``.
    """
    net = problem.network
    routes: list[list[int]] = []
    for i, p in enumerate(_simple_routes(net)):
        routes.append(list(p))
        if timer is not None and time_limit is not None and i % 512 == 511:
            if timer.elapsed() >= time_limit:
                return routes, False
    return routes, True


def _simple_routes(net) -> Iterator[list[int]]:
    """Simple S-D paths, or for a tour the empty tour and every circuit through the depot.

    A circuit is listed in both directions; ``d, v, d`` (one edge twice) is not a tour.
    """
    if not net.is_tour:
        yield from nx.all_simple_paths(net.graph, net.start, net.end)
        return
    d = net.start
    yield [d]
    for v in net.neighbours[d]:
        for p in nx.all_simple_paths(net.graph, d, int(v)):
            if len(p) >= 3:
                yield [*p, d]


@REGISTRY.register("brute-force")
class BruteForceSolver(MissionSolver):
    """Enumerates all simple S-D routes (networkx); exact for C_R and W_R."""

    exact = True
    stochastic = False
    objectives = ("orienteering", "book")
    requires = ("networkx",)
    Config = BruteForceConfig

    def _solve(self, problem: MissionProblem, *, seed: int | None, time_limit: float | None,
               timer: Timer, warm_start: Routes = ()) -> SolveResult:
        cfg: BruteForceConfig = self.config  # type: ignore[assignment]
        net = problem.network
        active = int(net.adjacency.any(axis=1).sum())
        if active > cfg.max_nodes:
            raise InputError(
                f"brute-force enumerates all routes and accepts at most {cfg.max_nodes} "
                f"connected nodes; this network has {active} (use an exact MILP solver)"
            )
        routes, complete = all_routes(problem, timer, time_limit)
        if not routes:
            return route_result(self.name, problem, None, status=Status.INFEASIBLE,
                                message="no route joins S and D")
        width = max(len(r) for r in routes)
        arr = np.zeros((len(routes), width), dtype=np.int64)
        lengths = np.array([len(r) for r in routes])
        for i, r in enumerate(routes):
            arr[i, : len(r)] = r
        m = batch_metrics(net, arr, lengths, problem.phi)
        ok = m["route_time"] <= net.budget * (1 + 1e-12)
        if not ok.any():
            return route_result(
                self.name,
                problem,
                None,
                status=Status.INFEASIBLE if complete else Status.TIME_LIMIT,
                evaluations=len(routes),
                message="no route fits the budget" if complete
                else f"time limit after {len(routes)} routes, none within the budget",
            )
        idx = np.flatnonzero(ok)
        if problem.objective == "orienteering":
            # lexicographic: largest W_R, then largest T_R
            order = np.lexsort((-m["route_time"][idx], -m["weight"][idx]))
            best = int(idx[order[0]])
        else:
            best = int(idx[np.argmin(m["cost"][idx])])
        key = "weight" if problem.objective == "orienteering" else "cost"
        value = float(m[key][best])
        bound = value if math.isfinite(value) and complete else math.nan
        return route_result(
            self.name,
            problem,
            routes[best],
            status=Status.OPTIMAL if complete else Status.TIME_LIMIT,
            bound=bound,
            evaluations=len(routes),
            message=f"{len(routes)} routes enumerated"
            + ("" if complete else " before the time limit"),
        )
