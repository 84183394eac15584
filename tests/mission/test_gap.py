"""Mission heuristics against CP-SAT-proven optima on the binding-budget corpus.

The corpus (``armpa_opt/mission/data/binding_corpus.json``, built by ``python -m
armpa_opt.mission.corpus``) holds 32 instances: 8 seeded networks of 15-50
nodes on open water with budgets at 25 / 50 / 75 % of T_full and T_nabla =
14 400 s. Each solver runs once per instance with the book settings and seed =
instance index. The bars are the measured mean / worst gaps plus a small
margin: a regression guard, not a target (the measured tables in ``docs/mission.md``
come from the ``binding_gap`` and ``orienteering_benchmarks`` studies' stores).
"""

import numpy as np
import pytest

from armpa_opt.mission.corpus import load_corpus
from armpa_opt.mission.solvers import get_solver

CORPUS = load_corpus()


def measure(solver, instances):
    """The relative gap of one solve per instance (seed = index): (optimum - W_R) / optimum."""
    gaps = []
    for i, inst in enumerate(instances):
        res = get_solver(solver).solve(inst.network(), seed=i)
        w = res.objective if res.status.has_solution else 0.0
        gaps.append((inst.optimum - w) / inst.optimum)
    return gaps
# measured mean / worst relative gap (seed = instance index, book settings)
MEASURED = {
    "de": (0.0509, 0.669),
    "pso": (0.0835, 0.666),
    "bbo": (0.0878, 0.669),
    "de-ls": (0.0021, 0.019),
    "pso-ls": (0.0004, 0.006),
    "bbo-ls": (0.0009, 0.011),
    "nsga2": (0.0407, 0.255),
    "nsga3": (0.0588, 0.669),
    "cpsat-anytime": (0.0, 0.0),
}
# the target for the memetic variants: mean <= 1 %, worst <= 5 %
MEMETIC_TARGET = (0.01, 0.05)
MEAN_MARGIN, WORST_MARGIN = 0.005, 0.02
QUICK = ["de", "de-ls"]
_RUNS: dict = {}


def gaps(name):
    if name not in _RUNS:
        _RUNS[name] = np.array(measure(name, CORPUS))
    return _RUNS[name]


def _check(name):
    g = gaps(name)
    mean, worst = MEASURED[name]
    assert g.min() >= -1e-9  # nobody beats a proven optimum
    assert g.mean() <= mean + MEAN_MARGIN, f"{name}: mean gap {g.mean():.2%}"
    assert g.max() <= worst + WORST_MARGIN, f"{name}: worst gap {g.max():.2%}"
    if name.endswith("-ls"):
        assert g.mean() <= MEMETIC_TARGET[0] and g.max() <= MEMETIC_TARGET[1]


@pytest.mark.parametrize("name", QUICK)
def test_gap_quick(name):
    _check(name)


@pytest.mark.slow
@pytest.mark.parametrize("name", [n for n in MEASURED if n not in QUICK])
def test_gap(name):
    _check(name)


def test_local_search_closes_most_of_the_gap():
    plain, memetic = gaps("de"), gaps("de-ls")
    assert memetic.mean() < 0.1 * plain.mean()
    assert (memetic <= plain + 1e-9).mean() >= 0.9  # rarely worse than the plain run
