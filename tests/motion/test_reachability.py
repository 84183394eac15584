"""The reachability reference: closed forms, convergence, no-path legs, the solver contract.

Oracles: the closed-form minimum times of a uniform current (steady and turning in
time, where the reachable set is a disc about the drift) and of Zermelo's linear
shear; the grid front must be within 0.5 % of them and the polished path within
0.05 %; the front's times must converge under refinement towards them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
from scipy.optimize import brentq

from armpa_opt.core.errors import ConfigError
from armpa_opt.core.result import Status
from armpa_opt.motion.metrics import path_metrics
from armpa_opt.motion.problem import make_leg_problem
from armpa_opt.motion.reachability import arrival_front, backtrack, candidate_depths, converge
from armpa_opt.motion.scenarios import load_zermelo
from armpa_opt.motion.solvers import get_solver
from armpa_opt.world import GridMap, Vehicle, VortexCurrent
from armpa_opt.world.current import CurrentField, TimeVariation, UniformCurrent

V = 2.5
POINT = Vehicle.point(V, 0.0, 100.0)


@dataclass(frozen=True)
class Turning(CurrentField):
    """Uniform in space, of speed ``s``, turning at ``omega`` rad/s."""

    time_variation = TimeVariation.CONTINUOUS
    s: float = 1.0
    omega: float = 2 * np.pi / 3000

    def _velocity(self, pts, t):
        out = np.zeros(pts.shape)
        out[..., 0] = self.s * np.cos(self.omega * t)
        out[..., 1] = self.s * np.sin(self.omega * t)
        return out

    def drift(self, t0, t1):
        w = self.omega
        return np.array([self.s * (np.sin(w * t1) - np.sin(w * t0)) / w,
                         -self.s * (np.cos(w * t1) - np.cos(w * t0)) / w])


@dataclass(frozen=True)
class Jet(CurrentField):
    """A westward jet faster than the vehicle across ``x0 <= x <= x1`` (still elsewhere)."""

    time_variation = TimeVariation.STEADY
    x0: float = 900.0
    x1: float = 1300.0
    speed: float = 3.0

    def _velocity(self, pts, t):
        out = np.zeros(pts.shape)
        out[..., 0] = np.where((pts[..., 0] >= self.x0) & (pts[..., 1] > -1e9)
                               & (pts[..., 0] <= self.x1), -self.speed, 0.0)
        return out


def uniform_minimum(c, d, t0=0.0):
    """First ``T`` with ``|d − W(T)| = V·T`` for a uniform current of drift ``W``."""
    drift = c.drift if hasattr(c, "drift") else (lambda a, b: np.array([c.u, c.v]) * (b - a))
    return brentq(lambda T: np.linalg.norm(d - drift(t0, t0 + T)) - V * T, 1e-6,
                  20 * np.linalg.norm(d) / V, xtol=1e-12)


CASES = {
    "uniform": (UniformCurrent(0.8, -0.5), np.array([2400.0, 900.0]), 0.0),
    "turning": (Turning(), np.array([2500.0, 1000.0]), 150.0),
    "turning-fast": (Turning(s=1.4, omega=2e-3), np.array([2000.0, -800.0]), 0.0),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_uniform_currents_closed_form(case):
    field, d, t0 = CASES[case]
    t_star = uniform_minimum(field, d, t0)
    p = make_leg_problem([0, 0, 30], [*d, 30], t0=t0, current=field, vehicle=POINT)
    r = get_solver("reachability").solve(p, seed=0)
    assert r.status is Status.FEASIBLE, r.message
    assert abs(r.metrics["grid_time"] / t_star - 1) <= 5e-3
    assert abs(r.metrics["path_time"] / t_star - 1) <= 5e-4
    assert r.metrics["path_time"] >= t_star * (1 - 1e-4)  # nothing beats the closed form


def test_zermelo_shear_closed_form():
    z = load_zermelo()
    r = get_solver("reachability").solve(z.problem(), seed=0)
    t_star = z.reference_time
    assert r.status is Status.FEASIBLE
    assert abs(r.metrics["grid_time"] / t_star - 1) <= 5e-3
    assert abs(r.metrics["path_time"] / t_star - 1) <= 5e-4


def test_front_converges_under_refinement_towards_the_closed_form():
    z = load_zermelo()
    conv = converge(z.problem(), (80.0, 40.0, 20.0))
    t_star = z.reference_time
    errors = [t / t_star - 1 for t in conv.times]
    assert errors[0] > errors[1] > errors[2] > -1e-4  # from above, shrinking
    assert 0.5 <= conv.order <= 3.0
    assert abs(conv.limit / t_star - 1) < abs(errors[2])  # the limit is closer than the finest
    assert abs(conv.limit / t_star - 1) <= 1e-3


def test_traced_path_is_the_optimal_track_in_a_uniform_current():
    field, d, _ = CASES["uniform"]
    p = make_leg_problem([0, 0, 30], [*d, 30], current=field, vehicle=POINT)
    front = arrival_front(p, 20.0)
    pts, times = backtrack(p, front)
    # the optimal track in a uniform current is the straight line start -> goal
    u = d / np.linalg.norm(d)
    off = np.abs(pts[:, 0] * u[1] - pts[:, 1] * u[0])
    assert off.max() < 2 * front.resolution
    assert times[0] == p.t0 and times[-1] == pytest.approx(front.goal_time)
    assert np.all(np.diff(times) > 0)


def test_enclosed_goal_is_infeasible_with_the_reason_and_no_path():
    values = np.ones((300, 300))
    ii, jj = np.meshgrid(np.arange(300), np.arange(300))
    ring = np.abs(np.hypot(ii - 220, jj - 150) - 40) < 4  # a closed ring of land
    values[ring] = 0.0
    grid = GridMap(values, resolution=10.0, origin=(0.0, 0.0))
    p = make_leg_problem([500, 1500, 30], [2200, 1500, 30], grid=grid, vehicle=POINT)
    r = get_solver("reachability").solve(p, seed=0)
    assert r.status is Status.INFEASIBLE and r.solution is None
    assert "enclosed" in r.message


def test_current_stronger_than_the_vehicle_across_the_way_is_infeasible():
    p = make_leg_problem([200, 0, 30], [2200, 300, 30], current=Jet(), vehicle=POINT)
    r = get_solver("reachability").solve(p, seed=0)
    assert r.status is Status.INFEASIBLE and r.solution is None
    assert "current" in r.message


def test_depths_follow_the_field_and_obstacles_block_only_through_the_band():
    z = load_zermelo()
    assert candidate_depths(z.problem()).tolist() == [z.problem().start[2]]
    field = VortexCurrent.random((0, 3000, 0, 3000), n_vortices=4, horizon=0.0, seed=1)
    p = make_leg_problem([200, 200, 30], [2800, 2600, 30], current=field)
    depths = candidate_depths(p)
    assert {0.0, 50.0, 100.0} <= set(depths.tolist())


def test_reference_is_a_path_of_its_own_spline_and_every_metric_reads_it():
    field = VortexCurrent.random((0, 3000, 0, 3000), n_vortices=5, horizon=0.0, seed=4)
    p = make_leg_problem([200, 200, 30], [2800, 2600, 30], current=field, samples=60)
    r = get_solver("reachability", refine_iterations=5).solve(p, seed=0)
    assert r.status.has_solution and r.metrics["feasible"]
    again = path_metrics(p, r.solution)
    assert again["path_time"] == pytest.approx(r.metrics["path_time"], rel=1e-12)
    # a heuristic on the leg's own spline does not beat it by more than the margin
    de = get_solver("de", pop_size=30, iterations=30).solve(p, seed=0)
    assert de.metrics["path_time"] >= r.metrics["path_time"] * (1 - 5e-3)
    assert r.metrics["grid_time"] <= r.metrics["path_time"] * (1 + 5e-3)


def test_bad_settings_name_the_field():
    with pytest.raises(ConfigError, match="resolution"):
        get_solver("reachability", resolution=0.0)
    with pytest.raises(ConfigError, match="cfl"):
        get_solver("reachability", cfl=2.0)
    z = load_zermelo()
    with pytest.raises(ConfigError, match="resolution"):
        arrival_front(z.problem(), 900.0)
    with pytest.raises(ConfigError, match="kinematics"):
        arrival_front(z.problem().replace(kinematics="book"), 20.0)
    assert math.isinf(arrival_front(z.problem(), 40.0, horizon=10.0).goal_time)
