"""The compiled path cost equals the numpy reference cost (6-14) to 1e-9 relative."""

import numpy as np
import pytest

from armpa_opt.motion import _fastcost
from armpa_opt.motion.cost import reference_cost
from armpa_opt.motion.problem import make_leg_problem
from armpa_opt.motion.scenarios import build_scenario
from armpa_opt.world import _kernels
from armpa_opt.world.current import (
    ForecastCurrent,
    NoCurrent,
    ShearCurrent,
    UniformCurrent,
    VortexCurrent,
)
from armpa_opt.world.obstacles import generate_leg_obstacles

pytestmark = pytest.mark.skipif(not _kernels.AVAILABLE, reason="numba not installed")

RTOL = 1e-9


@pytest.fixture(autouse=True)
def _compiled(monkeypatch):
    """These tests are about the compiled kernel: on even under ARMPA_OPT_NO_NUMBA=1."""
    monkeypatch.setattr(_kernels, "ENABLED", True)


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
    fast = problem.cost(X)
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
    np.testing.assert_array_equal(problem.cost(X), reference_cost(problem, X))


def _check_numpy(problem, X, monkeypatch):
    """The compiled cost against the numpy reference with every compiled kernel off."""
    fast = problem.cost(X)
    with monkeypatch.context() as mp:
        mp.setattr(_kernels, "ENABLED", False)
        ref = reference_cost(problem, X)
    assert np.array_equal(np.isinf(fast), np.isinf(ref))
    fin = np.isfinite(ref)
    np.testing.assert_allclose(fast[fin], ref[fin], rtol=RTOL)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_scenario_legs_against_pure_numpy(seed, monkeypatch):
    problem = build_scenario("ch6-s2", seed=seed).problem()
    for t0 in (0.0, 1234.5, 2900.0):  # the last one runs into the field's final snapshot
        leg = problem.replace(t0=t0)
        _check_numpy(leg, _population(leg, np.random.default_rng(seed)), monkeypatch)


def test_paths_off_the_map_and_on_the_layers(monkeypatch):
    """Samples outside the map and the depth window; control points on the layer depths."""
    problem = build_scenario("ch6-s2", seed=2).problem()
    rng = np.random.default_rng(8)
    lo, hi = problem.lower, problem.upper
    span = hi - lo
    wide = lo - 0.3 * span + rng.random((40, problem.n_var)) * 1.6 * span
    flat = _population(problem, rng, 40)
    flat[:, 2::3] = rng.choice([0.0, 50.0, 100.0], size=(40, problem.n_var // 3))
    _check_numpy(problem, np.vstack([wide, flat]), monkeypatch)


@pytest.mark.parametrize("n_layers,gamma", [(1, 0.02), (3, 0.0)])
def test_one_layer_and_no_vertical_term(n_layers, gamma, monkeypatch):
    field = VortexCurrent.random((-2000.0, 6000.0, -2000.0, 6000.0), speed_max=1.5,
                                 n_layers=n_layers, gamma=gamma, seed=3)
    problem = make_leg_problem((0.0, 0.0, 10.0), (3000.0, 2000.0, 50.0), current=field,
                               t0=500.0, check_reachable=False)
    _check_numpy(problem, _population(problem, np.random.default_rng(6)), monkeypatch)


def test_expm1_without_library_calls():
    """The branch-free expm1 of the SIMD field loop: within an ulp, −1 exactly far out."""
    rng = np.random.default_rng(0)
    q = np.concatenate([np.geomspace(1e-40, _kernels.Q_MAX, 20000),
                        rng.random(20000) * _kernels.Q_MAX, np.linspace(36.0, 39.0, 3001),
                        [0.0, _kernels.Q_MAX]])
    got = np.array([_kernels.expm1_neg(v) for v in q])
    ref = np.expm1(-q)
    assert np.all(np.abs(got - ref) <= np.spacing(np.abs(ref)))
    # next to −1, where sqrt(1 + expm1) is most sensitive, rounded once like −1 + e^{−q}
    far = q > 20.0
    np.testing.assert_array_equal(got[far], np.exp(-q[far]) - 1.0)
    assert np.all(got[q > 37.5] == -1.0)  # so the vertical term is 0 there


def _forecasts(truth, problem, rng):
    """Forecasts of ``truth`` as the loop builds them: a pattern, a bias, HADCP bins."""
    a, b = np.asarray(problem.start), np.asarray(problem.goal)
    sites = a + rng.random((40, 1)) * (b - a) + rng.normal(0, 150.0, (40, 3)) * [1, 1, 0.1]
    residuals = rng.normal(0, 0.3, (40, 3)) * [1, 1, 0.05]
    bias = np.array([0.15, -0.1, 0.0])
    for k in (0, 2, truth.n_snapshots - 1):
        start = truth.snapshot_start(k)
        yield ForecastCurrent(base=truth, base_time=start)
        yield ForecastCurrent(base=truth, base_time=start, bias=bias, sites=sites[:7],
                              residuals=residuals[:7], length_scale=500.0)
        yield ForecastCurrent(base=truth, base_time=start, sites=sites, residuals=residuals,
                              length_scale=250.0, prior=0.1)


@pytest.mark.parametrize("seed", [1, 2])
def test_forecast_of_a_vortex_field(seed, monkeypatch):
    """The loop's belief (a vortex snapshot + bias + HADCP corrections) compiled."""
    problem = build_scenario("ch6-s2", seed=seed).problem()
    rng = np.random.default_rng(seed)
    for fc in _forecasts(problem.current, problem, rng):
        leg = problem.replace(current=fc, t0=float(rng.uniform(0.0, 3000.0)))
        assert _fastcost._tables(leg)[0] == _fastcost._FORECAST
        _check_numpy(leg, _population(leg, rng), monkeypatch)


def test_forecast_of_another_field_uses_the_steady_path(monkeypatch):
    fc = ForecastCurrent(base=ShearCurrent(k=2e-4, y0=500.0), sites=np.array([[500.0, 200, 20]]),
                         residuals=np.array([[0.2, -0.1, 0.0]]))
    problem = make_leg_problem((0.0, 0.0, 10.0), (3000.0, 1500.0, 40.0), current=fc)
    assert _fastcost._tables(problem)[0] == _fastcost._STEADY
    _check_numpy(problem, _population(problem, np.random.default_rng(3)), monkeypatch)
