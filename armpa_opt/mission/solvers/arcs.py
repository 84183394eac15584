"""The directed-arc view of a network that the exact formulations share.

Each undirected edge {u, v} gives the arcs u->v and v->u, except arcs into S or
out of D (a route leaves S once and ends at D). Nodes and edges that cannot lie
on any S-D route within T_nabla (fastest S->i->D time over budget) are pruned;
this is exact, since route times only grow with more edges.

For a depot tour (S = D) every arc is kept in both directions, arcs into and
out of the depot included; the models then ask for one closed circuit through
the depot (or none: the empty tour).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armpa_opt.mission.network import OperationNetwork

_TOL = 1e-9


@dataclass(frozen=True)
class ArcData:
    """Arcs, nodes and coefficients of the orienteering model of a network.

    Attributes:
        start: S.
        end: D.
        nodes: Node ids kept (S and D first), ascending after them.
        arcs: ``(a, b)`` pairs of kept directed arcs.
        arc_edge: Edge row (in ``network.edges``) of each arc.
        arc_time: True time t of each arc's edge.
        arc_weight: True weight w of each arc's edge.
        node_score: Score of each kept node, aligned with ``nodes``.
        budget: T_nabla.
        reachable: Whether the fastest S-D route fits the budget.
        tour: Whether routes are depot tours (S = D; ``nodes`` then lists it once).
    """

    start: int
    end: int
    nodes: tuple[int, ...]
    arcs: tuple[tuple[int, int], ...]
    arc_edge: np.ndarray
    arc_time: np.ndarray
    arc_weight: np.ndarray
    node_score: np.ndarray
    budget: float
    reachable: bool
    tour: bool = False

    @property
    def interior(self) -> tuple[int, ...]:
        """Kept nodes other than S and D."""
        return self.nodes[1:] if self.tour else self.nodes[2:]


def budget_distances(network: OperationNetwork) -> tuple[np.ndarray, np.ndarray]:
    """Fastest times from S to every node and from every node to D (``inf``: unreachable).

    The pruning every exact model shares: a node ``i`` can be on a route within
    T_nabla only if ``ds[i] + dd[i] <= T_nabla``, an arc ``a -> b`` of time ``t``
    only if ``ds[a] + t + dd[b] <= T_nabla``.
    """
    from scipy.sparse.csgraph import shortest_path

    T = np.asarray(network.time_matrix)
    # a dense graph's 0 means "no edge": zero-time edges become a tiny positive time
    finite = np.where(np.isfinite(T), np.where(T > 0, T, 1e-300), 0.0)
    ds = shortest_path(finite, method="D", directed=False, indices=network.start)
    dd = ds if network.end == network.start else shortest_path(
        finite, method="D", directed=False, indices=network.end)
    return ds, dd


def arc_data(network: OperationNetwork) -> ArcData:
    """Build the pruned arc view of ``network`` (see :func:`budget_distances`)."""
    s, d, budget = network.start, network.end, network.budget
    ds, dd = budget_distances(network)
    limit = budget * (1 + _TOL)
    reachable = ds[d] <= limit
    keep = {int(i) for i in np.flatnonzero(ds + dd <= limit)} | {s, d}
    arcs, arc_edge = [], []
    for e, (u, v) in enumerate(network.edges.tolist()):
        if u not in keep or v not in keep:
            continue
        t = float(network.times[e])
        for a, b in ((u, v), (v, u)):
            if not network.is_tour and (a == d or b == s):
                continue
            if ds[a] + t + dd[b] > limit:
                continue
            arcs.append((a, b))
            arc_edge.append(e)
    ae = np.array(arc_edge, dtype=np.int64)
    nodes = (s, *sorted(keep - {s})) if network.is_tour else (s, d, *sorted(keep - {s, d}))
    return ArcData(
        start=s,
        end=d,
        nodes=nodes,
        arcs=tuple(arcs),
        arc_edge=ae,
        arc_time=np.asarray(network.times)[ae] if len(ae) else np.zeros(0),
        arc_weight=np.asarray(network.weights)[ae] if len(ae) else np.zeros(0),
        node_score=np.asarray(network.scores)[list(nodes)],
        budget=budget,
        reachable=bool(reachable),
        tour=network.is_tour,
    )


def route_from_arcs(data: ArcData, chosen: list[tuple[int, int]]) -> list[int] | None:
    """Follow the chosen arcs from S to D; ``None`` if they do not form such a path.

    For a tour: the circuit from the depot back to it, or ``[S]`` when no arc is chosen.
    """
    succ = dict(chosen)
    if len(succ) != len(chosen):
        return None  # two arcs leave one node
    route = [data.start]
    if data.tour and not chosen:
        return route
    while len(route) == 1 or route[-1] != data.end:
        nxt = succ.get(route[-1])
        if nxt is None or (nxt in route and not (data.tour and nxt == data.start)):
            return None
        route.append(nxt)
    if len(route) != len(chosen) + 1:
        return None  # arcs off the route (a subtour the model let through)
    return route


def integer_scale(values: np.ndarray, resolution: float) -> float:
    """1 if ``values`` are all integers (exact), else ``resolution / max|value|``."""
    v = np.asarray(values, dtype=float)
    if v.size == 0 or np.allclose(v, np.round(v), rtol=0, atol=1e-9):
        return 1.0
    top = float(np.max(np.abs(v)))
    return resolution / top if top > 0 else 1.0
