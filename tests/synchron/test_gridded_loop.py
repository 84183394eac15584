"""The closed loop in gridded currents: the flight takes the time the planner computed,
and a mission planned on a forecast dataset flies in a truth dataset (SPEC 6.1, 6.2)."""

from dataclasses import replace

import numpy as np
import pytest

from armpa_opt.motion.problem import make_leg_problem
from armpa_opt.motion.solvers import get_solver
from armpa_opt.synchron import flight, legs
from armpa_opt.synchron.forecast import CurrentKnowledge
from armpa_opt.world import VortexCurrent
from armpa_opt.world.current import ForecastCurrent
from armpa_opt.world.gridded import open_current, synthetic_pair
from armpa_opt.world.obstacles import ObstacleSet
from armpa_opt.world.world import build_world

from .test_harness import harness, open_water, square_network

A, B = np.array([500.0, 800.0, 30.0]), np.array([3400.0, 3100.0, 50.0])


def _pair(tmp_path, n=24):
    forecast, truth = synthetic_pair((0.0, 10_000.0, 0.0, 10_000.0), depths=(0.0, 50.0, 100.0),
                                     times=tuple(range(0, 14_401, 1800)), seed=4, n=n)
    paths = tmp_path / "forecast.nc", tmp_path / "truth.nc"
    forecast.to_netcdf(paths[0])
    truth.to_netcdf(paths[1])
    return paths


def _fields(tmp_path):
    vortex = VortexCurrent.random((0, 4000, 0, 4000), update_period=90.0, horizon=6000,
                                  noise=0.6, speed_max=0.9, seed=2)
    return {"vortex": vortex, "gridded": open_current(_pair(tmp_path)[1])}


@pytest.mark.parametrize("kind", ["vortex", "gridded"])
def test_the_flight_takes_the_time_its_planner_computed(tmp_path, kind):
    """In foresight, with no re-plan, flown time = planned time (one integration)."""
    world = replace(open_water(), current=_fields(tmp_path)[kind])
    problem = make_leg_problem(A, B, t0=40.0, grid=world.grid, current=world.current,
                               vehicle=world.vehicle, samples=60)
    initial = get_solver("de", pop_size=20, iterations=25).solve(problem, seed=1)
    leg = flight.LegFlight(
        world=world, knowledge=CurrentKnowledge(world.current, mode="foresight"),
        motion=get_solver("de", pop_size=20, iterations=20), update_period=1e6, budget=10,
        problem_options={"samples": 60})
    ex = flight.fly(leg, A, B, 40.0, initial, ObstacleSet(), np.random.default_rng(0))
    assert ex.reached
    planned = initial.solution.duration
    assert abs(ex.path_time - planned) <= 1e-4 * planned


def test_a_mission_planned_on_a_forecast_flies_in_the_truth(tmp_path, monkeypatch):
    fc, tr = _pair(tmp_path)
    world = build_world({
        "map": {"source": "none", "width_km": 4.0, "height_km": 4.0},
        "current": {"kind": "netcdf", "path": str(tr), "forecast": str(fc)},
        "obstacles": {"n_static": 0, "n_buoyant": 0},
    })
    assert world.forecast is not None and world.current is not world.forecast
    # (planning time out of the clock: the same mission on any machine, at any load)
    h = harness(world, square_network(budget=3600.0), mission="milp-cpsat", motion="de",
                planning_time_in_clock=False)
    seen = []
    real = legs.make_leg_problem

    def spy(*args, **kw):
        seen.append(kw["current"])
        return real(*args, **kw)

    monkeypatch.setattr(legs, "make_leg_problem", spy)
    res = h.run(seed=3)
    assert res.success and res.collisions == 0
    assert len(seen) >= len(res.legs)
    assert all(leg.reached for leg in res.legs)
    # the planners knew the forecast dataset (varying in time), never the truth
    for field in seen:
        assert isinstance(field, ForecastCurrent) and field.base is world.forecast
        assert not field.frozen
    # the flown legs took the true current's time, not the forecast's
    assert any(abs(leg.path_time - leg.planned_cost) > 1.0 for leg in res.legs)


def test_a_gridded_truth_without_forecast_issues_a_pattern_at_each_data_step(tmp_path):
    truth = open_current(_pair(tmp_path)[1])  # half-hourly steps
    k = CurrentKnowledge(truth, mode="forecast")
    assert k.update(0.0) is False  # the first pattern
    assert k.field.frozen and k.field.base_time == 0.0
    assert k.update(1799.0) is False
    assert k.update(1800.0) is True and k.field.base_time == 1800.0
    assert k.update(5000.0) is True and k.field.base_time == 3600.0
