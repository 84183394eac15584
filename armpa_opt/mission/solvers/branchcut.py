"""Branch-and-cut for the orienteering problem on SCIP (PySCIPOpt); proves optimality.

The undirected formulation of Fischetti, Salazar-González & Toth (1998), as
revisited by Kobeaga, Merino & Lozano (2021), for depot tours and for S-D
paths alike:

* a binary ``x_e`` per edge and ``y_v`` per node; edges that no route within
  T_nabla can use (``dist(S, u) + t_e + dist(v, D) > T_nabla`` both ways) and
  nodes out of reach are dropped first (exact: route times only add up);
* degree equations ``x(delta(v)) = 2 y_v``. A path is closed by a virtual
  edge D-S fixed to 1, so both cases are one cycle through S; a tour's depot
  has degree ``2 z`` with ``z = 0`` the empty tour (every ``y_v <= z``);
* the budget row ``sum t_e x_e <= T_nabla``; with integer times (TSPLIB) it is
  a knapsack row, and SCIP separates lifted cover cuts on it;
* **generalised subtour elimination** ``x(delta(W)) >= 2 y_v`` for every node
  set W without S and every v in W, separated exactly: at every LP point the
  support graph's connected components are checked first (a component without
  S gives a cut at once), then a max-flow/min-cut from S to each node v with
  ``y_v > 0`` (SciPy's ``maximum_flow`` on capacities scaled to integers; a
  cut is kept only if it is violated at the true LP values). The nodes on the
  far side of a violated cut wait for the next round; a round that finds no
  cut has checked every v, so the LP point meets every such cut;
* logical cuts ``x_e <= y_v`` separated when violated at fractional points;
* branching on the node variables y first (higher branching priority);
* a primal heuristic plugin: the LP's y values order the nodes, the best
  tour through the most-wanted ones is built and polished by the route local
  search (:mod:`armpa_opt.mission.localsearch`) and handed to SCIP; before
  SCIP starts it gets the warm start's routes, or else the route of a memetic
  solver (``de-ls`` by default, within 10 % of the time limit) as its first
  incumbent.

Status OPTIMAL only when SCIP proves it; the bound is SCIP's dual bound.
"""

from __future__ import annotations

import functools
import logging
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from armpa_opt.core.errors import ConfigError
from armpa_opt.core.result import SolveResult, Status
from armpa_opt.core.solver import SolverConfig, Timer
from armpa_opt.mission.localsearch import _graph as _ls_graph
from armpa_opt.mission.problem import MissionProblem
from armpa_opt.mission.solvers.arcs import budget_distances
from armpa_opt.mission.solvers.base import REGISTRY, ExactMissionSolver, Routes, route_result

logger = logging.getLogger(__name__)

_EPS = 1e-6
_FLOW_SCALE = 1e6


@dataclass(frozen=True, kw_only=True)
class BranchCutConfig(SolverConfig):
    """Settings of the branch-and-cut.

    Attributes:
        fractional_cuts: Separate subtour cuts at fractional LP points by max-flow
            (off: only connected components, i.e. the integer points' subtours).
        max_cuts: Subtour cuts added per separation round at most.
        heuristic: Run the LP-guided tour heuristic plugin.
        heuristic_freq: Node frequency of the heuristic (1: every node).
        memetic: Memetic solver whose route is SCIP's first incumbent when no warm
            start is given (``None``: none).
        memetic_share: Largest share of the time limit the memetic solver may use.
        log: Print SCIP's log.
    """

    fractional_cuts: bool = True
    max_cuts: int = 50
    heuristic: bool = True
    heuristic_freq: int = 5
    memetic: str | None = "de-ls"
    memetic_share: float = 0.1
    log: bool = False

    def __post_init__(self) -> None:
        for name, lo in (("max_cuts", 1), ("heuristic_freq", 1)):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or v < lo:
                raise ConfigError(name, f"must be an integer >= {lo}, got {v!r}")
        if self.memetic is not None and self.memetic not in ("de-ls", "pso-ls", "bbo-ls"):
            raise ConfigError("memetic", f"must be de-ls, pso-ls, bbo-ls or none, got "
                              f"{self.memetic!r}")
        if not isinstance(self.memetic_share, int | float) or not 0 < self.memetic_share < 1:
            raise ConfigError("memetic_share", f"must be in (0, 1), got {self.memetic_share!r}")


@dataclass
class _Model:
    """The sparsified graph and its SCIP variables."""

    s: int
    d: int
    tour: bool
    nodes: np.ndarray  # kept node ids
    eu: np.ndarray  # edge endpoints (node ids), real edges
    ev: np.ndarray
    et: np.ndarray  # edge times
    ew: np.ndarray  # edge weights
    x: list[Any]
    y: dict[int, Any]
    z: Any | None = None
    cuts: int = 0
    logical: int = 0
    rounds: int = 0
    maxflows: int = 0
    heuristic_found: int = 0
    memetic_weight: float = math.nan
    error: BaseException | None = None  # raised in a plugin callback, re-raised after the solve


def _sparsify(net) -> tuple[np.ndarray, np.ndarray]:
    """Kept node ids and kept edge rows: what some route within the budget can use."""
    limit = net.budget * (1 + 1e-9)
    ds, dd = budget_distances(net)
    ok_node = ds + dd <= limit
    ok_node[[net.start, net.end]] = True
    u, v = net.edges.T
    t = np.asarray(net.times)
    reach = np.minimum(ds[u] + t + dd[v], ds[v] + t + dd[u]) <= limit
    keep_e = reach & ok_node[u] & ok_node[v]
    return np.flatnonzero(ok_node), np.flatnonzero(keep_e)


@REGISTRY.register("milp-bc")
class BranchCutSolver(ExactMissionSolver):
    """Branch-and-cut on SCIP: exact separation of subtour cuts by max-flow (proves optimality)."""

    supports_warm_start = True
    requires = ("pyscipopt",)
    Config = BranchCutConfig

    def model_data(self, problem: MissionProblem) -> tuple[np.ndarray, np.ndarray] | None:
        """Kept node ids and edge rows (:func:`_sparsify`), ``None`` if the budget is too short.

        Args:
            problem: The checked problem.

        Returns:
            ``(nodes, edge_rows)``, or ``None`` when the fastest S-D path exceeds T_nabla.
        """
        net = problem.network
        if not net.is_tour and net.shortest_time() > net.budget * (1 + 1e-12):
            return None
        return _sparsify(net)

    def _solve_model(self, problem: MissionProblem, data: tuple[np.ndarray, np.ndarray], *,
                     seed: int | None, time_limit: float | None, timer: Timer,
                     warm_start: Routes) -> SolveResult:
        from pyscipopt import Model

        cfg: BranchCutConfig = self.config  # type: ignore[assignment]
        net = problem.network
        nodes, erows = data
        scip = Model("orienteering")
        scip.hideOutput(not cfg.log)
        scip.setParam("randomization/randomseedshift", 0 if seed is None else int(seed) % 2**20)
        scip.setParam("misc/catchctrlc", False)
        # the cuts live in a handler without constraints, which cannot lock variables:
        # no reduction may rely on locks
        scip.setParam("misc/allowstrongdualreds", False)
        scip.setParam("misc/allowweakdualreds", False)
        if time_limit is not None:
            scip.setParam("limits/time", max(time_limit - timer.elapsed(), 0.01))
        s, d = net.start, net.end
        eu, ev = net.edges[erows, 0], net.edges[erows, 1]
        et = np.asarray(net.times)[erows]
        ew = np.asarray(net.weights)[erows]
        x = [scip.addVar(vtype="B", name=f"x_{a}_{b}", obj=float(w))
             for a, b, w in zip(eu.tolist(), ev.tolist(), ew.tolist(), strict=True)]
        scores = np.asarray(net.scores)
        y = {}
        for v in nodes.tolist():
            fixed = v in (s, d)
            y[v] = scip.addVar(vtype="B", name=f"y_{v}", obj=float(scores[v]),
                               lb=1.0 if fixed else 0.0)
        m = _Model(s, d, net.is_tour, nodes, eu, ev, et, ew, x, y)
        for var in y.values():  # branch on the nodes first (Fischetti et al.)
            scip.chgVarBranchPriority(var, 10)
        _add_degree_rows(scip, m, net)
        scip.setMaximize()
        handler_cls, heuristic_cls = _plugins()
        hdlr = handler_cls(m, cfg)
        scip.includeConshdlr(hdlr, "subtour", "generalised subtour elimination",
                             sepapriority=1000, enfopriority=-1, chckpriority=-1,
                             sepafreq=1, needscons=False)
        if cfg.heuristic:
            from pyscipopt import SCIP_HEURTIMING

            scip.includeHeur(heuristic_cls(m, net, problem), "lptour", "LP-guided tour",
                             "Y", timingmask=SCIP_HEURTIMING.AFTERLPNODE,
                             freq=cfg.heuristic_freq)
        routes = list(warm_start)
        if cfg.memetic is not None and not routes:
            from armpa_opt.mission.solvers.base import REGISTRY as _solvers

            share = None if time_limit is None else cfg.memetic_share * time_limit
            first = _solvers.get(cfg.memetic)().solve(problem, seed=seed, time_limit=share)
            if first.solution is not None and first.metrics["feasible"]:
                routes.append(first.solution)
                m.memetic_weight = float(first.objective)
        for route in routes:
            _add_route(scip, m, route)
        if time_limit is not None:
            scip.setParam("limits/time", max(time_limit - timer.elapsed(), 0.01))
        scip.optimize()
        if m.error is not None:  # PySCIPOpt would have printed and dropped it
            raise m.error
        return self._result(problem, scip, m, time_limit, timer)

    def _result(self, problem, scip, m: _Model, time_limit, timer) -> SolveResult:
        st = scip.getStatus()
        # SCIP's dual bound is its infinity until the root LP is solved: then the trivial
        # bound (every kept node's score and every kept edge's positive weight) is reported
        net = problem.network
        trivial = float(np.asarray(net.scores)[m.nodes].sum() + np.clip(m.ew, 0, None).sum())
        dual = float(scip.getDualbound())
        bound = min(dual, trivial) if abs(dual) < scip.infinity() else trivial
        route = _route_of(scip, m, scip.getBestSol()) if scip.getNSols() else None
        limited = st in ("timelimit", "userinterrupt", "memlimit", "nodelimit")
        if st == "optimal" and route is not None:
            status = Status.OPTIMAL
        elif st == "infeasible":
            status, bound = Status.INFEASIBLE, math.nan
        elif limited:
            status = Status.TIME_LIMIT
        elif route is not None:
            status = Status.FEASIBLE
        else:
            status = Status.ERROR
        extra = {"cuts": m.cuts, "logical_cuts": m.logical, "separation_rounds": m.rounds,
                 "maxflows": m.maxflows,
                 "heuristic_routes": m.heuristic_found, "memetic_weight": m.memetic_weight,
                 "nodes_bb": int(scip.getNNodes()),
                 "kept_edges": len(m.x)}
        result = route_result(self.name, problem, route, status=status, bound=bound,
                              iterations=int(scip.getNNodes()), message=f"SCIP: {st}",
                              extra=extra)
        if route is not None and not result.metrics["feasible"]:
            return route_result(self.name, problem, route, status=Status.NUMERICAL_ERROR,
                                bound=bound, message="route overruns the budget (tolerance)",
                                extra=extra)
        if status is Status.OPTIMAL and result.objective < bound - 1e-6 * max(1.0, abs(bound)):
            # SCIP's gap tolerance: the bound stays as SCIP reports it, not proven equal
            result = route_result(self.name, problem, route, status=Status.FEASIBLE,
                                  bound=bound, message=f"SCIP: {st} within its gap tolerance",
                                  extra=extra)
        return result


# ---------------------------------------------------------------------- helpers
def _values(scip, m: _Model, sol) -> tuple[np.ndarray, dict[int, float]]:
    xv = np.fromiter((scip.getSolVal(sol, v) for v in m.x), dtype=float, count=len(m.x))
    yv = {v: scip.getSolVal(sol, var) for v, var in m.y.items()}
    return xv, yv


def _route_of(scip, m: _Model, sol) -> list[int] | None:
    """The route of an integer solution (``None`` if its edges do not form one)."""
    xv, _ = _values(scip, m, sol)
    on = np.flatnonzero(xv > 0.5)
    if m.tour and on.size == 0:
        return [m.s]
    nbr: dict[int, list[int]] = {}
    for i in on.tolist():
        a, b = int(m.eu[i]), int(m.ev[i])
        nbr.setdefault(a, []).append(b)
        nbr.setdefault(b, []).append(a)
    if len(nbr.get(m.s, [])) != (2 if m.tour else 1):
        return None
    route = [m.s, min(nbr[m.s])]
    end = m.s if m.tour else m.d
    while route[-1] != end and len(route) <= on.size + 1:
        step = [w for w in nbr.get(route[-1], []) if w != route[-2]]
        if len(step) != 1:
            return None
        route.append(step[0])
    return route if route[-1] == end and len(route) == on.size + 1 else None


def _add_route(scip, m: _Model, route, solving: bool = False) -> bool:
    """Give SCIP a known route as a solution (ignored if it does not fit the model).

    While solving, a route that needs a variable SCIP has fixed globally (by
    reduced costs against the incumbent, so the route cannot beat it) is skipped.
    """
    r = [int(v) for v in route]
    if any(v not in m.y for v in r):
        return False
    pos = {(int(a), int(b)): i for i, (a, b) in enumerate(zip(m.eu, m.ev, strict=True))}
    used = set()
    for a, b in zip(r[:-1], r[1:], strict=True):
        i = pos.get((min(a, b), max(a, b)))
        if i is None:
            return False
        used.add(i)
    values = [(var, 1.0 if i in used else 0.0) for i, var in enumerate(m.x)]
    values += [(var, 1.0 if v in r or v in (m.s, m.d) else 0.0) for v, var in m.y.items()]
    if m.z is not None:
        values.append((m.z, 1.0 if len(r) > 1 else 0.0))
    if solving:
        for var, val in values:
            t = scip.getTransformedVar(var)
            if not t.getLbGlobal() - 1e-9 <= val <= t.getUbGlobal() + 1e-9:
                return False
        # in the original space: presolve may have (multi-)aggregated variables, whose
        # values cannot be set in the transformed one
        sol = scip.createOrigSol()
        for var, val in values:
            scip.setSolVal(sol, var, val)
        return bool(scip.trySol(sol, printreason=False, free=True))
    sol = scip.createSol()
    for var, val in values:
        scip.setSolVal(sol, var, val)
    return bool(scip.addSol(sol, free=True))


def _components(n_nodes: int, m: _Model, xv: np.ndarray, tol: float) -> np.ndarray:
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    on = xv > tol
    a, b = m.eu[on], m.ev[on]
    g = coo_matrix((np.ones(a.size), (a, b)), shape=(n_nodes, n_nodes))
    _, labels = connected_components(g, directed=False)
    return labels


class _SubtourCuts:
    """Separation of x(delta(W)) >= 2 y_v (shared by the handler's callbacks)."""

    def __init__(self, m: _Model, cfg: BranchCutConfig):
        self.m, self.cfg = m, cfg
        self.k = int(max(int(m.nodes.max()), m.s, m.d)) + 1

    def violated(self, xv: np.ndarray, yv: dict[int, float], fractional: bool
                 ) -> list[tuple[np.ndarray, int]]:
        """Violated cuts as (mask of W over nodes, the node v whose y is on the right)."""
        m = self.m
        cuts: list[tuple[np.ndarray, int]] = []
        labels = _components(self.k, m, xv, _EPS)
        root = labels[m.s]
        d_label = labels[m.d]
        for lab in np.unique(labels[m.nodes]):
            if lab == root or (not m.tour and lab == d_label):
                continue
            members = m.nodes[labels[m.nodes] == lab]
            best = max(members.tolist(), key=lambda v: yv[v])
            if yv[best] > _EPS:
                cuts.append((labels == lab, best))
        if not m.tour and root != d_label:
            # S and D apart: with the virtual edge the D side must still reach S
            cuts.append((labels == d_label, m.d))
        if cuts or not fractional:
            return cuts[: self.cfg.max_cuts]
        return self._maxflow(xv, yv)

    def _maxflow(self, xv: np.ndarray, yv: dict[int, float]) -> list[tuple[np.ndarray, int]]:
        from scipy.sparse import csr_matrix
        from scipy.sparse.csgraph import maximum_flow

        m = self.m
        on = xv > _EPS
        a, b, c = m.eu[on], m.ev[on], xv[on]
        if not m.tour:  # the virtual edge D-S
            a, b, c = np.append(a, m.d), np.append(b, m.s), np.append(c, 1.0)
        cap = np.floor(c * _FLOW_SCALE).astype(np.int64)
        k = self.k
        g = csr_matrix((np.concatenate([cap, cap]), (np.concatenate([a, b]),
                                                      np.concatenate([b, a]))), shape=(k, k))
        g.sum_duplicates()
        # exact cut values use the true x values
        true = csr_matrix((np.concatenate([c, c]), (np.concatenate([a, b]),
                                                     np.concatenate([b, a]))), shape=(k, k))
        true.sum_duplicates()
        order = sorted((v for v in m.y if v != m.s and yv[v] > _EPS), key=lambda v: -yv[v])
        done = np.zeros(k, dtype=bool)
        cuts: list[tuple[np.ndarray, int]] = []
        for v in order:
            if done[v]:
                continue
            self.m.maxflows += 1
            res = maximum_flow(g, m.s, v)
            side = _sink_side(g, res.flow, m.s)
            value = float(true[~side][:, side].sum()) if side.any() else 0.0
            if value < 2 * yv[v] - 1e-4:
                cuts.append((side, v))
                # v's side has its cut this round (a node of it with a cut of its own
                # is found next round: the separation ends only when no v has one)
                done |= side
                if len(cuts) >= self.cfg.max_cuts:
                    break
            # (a cut that holds for v says nothing of the nodes on its side: u there may
            # hang on by a weaker cut of its own, so no node is skipped for it)
        return cuts


def _sink_side(g, flow, source: int) -> np.ndarray:
    """Nodes NOT reachable from the source in the residual graph (the sink's side)."""
    from scipy.sparse.csgraph import breadth_first_order

    resid = (g - flow).tocsr()
    resid.data[resid.data < 0] = 0
    resid.eliminate_zeros()
    reach = breadth_first_order(resid, source, directed=True, return_predecessors=False)
    side = np.ones(g.shape[0], dtype=bool)
    side[reach] = False
    return side


def _guarded(fallback: str):
    """Run a SCIP callback so that no exception is lost.

    PySCIPOpt prints an exception raised in a plugin callback and carries on (an
    interrupt from Ctrl-C or a stopping study runner too, and a bug in the
    separation would leave SCIP with whatever the callback had not returned).
    The first exception is kept on the model, the solve is interrupted and
    :meth:`BranchCutSolver._solve_model` raises it once ``optimize`` returns; the
    callback answers ``fallback`` (a ``SCIP_RESULT`` name; never "feasible") meanwhile.
    """
    def wrap(method):
        @functools.wraps(method)
        def guarded(self, *args, **kwargs):
            from pyscipopt import SCIP_RESULT

            answer = {"result": getattr(SCIP_RESULT, fallback)}
            if self.m.error is not None:
                return answer
            try:
                return method(self, *args, **kwargs)
            except BaseException as exc:  # kept and re-raised after the solve
                self.m.error = exc
                self.model.interruptSolve()
                return answer
        return guarded
    return wrap


def _plugins() -> tuple[type, type]:
    """The SCIP plugin classes (built on first use: importing SCIP is not free)."""
    return _subtour_handler_class(), _tour_heuristic_class()


@functools.cache
def _subtour_handler_class() -> type:
    """The constraint handler class of the subtour cuts (a subclass of SCIP's ``Conshdlr``)."""
    from pyscipopt import Conshdlr as _Conshdlr

    class _SubtourHandler(_Conshdlr):
        """Constraint handler enforcing and separating the subtour cuts."""

        def __init__(self, m: _Model, cfg: BranchCutConfig):
            self.m, self.cfg = m, cfg
            self.sep = _SubtourCuts(m, cfg)

        def _separate(self, sol, fractional: bool):
            from pyscipopt import SCIP_RESULT

            xv, yv = _values(self.model, self.m, sol)
            self.m.rounds += 1
            cuts = self.sep.violated(xv, yv, fractional)
            added, cutoff = _add_cuts(self.model, self.m, cuts) if cuts else (False, False)
            if fractional:
                more, cut2 = _add_logical_cuts(self.model, self.m, xv, yv,
                                               10 * self.cfg.max_cuts)
                added, cutoff = added or more, cutoff or cut2
            if not added:
                return None
            return SCIP_RESULT.CUTOFF if cutoff else SCIP_RESULT.SEPARATED

        @_guarded("DIDNOTFIND")
        def conssepalp(self, constraints, nusefulconss):
            from pyscipopt import SCIP_RESULT

            res = self._separate(None, self.cfg.fractional_cuts)
            return {"result": res or SCIP_RESULT.DIDNOTFIND}

        @_guarded("INFEASIBLE")
        def consenfolp(self, constraints, nusefulconss, solinfeasible):
            from pyscipopt import SCIP_RESULT

            res = self._separate(None, False)
            return {"result": res or SCIP_RESULT.FEASIBLE}

        @_guarded("INFEASIBLE")
        def consenfops(self, constraints, nusefulconss, solinfeasible, objinfeasible):
            from pyscipopt import SCIP_RESULT

            xv, yv = _values(self.model, self.m, None)
            if self.sep.violated(xv, yv, False):
                return {"result": SCIP_RESULT.INFEASIBLE}
            return {"result": SCIP_RESULT.FEASIBLE}

        @_guarded("INFEASIBLE")
        def conscheck(self, constraints, solution, checkintegrality, checklprows, printreason,
                      completely):
            from pyscipopt import SCIP_RESULT

            xv, yv = _values(self.model, self.m, solution)
            if self.sep.violated(np.round(xv), {v: round(val) for v, val in yv.items()}, False):
                return {"result": SCIP_RESULT.INFEASIBLE}
            return {"result": SCIP_RESULT.FEASIBLE}

        def conslock(self, constraint, locktype, nlockspos, nlocksneg):
            # the handler has no constraints to lock for; dual reductions are off instead
            pass

    return _SubtourHandler


@functools.cache
def _tour_heuristic_class() -> type:
    """The primal heuristic class (a subclass of SCIP's ``Heur``)."""
    from pyscipopt import Heur as _Heur

    class _TourHeuristic(_Heur):
        """Primal heuristic: a tour through the nodes the LP wants, polished by local search."""

        def __init__(self, m: _Model, net, problem: MissionProblem):
            self.m, self.net, self.problem = m, net, problem
            self.tried: set[tuple[int, ...]] = set()

        @_guarded("DIDNOTFIND")
        def heurexec(self, heurtiming, nodeinfeasible):
            from pyscipopt import SCIP_RESULT

            from armpa_opt.mission.localsearch import improve

            scip, m = self.model, self.m
            yv = {v: scip.getSolVal(None, var) for v, var in m.y.items()}
            wanted = sorted((v for v in m.y if v not in (m.s, m.d) and yv[v] > 0.5),
                            key=lambda v: -yv[v])
            start = _cheapest_insertion(self.net, wanted)
            key = tuple(start)
            if key in self.tried:
                return {"result": SCIP_RESULT.DIDNOTFIND}
            self.tried.add(key)
            route = list(improve(self.net, start).route)
            from armpa_opt.mission.evaluate import check_route

            if check_route(self.net, route):
                return {"result": SCIP_RESULT.DIDNOTFIND}
            if _add_route(scip, m, route, solving=True):
                m.heuristic_found += 1
                return {"result": SCIP_RESULT.FOUNDSOL}
            return {"result": SCIP_RESULT.DIDNOTFIND}

    return _TourHeuristic


def _add_degree_rows(scip, m: _Model, net) -> None:
    """Degree equations (2 y_v at a visited node, S and D as the route's ends) and the budget."""
    from pyscipopt import quicksum

    inc: dict[int, list[int]] = {v: [] for v in m.y}
    for i, (a, b) in enumerate(zip(m.eu.tolist(), m.ev.tolist(), strict=True)):
        inc[a].append(i)
        inc[b].append(i)
    if net.is_tour:
        m.z = scip.addVar(vtype="B", name="z")
        for v in m.y:
            if v != m.s:
                scip.addCons(m.y[v] <= m.z)
        scip.addCons(quicksum(m.x[i] for i in inc[m.s]) == 2 * m.z)
    else:
        # closed by the virtual edge D-S (fixed to 1): S and D have one real edge each
        scip.addCons(quicksum(m.x[i] for i in inc[m.s]) == 1)
        scip.addCons(quicksum(m.x[i] for i in inc[m.d]) == 1)
    for v in m.y:
        if v not in (m.s, m.d):
            scip.addCons(quicksum(m.x[i] for i in inc[v]) == 2 * m.y[v])
    scip.addCons(quicksum(float(t) * m.x[i] for i, t in enumerate(m.et.tolist())) <= net.budget)


def _add_cuts(scip, m: _Model, cuts) -> tuple[bool, bool]:
    """Add the subtour cuts as LP rows; returns (added any, found infeasible)."""
    added = cutoff = False
    for side, v in cuts:
        inside = side[m.eu] != side[m.ev]
        # the virtual edge D-S of a path crossing the cut: x(delta(W)) + 1 >= 2 y_v
        lhs = -1.0 if not m.tour and side[m.d] != side[m.s] else 0.0
        row = scip.createEmptyRowUnspec(name="gsec", lhs=lhs, rhs=None, local=False,
                                        removable=True)
        scip.cacheRowExtensions(row)
        for i in np.flatnonzero(inside).tolist():
            scip.addVarToRow(row, m.x[i], 1.0)
        scip.addVarToRow(row, m.y[v], -2.0)
        scip.flushRowExtensions(row)
        cutoff |= scip.addCut(row, forcecut=True)
        scip.releaseRow(row)
        added = True
        m.cuts += 1
    return added, cutoff


def _add_logical_cuts(scip, m: _Model, xv, yv, most: int) -> tuple[bool, bool]:
    """Add the violated logical cuts x_e <= y_v (v an end of e other than S, D)."""
    added = cutoff = False
    found = 0
    for end in (m.eu, m.ev):
        yend = np.array([yv[int(v)] for v in end.tolist()])
        free = ~np.isin(end, [m.s, m.d])
        for i in np.flatnonzero(free & (xv > yend + 1e-4)).tolist():
            row = scip.createEmptyRowUnspec(name="logic", lhs=None, rhs=0.0,
                                            local=False, removable=True)
            scip.cacheRowExtensions(row)
            scip.addVarToRow(row, m.x[i], 1.0)
            scip.addVarToRow(row, m.y[int(end[i])], -1.0)
            scip.flushRowExtensions(row)
            cutoff |= scip.addCut(row, forcecut=False)
            scip.releaseRow(row)
            added = True
            found += 1
            if found >= most:
                break
    m.logical += found
    return added, cutoff


def _cheapest_insertion(net, wanted: list[int]) -> list[int]:
    """A route through ``wanted`` (best first) by cheapest insertion within the budget."""
    g = _ls_graph(net)
    s, d = net.start, net.end
    r = [s, d] if not net.is_tour else [s]
    t_route = 0.0 if net.is_tour else float(g.T[s, d]) if np.isfinite(g.T[s, d]) else math.inf
    for v in wanted:
        if net.is_tour and len(r) == 1:
            r, t_route = [s, v, s], 2 * g.T[s, v]  # opened below by a second node
            continue
        i, extra = g.cheapest_place(r, v)
        if np.isfinite(extra) and t_route + extra <= net.budget:
            r = r[: i + 1] + [v] + r[i + 1:]
            t_route += extra
    if net.is_tour and len(r) == 3:
        return [s]
    return r
