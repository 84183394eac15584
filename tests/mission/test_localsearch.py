"""Route local search: moves keep routes valid and within budget, weight first."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armpa_opt.core.errors import ConfigError
from armpa_opt.mission import (
    OperationNetwork,
    Task,
    check_route,
    check_structure,
    decode,
    route_metrics,
)
from armpa_opt.mission.localsearch import LocalSearchConfig, improve
from armpa_opt.mission.solvers import get_solver

from .conftest import small_network

NETS = [small_network(s, k, frac=f) for s, k, f in ((1, 12, 0.3), (2, 25, 0.2), (3, 40, 0.15))]


def line_network(budget: float) -> OperationNetwork:
    """0 = S, 4 = D on a line 0-1-2-4, with a detour 1-3-2 carrying a task."""
    pos = [[0, 0, 0], [10, 0, 0], [20, 0, 0], [15, 5, 0], [30, 0, 0]]
    edges = [(0, 1), (1, 2), (2, 4), (1, 3), (3, 2)]
    tasks = [None, None, None, Task(8.0, 10.0, 0.0), None]
    return OperationNetwork(
        pos, edges, start=0, end=4, budget=budget, speed=1.0, tasks=tasks, neutral_weight=1.0
    )


def test_adds_a_detour_that_fits():
    net = line_network(budget=40.0)
    res = improve(net, [0, 1, 2, 4])
    assert res.route == (0, 1, 3, 2, 4)
    assert res.weight == pytest.approx(route_metrics(net, res.route)["weight"])
    assert res.weight > route_metrics(net, [0, 1, 2, 4])["weight"]


def test_keeps_the_budget():
    net = line_network(budget=31.0)  # the detour (+~4.1 s) does not fit
    assert improve(net, [0, 1, 2, 4]).route == (0, 1, 2, 4)


def test_over_budget_route_is_repaired():
    net = line_network(budget=31.0)
    res = improve(net, [0, 1, 3, 2, 4])
    assert res.route == (0, 1, 2, 4) and res.time <= net.budget


def test_two_opt_shortens_at_equal_weight():
    # square 0-1-2-3 with S = 0, D = 4 reached from 1 or 3; crossing diagonals 0-2, 1-3
    pos = [[0, 0, 0], [10, 0, 0], [10, 10, 0], [0, 10, 0], [20, 0, 0]]
    edges = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3), (1, 4), (3, 4)]
    net = OperationNetwork(pos, edges, start=0, end=4, budget=100.0, speed=1.0)
    res = improve(net, [0, 2, 1, 3, 4], LocalSearchConfig(max_insert=0, max_release=0))
    assert res.weight == pytest.approx(4.0)  # four neutral edges either way
    assert res.time < route_metrics(net, [0, 2, 1, 3, 4])["route_time"]
    assert check_route(net, res.route) == []


@st.composite
def random_networks(draw):
    """Seeded networks of 6-40 nodes whose budget binds more or less."""
    k = draw(st.integers(6, 40))
    return small_network(draw(st.integers(0, 10_000)), k, frac=draw(st.sampled_from([0.1, 0.3])))


@settings(max_examples=40, deadline=None)
@given(data=st.data())
def test_any_route_stays_valid_and_never_gets_worse(data):
    net = data.draw(st.one_of(st.sampled_from(NETS), random_networks()))
    seed = data.draw(st.integers(0, 10_000))
    keys = np.random.default_rng(seed).uniform(-100, 100, net.n_nodes)
    start = decode(net, keys)
    before = route_metrics(net, start)
    res = improve(net, start)
    after = route_metrics(net, res.route)
    assert check_structure(net, res.route) == []
    if not before["feasible"]:  # over budget: only moves that save time
        assert after["route_time"] <= before["route_time"] - 1e-9 or res.moves == 0
    else:
        assert after["feasible"]
        assert after["weight"] >= before["weight"] - 1e-9
        if after["weight"] <= before["weight"] + 1e-9:
            assert after["route_time"] <= before["route_time"] + 1e-9
    assert res.weight == pytest.approx(after["weight"])
    assert res.time == pytest.approx(after["route_time"])


@pytest.mark.parametrize("i", range(len(NETS)))
def test_cannot_beat_the_optimum(i):
    net = NETS[i]
    opt = get_solver("milp-cpsat").solve(net)
    res = improve(net, opt.solution)
    assert res.weight == pytest.approx(opt.objective, rel=1e-9)


def test_bad_settings_name_the_field():
    with pytest.raises(ConfigError, match="max_insert"):
        LocalSearchConfig(max_insert=3)
    with pytest.raises(ConfigError, match="max_release"):
        LocalSearchConfig(max_release=-1)


@st.composite
def random_tours(draw):
    """Depot tours: the seeded networks closed at their start, or complete scored graphs."""
    from .conftest import scored_tour, tour_network

    if draw(st.booleans()):
        return tour_network(small_network(draw(st.integers(0, 10_000)), draw(st.integers(6, 30))),
                            frac=draw(st.sampled_from([0.1, 0.3])))
    return scored_tour(draw(st.integers(0, 10_000)), draw(st.integers(5, 40)))


@settings(max_examples=40, deadline=None)
@given(data=st.data())
def test_tours_stay_valid_through_moves_and_kicks(data):
    """Local search and the iterated-search kick keep a tour a tour (the depot's score once)."""
    from armpa_opt.mission.localsearch import perturb

    net = data.draw(random_tours())
    seed = data.draw(st.integers(0, 10_000))
    rng = np.random.default_rng(seed)
    start = decode(net, rng.uniform(-100, 100, net.n_nodes))
    before = route_metrics(net, start)
    res = improve(net, start)
    after = route_metrics(net, res.route)
    assert check_structure(net, res.route) == []
    assert res.weight == pytest.approx(after["weight"])
    if before["feasible"]:
        assert after["feasible"] and after["weight"] >= before["weight"] - 1e-9
    kicked = perturb(net, res.route, rng)
    assert check_structure(net, kicked) == []
    again = improve(net, kicked)
    assert check_structure(net, again.route) == []
    if not route_metrics(net, kicked)["feasible"]:  # a double bridge may overrun
        assert again.time <= route_metrics(net, kicked)["route_time"] + 1e-9


def test_kick_leaves_paths_simple_on_sparse_networks():
    from armpa_opt.mission.localsearch import perturb

    net = NETS[2]
    route = get_solver("milp-cpsat").solve(net).solution
    rng = np.random.default_rng(0)
    kicks = {perturb(net, route, rng) for _ in range(30)}
    assert len(kicks) > 5  # the kicks differ
    for r in kicks:
        assert check_structure(net, r) == []


@settings(max_examples=40, deadline=None)
@given(data=st.data())
@pytest.mark.parametrize("kind", ["random", "ratio"])
def test_insertion_starts_give_valid_routes_within_the_budget(kind, data):
    """Random- and ratio-insertion starts: simple paths / valid tours within T_nabla, seeded."""
    from armpa_opt.mission.localsearch import random_insertion, ratio_insertion

    start = {"random": random_insertion, "ratio": ratio_insertion}[kind]
    if data.draw(st.booleans()):
        net = data.draw(random_tours())
    else:
        net = small_network(data.draw(st.integers(0, 10_000)), data.draw(st.integers(6, 30)))
    seed = data.draw(st.integers(0, 10_000))
    routes = [start(net, np.random.default_rng(seed + i)) for i in range(6)]
    assert start(net, np.random.default_rng(seed)) == routes[0]  # seeded
    for r in routes:
        m = route_metrics(net, r)
        assert check_structure(net, r) == []
        if net.is_tour or m["route_time"] <= net.budget:  # a path may not fit at all
            assert m["feasible"], r


def test_random_insertion_starts_differ_on_a_complete_graph():
    from armpa_opt.mission.localsearch import random_insertion

    from .conftest import scored_tour

    net = scored_tour(7, 40)
    routes = {random_insertion(net, np.random.default_rng(s)) for s in range(10)}
    assert len(routes) == 10
    assert all(len(r) >= 4 and route_metrics(net, r)["feasible"] for r in routes)


@pytest.mark.parametrize("max_cut", [1, 3, 6])
def test_kick_cuts_out_at_most_max_cut_nodes(max_cut):
    """A kick on a long OPLib tour removes at most ``max_cut`` nodes (the bridge moves none)."""
    from armpa_opt.mission.localsearch import perturb, random_insertion
    from armpa_opt.mission.tsplib import load_oplib, oplib_path

    net = load_oplib(oplib_path("kroA100-gen2"))
    rng = np.random.default_rng(max_cut)
    route = improve(net, random_insertion(net, rng)).route
    assert len(route) > 5 * max_cut  # a fifth of the tour is more than the cap
    cuts = []
    for _ in range(40):
        kicked = perturb(net, route, rng, strength=0.2, max_cut=max_cut)
        assert check_structure(net, kicked) == []
        cuts.append(len(set(route) - set(kicked)))
    assert max(cuts) <= max_cut and max(cuts) >= 1
    uncapped = [len(set(route) - set(perturb(net, route, rng, strength=0.2))) for _ in range(40)]
    assert max(uncapped) > max_cut  # without the cap, longer cuts happen


def test_ratio_insertion_prices_by_score_over_added_time():
    """With one candidate the rule is deterministic: best ratio first, then greedy to the end."""
    from armpa_opt.mission.localsearch import ratio_insertion, route_value

    from .conftest import scored_tour

    net = scored_tour(3, 30)
    a = ratio_insertion(net, np.random.default_rng(0), candidates=1)
    assert a == ratio_insertion(net, np.random.default_rng(99), candidates=1)
    T, sc = np.asarray(net.time_matrix), np.asarray(net.scores)
    d = net.start
    first = max((x for x in range(net.n_nodes) if x != d and T[d, x] + T[x, d] <= net.budget),
                key=lambda x: sc[x] / (T[d, x] + T[x, d]))
    assert first in a
    w, t = route_value(net, a)
    assert t <= net.budget and w > 0
    # nothing more fits at its cheapest place: the greedy stopped because it had to
    r = list(a)
    on = set(r)
    for x in set(range(net.n_nodes)) - on:
        extra = min(T[u, x] + T[x, v] - T[u, v] for u, v in zip(r, r[1:], strict=False))
        assert t + extra > net.budget


def test_ratio_starts_reach_clustered_optima_random_starts_miss():
    """OPLib pr264-gen1 (clustered, unit scores): polished random-insertion starts stay
    near 56 % of EA4OP's score, polished ratio-insertion starts reach it."""
    from armpa_opt.mission.localsearch import random_insertion, ratio_insertion, route_value
    from armpa_opt.mission.tsplib import load_oplib, oplib_path, oplib_reference

    net = load_oplib(oplib_path("pr264-gen1"))
    ref, _ = route_value(net, oplib_reference("pr264-gen1").route)
    cfg = LocalSearchConfig(max_insert=1, path_insert=False)  # the memetic's on dense graphs
    rng = np.random.default_rng(2024)
    rand = [improve(net, random_insertion(net, rng), cfg).weight / ref for _ in range(3)]
    ratio = [improve(net, ratio_insertion(net, rng), cfg).weight / ref for _ in range(3)]
    assert max(rand) < 0.8 and min(ratio) > 0.97



@settings(max_examples=40, deadline=None)
@given(data=st.data())
def test_recombined_children_are_valid_routes_within_the_budget(data):
    """A child of two feasible routes (paths or tours, sparse or complete) is a valid
    route within T_nabla, the same for the same seed, or None when it cannot be."""
    from armpa_opt.mission.localsearch import random_insertion, recombine

    if data.draw(st.booleans()):
        net = data.draw(random_tours())
    else:
        net = small_network(data.draw(st.integers(0, 10_000)), data.draw(st.integers(6, 30)))
    seed = data.draw(st.integers(0, 10_000))
    a, b = (improve(net, random_insertion(net, np.random.default_rng(seed + i))).route
            for i in (0, 1))
    for x, y in ((a, b), (b, a)):
        if not (route_metrics(net, x)["feasible"] and route_metrics(net, y)["feasible"]):
            continue
        child = recombine(net, x, y, np.random.default_rng(seed))
        assert child == recombine(net, x, y, np.random.default_rng(seed))
        if child is not None:
            assert check_structure(net, child) == []
            assert route_metrics(net, child)["feasible"], child
    assert recombine(net, a, a, np.random.default_rng(seed)) is None  # nothing to add


def test_recombination_keeps_both_parents_when_they_fit_and_cuts_by_ratio_otherwise():
    """Two halves of a complete scored graph as tours: with budget for all, the child
    visits every node of both; with a budget that binds, it is cut to the budget."""
    from armpa_opt.mission.localsearch import recombine

    from .conftest import scored_tour

    net = scored_tour(5, 12)
    order = list(range(1, net.n_nodes))
    left, right = order[: len(order) // 2], order[len(order) // 2:]
    a, b = (0, *left, 0), (0, *right, 0)
    roomy = net.replace(budget=1e9)
    child = recombine(roomy, a, b, np.random.default_rng(0))
    assert set(child) == set(range(net.n_nodes)) and check_structure(roomy, child) == []
    full = route_metrics(roomy, child)["route_time"]
    tight = net.replace(budget=0.6 * full)
    cut = recombine(tight, a, b, np.random.default_rng(0))
    assert cut is not None and check_structure(tight, cut) == []
    assert route_metrics(tight, cut)["feasible"]
    assert 3 < len(cut) < len(child)


@settings(max_examples=40, deadline=None)
@given(data=st.data())
def test_kicks_give_valid_routes_and_barred_nodes_stay_out(data):
    """scatter takes out 1..max_cut inner nodes where their neighbours are joined (a
    valid route over existing edges, a subset of the start); refilled with those nodes
    forbidden, no move brings one back; overfill gives a valid route within T_nabla or
    None; both the same for the same seed (paths and tours, sparse and complete)."""
    from armpa_opt.mission.localsearch import overfill, random_insertion, scatter

    if data.draw(st.booleans()):
        net = data.draw(random_tours())
    else:
        net = small_network(data.draw(st.integers(0, 10_000)), data.draw(st.integers(6, 30)))
    seed = data.draw(st.integers(0, 10_000))
    cut = data.draw(st.integers(1, 8))
    r = improve(net, random_insertion(net, np.random.default_rng(seed))).route
    kicked, removed = scatter(net, r, np.random.default_rng(seed), cut)
    assert (kicked, removed) == scatter(net, r, np.random.default_rng(seed), cut)
    assert len(removed) <= cut and not set(removed) & set(kicked)
    assert set(kicked) | set(removed) == set(r) and kicked[0] == r[0] and kicked[-1] == r[-1]
    assert check_structure(net, kicked) == []
    refilled = improve(net, kicked, forbid=removed)
    assert not set(removed) & set(refilled.route)
    assert check_structure(net, refilled.route) == []
    assert refilled.time <= net.budget * (1 + 1e-12)
    child = overfill(net, r, np.random.default_rng(seed), cut)
    assert child == overfill(net, r, np.random.default_rng(seed), cut)
    if child is not None:
        assert check_structure(net, child) == [] and route_metrics(net, child)["feasible"]


def test_kick_settings_are_checked():
    from armpa_opt.mission.localsearch import overfill, random_insertion, scatter

    net = NETS[1]
    rng = np.random.default_rng(0)
    r = improve(net, random_insertion(net, rng)).route
    for bad in (0, -1, 2.5, True):
        with pytest.raises(ConfigError, match="max_cut"):
            scatter(net, r, rng, bad)
        with pytest.raises(ConfigError, match="max_add"):
            overfill(net, r, rng, bad)
    with pytest.raises(ConfigError, match="forbid"):
        improve(net, r, forbid=[net.n_nodes])


def test_overfill_trades_a_route_for_a_cluster_no_single_insertion_pays_for():
    """berlin52-gen1 (unit scores): a 36-node tour that is TSP-optimal for its nodes
    (3 688 of 3 771) and that no move of the local search improves; the optimum
    (37, proven by milp-bc) visits another set. Walks of 300 kicks from it reach 37
    at every seed with the default kicks and at none with the double bridge and
    segment cut alone."""
    from armpa_opt.mission.problem import MissionProblem
    from armpa_opt.mission.solvers.memetic import MemeticConfig, _Improver
    from armpa_opt.mission.tsplib import load_oplib, oplib_path

    net = load_oplib(oplib_path("berlin52-gen1"))
    problem = MissionProblem(net, objective="orienteering")
    r0 = (0, 21, 31, 44, 18, 9, 8, 7, 40, 2, 17, 30, 20, 29, 22, 19, 49, 28, 15, 43, 45, 24, 3,
          5, 14, 4, 23, 47, 37, 36, 39, 38, 33, 34, 35, 48, 0)
    assert improve(net, r0, LocalSearchConfig(max_insert=1, path_insert=False)).route == r0

    def walk(cfg, seed):
        imp = _Improver(problem, cfg)
        return route_metrics(net, imp.iterate(r0, np.random.default_rng(seed), None, 300))

    for seed in range(4):
        assert walk(MemeticConfig(), seed)["weight"] == 37
        assert walk(MemeticConfig(ils_overfill=0.0, ils_scatter=0.0), seed)["weight"] == 36
