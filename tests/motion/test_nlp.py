"""The IPOPT planner's model: time limits, the cached current, strong currents."""

import math
import time

import numpy as np
import pytest

from armpa_opt.core.result import Status
from armpa_opt.motion.problem import make_leg_problem
from armpa_opt.motion.solvers import REGISTRY, get_solver
from armpa_opt.world import ShearCurrent, Vehicle, VortexCurrent
from armpa_opt.world.obstacles import Obstacle, ObstacleSet

ca = pytest.importorskip("casadi")

from armpa_opt.motion.solvers import casadi_model  # noqa: E402
from armpa_opt.motion.solvers.nlp import (  # noqa: E402
    AGGREGATE_SHARPNESS,
    DEADLINE_STATUS,
    NLPConfig,
    _Constraints,
    _Model,
    march_basis,
)


@pytest.fixture(scope="module")
def vortex_leg():
    field = VortexCurrent.random((0, 3000, 0, 3000), n_vortices=4, horizon=3000,
                                 update_period=300, seed=2)
    return make_leg_problem([200, 200, 30], [2800, 2600, 30], current=field, samples=40)


@pytest.fixture(scope="module")
def strong_leg():
    # u = -0.0025·y: 4.5 m/s at the start, stronger than the 2.5 m/s vehicle for
    # y < -1000 m, still water at the goal
    return make_leg_problem([3500, -1800, 50], [0, 0, 50], current=ShearCurrent(-0.0025),
                            vehicle=Vehicle(speed=2.5), samples=60)


def functions(model):
    x = model.nlp["x"]
    return ca.Function("fg", [x], [model.nlp["f"], model.nlp["g"],
                                   ca.jacobian(model.nlp["g"], x),
                                   ca.gradient(model.nlp["f"], x)])


def test_limit_spent_before_ipopt_returns_the_better_start(vortex_leg):
    warm = vortex_leg.straight()
    warm[1::3] += 300.0
    r = get_solver("nlp-ipopt").solve(vortex_leg, seed=0, time_limit=1e-9, warm_start=warm)
    assert r.status is Status.TIME_LIMIT
    assert "before IPOPT ran" in r.message
    costs = {float(vortex_leg.cost(x[None])[0]): x for x in (warm, vortex_leg.straight())}
    np.testing.assert_array_equal(r.solution.x, costs[min(costs)])


def test_one_solver_honours_a_deadline_per_call(vortex_leg):
    model = _Model(vortex_leg, NLPConfig(max_iter=3))
    x0 = vortex_leg.straight()
    _, code, iters, _ = model.run(x0, deadline=time.perf_counter())  # already passed
    assert code == DEADLINE_STATUS and iters == 0
    _, code, iters, _ = model.run(x0, deadline=time.perf_counter() + 600.0)
    assert code != DEADLINE_STATUS and iters > 0


def test_snapshot_functions_are_built_once_per_field(vortex_leg):
    later = make_leg_problem([300, 2500, 30], [2500, 300, 30], current=vortex_leg.current,
                             t0=900.0, samples=40)
    k = int(vortex_leg.current.snapshot_index(900.0))
    assert casadi_model.snapshot_function(vortex_leg, k) is casadi_model.snapshot_function(
        later, k)


def test_first_order_current_has_the_exact_first_derivatives(vortex_leg):
    exact = _Model(vortex_leg, NLPConfig(hessian="exact"))  # the current differentiated fully
    fast = _Model(vortex_leg, NLPConfig())  # through its 3x3 Jacobian per point
    x = vortex_leg.straight() + np.random.default_rng(0).normal(0.0, 200.0, vortex_leg.n_var)
    for a, b in zip(functions(exact)(x), functions(fast)(x), strict=True):
        np.testing.assert_allclose(np.asarray(b), np.asarray(a), rtol=1e-9, atol=1e-12)


def test_model_is_finite_where_the_current_beats_the_vehicle(strong_leg):
    model = _Model(strong_leg, NLPConfig())
    n = strong_leg.basis.samples - 1  # g starts with the crab discriminants, then v_g
    rng = np.random.default_rng(1)
    disc_min, vg_min = math.inf, math.inf
    for x in [strong_leg.straight()] + [rng.uniform(strong_leg.lower, strong_leg.upper)
                                        for _ in range(5)]:
        f, g, jac, grad = (np.asarray(v) for v in functions(model)(x))
        assert np.isfinite(f).all() and np.isfinite(g).all()
        assert np.isfinite(jac).all() and np.isfinite(grad).all()
        disc_min, vg_min = min(disc_min, g[:n].min()), min(vg_min, g[n:2 * n].min())
    # the points tried include segments without a crab angle and with v_g < 0
    assert disc_min < 0 and vg_min < 0


@pytest.mark.parametrize("name", ["nlp-ipopt", "hybrid"])
def test_strong_current_leg_ends_feasible_or_infeasible(name, strong_leg):
    settings = {"n_starts": 2, "de_pop_size": 20, "de_iterations": 10}
    cls = REGISTRY.get(name)
    solver = cls(**{k: v for k, v in settings.items() if k in cls.setting_names()})
    r = solver.solve(strong_leg, seed=0)
    assert r.status in (Status.FEASIBLE, Status.INFEASIBLE), r.message
    assert r.metrics["feasible"] is (r.status is Status.FEASIBLE)
    assert np.isfinite(r.solution.x).all() and math.isfinite(r.metrics["path_time"])
    assert "Invalid_Number" not in r.message


def test_merged_rows_are_never_weaker_than_their_samples():
    g = _Constraints()
    margin = ca.SX.sym("m", 30)
    g.add_soft(margin, AGGREGATE_SHARPNESS, 12)
    rows = ca.Function("rows", [margin], [ca.vertcat(*g.blocks)])
    assert g.lbg == [0.0] * 3
    rng = np.random.default_rng(0)
    for _ in range(20):
        m = rng.normal(0.0, 20.0, 30)
        r = np.asarray(rows(m)).ravel()
        tightest = np.array([m[a:a + 12].min() for a in range(0, 30, 12)])
        assert np.all(r <= tightest + 1e-12)  # never weaker than the tightest sample
        assert np.all(r >= tightest - np.log(12) / AGGREGATE_SHARPNESS - 1e-12)


def test_coarse_march_keeps_the_travel_time(vortex_leg):
    leg = make_leg_problem([200, 200, 30], [2800, 2600, 30], current=vortex_leg.current,
                           samples=120)
    assert march_basis(leg, NLPConfig()).samples == 30
    coarse, full = _Model(leg, NLPConfig()), _Model(leg, NLPConfig(march_samples=0))
    f_c, f_f = (ca.Function("f", [m.nlp["x"]], [m.nlp["f"]]) for m in (coarse, full))
    rng = np.random.default_rng(3)
    # smooth detours (as optimal paths are): 30 march segments resolve them
    for x in [leg.straight()] + [leg.straight() + rng.normal(0.0, 60.0, leg.n_var)
                                 for _ in range(4)]:
        x = np.clip(x, leg.lower, leg.upper)
        assert float(f_c(x)) == pytest.approx(float(f_f(x)), rel=1e-3)


def test_legs_with_few_samples_march_over_their_own(strong_leg, vortex_leg):
    for leg in (strong_leg, vortex_leg):  # 60 and 40 samples: not worth a coarser march
        assert march_basis(leg, NLPConfig()) is leg.basis


def test_depth_interpolation_is_exact_away_from_the_inner_layers(vortex_leg):
    field = vortex_leg.current
    depths = np.asarray(field.layers(0).depths)
    assert len(depths) == 3
    rounding = casadi_model.DEPTH_ROUNDING * np.diff(depths).min()
    rng = np.random.default_rng(5)
    z = rng.uniform(depths[0] - 10.0, depths[-1] + 10.0, 400)
    pts = np.c_[rng.uniform(0, 3000, 400), rng.uniform(0, 3000, 400), z]
    c = np.asarray(casadi_model.snapshot_function(vortex_leg, 0).map(400)(pts.T)[0]).T
    ref = field.velocity(pts, 0.0)
    far = np.abs(z - depths[1]) > rounding
    np.testing.assert_allclose(c[far], ref[far], rtol=1e-9, atol=1e-9)
    # within the rounding it stays close to the linear interpolation
    assert np.abs(c[~far] - ref[~far]).max() <= 0.05 * np.abs(ref).max()


def test_obstacle_tracks_are_written_as_the_obstacles_extend_them():
    obstacles = ObstacleSet([
        Obstacle.static([500.0, 400.0, 30.0], 80.0, growth=0.01),
        Obstacle("buoyant", [10.0, 20.0], [[900.0, 100.0, 60.0], [901.0, 100.5, 59.8]], 50.0),
    ])
    leg = make_leg_problem([0, 0, 30], [1500, 1200, 30], obstacles=obstacles, samples=40)
    t = ca.SX.sym("t", 6)
    tv = np.array([-30.0, 0.0, 15.0, 60.0, 400.0, 3000.0])
    for cen, obs in casadi_model.obstacle_centres(leg, 3600.0, t):
        np.testing.assert_allclose(np.asarray(ca.Function("c", [t], [cen])(tv)),
                                   obs.centre_at(tv), rtol=0, atol=1e-9)
