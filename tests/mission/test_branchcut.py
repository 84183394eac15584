"""milp-bc: the branch-and-cut against EA4OP's tours, CP-SAT and its own settings."""

import pytest

from armpa_opt.core.result import Status
from armpa_opt.mission.evaluate import check_route
from armpa_opt.mission.solvers import get_solver
from armpa_opt.mission.tsplib import check_tour, load_oplib, oplib_path, oplib_reference

from .conftest import small_network, tour_network


def _instance(name):
    net = load_oplib(oplib_path(name))
    return net, check_tour(net, oplib_reference(name).route).score


@pytest.mark.parametrize("name", ["gr48-gen1", "hk48-gen3", "att48-gen2", "eil51-gen3"])
def test_proves_small_oplib_instances_never_below_ea4op(name):
    net, ea4op = _instance(name)
    res = get_solver("milp-bc").solve(net, time_limit=120)
    assert res.status is Status.OPTIMAL
    assert res.objective >= ea4op  # a proof below a known tour would be wrong
    assert res.bound == pytest.approx(res.objective)
    assert check_route(net, res.solution) == []
    assert res.extra["cuts"] > 0  # the subtour cuts did the work


def test_agrees_with_cpsat_on_an_oplib_instance():
    net, _ = _instance("gr48-gen1")
    bc = get_solver("milp-bc").solve(net, time_limit=120)
    cp = get_solver("milp-cpsat").solve(net, time_limit=120)
    assert cp.status is Status.OPTIMAL and bc.objective == cp.objective


def test_stopped_early_it_reports_its_bound():
    net, ea4op = _instance("kroA100-gen3")
    res = get_solver("milp-bc").solve(net, time_limit=2.0)
    assert res.status in (Status.TIME_LIMIT, Status.OPTIMAL)
    if res.status is Status.TIME_LIMIT and res.solution is not None:
        assert res.bound >= res.objective and res.metrics["feasible"]
    assert res.stats.wall_time < 2.0 + 5.0


@pytest.mark.parametrize("fractional", [True, False])
def test_integer_separation_alone_is_exact(fractional):
    """Components at integer points suffice for correctness; max-flow only speeds up."""
    for net in (small_network(5, 25), tour_network(small_network(6, 20))):
        want = get_solver("milp-cpsat").solve(net).objective
        res = get_solver("milp-bc", fractional_cuts=fractional).solve(net)
        assert res.status is Status.OPTIMAL and res.objective == pytest.approx(want, rel=1e-9)


def test_warm_start_is_kept():
    net, _ = _instance("eil51-gen2")
    ref = oplib_reference("eil51-gen2").route
    res = get_solver("milp-bc", heuristic=False).solve(net, warm_start=list(ref), time_limit=0.5)
    assert res.solution is not None
    assert res.objective >= check_tour(net, ref).score


def _separator(n, edges, tour, s=0, d=None):
    """The subtour separation on a bare graph of ``n`` nodes (no SCIP model needed)."""
    import numpy as np

    from armpa_opt.mission.solvers.branchcut import BranchCutConfig, _Model, _SubtourCuts

    d = s if tour else d
    eu = np.array([a for a, _ in edges])
    ev = np.array([b for _, b in edges])
    m = _Model(s, d, tour, np.arange(n), eu, ev, np.ones(len(edges)), np.zeros(len(edges)),
               [None] * len(edges), {v: None for v in range(n)})
    return _SubtourCuts(m, BranchCutConfig(max_cuts=10**6))


def _cut_value(edges, xv, side, tour, s, d):
    val = sum(x for (a, b), x in zip(edges, xv, strict=True) if side[a] != side[b])
    return val + (1.0 if not tour and side[s] != side[d] else 0.0)  # the virtual edge D-S


def test_fractional_separation_misses_no_violated_cut():
    """A node hanging by a weak edge off a well-connected one is found (it was skipped).

    S = 0 holds 1 and 2 by edges of 1; 3 hangs off 2 by 0.3 and off 1 by 0.3, so
    x(delta({3})) = 0.6 < 2 y_3 = 1.2 (the min cut of 2 from S is 2 = 2 y_2: not violated).
    """
    import numpy as np

    edges = [(0, 1), (0, 2), (1, 2), (2, 3), (1, 3)]
    xv = np.array([1.0, 1.0, 0.7, 0.3, 0.3])
    yv = {0: 1.0, 1: 1.0, 2: 1.0, 3: 0.6}
    cuts = _separator(4, edges, tour=True).violated(xv, yv, fractional=True)
    assert any(side[3] and v == 3 for side, v in cuts)
    for side, v in cuts:
        assert _cut_value(edges, xv, side, True, 0, 0) < 2 * yv[v] - 1e-4


@pytest.mark.parametrize("seed", range(25))
def test_fractional_separation_is_exact_against_networkx_min_cuts(seed):
    """No cut returned means every node meets x(delta(W)) >= 2 y_v (networkx's min cuts)."""
    import networkx as nx
    import numpy as np

    rng = np.random.default_rng(seed)
    n = int(rng.integers(5, 12))
    tour = bool(rng.integers(2))
    s, d = 0, (0 if tour else n - 1)
    edges = [(a, b) for a in range(n) for b in range(a + 1, n) if rng.random() < 0.5]
    xv = np.round(rng.random(len(edges)) * rng.integers(0, 2, len(edges)), 2)
    yv = {v: float(np.round(rng.random(), 2)) for v in range(n)}
    yv[s] = yv[d] = 1.0
    cuts = _separator(n, edges, tour, s, d).violated(xv, yv, fractional=True)
    for side, v in cuts:  # every cut returned is violated, and S is outside it
        assert not side[s] and side[v]
        assert _cut_value(edges, xv, side, tour, s, d) < 2 * yv[v] - 1e-4
    if cuts:
        return
    g = nx.Graph()
    g.add_nodes_from(range(n))
    for (a, b), x in zip(edges, xv, strict=True):
        if x > 1e-6:
            g.add_edge(a, b, capacity=g.edges[a, b]["capacity"] + x if g.has_edge(a, b) else x)
    if not tour:
        cap = g.edges[d, s]["capacity"] + 1.0 if g.has_edge(d, s) else 1.0
        g.add_edge(d, s, capacity=cap)
    for v in range(n):
        if v != s and yv[v] > 1e-6:
            value = nx.minimum_cut_value(g, s, v) if nx.has_path(g, s, v) else 0.0
            assert value >= 2 * yv[v] - 1e-3, (v, value, yv[v])


@pytest.mark.parametrize("where,exc", [("separation", RuntimeError),
                                       ("heuristic", KeyboardInterrupt)])
def test_an_exception_in_a_scip_callback_ends_the_solve_and_is_raised(monkeypatch, where, exc):
    """PySCIPOpt prints and drops an exception raised in a plugin callback: a bug in the
    separation went unseen, and a study runner's stop (SIGTERM raised as
    KeyboardInterrupt inside the tour heuristic) was ignored until the time limit."""
    import armpa_opt.mission.localsearch as ls
    from armpa_opt.mission.solvers import branchcut

    calls = []
    if where == "separation":
        real = branchcut._SubtourCuts.violated

        def failing(self, xv, yv, fractional):
            calls.append(1)
            if len(calls) == 3:
                raise exc("boom")
            return real(self, xv, yv, fractional)

        monkeypatch.setattr(branchcut._SubtourCuts, "violated", failing)
    else:
        def failing(*args, **kwargs):
            calls.append(1)
            raise exc("stop")

        monkeypatch.setattr(ls, "improve", failing)
    net, _ = _instance("kroA100-gen3")
    with pytest.raises(exc):
        get_solver("milp-bc", memetic=None).solve(net, time_limit=60)
    assert len(calls) == (3 if where == "separation" else 1)  # no callback ran after it
