"""Metaheuristics against proven optima on 24 seeded networks of 12-20 nodes.

Measured with the book settings (population 70, 100 iterations, seed 0 per
network; budgets that bind, see ``small_network``): mean / worst relative gap
in W_R to the CP-SAT optimum was DE 1.1 % / 8.3 %, PSO 2.1 % / 17.3 %,
BBO 1.4 % / 9.9 %. The assertions keep a margin over those numbers.
"""

import numpy as np
import pytest

from armpa_opt.core.result import Status
from armpa_opt.mission import MissionProblem
from armpa_opt.mission.solvers import get_solver

from .conftest import small_network

MEAN_GAP = 0.05
WORST_GAP = 0.30
NETWORKS = [small_network(100 + s, 12 + s % 9) for s in range(24)]


@pytest.fixture(scope="module")
def optima():
    out = []
    for net in NETWORKS:
        res = get_solver("milp-cpsat").solve(net)
        assert res.status is Status.OPTIMAL
        out.append(res.objective)
    return out


@pytest.mark.parametrize("name", ["de", "pso", "bbo"])
def test_metaheuristic_gap_to_the_optimum(name, optima):
    gaps = []
    for net, opt in zip(NETWORKS, optima, strict=True):
        res = get_solver(name).solve(MissionProblem(net), seed=0)
        assert res.metrics["feasible"]
        gaps.append((opt - res.objective) / opt)
    gaps = np.array(gaps)
    assert gaps.min() >= -1e-9
    assert gaps.mean() <= MEAN_GAP, f"{name}: mean gap {gaps.mean():.3%}"
    assert gaps.max() <= WORST_GAP, f"{name}: worst gap {gaps.max():.3%}"
