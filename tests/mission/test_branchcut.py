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
