import math

import numpy as np
import pytest

from armpa_opt.core.errors import SolverUnavailableError
from armpa_opt.core.result import Status
from armpa_opt.motion.analytic import uniform_current_time, zermelo_shear_time
from armpa_opt.motion.metrics import PlannedPath
from armpa_opt.motion.problem import make_leg_problem
from armpa_opt.motion.solvers import REGISTRY, get_solver
from armpa_opt.motion.solvers.nlp import NLPIpopt
from armpa_opt.world import UniformCurrent, whitsunday_map

SMALL = {"pop_size": 30, "iterations": 30, "de_pop_size": 20, "de_iterations": 10}
POPULATION = REGISTRY.names(lambda c: "pop_size" in c.setting_names())
ZERMELO_TOL = {  # relative tolerance on T* at the book's settings (see docs/motion.md)
    "de": 0.001, "bbo": 0.001, "pso": 0.02,
    "scipy-de": 0.002, "pymoo-de": 0.002, "pymoo-pso": 0.002,
}


def small(name):
    cls = REGISTRY.get(name)
    return cls(**{k: v for k, v in SMALL.items() if k in cls.setting_names()})


def test_every_population_solver_has_a_zermelo_tolerance():
    # a new population planner must state how close it gets to T* (docs/motion.md)
    assert set(POPULATION) == set(ZERMELO_TOL)


@pytest.mark.parametrize("name", list(REGISTRY))
def test_uniform_current_matches_closed_form(name, uniform_problem):
    p = uniform_problem
    exact = uniform_current_time(p.goal - p.start, [0.4, -0.3, 0.0], p.speed)
    solver = small(name)
    r = solver.solve(p, seed=3)
    assert r.status is Status.FEASIBLE
    assert isinstance(r.solution, PlannedPath)
    assert abs(r.metrics["path_time"] - exact) / exact < 0.005
    assert r.stats.evaluations > 0
    for key in ("length", "collision_free", "cost", "violation_sway",
                "min_clearance_coast", "min_clearance_obstacles"):
        assert key in r.metrics


def test_de_without_straight_seed_finds_the_straight_line(uniform_problem):
    p = uniform_problem
    exact = uniform_current_time(p.goal - p.start, [0.4, -0.3, 0.0], p.speed)
    r = get_solver("de", pop_size=60, iterations=60, seed_straight=False).solve(p, seed=1)
    assert abs(r.metrics["path_time"] - exact) / exact < 0.005


def test_zermelo_nlp_within_half_percent(shear_problem):
    t_star, _ = zermelo_shear_time(2.0, 1000.0, 0.002)
    assert 481.0 < t_star < 483.0
    r = get_solver("nlp-ipopt").solve(shear_problem, seed=0)
    assert r.status is Status.FEASIBLE
    assert abs(r.metrics["path_time"] - t_star) / t_star < 0.005
    assert r.metrics["path_time"] < 500.0 - 10.0  # strictly faster than the straight line


@pytest.mark.slow
@pytest.mark.parametrize("name", POPULATION)
def test_zermelo_metaheuristics_within_stated_tolerance(name, shear_problem):
    t_star, _ = zermelo_shear_time(2.0, 1000.0, 0.002)
    r = get_solver(name).solve(shear_problem, seed=0)
    assert abs(r.metrics["path_time"] - t_star) / t_star < ZERMELO_TOL[name]
    assert r.metrics["path_time"] < 500.0


def test_same_seed_same_path_different_seed_different(shear_problem):
    a = small("de").solve(shear_problem, seed=5).solution.x
    b = small("de").solve(shear_problem, seed=5).solution.x
    c = small("de").solve(shear_problem, seed=6).solution.x
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_ipopt_iteration_limit_is_a_status():
    grid = whitsunday_map()
    p = make_leg_problem([5600, 4300, 30], [6900, 2400, 30], grid=grid, samples=60)
    r = get_solver("nlp-ipopt", max_iter=1, n_starts=1).solve(p, seed=0)
    assert r.status in (Status.ITERATION_LIMIT, Status.INFEASIBLE)
    assert "Maximum_Iterations_Exceeded" in r.message
    assert r.solution is not None


def test_missing_backend_gives_clear_message(monkeypatch):
    monkeypatch.setattr(NLPIpopt, "requires", ("casadi_not_installed_xyz",))
    with pytest.raises(SolverUnavailableError, match="casadi_not_installed_xyz"):
        NLPIpopt().solve(make_leg_problem([0, 0, 0], [100, 0, 0]))


def test_strong_current_band_gives_infeasible_status():
    # a 3 m/s cross current except a thin still strip far from the leg
    class Band(UniformCurrent):
        def _velocity(self, pts, t):
            out = np.zeros(pts.shape)
            out[..., 1] = np.where(pts[..., 1] > 1500, 0.0, 3.0)
            return out

    p = make_leg_problem([0, 0, 10], [1000, 0, 10], current=Band(), samples=40)
    r = small("de").solve(p, seed=0)
    assert r.status is Status.INFEASIBLE
    assert r.metrics["violation_ground_speed"] > 0
    assert math.isfinite(r.metrics["path_time"])
