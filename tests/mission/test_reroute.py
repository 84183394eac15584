"""Re-routing by bidirectional labelling: valid paths, exact when uncapped, never worse."""

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from armpa_opt.core.errors import ConfigError
from armpa_opt.mission import check_route, check_structure, decode, route_metrics
from armpa_opt.mission.reroute import (
    RerouteConfig,
    best_path,
    reoptimise_windows,
    replan_around,
    swap_detours,
)
from armpa_opt.mission.solvers import get_solver

from .conftest import small_network

UNCAPPED = RerouteConfig(buckets=1, per_bucket=10**4, max_labels=10**8)


@pytest.mark.parametrize(("seed", "k", "frac"), [(1, 10, 0.3), (2, 12, 0.2), (5, 16, 0.25)])
def test_uncapped_labelling_is_exact(seed, k, frac):
    net = small_network(seed, k, frac=frac)
    opt = get_solver("milp-cpsat").solve(net)
    res = best_path(net, net.start, net.end, net.budget, config=UNCAPPED)
    assert res.exact
    assert check_route(net, res.path) == []
    assert res.weight == pytest.approx(opt.objective, rel=1e-9)
    assert route_metrics(net, res.path)["weight"] == pytest.approx(res.weight)


def test_nothing_beats_the_optimum():
    net = small_network(2, 12, frac=0.2)
    opt = get_solver("milp-cpsat").solve(net)
    res = best_path(net, net.start, net.end, net.budget, incumbent=opt.objective + 1e-6)
    assert res.path is None and res.weight == pytest.approx(opt.objective + 1e-6)


@st.composite
def networks(draw):
    seed = draw(st.integers(0, 10_000))
    k = draw(st.integers(6, 30))
    frac = draw(st.sampled_from([0.1, 0.2, 0.35]))
    return small_network(seed, k, frac=frac)


@settings(max_examples=30, deadline=None)
@given(net=networks(), data=st.data())
def test_paths_are_simple_within_budget_and_avoid_forbidden_nodes(net, data):
    nodes = [n for n in range(net.n_nodes) if n not in (net.start, net.end)]
    forbidden = data.draw(st.lists(st.sampled_from(nodes), max_size=3, unique=True))
    cfg = RerouteConfig(buckets=data.draw(st.integers(1, 16)), per_bucket=2)
    res = best_path(net, net.start, net.end, net.budget, forbidden=forbidden, config=cfg)
    assume(res.path is not None)
    assert check_structure(net, res.path) == []
    m = route_metrics(net, res.path)
    assert m["feasible"] and m["weight"] == pytest.approx(res.weight)
    assert not set(forbidden) & set(res.path)


def _feasible_start(net, seed):
    """A decoded random route of ``net`` and its metrics (the example is skipped if it
    overruns the budget)."""
    keys = np.random.default_rng(seed).uniform(-100, 100, net.n_nodes)
    start = tuple(decode(net, keys))
    before = route_metrics(net, start)
    assume(before["feasible"])
    return start, before


@settings(max_examples=30, deadline=None)
@given(net=networks(), seed=st.integers(0, 10_000))
def test_windows_keep_routes_valid_and_never_worse(net, seed):
    start, before = _feasible_start(net, seed)
    route, n = reoptimise_windows(net, start, config=RerouteConfig(buckets=8, per_bucket=2))
    after = route_metrics(net, route)
    assert check_route(net, route) == []
    assert after["weight"] >= before["weight"] - 1e-9
    if n == 0:
        assert route == start
    else:
        assert after["weight"] > before["weight"]


@settings(max_examples=30, deadline=None)
@given(net=networks(), seed=st.integers(0, 10_000))
def test_detour_swaps_keep_routes_valid_and_never_worse(net, seed):
    start, before = _feasible_start(net, seed)
    route, changed = swap_detours(net, start, drops=4, max_drop=3)
    after = route_metrics(net, route)
    assert check_route(net, route) == []
    assert changed == (route != start)
    assert after["weight"] > before["weight"] if changed else route == start


def test_a_detour_swap_makes_the_coupled_change_the_search_missed():
    """``fresh`` k38-bT=14400: without the swap every seed of de-ls stops at 6.58 % below
    the CP-SAT optimum; the optimum gives up the 29-30 detour for an 8-node chain."""
    from armpa_opt.mission.corpus import corpus_path, load_corpus

    inst = next(i for i in load_corpus(corpus_path("fresh")) if i.name == "k38-bT=14400")
    net = inst.network()
    stuck = get_solver("de-ls", swap_drops=0, anchor_tries=0).solve(net, seed=1)
    assert stuck.objective < inst.optimum * 0.95
    route, changed = swap_detours(net, tuple(stuck.solution))
    assert changed and check_route(net, route) == []
    assert route_metrics(net, route)["weight"] == pytest.approx(inst.optimum, rel=1e-9)
    full = get_solver("de-ls").solve(net, seed=1)
    assert full.objective == pytest.approx(inst.optimum, rel=1e-9)
    assert full.extra["ls_swaps"] >= 1


def test_a_detour_swap_frees_time_by_re_routing_a_window():
    """``unseen`` k26-bT=14400: every seed of de-ls stopped 2.28 % below the CP-SAT
    optimum, which re-routes 8-25-3-18-10-13-4 onto the faster 8-18-9-4 and spends the
    time on 20-7-21-2-15 in place of 20-24-15 (a stretch of two edges, not one)."""
    from armpa_opt.mission.corpus import corpus_path, load_corpus

    inst = next(i for i in load_corpus(corpus_path("unseen")) if i.name == "k26-bT=14400")
    net = inst.network()
    stuck = get_solver("de-ls", swap_drops=0, anchor_tries=0).solve(net, seed=1)
    assert stuck.objective < inst.optimum * 0.98
    one_edge, changed = swap_detours(net, tuple(stuck.solution), spend=1)
    assert not changed and one_edge == tuple(stuck.solution)
    route, changed = swap_detours(net, tuple(stuck.solution), spend=2)
    assert changed and check_route(net, route) == []
    assert route_metrics(net, route)["weight"] == pytest.approx(inst.optimum, rel=1e-9)
    assert route_metrics(net, route)["route_time"] <= net.budget


@settings(max_examples=30, deadline=None)
@given(net=networks(), seed=st.integers(0, 10_000), tries=st.integers(0, 30))
def test_replans_around_a_stretch_keep_routes_valid_and_never_worse(net, seed, tries):
    start, before = _feasible_start(net, seed)
    route, draws = replan_around(net, start, np.random.default_rng(seed), tries=tries,
                                 config=RerouteConfig(buckets=8, per_bucket=2))
    after = route_metrics(net, route)
    assert check_route(net, route) == []
    n = len(start)
    assert draws == min(tries, (n - 3) * (n - 2) // 2) if route == start else 1 <= draws <= tries
    if route != start:
        assert after["weight"] > before["weight"]


def test_replans_around_a_stretch_on_a_depot_tour():
    from armpa_opt.mission.tsplib import check_tour, load_oplib, oplib_path

    net = load_oplib(oplib_path("eil51-gen2"))
    start = get_solver("de-ls", iterations=5, pop_size=10, ils_iterations=0, ils_starts=0,
                       ils_ratio_starts=0, ils_start_iterations=0, recombine=0,
                       ils_long_starts=0).solve(net, seed=0)
    tour = tuple(start.solution)
    route, _ = replan_around(net, tour, np.random.default_rng(1), tries=20)
    assert route[0] == route[-1] == net.start
    assert check_route(net, route) == []
    assert check_tour(net, route).score >= check_tour(net, tour).score


def test_a_replan_around_a_reversed_stretch_reaches_the_optimum():
    """``unseen`` k50 at half of T_full: de-ls (seeds 101 and 103 of my own) stops at
    1 495.23, 1.25 % below the CP-SAT optimum 1 514.19, which runs ten of the route's
    middle nodes in the opposite direction with a new way in and out (15-17-14-6 in,
    44-7-9-43-2 out, for 15-18-44 and 6-36-2): no move keeping that stretch's
    direction gets there; a re-plan around the reversed stretch does."""
    from armpa_opt.mission.corpus import corpus_path, load_corpus

    inst = next(i for i in load_corpus(corpus_path("unseen")) if i.name == "k50-b50%")
    net = inst.network()
    stuck = (15, 18, 44, 41, 10, 22, 12, 1, 39, 46, 42, 23, 4, 24, 30, 37, 35, 11, 0, 17,
             14, 6, 36, 2, 21)
    assert check_route(net, stuck) == []
    assert route_metrics(net, stuck)["weight"] == pytest.approx(1495.232, abs=1e-3)
    assert inst.optimum == pytest.approx(1514.194, abs=1e-3)
    # the labelling alone, from S to D, does not find it under its cap
    assert best_path(net, net.start, net.end, net.budget,
                     incumbent=route_metrics(net, stuck)["weight"] + 1e-9).path is None
    hits = 0
    for seed in range(20):  # re-planned again from each heavier route, as de-ls does
        rng, route = np.random.default_rng(seed), stuck
        while (found := replan_around(net, route, rng, tries=100)[0]) != route:
            assert check_route(net, found) == []
            assert route_metrics(net, found)["weight"] > route_metrics(net, route)["weight"]
            route = found
        assert route != stuck  # every seed finds a heavier route
        hits += route_metrics(net, route)["weight"] == pytest.approx(inst.optimum, rel=1e-9)
    assert hits >= 15  # 17 of these 20 seeds
    i, j = stuck.index(44), stuck.index(0)  # the optimum holds that stretch reversed
    full = get_solver("de-ls").solve(net, seed=101)
    assert full.objective == pytest.approx(inst.optimum, rel=1e-9)
    assert tuple(stuck[i:j + 1][::-1]) == tuple(
        full.solution[full.solution.index(0):full.solution.index(44) + 1])
    assert full.extra["ls_anchored"] >= 1


@settings(max_examples=30, deadline=None)
@given(net=networks(), seed=st.integers(0, 10_000), spend=st.integers(1, 3))
def test_give_ups_are_shorter_valid_routes(net, seed, spend):
    from armpa_opt.mission.reroute import _give_ups

    start, before = _feasible_start(net, seed)
    for ratio, _, short, lost, t1 in _give_ups(net, start, 3):
        after = route_metrics(net, short)
        assert check_route(net, short) == []
        assert short[0] == start[0] and short[-1] == start[-1]
        assert after["route_time"] == pytest.approx(t1, rel=1e-12)
        assert t1 < before["route_time"]
        assert lost == pytest.approx(before["weight"] - after["weight"], abs=1e-9)
        assert ratio >= 0
    route, changed = swap_detours(net, start, drops=3, max_drop=3, spend=spend)
    assert check_route(net, route) == []
    assert route_metrics(net, route)["weight"] > before["weight"] if changed else route == start


def test_bad_settings_name_the_field():
    with pytest.raises(ConfigError, match="buckets"):
        RerouteConfig(buckets=0)
    with pytest.raises(ConfigError, match="per_bucket"):
        RerouteConfig(per_bucket=1.5)
