import math

import numpy as np
import pytest

from armpa_opt.motion.problem import make_leg_problem
from armpa_opt.motion.replan import (
    evaluations_to_reach,
    remaining_points,
    replan,
    reproject,
)
from armpa_opt.motion.scenarios import build_scenario
from armpa_opt.motion.solvers import get_solver
from armpa_opt.motion.solvers.base import MotionSolver, RunOutcome


@pytest.fixture(scope="module")
def s1():
    return build_scenario("ch6-s1", 0)


def _advance(sc, path, k):
    pos, t = path.points[k], float(path.times[k])
    return make_leg_problem(pos, sc.goal, t0=t, grid=sc.world.grid, current=sc.world.current,
                            vehicle=sc.world.vehicle, samples=60)


def test_reprojection_follows_the_remaining_path(s1):
    p = s1.problem(samples=60)
    path = get_solver("de", pop_size=20, iterations=10).solve(p, seed=0).solution
    p2 = _advance(s1, path, 20)
    x = reproject(path, p2)
    pts = p2.sample(x)
    rest = remaining_points(path, p2.start)
    gap = np.linalg.norm(pts[:, None] - rest[None], axis=-1).min(axis=1)
    assert gap.max() < 60.0
    np.testing.assert_allclose(pts[0], p2.start)
    np.testing.assert_allclose(pts[-1], s1.goal)


def _detour(problem, amount=900.0):
    """Control points pushed sideways off the straight leg: a feasible but slow path."""
    x = problem.straight().reshape(-1, 3)
    d = problem.goal[:2] - problem.start[:2]
    normal = np.array([-d[1], d[0]]) / np.linalg.norm(d)
    x[:, :2] += amount * normal
    return np.clip(x.ravel(), problem.lower, problem.upper)


class _Fixed(MotionSolver):
    """Returns the decision vector it was built with (a scripted planner)."""

    name = "fixed"

    def __init__(self, x):
        super().__init__()
        self.x = x

    def with_budget(self, budget):
        return self

    def _solve(self, problem, rng, time_limit, x0):
        return RunOutcome(x=self.x)


def test_replan_adopts_a_better_feasible_path(s1):
    p = s1.problem(samples=60)
    previous = _Fixed(_detour(p)).solve(p).solution
    p2 = _advance(s1, previous, 10)
    out = replan(p2, previous, get_solver("de", pop_size=30, iterations=20), seed=1)
    assert out.adopted
    assert out.new_cost < out.previous_cost and out.result.metrics["feasible"]
    assert out.path is out.result.solution


def test_replan_keeps_the_old_path_when_the_new_one_is_worse(s1):
    p = s1.problem(samples=60)
    previous = get_solver("de", pop_size=30, iterations=20).solve(p, seed=0).solution
    p2 = _advance(s1, previous, 25)
    out = replan(p2, previous, _Fixed(_detour(p2)), seed=1)
    assert not out.adopted
    assert out.new_cost > out.previous_cost
    assert out.path is previous


def test_warm_replan_needs_fewer_evaluations_than_scratch():
    warm_evals, scratch_evals = [], []
    for seed in range(4):
        sc = build_scenario("ch6-s1", seed)
        p = sc.problem(samples=60)
        solver = get_solver("de", pop_size=40, iterations=40)
        path = solver.solve(p, seed=seed).solution
        # the vehicle is a third of the way along; the current has stepped since
        p2 = _advance(sc, path, 20)
        scratch = solver.solve(p2, seed=100 + seed)
        target = scratch.metrics["cost"]
        warm = replan(p2, path, solver, seed=100 + seed).result
        scratch_evals.append(evaluations_to_reach(scratch, target))
        warm_evals.append(evaluations_to_reach(warm, target))
    assert sum(math.isfinite(e) for e in warm_evals) >= 3
    assert np.median(warm_evals) < np.median(scratch_evals)


@pytest.mark.slow
def test_simulate_leg_scenario_2_reaches_goal():
    sc = build_scenario("ch6-s2", 1)
    ex = sc.simulate(get_solver("de", pop_size=40, iterations=40), budget=15, samples=80)
    assert ex.reached
    np.testing.assert_allclose(ex.trajectory[-1], sc.goal)
    assert ex.events[0].reason == "initial" and len(ex.events) >= 2
    assert np.all(np.diff(ex.times) > 0)
    assert ex.path_time == pytest.approx(ex.times[-1] - sc.t0)


def test_simulate_leg_scenario_1_replans_on_current_steps(s1):
    ex = s1.simulate(get_solver("de", pop_size=20, iterations=15), budget=8, samples=50)
    assert ex.reached
    assert any("current step" in e.reason for e in ex.events)
    assert ex.collision_free


def test_leg_row_has_the_common_header_and_the_flight(s1):
    from armpa_opt.core.jsonio import dumps
    from armpa_opt.motion.replan import leg_row

    solver = get_solver("de", pop_size=20, iterations=10)
    ex = s1.simulate(solver, budget=5, samples=40)
    row = leg_row(ex, solver=solver, instance="ch6-s1:0", seed=0)
    assert list(row)[:5] == ["layer", "solver", "instance", "seed", "settings_hash"]
    assert row["layer"] == "leg" and row["solver"] == "de"
    assert row["reached"] == ex.reached and row["path_time"] == ex.path_time
    assert row["replans"] == ex.n_replans and row["evaluations"] == ex.evaluations
    assert dumps(row)  # strict JSON
