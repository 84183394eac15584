"""The IPOPT planner's model: time limits, the cached current, strong currents."""

import math
import time

import numpy as np
import pytest

from armpa_opt.core.result import Status
from armpa_opt.motion.problem import make_leg_problem
from armpa_opt.motion.solvers import REGISTRY, get_solver
from armpa_opt.world import ShearCurrent, Vehicle, VortexCurrent

ca = pytest.importorskip("casadi")

from armpa_opt.motion.solvers import casadi_model  # noqa: E402
from armpa_opt.motion.solvers.nlp import DEADLINE_STATUS, NLPConfig, _Model  # noqa: E402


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
