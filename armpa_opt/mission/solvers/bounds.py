"""Knapsack relaxation: an upper bound on W_R that ignores routing (SPEC 2.5).

Any route is a set of distinct edges of total time <= T_nabla. Give each edge
the value ``w_e + (s_u + s_v)/2`` (its weight plus half the scores of its end
nodes); the value of a route is then at most the sum over its edges plus half
the scores of S and D (the only nodes with one route edge). On a depot tour
every node has two tour edges: the edges carry half the scores of their
non-depot ends and the depot's score is added once. A 0/1 knapsack over
the edges with capacity T_nabla therefore bounds every route's W_R; it is
solved exactly by HiGHS (``scipy.optimize.milp``). Only edges that fit on some
S-D route within the budget are items.

The reported route is the best of the fastest S-D route and the decodings of a
few key vectors biased by edge value, so the result also carries a gap.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from armpa_opt.core.errors import ConfigError
from armpa_opt.core.result import SolveResult, Status
from armpa_opt.core.rng import as_generator
from armpa_opt.core.solver import SolverConfig, Timer
from armpa_opt.mission.decode import KEY_HIGH, KEY_LOW
from armpa_opt.mission.problem import MissionProblem
from armpa_opt.mission.solvers.arcs import ArcData, arc_data
from armpa_opt.mission.solvers.base import REGISTRY, ArcModelSolver, Routes, route_result


@dataclass(frozen=True, kw_only=True)
class KnapsackConfig(SolverConfig):
    """Settings of the knapsack bound.

    Attributes:
        samples: Key vectors tried for the reported route.
    """

    samples: int = 200

    def __post_init__(self) -> None:
        if not isinstance(self.samples, int) or self.samples < 0:
            raise ConfigError("samples", f"must be an integer >= 0, got {self.samples!r}")


def knapsack_bound(problem: MissionProblem, time_limit: float | None = None) -> tuple[float, str]:
    """Upper bound on W_R over routes within T_nabla, and HiGHS's status message.

    Returns ``-inf`` if even the fastest S-D route exceeds the budget.
    """
    data = arc_data(problem.network)
    if not data.reachable:
        return -math.inf, "infeasible"
    return _knapsack(problem, data, time_limit)


def _knapsack(problem: MissionProblem, data: ArcData, time_limit: float | None
              ) -> tuple[float, str]:
    """The knapsack bound of :func:`knapsack_bound` over the arcs of ``data`` (reachable).

    Args:
        problem: The problem.
        data: Its pruned arc view, whose fastest S-D route fits the budget.
        time_limit: HiGHS's time limit in seconds, or ``None``.

    Returns:
        The bound and HiGHS's status message.
    """
    from scipy.optimize import Bounds, LinearConstraint, milp

    net = problem.network
    edges = np.unique(data.arc_edge)
    u, v = net.edges[edges].T
    if net.is_tour:
        # every tour node but the depot has two tour edges; the depot's score is certain
        half = net.scores.copy()
        half[net.start] = 0.0
        value = net.weights[edges] + 0.5 * (half[u] + half[v])
        const = float(net.scores[net.start])
    else:
        value = net.weights[edges] + 0.5 * (net.scores[u] + net.scores[v])
        const = 0.5 * (net.scores[net.start] + net.scores[net.end])
    cost = net.times[edges]
    if edges.size == 0:
        return const, "no items"
    opts = {} if time_limit is None else {"time_limit": max(time_limit, 0.01)}
    res = milp(
        -value,
        constraints=LinearConstraint(cost[None, :], -np.inf, net.budget),
        integrality=np.ones(edges.size),
        bounds=Bounds(0, 1),
        options=opts,
    )
    if res.x is None:  # time limit without an incumbent: fall back to the LP bound
        lp = milp(
            -value,
            constraints=LinearConstraint(cost[None, :], -np.inf, net.budget),
            bounds=Bounds(0, 1),
        )
        return float(-lp.fun) + const, "LP relaxation"
    # a MILP stopped early still reports a valid dual bound
    dual = getattr(res, "mip_dual_bound", None)
    best = -float(dual) if dual is not None and np.isfinite(dual) else -float(res.fun)
    return best + const, res.message


@REGISTRY.register("knapsack-bound")
class KnapsackBoundSolver(ArcModelSolver):
    """Upper bound by a 0/1 knapsack over edges (routing ignored), with a simple route."""

    requires = ("scipy",)
    Config = KnapsackConfig

    def _solve_model(self, problem: MissionProblem, data: ArcData, *, seed: int | None,
                     time_limit: float | None, timer: Timer, warm_start: Routes) -> SolveResult:
        cfg: KnapsackConfig = self.config  # type: ignore[assignment]
        bound, msg = _knapsack(problem, data, time_limit)
        import networkx as nx

        net = problem.network

        routes = [nx.dijkstra_path(net.graph, net.start, net.end, weight="time")]
        evaluations = 0
        if cfg.samples:
            rng = as_generator(0 if seed is None else seed)
            # bias keys by the value a node brings (its incident weights) per unit time
            gain = (net.weight_matrix.sum(axis=1) + net.scores) / np.maximum(
                np.where(np.isfinite(net.time_matrix), net.time_matrix, 0).sum(axis=1), 1e-9
            )
            base = np.interp(gain, (gain.min(), gain.max() + 1e-12), (KEY_LOW / 2, KEY_HIGH / 2))
            X = np.clip(base + rng.normal(0, 50, (cfg.samples, net.n_nodes)), KEY_LOW, KEY_HIGH)
            m, rts, lens = problem.evaluate(X)
            evaluations = cfg.samples
            ok = np.flatnonzero(m["route_time"] <= net.budget)
            if ok.size:
                best = ok[np.argmax(m["weight"][ok])]
                routes.append(rts[best, : lens[best]].tolist())
        results = [route_result(self.name, problem, r, bound=bound) for r in routes]
        feasible = [r for r in results if r.status is Status.FEASIBLE]
        best = max(feasible or results, key=lambda r: r.objective)
        status = best.status
        if status is Status.FEASIBLE and best.objective >= bound - 1e-9 * max(1.0, abs(bound)):
            status = Status.OPTIMAL
        return route_result(self.name, problem, best.solution, status=status, bound=bound,
                            evaluations=evaluations, message=f"knapsack: {msg}")
