"""Exact solvers reproduce the known optima of the built-in orienteering sets.

Tsiligirides (1984) sets 1-3 (also copied in ``data/`` for the CLI tests) and
the Chao diamond and square sets ship as package data with their optima.
"""

import json

import pytest

from armpa_opt.core.errors import InputError
from armpa_opt.core.result import Status
from armpa_opt.mission import (
    builtin_optima,
    builtin_orienteering,
    list_builtin_orienteering,
    load_orienteering,
)
from armpa_opt.mission.solvers import get_solver

from .conftest import DATA

OPTIMA = json.loads((DATA / "optima.json").read_text())
CASES = [(f, float(b), v) for f, d in OPTIMA.items() for b, v in d.items()]
SET2 = [c for c in CASES if c[0] == "tsiligirides_2.txt"]
OTHERS = [c for c in CASES if c[0] != "tsiligirides_2.txt"]
# budgets the MTZ MIP proved within ~20 s on two loaded cores
MIP_FAST = [("tsiligirides_1.txt", b) for b in (5, 10, 15, 60, 65, 73, 75)] + [
    ("tsiligirides_3.txt", b) for b in (15, 20, 25, 100, 105, 110)
]


def _ids(cases):
    return [f"{f[-5]}-{b:g}" for f, b, *_ in cases]


def _check(name, fname, budget, best, time_limit=None):
    net = load_orienteering(DATA / fname, budget=budget)
    res = get_solver(name).solve(net, time_limit=time_limit)
    assert res.metrics["feasible"]
    assert res.metrics["route_time"] <= budget
    if res.status is Status.OPTIMAL:
        assert res.objective == pytest.approx(best)
        assert res.bound == pytest.approx(best)
    else:  # stopped early: the incumbent and the bound must bracket the optimum
        assert res.status is Status.TIME_LIMIT
        assert res.objective <= best + 1e-9 <= res.bound + 1e-6
    return res


def test_start_and_end_follow_the_set_convention():
    net = load_orienteering(DATA / "tsiligirides_1.txt")
    assert (net.start, net.end) == (0, 31)


@pytest.mark.parametrize(("fname", "budget", "best"), SET2, ids=_ids(SET2))
def test_cpsat_set2(fname, budget, best):
    assert _check("milp-cpsat", fname, budget, best).status is Status.OPTIMAL


@pytest.mark.slow
@pytest.mark.parametrize(("fname", "budget", "best"), OTHERS, ids=_ids(OTHERS))
def test_cpsat_sets_1_and_3(fname, budget, best):
    assert _check("milp-cpsat", fname, budget, best).status is Status.OPTIMAL


@pytest.mark.parametrize("budget", [15.0, 20.0, 23.0, 45.0])
def test_mip_set2_quick(budget):
    # proven: the optimum; stopped by the limit: incumbent <= optimum <= bound
    best = OPTIMA["tsiligirides_2.txt"][f"{budget:g}"]
    _check("milp-mip", "tsiligirides_2.txt", budget, best, time_limit=60)


@pytest.mark.slow
@pytest.mark.parametrize(("fname", "budget", "best"), SET2, ids=_ids(SET2))
def test_mip_set2_all(fname, budget, best):
    _check("milp-mip", fname, budget, best, time_limit=120)


@pytest.mark.slow
@pytest.mark.parametrize(("fname", "budget"), MIP_FAST, ids=[f"{f[-5]}-{b}" for f, b in MIP_FAST])
def test_mip_where_it_finishes(fname, budget):
    _check("milp-mip", fname, budget, OPTIMA[fname][f"{budget:g}"], time_limit=60)


@pytest.mark.parametrize("budget", [15.0, 30.0, 45.0])
def test_cvxpy_cross_check(budget):
    best = OPTIMA["tsiligirides_2.txt"][f"{budget:g}"]
    _check("milp-cvxpy", "tsiligirides_2.txt", budget, best, time_limit=60)


@pytest.mark.parametrize("name", ["de", "pso", "bbo"])
def test_metaheuristics_on_a_benchmark(name):
    # complete graphs are hard for priority decoding: measured 64-74 % of the optimum
    best = OPTIMA["tsiligirides_2.txt"]["30"]
    net = load_orienteering(DATA / "tsiligirides_2.txt", budget=30)
    res = get_solver(name).solve(net, seed=0)
    assert res.metrics["feasible"] and res.objective <= best
    assert res.objective >= 0.5 * best


BUILTIN = list_builtin_orienteering()
CHAO_QUICK = [("chao_square_66", b) for b in (5.0, 10.0, 15.0)]
# proven by CP-SAT in 20-40 s each on two loaded cores
CHAO_SLOW = [("chao_square_66", b) for b in (20.0, 125.0, 130.0)] + [("chao_diamond_64", 80.0)]


def test_builtin_sets_and_optima():
    assert BUILTIN == [
        "chao_diamond_64",
        "chao_square_66",
        "tsiligirides_1",
        "tsiligirides_2",
        "tsiligirides_3",
    ]
    for name in BUILTIN:
        assert builtin_optima(name)  # every set has optima
    for f, table in OPTIMA.items():  # the copies in tests/ agree with the package data
        stem = f.removesuffix(".txt")
        assert builtin_orienteering(stem).read_text() == (DATA / f).read_text()
        assert builtin_optima(stem) == {float(b): float(v) for b, v in table.items()}
    chao = load_orienteering(builtin_orienteering("chao_diamond_64.txt"))
    assert (chao.start, chao.end, chao.n_nodes) == (0, 1, 64)


def test_unknown_builtin_lists_the_names():
    with pytest.raises(InputError, match="built-in: chao_diamond_64, chao_square_66, tsil"):
        builtin_orienteering("chao_hexagon")


def _check_builtin(name, budget, time_limit):
    best = builtin_optima(name)[budget]
    net = load_orienteering(builtin_orienteering(name), budget=budget)
    res = get_solver("milp-cpsat").solve(net, time_limit=time_limit)
    assert res.status is Status.OPTIMAL
    assert res.objective == pytest.approx(best) and res.metrics["route_time"] <= budget


@pytest.mark.parametrize(("name", "budget"), CHAO_QUICK, ids=[f"{n}-{b:g}" for n, b in CHAO_QUICK])
def test_cpsat_proves_chao(name, budget):
    _check_builtin(name, budget, time_limit=60)


@pytest.mark.slow
@pytest.mark.parametrize(("name", "budget"), CHAO_SLOW, ids=[f"{n}-{b:g}" for n, b in CHAO_SLOW])
def test_cpsat_proves_chao_slow(name, budget):
    _check_builtin(name, budget, time_limit=300)
