"""The compiled path cost equals the numpy reference cost (6-14) to 1e-9 relative."""

import numpy as np
import pytest

from armpa_opt.motion import _fastcost
from armpa_opt.motion.cost import cost, reference_cost
from armpa_opt.motion.problem import make_leg_problem
from armpa_opt.motion.scenarios import build_scenario
from armpa_opt.world import _kernels
from armpa_opt.world.current import NoCurrent, ShearCurrent, UniformCurrent, VortexCurrent
from armpa_opt.world.obstacles import generate_leg_obstacles

pytestmark = pytest.mark.skipif(not _kernels.AVAILABLE, reason="numba not installed")

RTOL = 1e-9


def _population(problem, rng, n=60):
    lo, hi = problem.lower, problem.upper
    X = lo + rng.random((n, problem.n_var)) * (hi - lo)
    straight = problem.straight()
    X[0] = straight
    # paths near the straight leg (mostly feasible) as well as random ones
    X[1:n // 2] = np.clip(straight + rng.normal(0, 0.02, (n // 2 - 1, problem.n_var))
                          * (hi - lo), lo, hi)
    return X


def _check(problem, rng):
    assert _fastcost.supported(problem)
    X = _population(problem, rng)
    fast = cost(problem, X)
    ref = reference_cost(problem, X)
    assert np.array_equal(np.isinf(fast), np.isinf(ref))
    fin = np.isfinite(ref)
    np.testing.assert_allclose(fast[fin], ref[fin], rtol=RTOL)


@pytest.mark.parametrize("name,seed", [("ch6-s1", 1), ("ch6-s2", 1), ("ch6-s2", 2),
                                       ("ch6-s2", 3)])
def test_scenario_legs(name, seed):
    problem = build_scenario(name, seed=seed).problem()
    _check(problem, np.random.default_rng(seed))
    # a leg started later (snapshots change along the path, obstacles extrapolated)
    _check(problem.replace(t0=1234.5), np.random.default_rng(seed + 10))


@pytest.mark.parametrize("current", [NoCurrent(), UniformCurrent(0.4, -0.3, 0.0),
                                     ShearCurrent(k=2e-4, y0=500.0)])
@pytest.mark.parametrize("kinematics", ["crab", "book"])
@pytest.mark.parametrize("objective", ["time", "length"])
def test_open_water_fields(current, kinematics, objective):
    problem = make_leg_problem((0.0, 0.0, 10.0), (3000.0, 1500.0, 40.0), current=current,
                               kinematics=kinematics, objective=objective)
    _check(problem, np.random.default_rng(4))


def test_strong_vortices_with_obstacles():
    field = VortexCurrent.random((-2000.0, 6000.0, -2000.0, 6000.0), speed_max=3.0,
                                 n_layers=4, seed=7)
    obs = generate_leg_obstacles((0, 0, 10), (3000, 2000, 50), field, 3, 3, rng=5)
    problem = make_leg_problem((0.0, 0.0, 10.0), (3000.0, 2000.0, 50.0), current=field,
                               obstacles=obs, t0=300.0, samples=60, check_reachable=False)
    _check(problem, np.random.default_rng(5))


def test_switch_off_is_the_reference(monkeypatch):
    problem = build_scenario("ch6-s2", seed=1).problem()
    X = _population(problem, np.random.default_rng(0), 10)
    monkeypatch.setattr(_kernels, "ENABLED", False)
    assert not _fastcost.supported(problem)
    np.testing.assert_array_equal(cost(problem, X), reference_cost(problem, X))
