"""The pitch limit (7-1) |theta| <= theta_max in the path cost and feasibility."""

import math

import numpy as np
import pytest

from armpa_opt.motion import _fastcost
from armpa_opt.motion.cost import evaluate, reference_cost
from armpa_opt.motion.metrics import path_metrics
from armpa_opt.motion.problem import make_leg_problem
from armpa_opt.world.vehicle import Vehicle


def steep_leg(pitch_max_deg=30.0):
    # 100 m down over 100 m ahead: a 45 degree dive on the straight line
    vehicle = Vehicle(pitch_max_deg=pitch_max_deg)
    return make_leg_problem((0, 0, 0), (100, 0, 100), vehicle=vehicle, samples=30,
                            window_size=400.0)


def test_a_dive_steeper_than_the_limit_is_penalised_and_infeasible():
    problem = steep_leg()
    x = problem.straight()[None]
    ev = evaluate(problem, x)
    assert ev.violations["pitch"][0] == pytest.approx(math.radians(45 - 30), rel=1e-6)
    m = path_metrics(problem, x[0])
    assert m["violation_pitch"] > 0 and not m["feasible"]
    relaxed = steep_leg(pitch_max_deg=50.0)
    assert evaluate(relaxed, x).violations["pitch"][0] == 0.0
    assert path_metrics(relaxed, x[0])["feasible"]


@pytest.mark.skipif(not _fastcost.supported(steep_leg()), reason="compiled kernel off")
def test_compiled_cost_has_the_same_pitch_term():
    problem = steep_leg()
    rng = np.random.default_rng(0)
    X = problem.straight()[None] + rng.normal(0, 10.0, size=(20, problem.n_var))
    X = np.clip(X, problem.lower, problem.upper)
    np.testing.assert_allclose(_fastcost.path_costs(problem, X), reference_cost(problem, X),
                               rtol=1e-9)
