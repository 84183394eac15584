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


def _flight(world, trigger="conflict"):
    return flight.LegFlight(
        world=world, knowledge=CurrentKnowledge(world.current, mode="foresight"),
        motion=get_solver("de", pop_size=20, iterations=20), update_period=60.0, budget=10,
        problem_options={"samples": 40, "obstacle_margin": 20.0}, obstacle_trigger=trigger,
    )


def _fly(monkeypatch, weak_replans, deadline=None):
    world = open_water()
    leg_flight = _flight(world)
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
    return flight.fly(leg_flight, A, B, 0.0, initial, ROCK, np.random.default_rng(1), deadline)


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


def _straight_flight(trigger):
    # a rock 200 m off the straight path A -> B: the sonar sees it on the way, the path
    # keeps well clear of it (its margin is 20 m), and the water is still
    world = open_water()
    aside = ObstacleSet([Obstacle("static", [0.0], [[2000.0, 2200.0, 50.0]], radius=40.0)])
    blind = make_leg_problem(A, B, grid=world.grid, current=world.current,
                             obstacles=ObstacleSet(), vehicle=world.vehicle, samples=40)
    initial = get_solver("de", pop_size=20, iterations=30).solve(blind, seed=0)
    assert aside.clearance(initial.solution.points, np.zeros(40)).min() > 100.0
    return flight.fly(_flight(world, trigger), A, B, 0.0, initial, aside,
                      np.random.default_rng(2))


def test_an_obstacle_clear_of_the_path_replans_only_with_the_change_trigger():
    quiet = _straight_flight("conflict")
    assert quiet.reached and quiet.collision_free
    assert [e.reason for e in quiet.events] == ["initial"]
    eager = _straight_flight("change")
    assert eager.reached and eager.collision_free
    # it re-plans when the rock comes into view and again when it leaves it
    seen = [e for e in eager.events if e.reason == "obstacle measurement"]
    assert len(seen) == 2


def test_deadline_gives_a_leg_up_only_when_late_and_a_way_round_fits():
    d = flight.LegDeadline(arrive_by=1000.0, back_by=500.0, speed=2.5)
    start = np.zeros(3)
    assert d.abandon(100.0, np.array([500.0, 0.0, 0.0]), start, 1000.0) == ""  # in time
    # late; back at the start at 100 + 200 = 300 s, before 500 s: given up
    why = d.abandon(100.0, np.array([500.0, 0.0, 0.0]), start, 1000.5)
    assert why.startswith("given up: arriving at 1000 s") and "500 s" in why
    # late, but back only at 100 + 1000/2.5 = 500.4 s: the leg is kept
    assert d.abandon(100.4, np.array([1000.0, 0.0, 0.0]), start, 5000.0) == ""
    assert flight.LegDeadline(1000.0, -np.inf, 2.5).abandon(0.0, start, start, 9e9) == ""


def test_a_leg_arriving_too_late_is_given_up_at_its_first_replan(monkeypatch):
    late = flight.LegDeadline(arrive_by=100.0, back_by=1e9, speed=2.5)
    ex = _fly(monkeypatch, weak_replans=False, deadline=late)
    assert not ex.reached and ex.info["failure"].startswith("given up")
    assert len(ex.events) == 2 and "obstacle measurement" in ex.events[1].reason
    assert ex.collision_free and ex.path_time < 1200 / 2.5  # it stopped short of the rock
    # without a way round the same leg is flown to its end
    stuck = flight.LegDeadline(arrive_by=100.0, back_by=-np.inf, speed=2.5)
    kept = _fly(monkeypatch, weak_replans=False, deadline=stuck)
    assert kept.reached and not kept.info["failure"]


def _peninsula():
    """A 20 m wide land spit from the bottom edge up to y = 2 km at x = 2 km, and a leg
    either side of it whose path has to turn over the spit's tip."""
    from armpa_opt.world.grid import GridMap

    world = open_water()
    yy, xx = np.mgrid[0:400, 0:400] * 10.0 + 5.0
    land = (np.abs(xx - 2000.0) < 10.0) & (yy < 2000.0)
    world = replace(world, grid=GridMap((~land).astype(float), origin=world.grid.origin,
                                        resolution=world.grid.resolution))
    a, b = np.array([1700.0, 500.0, 50.0]), np.array([2300.0, 500.0, 50.0])
    return world, a, b


def _over_the_tip(problem):
    """A path over the tip: clear of the spit along its spline, 10 samples ~400 m apart."""
    from armpa_opt.motion.metrics import make_path

    x = problem.straight().reshape(-1, 3)
    x[:, 1] += 1580.0 * np.sin(np.linspace(0.0, np.pi, len(x) + 2)[1:-1])
    return make_path(problem, x.ravel())


def test_a_path_clear_along_its_spline_can_cross_land_between_its_samples():
    from armpa_opt.motion.metrics import path_metrics

    world, a, b = _peninsula()
    problem = make_leg_problem(a, b, grid=world.grid, vehicle=world.vehicle, samples=10,
                               check_reachable=False)
    path = _over_the_tip(problem)
    assert path_metrics(problem, path.x)["min_clearance_coast"] > 0  # the spline is clear
    # the vehicle flies the chords between the samples, and the one over the tip cuts it
    assert not flight.clear_as_flown(problem, path.points)
    assert flight.clear_as_flown(problem, np.vstack([a, [1700, 2300, 50], [2300, 2300, 50], b]))


def test_an_initial_plan_that_crosses_land_between_its_samples_is_not_taken():
    from armpa_opt.synchron.leg_runner import _unplannable
    from armpa_opt.synchron.legs import LegPlanner
    from armpa_opt.synchron.seeds import SeedStreams
    from armpa_opt.synchron.settings import SynchronConfig

    world, a, b = _peninsula()
    de = get_solver("de", pop_size=20, iterations=10)
    crafted = []

    class OverTheTip:  # plans the path over the tip, with the metrics of its spline
        def solve(self, problem, seed=None):
            res = de.solve(problem, seed=seed)
            from armpa_opt.motion.metrics import path_metrics

            path = _over_the_tip(problem)
            crafted.append(path)
            return replace(res, solution=path, metrics=path_metrics(problem, path.x))

    knowledge = CurrentKnowledge(world.current, mode="foresight")
    planner = LegPlanner(world, OverTheTip(), SynchronConfig(samples=10), SeedStreams(1),
                         knowledge)
    res = planner.plan(0, a, b, 0.0, ObstacleSet(), world.current)
    assert crafted  # the planner's own plan was the path over the tip
    problem = make_leg_problem(a, b, grid=world.grid, vehicle=world.vehicle, samples=10,
                               check_reachable=False)
    # whatever the DE re-plan from scratch found, the vehicle sets out only on a path
    # that is clear as it is flown; the path over the tip is refused as it stands
    if _unplannable(res) == "":
        assert flight.clear_as_flown(problem, res.solution.points)
        assert res.solution is not crafted[0]
    else:
        assert res.metrics["clear_as_flown"] is False
