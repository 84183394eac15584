"""The bicubic table of a vortex current (``current_sampling="table"``) against the field.

The analytic field and the numpy reference march are the oracles: the table's
values at points it was never checked at, and the path costs read through it,
must stay within its stated accuracy; a table that cannot reach it is not used.
"""

import numpy as np
import pytest

from armpa_opt.core.errors import ConfigError
from armpa_opt.motion import _fastcost
from armpa_opt.motion.cost import reference_cost
from armpa_opt.motion.penalty import VIOLATION_KINDS, PenaltyWeights
from armpa_opt.motion.problem import make_leg_problem
from armpa_opt.motion.scenarios import build_scenario
from armpa_opt.synchron.settings import SynchronConfig
from armpa_opt.world import _kernels as K
from armpa_opt.world import _vortextable as VT
from armpa_opt.world.current import ForecastCurrent, VortexCurrent

pytestmark = pytest.mark.skipif(not K.AVAILABLE, reason="numba not installed")


def _random_paths(p, seed, pop=60):
    rng = np.random.default_rng(seed)
    X = p.lower + rng.random((pop, p.n_var)) * (p.upper - p.lower)
    return np.vstack([X, p.straight()[None]])


@pytest.mark.parametrize("seed", [3, 8])
def test_table_values_within_tolerance_at_random_points(seed):
    p = build_scenario("ch6-s2", seed=seed).problem()
    vt = K.cached_vortex_tables(p.current)
    snaps = np.arange(vt[1].shape[0])
    tol = VT.TOLERANCE * p.speed
    tab, x0, y0, inv_h, nx, ny, h, err = VT.build(vt, snaps, p.bounds, tol)
    assert err <= 0.5 * tol and h > 0
    rng = np.random.default_rng(seed)
    xmin, xmax, ymin, ymax = p.bounds
    worst = 0.0
    for si, k in enumerate(snaps):
        for layer in range(vt[1].shape[1]):
            xs = rng.uniform(xmin, xmax, 400)
            ys = rng.uniform(ymin, ymax, 400)
            for x, y in zip(xs, ys, strict=True):
                u, v, w, inside = VT.layer_value(tab, si, layer, x, y, x0, y0, inv_h, nx, ny)
                assert inside
                e = K._layer_sum(x, y, k, layer, *vt[1:6])
                worst = max(worst, abs(u - e[0]), abs(v - e[1]), abs(w - e[2]))
    assert worst <= tol  # points the build never probed


def test_a_point_outside_the_table_says_so():
    p = build_scenario("ch6-s2", seed=1).problem()
    vt = K.cached_vortex_tables(p.current)
    tab, x0, y0, inv_h, nx, ny, *_ = VT.build(vt, np.arange(2), p.bounds, 1e-3)
    assert not VT.layer_value(tab, 0, 0, x0 - 1.0, y0 + 1.0, x0, y0, inv_h, nx, ny)[3]
    assert VT.layer_value(tab, 0, 0, x0 + 1.0, y0 + 1.0, x0, y0, inv_h, nx, ny)[3]


@pytest.mark.parametrize("seed", [2, 5, 9])
def test_path_costs_through_the_table_match_the_reference(seed):
    p = build_scenario("ch6-s2", seed=seed).problem()
    q = p.replace(current_sampling="table")
    X = _random_paths(p, seed)
    ref = reference_cost(p, X)
    fast = q.cost(X)
    fin = np.isfinite(ref)
    assert np.array_equal(fin, np.isfinite(fast))
    rel = np.abs(fast[fin] - ref[fin]) / ref[fin]
    assert rel.max() <= 1e-4
    assert rel.max() > 0.0  # the table was read
    # the path times alone (no penalties)
    free = PenaltyWeights(**{k: 0.0 for k in VIOLATION_KINDS})
    t_exact = reference_cost(p.replace(weights=free), X)
    t_table = q.replace(weights=free).cost(X)
    fin = np.isfinite(t_exact)
    np.testing.assert_allclose(t_table[fin], t_exact[fin], rtol=1e-4)


def test_forecast_pattern_through_the_table():
    base = VortexCurrent.random((0.0, 6000.0, 0.0, 6000.0), speed_max=0.9, update_period=600.0,
                                seed=4)
    sites = np.array([[2500.0, 2500.0, 30.0], [3500.0, 3000.0, 30.0]])
    fc = ForecastCurrent(base=base, base_time=900.0, bias=np.array([0.05, -0.02, 0.0]),
                         sites=sites, residuals=np.array([[0.1, 0.0, 0.0], [0.0, -0.1, 0.0]]),
                         length_scale=400.0, prior=1.0)
    p = make_leg_problem((500.0, 500.0, 30.0), (5200.0, 4800.0, 30.0), current=fc)
    q = p.replace(current_sampling="table")
    X = _random_paths(p, 1)
    ref = reference_cost(p, X)
    fin = np.isfinite(ref)
    rel = np.abs(q.cost(X)[fin] - ref[fin]) / ref[fin]
    assert 0.0 < rel.max() <= 1e-4


def test_a_table_out_of_reach_falls_back_to_the_field(monkeypatch):
    p = build_scenario("ch6-s2", seed=4).problem()
    monkeypatch.setattr(VT, "MAX_NODES", 10)
    _fastcost._BAKED.clear()
    q = p.replace(current_sampling="table")
    X = _random_paths(p, 4, pop=20)
    np.testing.assert_allclose(q.cost(X), reference_cost(p, X), rtol=1e-9)
    _fastcost._BAKED.clear()


@pytest.mark.parametrize("seed", [2, 6])
def test_points_outside_the_table_are_read_from_the_field(monkeypatch, seed):
    """A table covering only part of the leg window: the midpoints and the split pieces
    (snapshot changes inside a segment) beyond it are read analytically."""
    p = build_scenario("ch6-s2", seed=seed).problem()
    X = _random_paths(p, seed)
    _fastcost._BAKED.clear()
    whole = p.replace(current_sampling="table").cost(X)  # a table over the whole window
    build = VT.build

    def western_half(vortex, snaps, bounds, tol):
        xmin, xmax, ymin, ymax = bounds
        return build(vortex, snaps, (xmin, 0.5 * (xmin + xmax), ymin, ymax), tol)

    monkeypatch.setattr(VT, "build", western_half)
    _fastcost._BAKED.clear()
    q = p.replace(current_sampling="table")
    pts = p.sample(X)
    half = 0.5 * (p.bounds[0] + p.bounds[1])
    assert (pts[..., 0] > half).any() and (pts[..., 0] < half).any()
    ref = reference_cost(p, X)
    fast = q.cost(X)
    _fastcost._BAKED.clear()
    fin = np.isfinite(ref)
    assert np.array_equal(fin, np.isfinite(fast))
    rel = np.abs(fast[fin] - ref[fin]) / ref[fin]
    assert 0.0 < rel.max() <= 1e-4
    assert not np.array_equal(fast, whole)  # the eastern reads were not the table's


def test_a_table_beside_the_leg_gives_the_exact_costs(monkeypatch):
    """Every point outside the table (one built beside the window): the analytic costs."""
    p = build_scenario("ch6-s2", seed=3).problem()
    build = VT.build

    def beside(vortex, snaps, bounds, tol):
        xmin, xmax, ymin, ymax = bounds
        return build(vortex, snaps, (xmax + 10.0, 2 * xmax - xmin, ymin, ymax), tol)

    monkeypatch.setattr(VT, "build", beside)
    _fastcost._BAKED.clear()
    X = _random_paths(p, 3)
    fast = p.replace(current_sampling="table").cost(X)
    _fastcost._BAKED.clear()
    np.testing.assert_allclose(fast, p.cost(X), rtol=1e-12)


def test_bad_sampling_is_refused_by_name():
    p = build_scenario("ch6-s2", seed=1).problem()
    with pytest.raises(ConfigError, match="current_sampling.*exact, table"):
        p.replace(current_sampling="bilinear")
    with pytest.raises(ConfigError, match="current_sampling"):
        SynchronConfig(current_sampling="fast")


@pytest.mark.parametrize("layers, horizon", [(1, 14_400.0), (2, 600.0), (4, 3600.0)])
def test_other_layer_counts_and_horizons(layers, horizon):
    """One layer (no depth blend), a steady field (one snapshot), several snapshots."""
    field = VortexCurrent.random((0.0, 5000.0, 0.0, 5000.0), n_layers=layers, horizon=horizon,
                                 speed_max=0.9, seed=layers)
    p = make_leg_problem((400.0, 600.0, 20.0), (4600.0, 4100.0, 60.0), current=field, t0=300.0)
    q = p.replace(current_sampling="table")
    X = _random_paths(p, layers)
    ref = reference_cost(p, X)
    fin = np.isfinite(ref)
    rel = np.abs(q.cost(X)[fin] - ref[fin]) / ref[fin]
    assert 0.0 < rel.max() <= 1e-4


def test_the_cli_offers_every_sampling():
    from armpa_opt.cli.motion import Sampling
    from armpa_opt.motion.problem import CURRENT_SAMPLING

    assert {m.value for m in Sampling} == set(CURRENT_SAMPLING)
