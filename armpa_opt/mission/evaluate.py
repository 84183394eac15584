"""Route validity (book 5.2) and route metrics, including the mission cost (5-5).

A route is a sequence of node ids. Its value W_R is the sum of the weights of
its edges plus the scores of its nodes (book networks have zero node scores;
orienteering instances have zero edge weights); a depot tour counts the
depot's score once. Its time T_R is the sum of its
edge times (5-4).

The book's cost (5-5), with the time term normalised by T_nabla (SPEC 2.4)::

    C_R = [Phi1 |T_R - T_nabla| / T_nabla + Phi2 / ((Phi3/Phi4) W_R)] (1 + Phi5 Lambda_R)
    Lambda_R = max(1 - T_nabla / T_R, 0)

Phi3/Phi4 rescales every weight, as it scales rho/xi in (5-5).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from armpa_opt.core.errors import ConfigError
from armpa_opt.core.resources import shipped_default
from armpa_opt.mission.network import OperationNetwork

TIE_BREAK = 1e-6
"""Weight of the T_R/T_nabla tie-break in the orienteering fitness (larger T_R wins ties)."""


@dataclass(frozen=True, kw_only=True)
class CostWeights:
    """The user factors Phi1..Phi5 of the mission cost (5-5).

    Defaults (``[phi]`` of the shipped ``mission_ch5.toml``): ``phi1 = 1`` (time use),
    ``phi2 = 10`` (inverse weight), ``phi3 = phi4 = 1`` (weight scale), ``phi5 = 10``
    (penalty on overstepping T_nabla). With the time term
    normalised, ``phi2 = 10`` makes a route of total weight ~100 trade about 0.1 of the
    time term, so both parts matter on the book's networks.
    """

    phi1: float = field(default_factory=shipped_default("mission_ch5", "phi", "phi1"))
    phi2: float = field(default_factory=shipped_default("mission_ch5", "phi", "phi2"))
    phi3: float = field(default_factory=shipped_default("mission_ch5", "phi", "phi3"))
    phi4: float = field(default_factory=shipped_default("mission_ch5", "phi", "phi4"))
    phi5: float = field(default_factory=shipped_default("mission_ch5", "phi", "phi5"))

    def __post_init__(self) -> None:
        for name in ("phi1", "phi2", "phi3", "phi4", "phi5"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
                raise ConfigError(name, f"must be a finite number >= 0, got {v!r}")
        if self.phi4 == 0 or self.phi3 == 0:
            raise ConfigError("phi3", "phi3 and phi4 must be > 0")


def check_route(network: OperationNetwork, route: Sequence[int]) -> list[str]:
    """Violations of the five validity rules (book 5.2, SPEC 2.2); empty if valid.

    Rules: starts at S and ends at D; uses only existing edges; visits no node
    twice; traverses no edge twice; T_R <= T_nabla.
    """
    return check_structure(network, route) + (
        [] if route_time(network, route) <= network.budget * (1 + 1e-12) else ["over budget"]
    )


def check_structure(network: OperationNetwork, route: Sequence[int]) -> list[str]:
    """Violations of the four structural rules (all but time feasibility)."""
    problems: list[str] = []
    r = [int(n) for n in route]
    if network.is_tour:
        return _tour_structure(network, r)
    if len(r) < 2:
        return ["a route needs at least the start and the end"]
    if r[0] != network.start:
        problems.append(f"route starts at {r[0]}, not at S = {network.start}")
    if r[-1] != network.end:
        problems.append(f"route ends at {r[-1]}, not at D = {network.end}")
    if any(not 0 <= n < network.n_nodes for n in r):
        return problems + ["route has node ids outside the network"]
    adj = network.adjacency
    missing = [(u, v) for u, v in zip(r[:-1], r[1:], strict=True) if not adj[u, v]]
    if missing:
        problems.append(f"route uses non-existent edges {missing[:3]}")
    if len(set(r)) != len(r):
        problems.append("route visits a node twice")
    pairs = [frozenset(p) for p in zip(r[:-1], r[1:], strict=True)]
    if len(set(pairs)) != len(pairs):
        problems.append("route traverses an edge twice")
    return problems


def _tour_structure(network: OperationNetwork, r: list[int]) -> list[str]:
    """Violations of a depot tour: (S,) or S, v1, ..., vk, S with k >= 2 distinct nodes."""
    d = network.start
    if r == [d]:
        return []
    if len(r) < 2 or r[0] != d or r[-1] != d:
        return [f"a tour starts and ends at the depot {d}: (S,) or (S, v1, ..., vk, S)"]
    if any(not 0 <= n < network.n_nodes for n in r):
        return ["route has node ids outside the network"]
    problems: list[str] = []
    if len(r) < 4:
        problems.append("a tour visits at least two nodes besides the depot (no edge twice)")
    adj = network.adjacency
    missing = [(u, v) for u, v in zip(r[:-1], r[1:], strict=True) if not adj[u, v]]
    if missing:
        problems.append(f"route uses non-existent edges {missing[:3]}")
    if len(set(r[:-1])) != len(r) - 1:
        problems.append("route visits a node twice")
    return problems


def route_time(network: OperationNetwork, route: Sequence[int]) -> float:
    """T_R: sum of edge times along the route (5-4); ``inf`` if an edge is missing."""
    r = np.asarray(route, dtype=np.int64)
    return float(network.time_matrix[r[:-1], r[1:]].sum()) if len(r) > 1 else 0.0


def route_metrics(
    network: OperationNetwork, route: Sequence[int], phi: CostWeights | None = None
) -> dict[str, float | int | bool]:
    """All metrics of one route (SPEC 2.4).

    Returns:
        ``weight`` W_R, ``tasks`` (task edges + scored nodes visited), ``route_time`` T_R,
        ``budget`` T_nabla, ``remaining`` T_nabla - T_R, ``penalty`` Lambda_R,
        ``cost`` C_R (5-5), ``nodes`` (route length), ``feasible`` (all five rules hold).
    """
    r = np.asarray(route, dtype=np.int64)
    m = batch_metrics(network, r[None, :], np.array([len(r)]), phi)
    out: dict[str, float | int | bool] = {k: float(v[0]) for k, v in m.items()}
    out["tasks"] = int(out["tasks"])
    out["nodes"] = int(out["nodes"])
    out["feasible"] = not check_route(network, r.tolist())
    return out


def batch_metrics(
    network: OperationNetwork,
    routes: np.ndarray,
    lengths: np.ndarray,
    phi: CostWeights | None = None,
) -> dict[str, np.ndarray]:
    """Metrics of many routes at once.

    Args:
        network: The network.
        routes: ``(n, L)`` node ids; row ``i`` holds a route in its first ``lengths[i]``
            entries (the rest is ignored).
        lengths: ``(n,)`` number of nodes of each route.
        phi: Cost factors (defaults if ``None``).

    Returns:
        Arrays ``(n,)`` keyed like :func:`route_metrics` (without ``feasible``).
    """
    phi = phi or CostWeights()
    routes = np.asarray(routes, dtype=np.int64)
    lengths = np.asarray(lengths, dtype=np.int64)
    n, width = routes.shape
    col = np.arange(width)
    node_mask = col[None, :] < lengths[:, None]
    safe = np.where(node_mask, routes, 0)
    if width > 1:
        u, v = safe[:, :-1], safe[:, 1:]
        edge_mask = col[None, 1:] < lengths[:, None]
        t = np.where(edge_mask, network.time_matrix[u, v], 0.0).sum(axis=1)
        w_edges = np.where(edge_mask, network.weight_matrix[u, v], 0.0).sum(axis=1)
        task_edges = (edge_mask & network.task_matrix[u, v]).sum(axis=1)
    else:
        t = w_edges = np.zeros(n)
        task_edges = np.zeros(n, dtype=np.int64)
    scores = network.scores[safe]
    if network.is_tour:  # the depot closes the tour: its score counts once
        node_mask = node_mask & ~((col[None, :] == lengths[:, None] - 1) & (lengths[:, None] > 1))
    w = w_edges + np.where(node_mask, scores, 0.0).sum(axis=1)
    task_nodes = (node_mask & (scores > 0)).sum(axis=1)
    budget = network.budget
    return {
        "weight": w,
        "tasks": (task_edges + task_nodes).astype(float),
        "route_time": t,
        "budget": np.full(n, budget),
        "remaining": budget - t,
        "penalty": penalty(t, budget),
        "cost": mission_cost(t, w, budget, phi),
        "nodes": lengths.astype(float),
    }


def penalty(route_time: np.ndarray | float, budget: float) -> np.ndarray:
    """(5-5) Lambda_R = max(1 - T_nabla / T_R, 0)."""
    t = np.asarray(route_time, dtype=float)
    with np.errstate(divide="ignore"):
        return np.maximum(1.0 - budget / np.where(t > 0, t, np.inf), 0.0)


def mission_cost(
    route_time: np.ndarray | float,
    weight: np.ndarray | float,
    budget: float,
    phi: CostWeights | None = None,
) -> np.ndarray:
    """(5-5) mission cost C_R with the time term normalised by T_nabla (SPEC 2.4).

    A route of zero weight gets ``inf`` (the 1/W_R term diverges).
    """
    phi = phi or CostWeights()
    t = np.asarray(route_time, dtype=float)
    w = np.asarray(weight, dtype=float) * (phi.phi3 / phi.phi4)
    with np.errstate(divide="ignore"):
        inv_w = np.where(w > 0, 1.0 / np.where(w > 0, w, 1.0), np.inf)
    base = phi.phi1 * np.abs(t - budget) / budget + phi.phi2 * inv_w
    return base * (1.0 + phi.phi5 * penalty(t, budget))


def orienteering_fitness(route_time: np.ndarray, weight: np.ndarray, budget: float) -> np.ndarray:
    """Penalised minimisation form of "maximise W_R s.t. T_R <= T_nabla" (SPEC 2.4).

    Feasible routes score ``-(W_R + TIE_BREAK * T_R/T_nabla) <= 0``; routes over
    budget score ``1 + (T_R - T_nabla)/T_nabla > 0``, so every feasible route beats
    every infeasible one, and less overrun beats more.
    """
    t = np.asarray(route_time, dtype=float)
    w = np.asarray(weight, dtype=float)
    feasible = t <= budget * (1 + 1e-12)
    return np.where(feasible, -(w + TIE_BREAK * t / budget), 1.0 + (t - budget) / budget)
