"""Conformance of the shared DE / PSO / BBO engines."""

import numpy as np
import pytest

from armpa_opt.core.errors import ConfigError, InputError
from armpa_opt.optim import BBOConfig, DEConfig, PSOConfig, minimize
from armpa_opt.optim.bbo import species_probabilities

CONFIGS = {
    "de": DEConfig(pop_size=30, iterations=150),
    "pso": PSOConfig(pop_size=30, iterations=150),
    "bbo": BBOConfig(pop_size=30, iterations=150, mu=1.0),
}
LO, HI = -5 * np.ones(4), 5 * np.ones(4)
TARGET = np.array([1.3, -2.0, 0.5, 4.0])


def sphere(X):
    return ((X - TARGET) ** 2).sum(axis=1)


@pytest.mark.parametrize("name", CONFIGS)
def test_converges_on_shifted_sphere(name):
    res = minimize(CONFIGS[name], sphere, LO, HI, np.random.default_rng(1))
    tol = {"de": 1e-6, "pso": 1e-6, "bbo": 0.05}[name]
    assert res.f < tol
    assert np.allclose(sphere(res.x[None])[0], res.f)
    # history is the running best: non-increasing
    assert all(b <= a + 1e-15 for a, b in zip(res.history, res.history[1:], strict=False))
    assert res.iterations == CONFIGS[name].iterations


@pytest.mark.parametrize("name", CONFIGS)
def test_candidates_stay_in_box(name):
    seen = []

    def cost(X):
        seen.append(X.copy())
        return sphere(X * 10)  # optimum outside the box pushes candidates onto it

    minimize(CONFIGS[name], cost, LO, HI, np.random.default_rng(0), iterations=20)
    allX = np.vstack(seen)
    assert np.all(allX >= LO) and np.all(allX <= HI)


@pytest.mark.parametrize("name", CONFIGS)
def test_deterministic_by_seed(name):
    a = minimize(CONFIGS[name], sphere, LO, HI, np.random.default_rng(7), iterations=20)
    b = minimize(CONFIGS[name], sphere, LO, HI, np.random.default_rng(7), iterations=20)
    c = minimize(CONFIGS[name], sphere, LO, HI, np.random.default_rng(8), iterations=20)
    assert np.array_equal(a.x, b.x) and a.history == b.history
    assert not np.array_equal(a.x, c.x)


@pytest.mark.parametrize("name", CONFIGS)
def test_warm_start_rows_enter_first_population(name):
    init = np.tile(TARGET, (3, 1))
    res = minimize(
        CONFIGS[name], sphere, LO, HI, np.random.default_rng(0), init=init, iterations=0
    )
    assert res.f == 0.0
    assert res.evaluations == CONFIGS[name].pop_size


@pytest.mark.parametrize("name", CONFIGS)
def test_ask_tell_matches_minimize(name):
    cfg = CONFIGS[name]
    eng = cfg.build(LO, HI, np.random.default_rng(3))
    for _ in range(11):
        X = eng.ask()
        eng.tell(X, sphere(X))
    ref = minimize(cfg, sphere, LO, HI, np.random.default_rng(3), iterations=10)
    assert eng.best_f == ref.f and eng.evaluations == ref.evaluations


def test_time_limit_stops_early():
    res = minimize(CONFIGS["de"], sphere, LO, HI, np.random.default_rng(0), time_limit=0.0)
    assert res.stopped == "time_limit" and res.iterations == 0


def test_nan_cost_never_selected():
    def cost(X):
        f = sphere(X)
        f[X[:, 0] > 0] = np.nan
        return f

    res = minimize(CONFIGS["de"], cost, LO, HI, np.random.default_rng(0), iterations=30)
    assert np.isfinite(res.f) and res.x[0] <= 0


@pytest.mark.parametrize(
    "make, field",
    [
        (lambda: DEConfig(cr=1.5), "cr"),
        (lambda: DEConfig(f_min=0.9, f_max=0.5), "f_min"),
        (lambda: PSOConfig(pop_size=2), "pop_size"),
        (lambda: PSOConfig(w_min=1.0, w_max=0.5), "w_min"),
        (lambda: BBOConfig(m_max=-0.1), "m_max"),
        (lambda: BBOConfig(pop_size=10, elites=10), "elites"),
    ],
)
def test_bad_config_names_the_field(make, field):
    with pytest.raises(ConfigError, match=field):
        make()


def test_bad_bounds_and_shapes():
    with pytest.raises(InputError):
        minimize(CONFIGS["de"], sphere, HI, LO, np.random.default_rng(0))
    with pytest.raises(InputError, match="shape"):
        minimize(CONFIGS["de"], lambda X: X, LO, HI, np.random.default_rng(0))


def test_species_probabilities_is_stationary():
    n = 12
    s = np.arange(n) / (n - 1)
    lam, mu = 1 - s, s
    p = species_probabilities(lam, mu)
    assert np.isclose(p.sum(), 1.0) and np.all(p >= 0)
    # (5-11) with dP/dt = 0: P_S (lam_S + mu_S) = P_{S-1} lam_{S-1} + P_{S+1} mu_{S+1}
    inflow = np.zeros(n)
    inflow[1:] += p[:-1] * lam[:-1]
    inflow[:-1] += p[1:] * mu[1:]
    assert np.allclose(p * (lam + mu), inflow, atol=1e-12)
    # symmetric rates give the binomial distribution
    from scipy.stats import binom

    assert np.allclose(p, binom.pmf(np.arange(n), n - 1, 0.5), atol=1e-10)
