"""Re-routing by bidirectional label setting (beyond the book).

:func:`best_path` finds a heavy simple path between two nodes within a time
budget, avoiding given nodes: the resource-constrained best-weight elementary
path problem. Applied from S to D with T_nabla it re-plans the whole route;
applied between two route nodes with the rest of the route forbidden and the
segment's time plus the slack as budget, it re-optimises one segment. Unlike
the single moves of :mod:`armpa_opt.mission.localsearch`, it can reach a route
that covers the same tasks in the opposite direction.

The search is a label-setting dynamic programme run from both ends (a
meet-in-the-middle bidirectional labelling, as used for the elementary
shortest path problem with resource constraints):

* a **label** at node v is a simple path from the origin to v with its time t,
  weight w (edge weights and node scores, as W_R) and node set M;
* labels are extended in order of time along every edge to a node not in M,
  while ``t <= horizon`` (half the budget) and t plus the fastest time from the
  node to the far end fits the budget (an exact pruning: times only add up);
* a label is **dominated** when another label at the same node has t' <= t,
  w' >= w and M' a subset of M (every completion of the one is open to the
  other, so dropping it is exact);
* the **cap**: per node and time bucket (``buckets`` buckets over the horizon)
  at most ``per_bucket`` labels are kept, the heaviest; this bounds the work;
* forward labels at u and backward labels at v are **joined** over every edge
  (u, v) when the times fit the budget and the node sets are disjoint. Every
  path within the budget has such an edge (the last node reached within half
  the budget and the next one), so the join is exact for the labels kept.

Without the cap taking effect (:attr:`PathResult.exact`), the path is optimal;
with it, it is a heuristic whose route is still valid and within the budget.
"""

from __future__ import annotations

import heapq
import weakref
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from armpa_opt.core.errors import ConfigError
from armpa_opt.mission.network import OperationNetwork


@dataclass(frozen=True, kw_only=True)
class RerouteConfig:
    """Settings of :func:`best_path`.

    Attributes:
        buckets: Time buckets over the horizon (half the budget) per node.
        per_bucket: Labels kept per node and bucket (the heaviest).
        max_labels: Labels created per direction at most (the search then stops
            extending; this bounds the work on dense networks).
    """

    buckets: int = 24
    per_bucket: int = 3
    max_labels: int = 5_000

    def __post_init__(self) -> None:
        for name, hi in (("buckets", 10**5), ("per_bucket", 10**4), ("max_labels", 10**8)):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or not 1 <= v <= hi:
                raise ConfigError(name, f"must be an integer in [1, {hi}], got {v!r}")


@dataclass(frozen=True)
class PathResult:
    """Outcome of :func:`best_path`.

    Attributes:
        path: The path (origin to destination), or ``None`` if none beats ``incumbent``.
        weight: Its weight (edge weights plus node scores), or the incumbent.
        exact: True if the cap never dropped a label: then no path beats ``weight``.
        labels: Labels created (both directions).
    """

    path: tuple[int, ...] | None
    weight: float
    exact: bool
    labels: int


class _Labels:
    """Labels of one direction: parallel lists, plus the kept labels of each node."""

    def __init__(self) -> None:
        self.t: list[float] = []
        self.w: list[float] = []
        self.node: list[int] = []
        self.parent: list[int] = []
        self.mask: list[int] = []
        self.dead: list[bool] = []
        self.capped = False

    def add(self, t: float, w: float, node: int, parent: int, mask: int) -> int:
        self.t.append(t)
        self.w.append(w)
        self.node.append(node)
        self.parent.append(parent)
        self.mask.append(mask)
        self.dead.append(False)
        return len(self.t) - 1

    def path(self, i: int) -> list[int]:
        """Nodes from label ``i`` back to the origin."""
        out = []
        while i >= 0:
            out.append(self.node[i])
            i = self.parent[i]
        return out


_NEIGHBOURS: dict[int, tuple[weakref.ref, list[list[tuple[int, float, float]]]]] = {}


def _neighbours(network: OperationNetwork) -> list[list[tuple[int, float, float]]]:
    """Per node ``(v, t_uv, w_uv + s_v)`` over its edges (built once per network object)."""
    key = id(network)
    entry = _NEIGHBOURS.get(key)
    if entry is not None and entry[0]() is network:
        return entry[1]
    out = _build_neighbours(network)
    _NEIGHBOURS[key] = (weakref.ref(network, lambda _, key=key: _NEIGHBOURS.pop(key, None)), out)
    return out


def _build_neighbours(network: OperationNetwork) -> list[list[tuple[int, float, float]]]:
    T = np.asarray(network.time_matrix)
    W = np.asarray(network.weight_matrix)
    s = np.asarray(network.scores)
    out = []
    for u in range(network.n_nodes):
        vs = np.flatnonzero(np.isfinite(T[u]))
        out.append([(int(v), float(T[u, v]), float(W[u, v] + s[v])) for v in vs])
    return out


def _label_setting(
    nbrs: list[list[tuple[int, float, float]]],
    origin: int,
    to_far: list[float],
    budget: float,
    horizon: float,
    w0: float,
    forbid: int,
    cfg: RerouteConfig,
) -> tuple[_Labels, list[list[int]]]:
    """Labels from ``origin`` with t <= horizon; per node the kept ones, heaviest first."""
    lab = _Labels()
    lab.add(0.0, w0, origin, -1, forbid | (1 << origin))
    k = len(nbrs)
    # kept labels per node as (t, w, mask, id), and per (node, bucket) for the cap
    kept_at: list[list[tuple[float, float, int, int]]] = [[] for _ in range(k)]
    kept_at[origin].append((0.0, w0, lab.mask[0], 0))
    cells: list[dict[int, list[tuple[float, float, int, int]]]] = [{} for _ in range(k)]
    cells[origin][0] = [kept_at[origin][0]]
    scale = cfg.buckets / max(horizon, 1e-300)
    per_bucket, max_labels = cfg.per_bucket, cfg.max_labels
    heap = [(0.0, 0)]
    dead, node_of, lw, lm = lab.dead, lab.node, lab.w, lab.mask
    while heap:
        t, i = heapq.heappop(heap)
        if dead[i]:
            continue
        if len(lw) >= max_labels:
            lab.capped = True
            break
        w, m = lw[i], lm[i]
        for v, tv, wv in nbrs[node_of[i]]:
            if m >> v & 1:
                continue
            nt = t + tv
            if nt > horizon or nt + to_far[v] > budget:
                continue
            nw, nm = w + wv, m | (1 << v)
            cell = cells[v].setdefault(min(int(nt * scale), cfg.buckets), [])
            lightest = None
            if len(cell) >= per_bucket:  # the cap: keep the heaviest
                lab.capped = True
                lightest = min(cell, key=lambda e: e[1])
                if lightest[1] >= nw:
                    continue
            # dominance: t' <= t, w' >= w and M' a subset of M
            for ot, ow, om, _ in kept_at[v]:
                if ow >= nw and ot <= nt and not om & ~nm:
                    break
            else:
                if lightest is not None:
                    cell.remove(lightest)
                    kept_at[v].remove(lightest)
                    dead[lightest[3]] = True
                j = lab.add(nt, nw, v, i, nm)
                entry = (nt, nw, nm, j)
                cell.append(entry)
                kept_at[v].append(entry)
                heapq.heappush(heap, (nt, j))
    kept = [sorted((e[3] for e in at), key=lambda i: -lw[i]) for at in kept_at]
    return lab, kept


def best_path(
    network: OperationNetwork,
    origin: int,
    destination: int,
    budget: float,
    *,
    forbidden: Iterable[int] = (),
    incumbent: float = -np.inf,
    config: RerouteConfig | None = None,
) -> PathResult:
    """Heaviest simple ``origin``-``destination`` path within ``budget`` found by labelling.

    Args:
        network: The network (its own budget is not used).
        origin: First node of the path.
        destination: Last node of the path.
        budget: Largest path time.
        forbidden: Nodes the path must not visit.
        incumbent: Only paths heavier than this are of interest.
        config: Cap of the labelling.

    Returns:
        The best path found that beats ``incumbent`` (``path`` is ``None`` if none does).
    """
    cfg = config or RerouteConfig()
    if origin == destination:
        raise ValueError("origin and destination must differ")
    from scipy.sparse.csgraph import shortest_path

    T = np.asarray(network.time_matrix)
    s = np.asarray(network.scores)
    finite = np.where(np.isfinite(T), T, 0.0)
    D = shortest_path(finite, method="D", directed=False, indices=[origin, destination])
    nbrs = _neighbours(network)
    forbid = 0
    for n in forbidden:
        forbid |= 1 << int(n)
    forbid &= ~((1 << origin) | (1 << destination))
    horizon = budget / 2
    fwd, f_kept = _label_setting(
        nbrs, origin, D[1].tolist(), budget, horizon, float(s[origin]), forbid, cfg
    )
    bwd, b_kept = _label_setting(
        nbrs, destination, D[0].tolist(), budget, horizon, float(s[destination]), forbid, cfg
    )
    best, pair = float(incumbent), None
    ft, fw, fm = fwd.t, fwd.w, fwd.mask
    bt, bw, bm = bwd.t, bwd.w, bwd.mask
    for u, fu in enumerate(f_kept):
        for v, tv, wv in nbrs[u] if fu else ():
            bv = b_kept[v]
            if not bv:
                continue
            edge_w = wv - float(s[v])  # v's score is in the backward label
            top = bw[bv[0]]
            for i in fu:  # heaviest first: stop when even the heaviest completion loses
                if fw[i] + edge_w + top <= best:
                    break
                ti, mi = ft[i] + tv, fm[i] & ~forbid
                if mi >> v & 1:
                    continue
                for j in bv:
                    if fw[i] + edge_w + bw[j] <= best:
                        break
                    if ti + bt[j] <= budget and not mi & bm[j]:
                        best, pair = fw[i] + edge_w + bw[j], (i, j)
                        break
    exact = not (fwd.capped or bwd.capped)
    n_labels = len(fwd.t) + len(bwd.t)
    if pair is None:
        return PathResult(None, best, exact, n_labels)
    path = fwd.path(pair[0])[::-1] + bwd.path(pair[1])
    return PathResult(tuple(path), best, exact, n_labels)


def reoptimise_windows(
    network: OperationNetwork,
    route: tuple[int, ...],
    *,
    span: float = 0.5,
    config: RerouteConfig | None = None,
) -> tuple[tuple[int, ...], int]:
    """Re-route windows of ``route`` (``span`` of its nodes each, half-overlapping) by labelling.

    Each window ``r[i..j]`` is replaced by the best path from ``r[i]`` to ``r[j]``
    that avoids the rest of the route and fits its time plus the route's slack,
    when that path is heavier. Returns the route and the windows improved.
    """
    T = np.asarray(network.time_matrix)
    W = np.asarray(network.weight_matrix)
    s = np.asarray(network.scores)
    r = list(route)
    improved = 0
    n = len(r)
    width = max(2, int(round(span * (n - 1))))
    step = max(1, width // 2)
    starts = list(range(0, max(n - 1 - width, 0) + 1, step))
    if starts[-1] + width < n - 1:
        starts.append(n - 1 - width)
    for i in starts:
        n = len(r)
        j = min(i + width, n - 1)
        if j - i < 2:
            continue
        a = np.asarray(r)
        seg = a[i : j + 1]
        t_route = float(T[a[:-1], a[1:]].sum())
        t_seg = float(T[seg[:-1], seg[1:]].sum())
        w_seg = float(W[seg[:-1], seg[1:]].sum() + s[seg].sum())
        found = best_path(
            network,
            r[i],
            r[j],
            network.budget - t_route + t_seg,
            forbidden=r[:i] + r[j + 1 :],
            incumbent=w_seg + 1e-9,
            config=config,
        )
        if found.path is None:
            continue
        cand = r[:i] + list(found.path) + r[j + 1 :]
        c = np.asarray(cand)
        distinct = cand[1:] if network.is_tour else cand  # a tour's depot closes it
        if len(set(distinct)) == len(distinct) and float(
            T[c[:-1], c[1:]].sum()
        ) <= network.budget * (1 + 1e-12):
            r = cand
            improved += 1
    return tuple(r), improved


def _fastest_path(finite: np.ndarray, a: int, b: int, avoid: list[int]) -> tuple[int, ...] | None:
    """The fastest ``a``-``b`` path through no node of ``avoid`` (``finite``: 0 = no edge)."""
    from scipy.sparse.csgraph import dijkstra

    m = finite.copy()
    m[avoid, :] = 0.0
    m[:, avoid] = 0.0
    from armpa_opt.mission.localsearch import walk_back

    dist, pred = dijkstra(m, directed=False, indices=a, return_predecessors=True)
    return tuple(walk_back(pred, a, b)) if np.isfinite(dist[b]) else None


_GiveUp = tuple[float, int, tuple[int, ...], float, float]


def _give_ups(network: OperationNetwork, route: tuple[int, ...], max_drop: int
              ) -> list[_GiveUp]:
    """Shortened routes ``(lost per second saved, position, route, lost, time)``, distinct.

    Two kinds: a stretch of 1 to ``max_drop`` inner nodes dropped where its ends
    are joined by an edge; and a window of 2 to ``max_drop + 2`` edges re-routed
    onto the fastest path between its ends through no other node of the route
    (its own nodes may stay), when that is faster.
    """
    from armpa_opt.mission.localsearch import _graph, route_value

    g = _graph(network)
    T = g.T
    w0, t0 = route_value(network, route)
    out: dict[tuple[int, ...], _GiveUp] = {}

    def keep(i: int, short: tuple[int, ...]) -> None:
        if short in out or not g.valid(short):
            return
        w1, t1 = route_value(network, short)
        if t1 < t0 - 1e-9:
            out[short] = (max(w0 - w1, 0.0) / (t0 - t1), i, short, w0 - w1, t1)

    n = len(route)
    for i in range(1, n - 1):
        for j in range(i, min(i + max_drop, n - 1)):
            u, v = route[i - 1], route[j + 1]
            if u != v and np.isfinite(T[u, v]):
                keep(i, route[:i] + route[j + 1:])
    finite = np.where(np.isfinite(T), T, 0.0)
    for i in range(n - 2):
        for j in range(i + 2, min(i + max_drop + 3, n)):
            a, b = route[i], route[j]
            if a == b:
                continue
            avoid = sorted((set(route[:i]) | set(route[j + 1:])) - {a, b})
            path = _fastest_path(finite, a, b, avoid)
            if path is not None:
                keep(i, tuple(route[:i]) + path + tuple(route[j + 1:]))
    return sorted(out.values(), key=lambda d: (d[0], d[1]))


def swap_detours(
    network: OperationNetwork,
    route: tuple[int, ...],
    *,
    drops: int = 6,
    max_drop: int = 4,
    spend: int = 2,
    config: RerouteConfig | None = None,
) -> tuple[tuple[int, ...], bool]:
    """Give up time on one stretch of ``route`` and spend it on a new detour elsewhere.

    A coupled two-segment change that no single move or kick makes: when the
    budget binds, a heavy chain of unvisited nodes fits only once time is freed
    elsewhere. The ``drops`` shortened routes that give up the least weight per
    second saved are tried in turn: a stretch of 1 to ``max_drop`` inner nodes
    dropped (its ends joined by an edge), or a window of up to ``max_drop + 2``
    edges re-routed onto the fastest path through no other route node
    (:func:`_give_ups`). For each, every
    stretch of 1 to ``spend`` edges of the shortened route is replaced by the
    heaviest path between its ends through unvisited nodes that fits the
    stretch's time plus the new slack (:func:`best_path`). Returns the heaviest
    route found (``route`` itself if none is heavier) and whether it changed.

    On the ``unseen`` corpus's k26 at T_nabla = 14 400 s every seed of ``de-ls``
    stopped 2.3 % below the optimum, which re-routes one window onto a faster
    path (8-18-9-4 instead of 8-25-3-18-10-13-4) and spends the time on a
    three-node detour in place of one node (20-7-21-2-15 for 20-24-15): neither a
    dropped stretch nor a detour on one edge.
    """
    from armpa_opt.mission.localsearch import _graph, route_value

    g = _graph(network)
    T, W, s = g.T, g.W, g.s
    w0, _ = route_value(network, route)
    best, w_best = route, w0
    for _, _, short, lost, t1 in _give_ups(network, route, max_drop)[:drops]:
        slack = network.budget - t1
        on_route = set(short)
        m = len(short)
        for k in range(m - 1):
            for span in range(1, min(spend, m - 1 - k) + 1):
                a, b = short[k], short[k + span]
                if a == b:
                    continue
                seg = np.asarray(short[k : k + span + 1])
                t_seg = float(T[seg[:-1], seg[1:]].sum())
                w_seg = float(W[seg[:-1], seg[1:]].sum() + s[seg].sum())
                found = best_path(network, a, b, t_seg + slack,
                                  forbidden=on_route - {a, b},
                                  incumbent=w_seg + lost + 1e-9, config=config)
                if found.path is None:
                    continue
                cand = short[:k] + tuple(found.path) + short[k + span + 1:]
                if not g.valid(cand):
                    continue
                w, t = route_value(network, cand)
                if t <= network.budget * (1 + 1e-12) and w > w_best + 1e-9:
                    best, w_best = cand, w
    return best, best != route


SHORT_STRETCH = 4
"""Most inner nodes of a short stretch in :func:`replan_around`."""


def replan_around(
    network: OperationNetwork,
    route: tuple[int, ...],
    rng: np.random.Generator,
    *,
    tries: int = 40,
    config: RerouteConfig | None = None,
) -> tuple[tuple[int, ...], int]:
    """Keep one stretch of ``route``, either way round, and re-plan the rest by labelling.

    A stretch ``r[i..j]`` (at least two inner nodes) is kept as it is or reversed;
    the way from S to its new first node and from its new last node to D are
    re-planned by :func:`best_path` through no node of the stretch, one after the
    other: the first with the second's fastest time held back, the second in what
    is left (which of the two goes first is drawn too). Where a whole-route
    re-plan loses the best route to the labelling's cap, the stretch anchors the
    search: each part spans fewer nodes and less time, so fewer labels compete.
    And where the better route covers a long stretch the other way round, no
    move that keeps the stretch's direction gets there (the ``unseen`` corpus's
    k50 at half of T_full: every seed of ``de-ls`` 1.25 % below the optimum,
    which runs the route's middle ten nodes in the opposite direction with a new
    way in and out).

    Stretches are drawn from ``rng`` without replacement, short ones (at most
    :data:`SHORT_STRETCH` inner nodes) and longer ones in turn, each with a drawn
    orientation and order (first improvement); the search stops at the first
    heavier route or after ``tries`` draws that give none (at most every stretch
    once). Returns the route (``route`` itself if none is heavier) and the number
    of draws made.
    """
    from scipy.sparse.csgraph import shortest_path

    from armpa_opt.mission.localsearch import _graph, route_value

    g = _graph(network)
    T = g.T
    n = len(route)
    pairs = [(i, j) for i in range(1, n - 1) for j in range(i + 1, n - 1)]
    if not pairs or tries <= 0:
        return route, 0
    finite = np.where(np.isfinite(T), T, 0.0)
    fastest = shortest_path(finite, method="D", directed=True)
    s, d = route[0], route[-1]
    w0, _ = route_value(network, route)

    # stretches without replacement, short (at most SHORT_STRETCH inner nodes) and
    # long ones in turn: both kinds gain, and short ones are the fewer
    short = [p for p in pairs if p[1] - p[0] < SHORT_STRETCH]
    long_ = [p for p in pairs if p[1] - p[0] >= SHORT_STRETCH]
    a = [short[k] for k in rng.permutation(len(short))]
    b = [long_[k] for k in rng.permutation(len(long_))]
    order = [x for pair in zip(a, b, strict=False) for x in pair]
    order += a[len(b):] + b[len(a):]
    tries = min(tries, len(order))
    for draw in range(1, tries + 1):
        i, j = order[draw - 1]
        kept = list(route[i : j + 1])
        if rng.random() < 0.5:
            kept.reverse()
        t_kept = g.time(tuple(kept))
        if not np.isfinite(t_kept):
            continue
        rest = network.budget - t_kept
        if not rest > 0:
            continue
        if rng.random() < 0.5:  # the way in first
            head = best_path(network, s, kept[0], rest - fastest[kept[-1], d],
                             forbidden=kept[1:], config=config).path
            tail = None if head is None else best_path(
                network, kept[-1], d, rest - g.time(head),
                forbidden=[*head, *kept[:-1]], config=config).path
        else:
            tail = best_path(network, kept[-1], d, rest - fastest[s, kept[0]],
                             forbidden=kept[:-1], config=config).path
            head = None if tail is None else best_path(
                network, s, kept[0], rest - g.time(tail),
                forbidden=[*tail, *kept[1:]], config=config).path
        if head is None or tail is None:
            continue
        cand = head + tuple(kept[1:-1]) + tail
        if not g.valid(cand):
            continue
        w, t = route_value(network, cand)
        if t <= network.budget * (1 + 1e-12) and w > w0 + 1e-9:
            return cand, draw
    return route, tries


__all__ = ["PathResult", "RerouteConfig", "best_path", "reoptimise_windows",
           "replan_around", "swap_detours"]
