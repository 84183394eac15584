import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from armpa_opt.motion.cost import evaluate
from armpa_opt.motion.kinematics import ground_speed, march
from armpa_opt.motion.problem import make_leg_problem
from armpa_opt.motion.spline import SplineBasis
from armpa_opt.world import NoCurrent, ShearCurrent, UniformCurrent, Vehicle

coords = st.floats(-5000, 5000, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(1, 8),
    degree=st.integers(1, 4),
    a=arrays(float, 3, elements=coords),
    b=arrays(float, 3, elements=coords),
    data=st.data(),
)
def test_spline_starts_and_ends_at_leg_ends(n, degree, a, b, data):
    if n + 2 < degree + 1:
        degree = n + 1
    basis = SplineBasis(n_free=n, degree=degree, samples=17)
    X = data.draw(arrays(float, (3, 3 * n), elements=coords))
    pts = basis.sample(X, a, b)
    assert pts.shape == (3, 17, 3)
    np.testing.assert_allclose(pts[:, 0], np.broadcast_to(a, (3, 3)), atol=1e-9)
    np.testing.assert_allclose(pts[:, -1], np.broadcast_to(b, (3, 3)), atol=1e-9)


def test_straight_control_points_give_a_straight_line():
    basis = SplineBasis(n_free=5, samples=50)
    a, b = np.array([0.0, 0, 10]), np.array([900.0, 300, 60])
    pts = basis.sample(basis.straight(a, b), a, b)
    u = (pts - a) @ (b - a) / np.dot(b - a, b - a)
    np.testing.assert_allclose(pts, a + u[:, None] * (b - a), atol=1e-9)
    np.testing.assert_allclose(u, np.linspace(0, 1, 50), atol=1e-9)


def test_fit_recovers_a_spline():
    basis = SplineBasis(n_free=5, samples=200)
    rng = np.random.default_rng(1)
    a, b = np.zeros(3), np.array([1000.0, 0, 0])
    x = basis.straight(a, b) + rng.normal(0, 50, 15)
    pts = basis.sample(x, a, b)
    x_fit = basis.fit(pts, a, b)
    fitted = basis.sample(x_fit, a, b)
    # the re-fitted curve follows the original one (chord-length resampling)
    gap = np.linalg.norm(fitted[:, None] - pts[None], axis=-1).min(axis=1)
    assert gap.max() < 10.0


@settings(max_examples=40, deadline=None)
@given(u=st.floats(-1.5, 1.5), v=st.floats(-1.5, 1.5), seed=st.integers(0, 10_000))
def test_population_cost_equals_row_costs(u, v, seed):
    p = make_leg_problem([0, 0, 30], [700, 200, 30], current=UniformCurrent(u, v),
                         samples=30)
    rng = np.random.default_rng(seed)
    X = p.lower + rng.random((6, p.n_var)) * (p.upper - p.lower)
    whole = p.cost(X)
    rows = np.array([p.cost(x[None])[0] for x in X])
    np.testing.assert_allclose(whole, rows, rtol=1e-12)


def test_crab_and_book_ground_speed():
    t = np.array([[1.0, 0, 0]])
    c = np.array([[0.5, 0.6, 0]])
    vg, surge, cross, ok = ground_speed(c, t, 2.0, "crab")
    assert np.isclose(vg[0], 0.5 + np.sqrt(4 - 0.36)) and ok[0]
    vg, surge, cross, ok = ground_speed(c, t, 2.0, "book")
    assert np.isclose(vg[0], 2.5) and np.isclose(cross[0], 0.6)
    vg, *_, ok = ground_speed(np.array([[0.0, 3.0, 0]]), t, 2.0, "crab")
    assert not ok[0]


def test_march_time_in_still_water_is_length_over_speed():
    basis = SplineBasis(samples=40)
    a, b = np.zeros(3), np.array([1000.0, 500, 20])
    pts = basis.sample(basis.straight(a, b) + 30.0, a, b)
    kin = march(pts[None], NoCurrent(), 100.0, 2.5)
    assert np.isclose(kin.duration[0], kin.length[0] / 2.5)
    assert np.isclose(kin.times[0, 0], 100.0)


def test_shear_straight_line_is_500_s():
    p = make_leg_problem([0, 0, 50], [1000, 0, 50], current=ShearCurrent(0.002),
                         vehicle=Vehicle(speed=2.0))
    ev = evaluate(p, p.straight()[None])
    assert np.isclose(ev.kin.duration[0], 500.0)
    assert ev.cost[0] == ev.base[0]


@settings(max_examples=60, deadline=None)
@given(n=st.integers(1, 12), degree=st.integers(1, 5), m=st.integers(3, 400))
def test_design_matrix_equals_scipy_bit_for_bit(n, degree, m):
    from scipy.interpolate import BSpline

    from armpa_opt.motion.spline import clamped_knots, design_matrix

    if n + 2 < degree + 1:
        return
    knots = clamped_knots(n + 2, degree)
    u = np.linspace(0.0, 1.0, m)
    ours = design_matrix(u, knots, degree)
    assert np.array_equal(ours, BSpline.design_matrix(u, knots, degree).toarray())
