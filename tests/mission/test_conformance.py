"""Every registered mission solver against brute-force optima on tiny networks."""

import math

import numpy as np
import pytest

from armpa_opt.core.errors import ConfigError, InputError
from armpa_opt.core.registry import UnknownNameError
from armpa_opt.core.result import SolveResult, Status
from armpa_opt.mission import MissionProblem, check_structure
from armpa_opt.mission.solvers import REGISTRY, get_solver

from .conftest import scored_tour, small_network, tour_network, toy_network

ALL = list(REGISTRY)
EXACT = REGISTRY.names(lambda c: c.exact)
HEURISTIC = REGISTRY.names(lambda c: not c.exact)
STOCHASTIC = REGISTRY.names(lambda c: c.stochastic)
FAST = {"iterations": 30}  # fewer generations keep the conformance runs short

PATHS = [toy_network(40.0)] + [
    small_network(s, k) for s, k in ((1, 8), (2, 10), (3, 11), (4, 12))
]
# depot tours (SPEC 6.4): the same networks closed at their start, and a complete
# scored graph with explicit (TSPLIB-rounded) edge times as OPLib instances have
TOURS = [tour_network(small_network(s, k)) for s, k in ((1, 8), (3, 11), (4, 12))] + [
    scored_tour(7, 8)
]
INSTANCES = PATHS + TOURS
_OPT: dict = {}


def solver(name: str):
    cls = REGISTRY.get(name)
    # every stochastic solver accepts ``iterations`` (engine field or its own)
    return cls(**FAST) if cls.stochastic else cls()


def optimum(i: int, objective: str) -> SolveResult:
    key = (i, objective)
    if key not in _OPT:
        _OPT[key] = get_solver("brute-force").solve(MissionProblem(INSTANCES[i], objective))
    return _OPT[key]


def test_unknown_solver_lists_names():
    with pytest.raises(UnknownNameError, match="registered: bbo, bbo-ls, brute-force"):
        REGISTRY.get("simplex")


@pytest.mark.parametrize("i", range(len(INSTANCES)))
@pytest.mark.parametrize("name", EXACT)
def test_exact_solvers_hit_the_optimum(name, i):
    best = optimum(i, "orienteering")
    res = solver(name).solve(MissionProblem(INSTANCES[i]), seed=0)
    assert res.status is Status.OPTIMAL
    assert res.objective == pytest.approx(best.objective, rel=1e-9)
    assert check_structure(INSTANCES[i], res.solution) == []
    assert res.metrics["feasible"]
    if math.isfinite(res.bound):
        assert res.bound >= res.objective - 1e-6
        assert res.gap <= 1e-4


@pytest.mark.parametrize("i", range(len(INSTANCES)))
@pytest.mark.parametrize("name", HEURISTIC)
def test_heuristics_return_valid_routes(name, i):
    best = optimum(i, "orienteering")
    res = solver(name).solve(MissionProblem(INSTANCES[i]), seed=0)
    assert res.status in (Status.FEASIBLE, Status.OPTIMAL)
    assert check_structure(INSTANCES[i], res.solution) == []
    assert res.metrics["feasible"]
    assert res.objective <= best.objective + 1e-9  # nobody beats the proven optimum
    assert res.stats.wall_time > 0 and res.stats.cpu_time >= 0
    if name == "knapsack-bound":
        assert res.bound >= best.objective - 1e-9


@pytest.mark.parametrize("i", [0, 2, 4, len(PATHS) + 1])
@pytest.mark.parametrize("name", REGISTRY.names(lambda c: "book" in c.objectives))
def test_book_objective(name, i):
    best = optimum(i, "book")
    res = solver(name).solve(MissionProblem(INSTANCES[i], "book"), seed=0)
    assert res.sense == "min"
    assert check_structure(INSTANCES[i], res.solution) == []
    assert res.objective == pytest.approx(res.metrics["cost"])
    if res.metrics["feasible"]:
        assert res.objective >= best.objective - 1e-9


@pytest.mark.parametrize("name", ALL)
def test_budget_too_small_is_infeasible_not_an_error(name):
    net = INSTANCES[2]
    tight = net.replace(budget=0.5 * net.shortest_time())
    res = solver(name).solve(MissionProblem(tight), seed=0)
    assert res.status is Status.INFEASIBLE
    assert not res.status.has_solution


@pytest.mark.parametrize("name", ALL)
def test_tour_without_room_for_a_triangle_is_the_empty_tour(name):
    """No tour of two nodes fits: the depot alone, with its score, is the optimum."""
    net = TOURS[-1]
    d = net.start
    shortest = min(
        net.time_matrix[d, x] + net.time_matrix[x, y] + net.time_matrix[y, d]
        for x in range(net.n_nodes) for y in range(net.n_nodes) if len({d, x, y}) == 3
    )
    tight = net.replace(budget=0.99 * shortest)
    res = solver(name).solve(MissionProblem(tight), seed=0)
    assert res.solution == (d,)
    assert res.objective == pytest.approx(net.scores[d])
    assert res.status is (Status.OPTIMAL if REGISTRY.get(name).exact else res.status)
    assert res.status.has_solution


@pytest.mark.parametrize("name", ALL)
def test_tour_whose_budget_fits_no_edge_is_the_depot_alone(name):
    """Not one arc within T_nabla (the models have no arc variable): the depot, its score."""
    net = TOURS[-1]
    tight = net.replace(budget=0.5 * float(np.min(net.times)))
    res = solver(name).solve(MissionProblem(tight), seed=0)
    assert res.solution == (net.start,)
    assert res.objective == pytest.approx(net.scores[net.start])
    assert res.status.has_solution


@pytest.mark.parametrize("name", STOCHASTIC)
def test_same_seed_same_result_other_seed_other_run(name):
    net = small_network(7, 30, frac=0.2)
    s = solver(name)
    a, b, c = (s.solve(MissionProblem(net), seed=x) for x in (5, 5, 6))
    assert a.solution == b.solution and a.objective == b.objective
    assert a.stats.history == b.stats.history
    assert (a.stats.history, a.solution) != (c.stats.history, c.solution)


def test_bad_solver_setup():
    with pytest.raises(ConfigError, match="objective"):
        get_solver("milp-cpsat").solve(MissionProblem(INSTANCES[0], "book"))
    with pytest.raises(ConfigError, match="time_limit"):
        get_solver("de").solve(INSTANCES[0], time_limit=-1.0)
    with pytest.raises(InputError, match="at most 12"):
        get_solver("brute-force").solve(small_network(1, 20))
    with pytest.raises(ConfigError, match="pop_size"):
        get_solver("de", pop_size=1)
    with pytest.raises(ConfigError, match="objective"):
        MissionProblem(INSTANCES[0], "fastest")


def test_metaheuristic_overrides_reach_the_engine():
    s = get_solver("pso", pop_size=20, iterations=5, c1=1.0)
    assert s.config.engine.pop_size == 20 and s.config.engine.c1 == 1.0
    res = s.solve(INSTANCES[1], seed=1)
    assert res.stats.iterations == 5


def test_moo_returns_a_pareto_set():
    res = solver("nsga2").solve(MissionProblem(INSTANCES[4]), seed=0)
    pareto = res.extra["pareto"]
    assert pareto and any(p["route"] == res.solution for p in pareto)
    # the problem's own objective picks the point: largest W_R for orienteering ...
    best_w = max((p for p in pareto if p["feasible"]), key=lambda p: p["weight"])
    assert res.metrics["weight"] == pytest.approx(best_w["weight"])
    # ... and C_R (the book's choice) when asked
    by_cost = get_solver("nsga2", iterations=30, select="cost").solve(
        MissionProblem(INSTANCES[4]), seed=0)
    chosen = min((p for p in by_cost.extra["pareto"] if p["feasible"]), key=lambda p: p["cost"])
    assert by_cost.metrics["cost"] == pytest.approx(chosen["cost"])


def test_a_warm_start_seeds_the_search_and_a_bad_one_is_refused():
    net = small_network(2, 30)
    opt = get_solver("milp-cpsat").solve(net)
    problem = MissionProblem(net)
    res = get_solver("de", iterations=1).solve(problem, seed=0, warm_start=[opt.solution])
    assert res.objective == pytest.approx(opt.objective)
    warm = get_solver("milp-cpsat").solve(problem, warm_start=opt.solution)
    assert warm.objective == pytest.approx(opt.objective)
    # one channel, checked: a route that is not one of the network's is an error, not
    # silently dropped (node 99 does not exist)
    for name in ("de", "milp-cpsat", "nsga2"):
        with pytest.raises(InputError, match="warm_start"):
            get_solver(name).solve(problem, seed=0, warm_start=[opt.solution, (0, 99)])


def test_restricted_network_replans(water):
    net = small_network(5, 25)
    plan = get_solver("milp-cpsat").solve(net)
    route = plan.solution
    j = route[1]
    spent = net.time_matrix[route[0], j]
    sub = net.restrict(
        start=j, budget=net.budget - spent, removed_edges=[route[:2]], removed_nodes=[route[0]]
    )
    res = get_solver("milp-cpsat").solve(sub)
    assert res.solution[0] == j and route[0] not in res.solution
    # the rest of the old plan is still feasible, so the re-plan is at least as good
    assert res.objective >= plan.objective - net.weight_matrix[route[0], j] - 1e-6
