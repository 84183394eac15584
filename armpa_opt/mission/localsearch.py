"""Route local search for the orienteering objective (beyond the book).

The book's priority decoding (Fig 5.2) visits nodes in key order, so many good
routes are hard for DE, PSO or BBO to express. :func:`improve` polishes a
decoded route with moves on the route itself; every move keeps a simple S-D
path (or a depot tour) over existing edges within T_nabla:

* **re-route** a segment: the nodes strictly between route positions ``i`` and
  ``j`` (at most ``max_release`` of them) are replaced by a path of at most
  ``max_insert`` nodes that are off the route or released by the move. This one
  neighbourhood holds *drop* (fewer nodes), *add* (more nodes, including the
  classic insertion of one node between two consecutive ones) and *swap* (one
  node for another);
* **2-opt**: reverse the segment between two positions (the edges at both ends
  change);
* **relocate**: move one node to another place on the route.

Moves are ranked weight first, then time: a move is improving if it raises W_R,
or keeps W_R and shortens T_R (which frees time for later additions). Each step
applies the best improving move over all neighbourhoods (best improvement);
the search stops at a local optimum or after ``max_moves`` moves. Every
neighbourhood is evaluated with numpy over all positions at once; with numba,
the re-route, 2-opt and relocate moves are priced by a compiled scan instead
(:mod:`armpa_opt.mission._ls_kernel`), which picks the same move (tested).

:func:`random_insertion` gives random feasible routes (starts for the
iterated local search) and :func:`perturb` its kicks.
"""

from __future__ import annotations

import dataclasses
import weakref
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from armpa_opt.core.errors import ConfigError
from armpa_opt.mission.network import OperationNetwork

_EPS_W = 1e-9
_EPS_T = 1e-9


@dataclass(frozen=True, kw_only=True)
class LocalSearchConfig:
    """Settings of :func:`improve`.

    Attributes:
        max_insert: Largest number of nodes a re-routed segment may pass through (0-2).
        max_release: Largest number of route nodes one re-route may take out.
        two_opt: Use 2-opt moves.
        relocate: Use relocate moves.
        path_insert: Use path-insertion moves (a valuable edge or node off the route
            reached by fastest paths, replacing any segment).
        path_candidates: Best-priced path insertions checked for validity per step.
        max_moves: Improving moves applied at most per call.
    """

    max_insert: int = 2
    max_release: int = 3
    two_opt: bool = True
    relocate: bool = True
    path_insert: bool = True
    path_candidates: int = 20
    max_moves: int = 500

    def __post_init__(self) -> None:
        limits = (("max_insert", 0, 2), ("max_release", 0, 50), ("max_moves", 0, 10**6))
        for name, lo, hi in limits:
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or not lo <= v <= hi:
                raise ConfigError(name, f"must be an integer in [{lo}, {hi}], got {v!r}")


@dataclass(frozen=True)
class LocalSearchResult:
    """Outcome of :func:`improve`.

    Attributes:
        route: The improved route (node ids, S to D).
        weight: Its W_R.
        time: Its T_R.
        moves: Improving moves applied.
        scans: Neighbourhood evaluations (one per step, all moves of the step).
    """

    route: tuple[int, ...]
    weight: float
    time: float
    moves: int
    scans: int


@dataclass(frozen=True)
class _Move:
    gain_w: float
    gain_t: float  # time saved (positive is better)
    route: list[int]

    def better_than(self, other: _Move | None) -> bool:
        if other is None:
            return True
        if self.gain_w > other.gain_w + _EPS_W:
            return True
        return abs(self.gain_w - other.gain_w) <= _EPS_W and self.gain_t > other.gain_t + _EPS_T


class _Graph:
    """Dense views of a network used by the moves."""

    def __init__(self, network: OperationNetwork):
        self.T = np.asarray(network.time_matrix)  # inf where there is no edge
        self.W = np.asarray(network.weight_matrix)
        self.s = np.asarray(network.scores)
        self.k = network.n_nodes
        self.budget = network.budget
        self.tour = network.is_tour
        self.depot = network.start
        self._sp = None
        self._frozen: tuple[np.ndarray, ...] | None = None
        self.unblocked = np.zeros(self.k, dtype=bool)  # no node barred (the compiled scan's)

    @property
    def frozen(self) -> tuple[np.ndarray, ...]:
        """``(T, T', W, W', s)`` as the compiled scan takes them (C-contiguous float64)."""
        if self._frozen is None:
            from armpa_opt.world._kernels import frozen

            self._frozen = tuple(frozen(np.ascontiguousarray(a))
                                 for a in (self.T, self.T.T, self.W, self.W.T, self.s))
        return self._frozen

    @property
    def shortest(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Fastest-path times ``D``, predecessors and the weights ``WD`` along those paths."""
        if self._sp is None:
            from scipy.sparse.csgraph import shortest_path

            finite = np.where(np.isfinite(self.T), self.T, 0.0)
            D, pred = shortest_path(finite, method="D", directed=False, return_predecessors=True)
            WD = np.zeros_like(D)
            for src in range(self.k):
                # weight of the fastest path src -> t, accumulated along the predecessor tree
                order = np.argsort(D[src])
                for t in order:
                    p = pred[src, t]
                    if p >= 0:
                        WD[src, t] = WD[src, p] + self.W[p, t] + self.s[t]
            self._sp = (D, pred, WD)
        return self._sp

    def path(self, a: int, b: int) -> list[int]:
        """Nodes of the fastest path from ``a`` to ``b``, both ends included."""
        return walk_back(self.shortest[1][a], a, b)

    def weight(self, r: Sequence[int]) -> float:
        a = np.asarray(r)
        visits = a[:-1] if self.tour and len(a) > 1 else a  # the depot's score once
        return float(self.W[a[:-1], a[1:]].sum() + self.s[visits].sum())

    def valid(self, r: Sequence[int]) -> bool:
        """Whether ``r`` visits no node twice (a tour: the depot at both ends, >= 2 others)."""
        if self.tour:
            return len(r) != 3 and len(set(r[:-1])) == len(r) - 1
        return len(set(r)) == len(r)

    def time(self, r: Sequence[int]) -> float:
        a = np.asarray(r)
        return float(self.T[a[:-1], a[1:]].sum())

    def cheapest_place(self, r: Sequence[int], x: int) -> tuple[int, float]:
        """``(p, extra)``: ``x`` between ``r[p]`` and ``r[p + 1]`` adds the least time, ``extra``.

        Only places with both edges count; ``extra`` is inf where ``x`` has none.
        """
        a = np.asarray(r)
        with np.errstate(invalid="ignore"):  # inf - inf where an edge is missing
            extra = self.T[a[:-1], x] + self.T[x, a[1:]] - self.T[a[:-1], a[1:]]
        extra = np.where(np.isfinite(extra), extra, np.inf)
        p = int(np.argmin(extra))
        return p, float(extra[p])


def walk_back(pred: np.ndarray, a: int, b: int) -> list[int]:
    """The path ``a`` … ``b`` read back along a shortest-path predecessor row of ``a``."""
    out = [b]
    while out[-1] != a:
        out.append(int(pred[out[-1]]))
    return out[::-1]


_GRAPHS: dict[int, tuple[weakref.ref, _Graph]] = {}


def _graph(network: OperationNetwork) -> _Graph:
    """The dense views of ``network``, built once per network object and reused."""
    entry = _GRAPHS.get(id(network))
    if entry is not None and entry[0]() is network:
        return entry[1]
    g = _Graph(network)
    key = id(network)
    _GRAPHS[key] = (weakref.ref(network, lambda _, key=key: _GRAPHS.pop(key, None)), g)
    return g


def improve(
    network: OperationNetwork,
    route: Sequence[int],
    config: LocalSearchConfig | None = None,
    *,
    forbid: Sequence[int] = (),
) -> LocalSearchResult:
    """Improve a route by local search (see the module docstring).

    Args:
        network: The network (its budget is T_nabla).
        route: A simple S-D path; if it overruns T_nabla, moves that save time are
            taken until it fits (weight is then secondary).
        config: Move settings.
        forbid: Nodes no move may bring onto the route (a kick's removed nodes
            while the route is refilled, :func:`scatter`); with any, the
            path-insertion moves are off (their fastest paths may pass through them).

    Returns:
        The local optimum reached (the input route if nothing improves it).

    Raises:
        ConfigError: A forbidden node is not a node of the network.
    """
    cfg = config or LocalSearchConfig()
    g = _graph(network)
    r = [int(n) for n in route]
    blocked = None
    if len(forbid):
        bad = [v for v in forbid if not 0 <= int(v) < g.k]
        if bad:
            raise ConfigError("forbid", f"must be node ids in [0, {g.k - 1}], got {bad[0]!r}")
        blocked = np.zeros(g.k, dtype=bool)
        blocked[np.asarray(forbid, dtype=np.int64)] = True
        cfg = dataclasses.replace(cfg, path_insert=False)
    moves = scans = 0
    if g.tour and len(r) == 1:  # the empty tour: the best triangle opens it
        scans += 1
        first = _best_triangle(g)
        if first is not None:
            r, moves = first, 1
    while moves < cfg.max_moves:
        slack = g.budget - g.time(r)
        scans += 1
        best = _best_move(g, r, slack, cfg, blocked)
        if best is None:
            break
        r = best.route
        moves += 1
    return LocalSearchResult(tuple(r), g.weight(r), g.time(r), moves, scans)


def _best_triangle(g: _Graph) -> list[int] | None:
    """The heaviest (then fastest) tour ``depot, x, y, depot`` within the budget."""
    d = g.depot
    t = g.T[d][:, None] + g.T + g.T[:, d][None, :]
    w = g.W[d][:, None] + g.W + g.W[:, d][None, :] + g.s[:, None] + g.s[None, :]
    ok = np.isfinite(t) & (t <= g.budget * (1 + 1e-12))
    ok[d, :] = ok[:, d] = False
    np.fill_diagonal(ok, False)
    if not ok.any():
        return None
    flat = np.flatnonzero(ok)
    best = flat[np.lexsort((t.ravel()[flat], -w.ravel()[flat]))[0]]
    x, y = divmod(int(best), g.k)
    return [d, x, y, d]


def _best_move(g: _Graph, r: list[int], slack: float, cfg: LocalSearchConfig,
               blocked: np.ndarray | None = None) -> _Move | None:
    over = slack < 0
    best: _Move | None = None
    from armpa_opt.world import _kernels

    if _kernels.enabled():
        reroute, two_opt, relocate = _compiled_moves(g, r, slack, cfg, blocked)
    else:
        reroute = _reroute(g, r, slack, cfg, blocked)
        two_opt = _two_opt(g, r, slack) if cfg.two_opt else None
        relocate = _relocate(g, r, slack) if cfg.relocate else None
    path = _path_insert(g, r, slack, cfg) if cfg.path_insert and not over else None
    for candidate in (reroute, path, two_opt, relocate):
        if candidate is None:
            continue
        if over:  # first get within the budget: time saved decides
            if candidate.gain_t > _EPS_T and (best is None or candidate.gain_t > best.gain_t):
                best = candidate
        elif _improving(candidate) and candidate.better_than(best):
            best = candidate
    return best


def _compiled_moves(
    g: _Graph, r: list[int], slack: float, cfg: LocalSearchConfig,
    blocked: np.ndarray | None = None,
) -> list[_Move | None]:
    """The best re-route, 2-opt and relocate moves, priced by the compiled scan.

    The same moves as :func:`_reroute`, :func:`_two_opt` and :func:`_relocate`
    (the reference), from :func:`armpa_opt.mission._ls_kernel.best_moves`.
    """
    from armpa_opt.mission import _ls_kernel as K

    ints, gains = K.best_moves(
        *g.frozen, np.asarray(r, dtype=np.int64), float(slack), float(g.budget), g.tour,
        cfg.max_insert, cfg.max_release, cfg.two_opt, cfg.relocate,
        g.unblocked if blocked is None else blocked,
    )
    out: list[_Move | None] = []
    for (kind, i, j, x, y), (gw, gt) in zip(ints.tolist(), gains.tolist(), strict=True):
        if kind == K.NONE:
            out.append(None)
            continue
        if kind == K.DROP:
            route = r[: i + 1] + r[j:]
        elif kind == K.ONE:
            route = r[: i + 1] + [x] + r[j:]
        elif kind == K.TWO:
            route = r[: i + 1] + [x, y] + r[j:]
        elif kind == K.TWO_OPT:
            route = r[:i] + r[i : j + 1][::-1] + r[j + 1 :]
        else:  # relocate r[i] to between r[j] and r[j + 1]
            rest = r[:i] + r[i + 1 :]
            at = j + 1 if j < i else j
            route = rest[:at] + [r[i]] + rest[at:]
        out.append(_Move(gw, gt, route))
    return out


def _improving(m: _Move) -> bool:
    return m.gain_w > _EPS_W or (abs(m.gain_w) <= _EPS_W and m.gain_t > _EPS_T)


def _pick(gain_w: np.ndarray, gain_t: np.ndarray, ok: np.ndarray, over: bool) -> int | None:
    """Index of the best admissible entry (weight first, then time), or ``None``."""
    if not ok.any():
        return None
    if over:
        key_t = np.where(ok, gain_t, -np.inf)
        i = int(np.argmax(key_t))
        return i if key_t[i] > _EPS_T else None
    gw = np.where(ok, gain_w, -np.inf)
    top = gw.max()
    if top > _EPS_W:
        tie = ok & (gain_w >= top - _EPS_W)
    else:
        tie = ok & (np.abs(gain_w) <= _EPS_W) & (gain_t > _EPS_T)
        if not tie.any():
            return None
    return int(np.argmax(np.where(tie, gain_t, -np.inf)))


def _segments(g: _Graph, ra: np.ndarray, pairs: list[tuple[int, int]]
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(i, j, time, weight, free nodes)`` of each segment ``r[i..j]`` of ``pairs``.

    A segment's time and weight (its edges and inner nodes' scores) come from the
    route's cumulative sums in O(1); its free nodes are those a new path may use:
    off the route, or released by the move.
    """
    on_route = np.zeros(g.k, dtype=bool)
    on_route[ra] = True
    cum_t = np.concatenate([[0.0], np.cumsum(g.T[ra[:-1], ra[1:]])])
    cum_w = np.concatenate([[0.0], np.cumsum(g.W[ra[:-1], ra[1:]])])
    cum_s = np.concatenate([[0.0], np.cumsum(g.s[ra])])
    lo_i = np.array([p[0] for p in pairs])
    hi_j = np.array([p[1] for p in pairs])
    old_t = cum_t[hi_j] - cum_t[lo_i]
    old_w = cum_w[hi_j] - cum_w[lo_i] + (cum_s[hi_j] - cum_s[lo_i + 1])  # inner node scores
    free = np.broadcast_to(~on_route, (len(pairs), g.k)).copy()
    for p, (i, j) in enumerate(pairs):
        free[p, ra[i + 1 : j]] = True
    return lo_i, hi_j, old_t, old_w, free


def _reroute(g: _Graph, r: list[int], slack: float, cfg: LocalSearchConfig,
             blocked: np.ndarray | None = None) -> _Move | None:
    """Best replacement of the inner nodes of a segment ``r[i..j]`` by <= max_insert nodes.

    No new path passes through a node where ``blocked`` is True.
    """
    n = len(r)
    ra = np.asarray(r)
    pairs = [(i, j) for i in range(n - 1) for j in range(i + 1, min(n, i + cfg.max_release + 2))]
    if not pairs:
        return None
    lo_i, hi_j, old_t, old_w, free = _segments(g, ra, pairs)
    if blocked is not None:
        free &= ~blocked
    a, b = ra[lo_i], ra[hi_j]
    over = slack < 0
    best: _Move | None = None
    # a tour keeps two nodes besides the depot: new length n - (j - i - 1) + inserted != 3
    kept = n - (hi_j - lo_i - 1)
    def tour_ok(inserted: int) -> np.ndarray:
        return kept + inserted != 3 if g.tour else np.ones(len(pairs), dtype=bool)

    # drop: the direct edge a-b replaces the inner nodes
    new_t = g.T[a, b]
    ok = np.isfinite(new_t) & (hi_j - lo_i >= 2) & tour_ok(0)
    gain_t = old_t - np.where(ok, new_t, 0.0)
    gain_w = np.where(ok, g.W[a, b], 0.0) - old_w
    idx = _pick(gain_w, gain_t, _fits(ok, gain_t, slack, g), over)
    if idx is not None:
        i, j = pairs[idx]
        best = _Move(float(gain_w[idx]), float(gain_t[idx]), r[: i + 1] + r[j:])
    # add / swap through one node x: a-x-b
    if cfg.max_insert >= 1:
        new_t = g.T[a] + g.T[:, b].T  # (P, k)
        ok = free & np.isfinite(new_t) & (tour_ok(1) & (a != b))[:, None]
        gain_t = old_t[:, None] - np.where(ok, new_t, 0.0)
        gain_w = np.where(ok, g.W[a] + g.W[:, b].T + g.s[None, :], 0.0) - old_w[:, None]
        ok = _fits(ok, gain_t, slack, g)
        idx = _pick(gain_w.ravel(), gain_t.ravel(), ok.ravel(), over)
        if idx is not None:
            p, x = divmod(idx, g.k)
            i, j = pairs[p]
            m = _Move(float(gain_w.flat[idx]), float(gain_t.flat[idx]), r[: i + 1] + [x] + r[j:])
            best = _choose(best, m, over)
    # add / swap through two nodes x, y: a-x-y-b
    if cfg.max_insert >= 2:
        # x must neighbour a and y must neighbour b: both neighbour the route
        near = np.isfinite(g.T[ra]).any(axis=0)
        cand = np.flatnonzero(free.any(axis=0) & near)
        if len(cand) >= 2:
            c = len(cand)
            fa = free[:, cand]
            t_ax, t_yb = g.T[np.ix_(a, cand)], g.T[np.ix_(cand, b)].T  # (P, c)
            w_ax, w_yb = g.W[np.ix_(a, cand)], g.W[np.ix_(cand, b)].T
            sc = g.s[cand]
            new_t = t_ax[:, :, None] + g.T[np.ix_(cand, cand)][None] + t_yb[:, None, :]
            ok = fa[:, :, None] & fa[:, None, :] & np.isfinite(new_t)
            ok &= ~np.eye(c, dtype=bool)[None] & tour_ok(2)[:, None, None]
            new_w = (
                (w_ax + sc)[:, :, None] + g.W[np.ix_(cand, cand)][None] + (w_yb + sc)[:, None, :]
            )
            gain_t = old_t[:, None, None] - np.where(ok, new_t, 0.0)
            gain_w = np.where(ok, new_w, 0.0) - old_w[:, None, None]
            ok = _fits(ok, gain_t, slack, g)
            idx = _pick(gain_w.ravel(), gain_t.ravel(), ok.ravel(), over)
            if idx is not None:
                p, rest = divmod(idx, c * c)
                xi, yi = divmod(rest, c)
                i, j = pairs[p]
                route = r[: i + 1] + [int(cand[xi]), int(cand[yi])] + r[j:]
                m = _Move(float(gain_w.flat[idx]), float(gain_t.flat[idx]), route)
                best = _choose(best, m, over)
    return best


def _fits(ok: np.ndarray, gain_t: np.ndarray, slack: float, g: _Graph) -> np.ndarray:
    """Admissible moves: the new T_R = T_R - gain_t stays within T_nabla.

    A route over budget (``slack < 0``) may take any move; :func:`_pick` then ranks
    by time saved.
    """
    if slack < 0:
        return ok
    return ok & (gain_t >= -slack - 1e-9 * g.budget)


def _choose(best: _Move | None, m: _Move, over: bool) -> _Move:
    if best is None:
        return m
    if over:
        return m if m.gain_t > best.gain_t else best
    return m if m.better_than(best) else best


def _path_insert(g: _Graph, r: list[int], slack: float, cfg: LocalSearchConfig) -> _Move | None:
    """Replace a segment ``r[i..j]`` by ``a ~> u - v ~> b`` over fastest paths.

    ``(u, v)`` is a valuable edge off the route (either direction) or ``u = v`` a
    scored node off the route. Candidates are priced with the fastest-path times
    and weights, then checked best-first until one gives a simple route.
    """
    D, _, WD = g.shortest
    n = len(r)
    ra = np.asarray(r)
    on_route = np.zeros(g.k, dtype=bool)
    on_route[ra] = True
    off = ~on_route
    uu, vv = np.nonzero(np.triu(np.isfinite(g.T), 1) & (g.W > 0) & off[:, None] & off[None, :])
    targets_u = np.concatenate([uu, vv, np.flatnonzero(off & (g.s > 0))])
    targets_v = np.concatenate([vv, uu, np.flatnonzero(off & (g.s > 0))])
    if targets_u.size == 0:
        return None
    single = targets_u == targets_v
    core_t = np.where(single, 0.0, g.T[targets_u, targets_v])
    core_w = np.where(single, 0.0, g.W[targets_u, targets_v] + g.s[targets_v]) + g.s[targets_u]
    edge_t = g.T[ra[:-1], ra[1:]]
    edge_w = g.W[ra[:-1], ra[1:]]
    cum_t = np.concatenate([[0.0], np.cumsum(edge_t)])
    cum_w = np.concatenate([[0.0], np.cumsum(edge_w)])
    cum_s = np.concatenate([[0.0], np.cumsum(g.s[ra])])
    lo_i, hi_j = np.triu_indices(n, 1)
    a, b = ra[lo_i], ra[hi_j]
    old_t = cum_t[hi_j] - cum_t[lo_i]
    old_w = cum_w[hi_j] - cum_w[lo_i] + cum_s[hi_j] - cum_s[lo_i + 1]
    # a ~> u, (u, v), v ~> b; WD counts the scores of the nodes after the first
    new_t = D[a][:, targets_u] + core_t[None, :] + D[targets_v][:, b].T
    new_w = (
        WD[a][:, targets_u]
        + core_w[None, :]
        - g.s[targets_u][None, :]
        + WD[targets_v][:, b].T
        - g.s[b][:, None]
    )
    gain_t = old_t[:, None] - new_t
    gain_w = new_w - old_w[:, None]
    ok = np.isfinite(new_t) & (gain_t >= -slack - 1e-9 * g.budget) & (gain_w > _EPS_W)
    if not ok.any():
        return None
    flat = np.flatnonzero(ok.ravel())
    order = flat[np.lexsort((-gain_t.ravel()[flat], -gain_w.ravel()[flat]))]
    for idx in order[: cfg.path_candidates]:
        p, t = divmod(int(idx), targets_u.size)
        i, j = int(lo_i[p]), int(hi_j[p])
        u, v = int(targets_u[t]), int(targets_v[t])
        middle = g.path(r[i], u)[1:] + ([v] if u != v else []) + g.path(v, r[j])[1:-1]
        route = r[: i + 1] + middle + r[j:]
        if not g.valid(route):
            continue
        w, t_new = g.weight(route), g.time(route)
        if t_new <= g.budget * (1 + 1e-12):
            return _Move(w - g.weight(r), g.time(r) - t_new, route)
    return None


def _two_opt(g: _Graph, r: list[int], slack: float) -> _Move | None:
    """Best reversal of ``r[i..j]`` (1 <= i < j <= n - 2)."""
    n = len(r)
    if n < 4:
        return None
    ra = np.asarray(r)
    lo_i, hi_j = np.triu_indices(n - 1, 1)
    keep = (lo_i >= 1) & (hi_j <= n - 2)
    lo_i, hi_j = lo_i[keep], hi_j[keep]
    if lo_i.size == 0:
        return None
    p, q = ra[lo_i - 1], ra[lo_i]
    u, v = ra[hi_j], ra[hi_j + 1]
    new_t = g.T[p, u] + g.T[q, v]
    old_t = g.T[p, q] + g.T[u, v]
    ok = np.isfinite(new_t)
    gain_t = old_t - np.where(ok, new_t, 0.0)
    gain_w = np.where(ok, g.W[p, u] + g.W[q, v], 0.0) - (g.W[p, q] + g.W[u, v])
    idx = _pick(gain_w, gain_t, _fits(ok, gain_t, slack, g), slack < 0)
    if idx is None:
        return None
    i, j = int(lo_i[idx]), int(hi_j[idx])
    route = r[:i] + r[i : j + 1][::-1] + r[j + 1 :]
    return _Move(float(gain_w[idx]), float(gain_t[idx]), route)


def _relocate(g: _Graph, r: list[int], slack: float) -> _Move | None:
    """Best move of one inner node ``r[p]`` to between ``r[q]`` and ``r[q + 1]``."""
    n = len(r)
    if n < 4:
        return None
    ra = np.asarray(r)
    P, Q = np.meshgrid(np.arange(1, n - 1), np.arange(0, n - 1), indexing="ij")
    P, Q = P.ravel(), Q.ravel()
    keep = (Q != P) & (Q != P - 1)
    P, Q = P[keep], Q[keep]
    if P.size == 0:
        return None
    x, prev, nxt = ra[P], ra[P - 1], ra[P + 1]
    a, b = ra[Q], ra[Q + 1]
    rem_t = g.T[prev, nxt] - g.T[prev, x] - g.T[x, nxt]
    rem_w = g.W[prev, nxt] - g.W[prev, x] - g.W[x, nxt]
    ins_t = g.T[a, x] + g.T[x, b] - g.T[a, b]
    ins_w = g.W[a, x] + g.W[x, b] - g.W[a, b]
    ok = np.isfinite(rem_t) & np.isfinite(ins_t)
    gain_t = -np.where(ok, rem_t + ins_t, 0.0)
    gain_w = np.where(ok, rem_w + ins_w, 0.0)
    idx = _pick(gain_w, gain_t, _fits(ok, gain_t, slack, g), slack < 0)
    if idx is None:
        return None
    p, q = int(P[idx]), int(Q[idx])
    node = r[p]
    rest = r[:p] + r[p + 1 :]
    at = q + 1 if q < p else q  # insertion index in ``rest``
    route = rest[:at] + [node] + rest[at:]
    return _Move(float(gain_w[idx]), float(gain_t[idx]), route)


def perturb(
    network: OperationNetwork,
    route: Sequence[int],
    rng: np.random.Generator,
    strength: float = 0.2,
    tries: int = 10,
    max_cut: int | None = None,
) -> tuple[int, ...]:
    """A kick for iterated local search: a double bridge, then a segment cut out.

    The double bridge swaps two adjacent stretches of the route's inner nodes
    (``A B C D -> A C B D``, the classic kick 2-opt cannot undo), when the three
    new junctions are edges of the network; the route may then overrun the
    budget, which the local search repairs first. Then a segment of 1 to
    ``strength`` x (inner nodes) nodes, and at most ``max_cut`` (``None``: no
    cap), is replaced by the fastest path between its ends when that keeps the
    route simple (up to ``tries`` random segments).
    A tour left with one node besides the depot becomes the empty tour. The
    route comes back unchanged if neither step applies.
    """
    g = _graph(network)
    r = [int(n) for n in route]
    n = len(r) - 2  # inner nodes
    if n < 1:
        return tuple(r)
    if n >= 8:
        a, b, c = sorted(rng.choice(np.arange(2, n + 1), size=3, replace=False).tolist())
        bridged = r[:a] + r[b:c] + r[a:b] + r[c:]
        if np.isfinite(g.T[r[a - 1], r[b]]) and np.isfinite(g.T[r[c - 1], r[a]]) and np.isfinite(
            g.T[r[b - 1], r[c]]
        ):
            r = bridged
    top = max(1, int(round(strength * n)))
    if max_cut is not None:
        top = min(top, max_cut)
    for _ in range(tries):
        length = int(rng.integers(1, top + 1))
        i = int(rng.integers(1, n - length + 2))  # r[i .. i+length-1] is cut
        a, b = r[i - 1], r[i + length]
        middle = g.path(a, b)[1:-1] if a != b else []
        cand = r[:i] + middle + r[i + length:]
        if g.tour and len(cand) <= 3:
            return (r[0],)
        joined = all(np.isfinite(g.T[u, v]) for u, v in zip(cand, cand[1:], strict=False))
        if g.valid(cand) and joined:
            return tuple(cand)
    return tuple(r)


def scatter(
    network: OperationNetwork,
    route: Sequence[int],
    rng: np.random.Generator,
    max_cut: int,
) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """A kick that removes 1 to ``max_cut`` inner nodes from anywhere on the route.

    The nodes are drawn at random and taken out one at a time where their two
    route neighbours are joined by an edge (else the node stays); a depot tour
    keeps two nodes besides the depot. Refilled by :func:`improve` with the
    removed nodes forbidden, the route must take up *other* nodes: the segment cut
    of :func:`perturb` is refilled mostly with the nodes it cut, while this kick
    moves the route to another set of nodes of the same weight and length (a
    unit-score OPLib tour of 36 nodes whose slack no 37th node fits, where the
    optimum visits another set).

    Returns:
        ``(route, removed)``; ``removed`` is empty when no node could be taken out.
    """
    if not isinstance(max_cut, int) or isinstance(max_cut, bool) or max_cut < 1:
        raise ConfigError("max_cut", f"must be an integer >= 1, got {max_cut!r}")
    g = _graph(network)
    r = [int(n) for n in route]
    keep = 4 if g.tour else 2  # a tour: the depot twice and two nodes
    want = int(rng.integers(1, max_cut + 1))
    removed: list[int] = []
    for x in rng.permutation(r[1:-1]).tolist():
        if len(removed) == want or len(r) <= keep:
            break
        i = r.index(x)
        if np.isfinite(g.T[r[i - 1], r[i + 1]]):
            r = r[:i] + r[i + 1:]
            removed.append(x)
    return tuple(r), tuple(removed)


def random_insertion(network: OperationNetwork, rng: np.random.Generator) -> tuple[int, ...]:
    """A random route within the budget: nodes in random order, each at its cheapest place.

    Starts from the fastest S-D path (a depot tour: from the empty tour, which
    the first two nodes that fit close into a triangle); every other node, in an
    order drawn from ``rng``, goes between the two consecutive route nodes where
    it adds the least time, when both edges exist and the route stays within
    T_nabla. On sparse networks a node with no such place is reached by fastest
    paths from and back to the route (the three cheapest places tried), when
    they pass through no route node. A start for the local search in a basin
    of its own.
    """
    g = _graph(network)
    if g.tour:
        r: list[int] = [g.depot]
    else:
        r = g.path(network.start, network.end)
        if not g.valid(r) or g.time(r) > g.budget * (1 + 1e-12):
            return tuple(r)
    on = np.zeros(g.k, dtype=bool)
    on[r] = True
    spent = g.time(r)
    first: int | None = None
    for x in rng.permutation(g.k).tolist():
        if on[x]:
            continue
        if g.tour and len(r) == 1:  # open the tour with a triangle depot-first-x-depot
            if first is None:
                first = x
                continue
            t = g.T[g.depot, first] + g.T[first, x] + g.T[x, g.depot]
            if np.isfinite(t) and t <= g.budget * (1 + 1e-12):
                r = [g.depot, first, x, g.depot]
                on[[first, x]] = True
                spent = float(t)
            continue
        p, cost = g.cheapest_place(r, x)
        if np.isfinite(cost):
            if spent + cost <= g.budget * (1 + 1e-12):
                r.insert(p + 1, x)
                on[x] = True
                spent += cost
            continue
        a = np.asarray(r)
        # x is no neighbour of two consecutive route nodes (a sparse network): reach
        # it by fastest paths a ~> x ~> b, where those pass through no route node
        D = g.shortest[0]
        extra = D[a[:-1], x] + D[x, a[1:]] - g.T[a[:-1], a[1:]]
        for p in np.argsort(extra, kind="stable")[:3].tolist():
            if not spent + extra[p] <= g.budget * (1 + 1e-12):
                break
            middle = g.path(r[p], x)[1:] + g.path(x, r[p + 1])[1:-1]
            if not on[middle].any() and len(set(middle)) == len(middle):
                r[p + 1 : p + 1] = middle
                on[middle] = True
                spent = g.time(r)
                break
    return tuple(r)


def ratio_insertion(network: OperationNetwork, rng: np.random.Generator, *,
                    candidates: int = 4, power: float = 4.0) -> tuple[int, ...]:
    """A greedy-random route: Tsiligirides' stochastic rule, applied to insertions.

    From the fastest S-D path (a depot tour: from the depot alone), each step
    prices every node off the route at its cheapest place between two
    consecutive route nodes (both edges present, within T_nabla): its gain
    (the node's score and the task weights of its two edges, less the weight
    of the edge it replaces) over the time it adds. One of the ``candidates``
    best-priced nodes is inserted, drawn with probability proportional to
    ratio ** ``power`` (Tsiligirides 1984 draws the next node of a route the
    same way, with 4 and 4). Stops when no node fits; a tour left with one
    node besides the depot becomes the empty tour. Where
    :func:`random_insertion` scatters a route over the whole map, this one
    grows it where value is dense: a start in a basin the random ones miss
    (clustered instances such as OPLib's pr264).
    """
    g = _graph(network)
    tour = g.tour
    r: list[int] = [g.depot, g.depot] if tour else g.path(network.start, network.end)
    if not tour and (not g.valid(r) or g.time(r) > g.budget * (1 + 1e-12)):
        return tuple(r)
    on = np.zeros(g.k, dtype=bool)
    on[r] = True
    spent = 0.0 if tour else g.time(r)
    while True:
        a = np.asarray(r)
        u, v = a[:-1, None], a[1:, None]
        if tour and len(r) == 2:  # the depot alone: out and back
            base_t = np.zeros((1, 1))
            base_w = np.zeros((1, 1))
        else:
            base_t, base_w = g.T[u, v], g.W[u, v]
        extra = g.T[u, np.arange(g.k)] + g.T[np.arange(g.k), v] - base_t
        gain = g.W[u, np.arange(g.k)] + g.W[np.arange(g.k), v] - base_w + g.s[None, :]
        extra = np.where(np.isfinite(extra) & ~on[None, :]
                         & (spent + extra <= g.budget * (1 + 1e-12)), extra, np.inf)
        place = np.argmin(extra, axis=0)
        cost = extra[place, np.arange(g.k)]
        ok = np.flatnonzero(np.isfinite(cost))
        if ok.size == 0:
            break
        ratio = np.maximum(gain[place[ok], ok], 0.0) / np.maximum(cost[ok], 1e-9)
        best = np.argsort(-ratio, kind="stable")[:candidates]
        top, p = ok[best], ratio[best] ** power
        x = int(top[rng.choice(top.size, p=p / p.sum())] if p.sum() > 0 else rng.choice(top))
        r.insert(int(place[x]) + 1, x)
        on[x] = True
        spent += float(cost[x])
    if tour:
        return (g.depot,) if len(r) <= 3 else tuple(r)
    return tuple(r)


def recombine(network: OperationNetwork, a: Sequence[int], b: Sequence[int],
              rng: np.random.Generator) -> tuple[int, ...] | None:
    """A child of two routes: ``a`` with ``b``'s other nodes inserted, then cut to the budget.

    Route-level crossover in the way of EA4OP's (Kobeaga, Merino & Lozano 2018):
    the nodes of ``b`` that ``a`` does not visit are inserted, in an order drawn
    from ``rng``, each at its cheapest place between two consecutive nodes of the
    child (both edges present), whatever the budget; then, while the child
    overruns T_nabla, the inner node whose removal loses the least weight per
    second saved is dropped (the edge joining its neighbours present). On a
    sparse network, where a node of ``b`` may have no such place, ``b``'s own
    stretch through it replaces the child's stretch between the same two nodes.
    Two
    local optima from different basins so give a route holding the valuable
    parts of both, for the local search to polish. Returns ``None`` when ``b``
    adds nothing to ``a`` or the child cannot be brought within the budget.
    """
    g = _graph(network)
    r = [int(n) for n in a]
    if g.tour and len(r) == 1:
        r = [g.depot, g.depot]
    on = np.zeros(g.k, dtype=bool)
    on[r] = True
    added = _insert_each(g, r, rng.permutation([int(n) for n in b if not on[int(n)]]).tolist(),
                         on)
    # on a sparse network a node of b may have no place between two child nodes:
    # b's own stretch through it replaces the child's between the stretch's ends
    bb = [int(n) for n in b]
    i = 1
    while i < len(bb) - 1:
        if on[bb[i]]:
            i += 1
            continue
        j = i
        while j < len(bb) - 1 and not on[bb[j]]:
            j += 1  # bb[i:j] are off the child, bb[i - 1] and bb[j] on it
        run = bb[i:j]
        u, v = bb[i - 1], bb[j]
        where = {n: k for k, n in enumerate(r)}
        if u not in where or v not in where:  # an end left the child with an earlier stretch
            i = j
            continue
        p, q = where[u], where[v]
        if g.tour and u == v == g.depot:
            p, q = 0, len(r) - 1
        if p < q:
            cand = r[: p + 1] + run + r[q:]
        else:
            cand = r[: q + 1] + run[::-1] + r[p:]
        if g.valid(cand) and all(np.isfinite(g.T[x, y]) for x, y in zip(cand, cand[1:],
                                                                          strict=False)):
            on[[n for n in r if n not in cand]] = False
            r = cand
            on[run] = True
            added = True
        i = j
    return _cut_to_budget(g, r) if added else None


def overfill(
    network: OperationNetwork,
    route: Sequence[int],
    rng: np.random.Generator,
    max_add: int,
) -> tuple[int, ...] | None:
    """A kick that adds a cluster of nodes whatever the budget, then cuts back to it.

    EA4OP's add-then-drop mutation (Kobeaga, Merino & Lozano 2018) with a cluster:
    a random node off the route and its nearest off-route nodes (by the time
    there and back; 1 to ``max_add`` nodes in all) are inserted, each at its
    cheapest place between two consecutive nodes (both edges present); then the
    inner node whose removal loses the least weight per second saved is dropped
    until the route fits T_nabla (as in :func:`recombine`). A cluster that no
    single insertion pays for (each of its nodes far from the route, together
    cheap) so comes in for other nodes, which the local search alone never
    trades. Returns ``None`` when no node could be inserted or the route cannot
    be brought within the budget.
    """
    if not isinstance(max_add, int) or isinstance(max_add, bool) or max_add < 1:
        raise ConfigError("max_add", f"must be an integer >= 1, got {max_add!r}")
    g = _graph(network)
    r = [int(n) for n in route]
    if g.tour and len(r) == 1:
        return None
    on = np.zeros(g.k, dtype=bool)
    on[r] = True
    off = np.flatnonzero(~on)
    if not len(off):
        return None
    x = int(rng.choice(off))
    near = off[np.argsort(g.T[x, off] + g.T[off, x], kind="stable")]
    cluster = [x] + [int(y) for y in near if y != x][: int(rng.integers(1, max_add + 1)) - 1]
    return _cut_to_budget(g, r) if _insert_each(g, r, cluster, on) else None


def _insert_each(g: _Graph, r: list[int], nodes: list[int], on: np.ndarray) -> bool:
    """Insert ``nodes`` in turn into ``r``, each at its cheapest place, whatever the budget.

    A node with no place (an edge missing on either side) is left out; ``on``
    marks the nodes inserted. Whether any was.
    """
    added = False
    for x in nodes:
        if g.tour and len(r) == 2:  # the depot alone: out and back
            p, cost = 0, float(g.T[g.depot, x] + g.T[x, g.depot])
        else:
            p, cost = g.cheapest_place(r, x)
        if np.isfinite(cost):
            r.insert(p + 1, x)
            on[x] = True
            added = True
    return added


def _cut_to_budget(g: _Graph, r: list[int]) -> tuple[int, ...] | None:
    """``r`` with the lightest nodes per second saved dropped until it fits T_nabla.

    ``None`` when no node can be dropped (the edge joining its neighbours missing)
    before the route fits, or the result visits a node twice.
    """
    while g.time(r) > g.budget * (1 + 1e-12):
        ra = np.asarray(r)
        prev, mid, nxt = ra[:-2], ra[1:-1], ra[2:]
        saved = g.T[prev, mid] + g.T[mid, nxt] - g.T[prev, nxt]
        lost = g.W[prev, mid] + g.W[mid, nxt] - g.W[prev, nxt] + g.s[mid]
        ok = np.isfinite(saved) & (saved > 0)
        if g.tour and len(r) <= 4:
            ok[:] = False
        if not ok.any():
            return None
        ratio = np.where(ok, np.maximum(lost, 0.0) / np.where(ok, saved, 1.0), np.inf)
        i = int(np.lexsort((-np.where(ok, saved, 0.0), ratio))[0])
        del r[i + 1]
    if g.tour and len(r) <= 3:
        return (g.depot,)
    return tuple(r) if g.valid(r) else None


def route_value(network: OperationNetwork, route: Sequence[int]) -> tuple[float, float]:
    """``(W_R, T_R)`` of a route, as the local search computes them."""
    g = _graph(network)
    return g.weight(route), g.time(route)


__all__ = [
    "LocalSearchConfig",
    "LocalSearchResult",
    "improve",
    "perturb",
    "random_insertion",
    "ratio_insertion",
    "recombine",
    "route_value",
]
