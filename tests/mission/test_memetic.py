"""Memetic variants and the anytime CP-SAT heuristic."""

import pytest

from armpa_opt.core.errors import ConfigError
from armpa_opt.core.result import Status
from armpa_opt.mission import (
    MissionProblem,
    builtin_optima,
    builtin_orienteering,
    check_route,
    load_orienteering,
)
from armpa_opt.mission.corpus import load_corpus
from armpa_opt.mission.solvers import get_solver

from .conftest import small_network

CORPUS = {c.name: c for c in load_corpus()}


def test_book_solvers_are_untouched_by_the_memetic_variants():
    plain = get_solver("de")
    assert not hasattr(plain.config, "local_search")
    memetic = get_solver("de-ls", ls_every=5, pop_size=20)
    assert memetic.config.ls_every == 5 and memetic.config.engine.pop_size == 20
    assert memetic.config.engine.cr == plain.config.engine.cr  # same book engine settings


def test_memetic_reports_its_local_search():
    net = small_network(4, 30, frac=0.2)
    res = get_solver("pso-ls", iterations=20, ls_individuals=3).solve(net, seed=0)
    assert res.extra["ls_rounds"] == 2  # every 10 generations
    assert res.extra["ls_reroutes"] == 1  # the whole-route re-plan, at the end here
    assert res.extra["ls_scans"] >= res.extra["ls_moves"]
    assert res.metrics["feasible"]
    default = get_solver("pso-ls").solve(net, seed=0)
    assert default.extra["ls_rounds"] == 0 and default.extra["ls_reroutes"] == 1
    assert check_route(net, default.solution) == []


def test_memetic_without_labelling_is_the_local_search_alone():
    net = small_network(4, 30, frac=0.2)
    res = get_solver("de-ls", reroute=None, ls_individuals=3).solve(net, seed=0)
    assert res.extra["ls_reroutes"] == 0 and res.extra["ls_windows"] == 0
    assert res.metrics["feasible"]


def test_memetic_is_deterministic():
    net = small_network(6, 25, frac=0.25)
    a, b = (get_solver("bbo-ls").solve(net, seed=3) for _ in range(2))
    assert a.solution == b.solution and a.extra == b.extra


@pytest.mark.parametrize("name", ["de-ls", "pso-ls", "bbo-ls"])
def test_memetic_beats_or_matches_the_plain_solver_on_a_corpus_instance(name):
    inst = CORPUS["k45-b50%"]  # the plain solvers miss the optimum by about 25 %
    net = inst.network()
    plain = get_solver(name.removesuffix("-ls")).solve(net, seed=1)
    memetic = get_solver(name).solve(net, seed=1)
    assert memetic.objective >= plain.objective - 1e-9
    assert memetic.objective >= 0.95 * inst.optimum


def test_memetic_is_orienteering_only():
    with pytest.raises(ConfigError, match="objective"):
        get_solver("bbo-ls").solve(MissionProblem(small_network(1, 10), "book"))


@pytest.mark.parametrize("field,value", [
    ("ls_every", 0), ("ils_starts", -1), ("ils_start_iterations", 2.5), ("ils_accept", 0.9),
    ("ils_strength", -0.1), ("ils_restart", 0), ("recombine", -1), ("recombine_elite", 1),
    ("swap_spend", 0), ("swap_spend", 1.5), ("ils_overfill", 1.5), ("ils_scatter", -0.1),
    ("ils_long_starts", -1), ("ils_long_starts", 1.5), ("anchor_tries", -1),
    ("anchor_tries", 2.5),
])
def test_bad_memetic_settings(field, value):
    with pytest.raises(ConfigError, match=field):
        get_solver("de-ls", **{field: value})


PERTURB_ONLY = {"ils_overfill": 0.0, "ils_scatter": 0.0}
"""The walks' kicks before the overfill and scatter kicks: double bridge and segment cut."""


def test_kick_shares_must_sum_to_at_most_one():
    with pytest.raises(ConfigError, match="ils_overfill \\+ ils_scatter must be at most 1"):
        get_solver("de-ls", ils_overfill=0.7, ils_scatter=0.4)
    get_solver("de-ls", ils_overfill=0.75, ils_scatter=0.25)  # all kicks of the two kinds


def test_random_starts_reach_another_basin():
    """One walk from the best route stays in its basin; random starts find others.

    OPLib att48-gen3: the iterated local search from the population's best alone
    ends at 947 (a far, sparse tour) for these seeds; with the random-insertion
    starts it reaches EA4OP's 1 049 (proven optimal by ``milp-bc``). (With the
    perturb kicks only: the overfill kicks reach it from the best route alone.)
    """
    from armpa_opt.mission.tsplib import load_oplib, oplib_path

    net = load_oplib(oplib_path("att48-gen3"))
    alone = [get_solver("de-ls", ils_starts=0, ils_ratio_starts=0, ils_long_starts=0,
                        **PERTURB_ONLY)
             .solve(net, seed=s).objective for s in (1, 2)]
    starts = [get_solver("de-ls", **PERTURB_ONLY).solve(net, seed=s) for s in (1, 2)]
    assert max(alone) < 1049 - 1e-9
    assert [r.objective for r in starts] == [1049.0, 1049.0]
    assert all(r.extra["ls_starts"] == 3 + 8 + 4 for r in starts)


def test_recombination_joins_what_the_walks_found_apart():
    """OPLib pr226-gen1 (unit scores, clustered): for this seed the short and long walks
    end 5 nodes below EA4OP's tour; children of their best routes reach its score
    (with the perturb kicks only: the overfill kicks reach it without children)."""
    from armpa_opt.mission.tsplib import check_tour, load_oplib, oplib_path, oplib_reference

    net = load_oplib(oplib_path("pr226-gen1"))
    ea4op = check_tour(net, oplib_reference("pr226-gen1").route).score
    without = get_solver("de-ls", recombine=0, ils_long_starts=0,
                         **PERTURB_ONLY).solve(net, seed=1)
    with_children = get_solver("de-ls", ils_long_starts=0, **PERTURB_ONLY).solve(net, seed=1)
    assert without.extra["ls_children"] == 0
    assert without.objective < ea4op - 1e-9
    assert with_children.extra["ls_children"] > 0
    assert with_children.objective >= ea4op - 1e-9
    assert check_route(net, with_children.solution) == []


def test_long_walks_from_random_starts_reach_a_basin_several_regions_away():
    """OPLib pr136-gen2, seed 3: every walk from the population's routes, the short
    random-start walks and their children end at 4 179 (97.0 % of EA4OP's 4 309; the
    better tours differ in several clusters at once); the long walks from three
    random-insertion routes reach 4 263. They only add candidates after the rest, so
    the route cannot get lighter for a seed, and each adds ``ils_iterations`` kicks."""
    from armpa_opt.mission.tsplib import load_oplib, oplib_path

    net = load_oplib(oplib_path("pr136-gen2"))
    without = get_solver("de-ls", ils_long_starts=0).solve(net, seed=3)
    with_walks = get_solver("de-ls").solve(net, seed=3)
    assert without.objective == 4179.0
    assert with_walks.objective == 4263.0
    assert with_walks.extra["ls_kicks"] == without.extra["ls_kicks"] + 3 * 300
    assert check_route(net, with_walks.solution) == []


def test_long_random_walks_are_for_dense_networks_only():
    """On a sparse edge-task network the extra long walks do not run: same run."""
    from armpa_opt.mission.solvers.memetic import DENSE_DEGREE

    net = CORPUS["k45-b50%"].network()
    assert 2 * net.n_edges / net.n_nodes <= DENSE_DEGREE
    runs = [get_solver("de-ls", ils_long_starts=k).solve(net, seed=4) for k in (0, 5)]
    assert runs[0].solution == runs[1].solution
    assert runs[0].extra["ls_kicks"] == runs[1].extra["ls_kicks"]


def test_replans_around_a_stretch_are_for_sparse_networks_only():
    """On a complete OPLib network the re-plans around a kept stretch do not run
    (the labelling would fight every node's edges): the same run with or without."""
    from armpa_opt.mission.tsplib import load_oplib, oplib_path

    net = load_oplib(oplib_path("att48-gen1"))
    fast = {"iterations": 10, "pop_size": 12, "ils_iterations": 20, "ils_starts": 1,
            "ils_ratio_starts": 0, "recombine": 4, "ils_long_starts": 0}
    runs = [get_solver("de-ls", anchor_tries=k, **fast).solve(net, seed=2) for k in (0, 40)]
    assert runs[0].solution == runs[1].solution
    assert runs[1].extra["ls_anchors"] == 0


def test_replans_around_a_stretch_only_add_to_a_sparse_run():
    """They come last: with them, a run's route is as heavy or heavier, seed for seed."""
    inst = CORPUS["k45-b50%"]
    net = inst.network()
    for seed in (4, 5):
        off = get_solver("de-ls", anchor_tries=0).solve(net, seed=seed)
        on = get_solver("de-ls").solve(net, seed=seed)
        assert on.extra["ls_anchors"] >= 40 and off.extra["ls_anchors"] == 0
        assert on.objective >= off.objective - 1e-9
        assert check_route(net, on.solution) == []


def test_anytime_proves_a_corpus_instance():
    inst = CORPUS["k40-b50%"]
    res = get_solver("cpsat-anytime").solve(inst.network(), seed=0)
    assert res.status is Status.OPTIMAL
    assert res.objective == pytest.approx(inst.optimum, rel=1e-9)
    assert res.bound >= res.objective - 1e-6
    assert res.extra["heuristic_objective"] <= res.objective + 1e-9


def test_anytime_reports_a_bound_when_stopped():
    best = builtin_optima("chao_square_66")[60.0]
    net = load_orienteering(builtin_orienteering("chao_square_66"), budget=60.0)
    res = get_solver("cpsat-anytime", iterations=20).solve(net, seed=0, time_limit=3.0)
    assert res.status in (Status.TIME_LIMIT, Status.OPTIMAL)
    assert res.metrics["feasible"]
    assert res.objective <= best + 1e-9 <= res.bound + 1e-6
    assert res.gap == pytest.approx((res.bound - res.objective) / res.objective)


def test_anytime_never_reports_a_bound_below_its_route(monkeypatch):
    # CP-SAT interrupted before it has a bound (as when the machine is loaded) must not
    # leave the result with a "bound" below the route it reports
    from armpa_opt.mission.solvers import cpsat
    from armpa_opt.mission.solvers.base import route_result
    from armpa_opt.mission.solvers.bounds import knapsack_bound

    def broken(self, problem, **kwargs):
        return route_result(
            "milp-cpsat", MissionProblem(problem.network), None, status=Status.ERROR, bound=0.0
        )

    monkeypatch.setattr(cpsat.CPSATSolver, "solve", broken)
    net = small_network(5, 30, frac=0.3)
    res = get_solver("cpsat-anytime", iterations=10).solve(net, seed=1, time_limit=2.0)
    assert res.status is Status.TIME_LIMIT
    assert res.objective > 0
    assert res.bound == pytest.approx(knapsack_bound(MissionProblem(net))[0])
    assert res.bound >= res.objective


def test_anytime_leaves_cpsat_its_share_of_the_limit(monkeypatch):
    from armpa_opt.mission.solvers import cpsat

    seen = {}
    original = cpsat.CPSATSolver.solve

    def spy(self, problem, *, seed=None, time_limit=None, warm_start=None):
        seen["limit"] = time_limit
        seen["warm_start"] = warm_start
        return original(self, problem, seed=seed, time_limit=time_limit,
                        warm_start=warm_start)

    monkeypatch.setattr(cpsat.CPSATSolver, "solve", spy)
    net = small_network(5, 30, frac=0.3)
    get_solver("cpsat-anytime", iterations=2000, heuristic_share=0.4).solve(
        net, seed=0, time_limit=1.0
    )
    assert seen["limit"] >= 0.3 - 1e-9
    # the heuristic's route reaches CP-SAT through the one checked channel
    assert seen["warm_start"] and seen["warm_start"][0][0] == net.start


def test_anytime_settings():
    with pytest.raises(ConfigError, match="heuristic"):
        get_solver("cpsat-anytime", heuristic="cpsat-anytime")
    with pytest.raises(ConfigError, match="time_limit"):
        get_solver("cpsat-anytime", time_limit=0.0)
    for share in (0.0, 1.0, -0.2, True, "half"):
        with pytest.raises(ConfigError, match="heuristic_share"):
            get_solver("cpsat-anytime", heuristic_share=share)


def test_anytime_keeps_the_heuristic_route_when_cpsat_finds_none(monkeypatch):
    from armpa_opt.mission.solvers import cpsat
    from armpa_opt.mission.solvers.base import route_result

    def no_route(self, problem, **kwargs):
        return route_result(
            "milp-cpsat", MissionProblem(problem.network), None, status=Status.TIME_LIMIT
        )

    monkeypatch.setattr(cpsat.CPSATSolver, "solve", no_route)
    net = small_network(4, 20, frac=0.2)
    res = get_solver("cpsat-anytime", iterations=10).solve(net, seed=0, time_limit=2.0)
    assert res.status is Status.TIME_LIMIT
    assert res.objective == pytest.approx(res.extra["heuristic_objective"])
    assert res.metrics["feasible"]


@pytest.mark.parametrize("name", ["de-ls", "bbo-ls"])
def test_time_limit_ends_the_closing_stages(name):
    """Past the limit the stages after the engine are skipped; the best route is still polished.

    kroA100-gen3 (complete, 100 nodes): the engine alone needs longer than 0.3 s, so the
    random starts and the long walk do not run, and the route returned fits the budget.
    """
    from armpa_opt.mission.tsplib import load_oplib, oplib_path

    net = load_oplib(oplib_path("kroA100-gen3"))
    full = get_solver(name).solve(net, seed=2)
    short = get_solver(name).solve(net, seed=2, time_limit=0.3)
    assert full.extra["ls_starts"] == 3 + 8 + 4 and full.extra["ls_kicks"] > 0
    assert short.extra["ls_starts"] < full.extra["ls_starts"]
    assert short.extra["ls_kicks"] < full.extra["ls_kicks"]
    assert short.metrics["feasible"] and short.objective > 0
    assert short.stats.wall_time < 0.3 + 5.0
