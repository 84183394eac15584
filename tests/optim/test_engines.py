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
    eng.horizon = 10  # what minimize(iterations=10) plans the run for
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
        (lambda: BBOConfig(mu=0.0), "mu"),
        (lambda: BBOConfig(immigration=1.5), "immigration"),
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


def _started(cfg, seed=0):
    eng = cfg.build(LO, HI, np.random.default_rng(seed))
    X = eng.ask()
    eng.tell(X, sphere(X))
    return eng


def test_bbo_rates_with_the_book_mission_settings():
    # population 70, E_r = mu = 0.2, m_max = 0.5 (book 5.5)
    eng = _started(BBOConfig(pop_size=70, mu=0.2, m_max=0.5))
    # (5-12): the best habitat (S = S_max) receives nothing, the worst gives nothing
    assert eng.lam_rank[0] == 0.0 and eng.lam_rank[-1] == 1.0
    assert eng.mu_rank[-1] == 0.0 and eng.mu_rank[0] == pytest.approx(0.2)
    # (5-14) spans [0, m_max]: zero at the most probable species count only
    m = eng.mutation_rank
    assert m.min() == 0.0 and m.max() == pytest.approx(0.5, abs=1e-6)
    assert np.count_nonzero(m == 0.0) == 1 and np.all(m >= 0) and np.all(m <= 0.5)


def test_bbo_steady_state_is_binomial_for_the_book_rates():
    # detailed balance of (5-12) gives P_S ~ Binomial(S_max, I / (I + E))
    from scipy.stats import binom

    from armpa_opt.optim.bbo import migration_rates

    lam, mu = migration_rates(69, 1.0, 0.2)
    p = species_probabilities(lam, mu)
    assert np.allclose(p, binom.pmf(np.arange(70), 69, 1 / 1.2), atol=1e-12)
    with pytest.raises(ValueError, match="steady state"):
        species_probabilities(1 - 0.2 * np.arange(70) / 69, mu)  # lambda(S_max) = 0.8


def test_bbo_motion_setting_is_lambda_one_minus_mu():
    eng = _started(BBOConfig(pop_size=30, mu=1.0, m_max=0.1))
    assert np.allclose(eng.lam_rank, 1.0 - eng.mu_rank)
    assert eng.mutation_rank.min() == 0.0 and eng.mutation_rank.max() > 0.09


def _inertia_run(cfg, generations):
    eng = _started(cfg)
    w = []
    for _ in range(generations):
        w.append(eng.inertia())  # the inertia the coming velocity update uses
        X = eng.ask()
        eng.tell(X, sphere(X))
    return w, eng


@pytest.mark.parametrize("t_max", [1, 5, 100])
def test_pso_inertia_runs_from_the_first_to_the_last_generation(t_max):
    # omega = (t_max - t) / t_max with t = 1 .. t_max (the book's "for t = 1 to t_max")
    w, eng = _inertia_run(PSOConfig(pop_size=8, iterations=t_max), t_max)
    assert w[0] == pytest.approx((t_max - 1) / t_max)
    assert w[-1] == 0.0
    assert np.allclose(np.diff(w), -1.0 / t_max)
    assert eng.inertia_history == w  # the values the updates actually used


def test_pso_inertia_range_and_horizon_of_minimize():
    w, _ = _inertia_run(PSOConfig(pop_size=8, iterations=4, w_max=1.5, w_min=0.5), 4)
    assert w == pytest.approx([1.25, 1.0, 0.75, 0.5])
    seen = []
    minimize(
        PSOConfig(pop_size=8, iterations=100),
        sphere,
        LO,
        HI,
        np.random.default_rng(0),
        iterations=10,
        callback=lambda eng: seen.append(eng.inertia_history[-1]),  # after each generation
    )
    assert seen[0] == pytest.approx(0.9) and seen[-1] == 0.0


@pytest.mark.parametrize(("mutant", "per_gen"), [(True, 2), (False, 1)])
def test_de_evaluation_count(mutant, per_gen):
    cfg = DEConfig(pop_size=10, iterations=7, mutant_selection=mutant)
    res = minimize(cfg, sphere, LO, HI, np.random.default_rng(0))
    assert cfg.evaluations_per_generation == per_gen * 10
    assert res.evaluations == 10 + 7 * per_gen * 10


@pytest.mark.parametrize("name", CONFIGS)
def test_inject_replaces_the_worst(name):
    eng = _started(CONFIGS[name])
    worst = float(eng.fitness.max())
    assert eng.inject(TARGET[None, :], np.array([0.0])) == 1
    assert eng.best_f == 0.0 and np.array_equal(eng.best_x, TARGET)
    assert float(eng.fitness.max()) <= worst
    assert eng.inject(np.full((1, 4), 5.0), np.array([np.inf])) == 0
    X = eng.ask()
    eng.tell(X, sphere(X))
    assert eng.best_f == 0.0


@pytest.mark.parametrize("n", [4, 5, 17, 70, 120])
def test_de_triplets_are_the_argsort_picks_distinct_and_not_i(n):
    from armpa_opt.optim.de import three_others

    rng = np.random.default_rng(n)
    for _ in range(50):
        keys = rng.random((n, n - 1))
        expect = np.argsort(keys, axis=1)[:, :3]
        expect = expect + (expect >= np.arange(n)[:, None])
        r = three_others(keys)
        assert np.array_equal(r, expect)
        assert (r != np.arange(n)[:, None]).all()
        assert (r[:, 0] != r[:, 1]).all() and (r[:, 1] != r[:, 2]).all()
        assert (r[:, 0] != r[:, 2]).all() and r.min() >= 0 and r.max() < n
