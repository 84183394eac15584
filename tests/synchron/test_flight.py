"""A leg's flight: what it does when its re-plans cannot keep off what the sonar sees."""

from dataclasses import replace

import numpy as np

from armpa_opt.motion.problem import make_leg_problem
from armpa_opt.motion.solvers import get_solver
from armpa_opt.synchron import flight
from armpa_opt.synchron.forecast import CurrentKnowledge
from armpa_opt.world.obstacles import Obstacle, ObstacleSet

from .test_harness import open_water

A, B = np.array([500.0, 2000.0, 50.0]), np.array([3500.0, 2000.0, 50.0])
ROCK = ObstacleSet([Obstacle("static", [0.0], [[2000.0, 2000.0, 50.0]], radius=150.0)])


def _fly(monkeypatch, weak_replans):
    world = open_water()
    leg_flight = flight.LegFlight(
        world=world, knowledge=CurrentKnowledge(world.current, mode="foresight"),
        motion=get_solver("de", pop_size=20, iterations=20), update_period=60.0, budget=10,
        problem_options={"samples": 40, "obstacle_margin": 20.0},
    )
    # the initial plan knows nothing of the rock (1.5 km ahead, the sonar sees 300 m)
    blind = make_leg_problem(A, B, grid=world.grid, current=world.current,
                             obstacles=ObstacleSet(), vehicle=world.vehicle, samples=40)
    initial = get_solver("de", pop_size=20, iterations=30).solve(blind, seed=0)
    assert ROCK.clearance(initial.solution.points, np.zeros(40)).min() < 0  # it crosses
    if weak_replans:
        real = flight.replan

        def weak(problem_now, previous_path, solver, **kw):
            # a warm-started re-plan that never gets clear of the rock: keeps the old path
            out = real(problem_now, previous_path, solver, **kw)
            res = replace(out.result, metrics={**out.result.metrics, "collision_free": False})
            return replace(out, adopted=False, path=previous_path, result=res)

        monkeypatch.setattr(flight, "replan", weak)
    return flight.fly(leg_flight, A, B, 0.0, initial, ROCK, np.random.default_rng(1))


def test_a_full_replan_takes_over_when_the_warm_replan_stays_on_the_obstacle(monkeypatch):
    ex = _fly(monkeypatch, weak_replans=True)
    full = [e for e in ex.events if "full re-plan" in e.reason]
    assert full and full[0].adopted
    assert ex.reached and ex.collision_free
    assert ex.min_clearance_obstacles > 0


def test_warm_replans_avoid_the_obstacle_on_their_own(monkeypatch):
    ex = _fly(monkeypatch, weak_replans=False)
    assert not any("full re-plan" in e.reason for e in ex.events)
    assert any("obstacle measurement" in e.reason and e.adopted for e in ex.events)
    assert ex.reached and ex.collision_free
