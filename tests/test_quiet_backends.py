"""Backend chatter (CasADi/IPOPT, CP-SAT, HiGHS) stays off the terminal and goes to logging.

The checks capture file descriptors 1 and 2 (``capfd``), so output written by the
native libraries themselves, not only Python's ``sys.stdout``, would be seen.
"""

import logging

import pytest

from armpa_opt.mission import MissionProblem, generate_network
from armpa_opt.mission.solvers import REGISTRY as MISSION
from armpa_opt.motion.problem import make_leg_problem
from armpa_opt.motion.solvers import REGISTRY as MOTION
from armpa_opt.world import GridMap, ShearCurrent, Vehicle


def strong_current_leg():
    """A leg whose shear current reaches the vehicle's speed: IPOPT meets NaN evaluations."""
    return make_leg_problem(
        [3500.0, -1800.0, 50.0],
        [0.0, 0.0, 50.0],
        current=ShearCurrent(-0.0025),
        vehicle=Vehicle(speed=2.5, u_max=2.7),
    )


def small_problem():
    net = generate_network(
        GridMap.all_water(5000, 5000, 50), n_nodes=10, seed=1, budget=3000.0, n_tasks=6
    )
    return MissionProblem(net)


def test_ipopt_on_a_strong_current_leg_prints_nothing(capfd):
    MOTION.get("nlp-ipopt").check_available()
    result = MOTION.get("nlp-ipopt")().solve(strong_current_leg(), seed=0)
    out, err = capfd.readouterr()
    assert result.stats.iterations > 0  # IPOPT really ran
    assert out == ""
    assert err == ""


def test_ipopt_log_goes_to_logging_at_debug_level(capfd, caplog):
    caplog.set_level(logging.DEBUG, logger="armpa_opt")
    MOTION.get("nlp-ipopt")(n_starts=1, max_iter=30).solve(strong_current_leg(), seed=0)
    out, err = capfd.readouterr()
    assert out == "" and err == ""
    logs = [r.getMessage() for r in caplog.records if r.name.endswith("motion.solvers.nlp")]
    assert any("IPOPT log" in m and "iter" in m for m in logs)


@pytest.mark.parametrize(
    ("solver", "settings"),
    [
        ("milp-cpsat", {}),
        ("milp-mip", {"backend": "HIGHS"}),
        ("milp-mip", {"backend": "SCIP"}),
        ("milp-cvxpy", {}),
    ],
)
def test_exact_mission_solvers_print_nothing(capfd, solver, settings):
    cls = MISSION.get(solver)
    cls.check_available()
    result = cls(**settings).solve(small_problem(), seed=0)
    out, err = capfd.readouterr()
    assert result.status.has_solution
    assert out == ""
    assert err == ""


def test_cpsat_search_log_goes_to_logging_at_debug_level(capfd, caplog):
    caplog.set_level(logging.DEBUG, logger="armpa_opt")
    MISSION.get("milp-cpsat")().solve(small_problem(), seed=0)
    out, err = capfd.readouterr()
    assert out == "" and err == ""
    logs = [r.getMessage() for r in caplog.records if r.name.endswith("solvers.cpsat")]
    assert any("CP-SAT" in m for m in logs)
