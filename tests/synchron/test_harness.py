"""The Synchron closed loop on scripted worlds with known answers."""

import math

import numpy as np
import pytest

from armpa_opt.core.errors import ConfigError
from armpa_opt.core.registry import UnknownNameError
from armpa_opt.mission.evaluate import check_route
from armpa_opt.mission.network import OperationNetwork, Task
from armpa_opt.synchron import EventKind, Synchron, SynchronConfig
from armpa_opt.world.world import build_world

SMALL_MOTION = {"pop_size": 16, "iterations": 12}
SMALL_MISSION = {"pop_size": 20, "iterations": 15}


def open_water(current=None):
    cfg = {
        "map": {"source": "none", "width_km": 4.0, "height_km": 4.0},
        "current": current or {"kind": "none"},
        "obstacles": {"n_static": 0, "n_buoyant": 0},
    }
    return build_world(cfg)


def square_network(budget=2800.0):
    """S=0 -> A=1 -> B=2 -> D=3 around a 2 km square, plus the diagonal A-D and S-D."""
    pos = [(1000, 1000, 50), (3000, 1000, 50), (3000, 3000, 50), (1000, 3000, 50)]
    edges = [(0, 1), (1, 2), (2, 3), (1, 3), (0, 3)]
    tasks = [
        Task(priority=8, risk=10, duration=100),
        Task(priority=9, risk=10, duration=100),
        Task(priority=9, risk=10, duration=100),
        None,
        None,
    ]
    return OperationNetwork(pos, edges, start=0, end=3, budget=budget, speed=2.5, tasks=tasks)


def harness(world, net, mission="milp-cpsat", motion="de", **cfg):
    opts = {
        "objective": "orienteering",
        "late_tolerance": 1.0,
        "time_reserve": 0.0,
        "reserve_min": 0.0,
        "samples": 40,
        **cfg,
    }
    return Synchron(
        world,
        net,
        mission_solver=mission,
        motion_solver=motion,
        config=SynchronConfig(**opts),
        mission_options=SMALL_MISSION if mission in ("de", "pso", "bbo") else None,
        motion_options=SMALL_MOTION if motion in ("de", "pso", "bbo") else None,
    )


def test_late_leg_triggers_exactly_one_mission_replan():
    # a 0.45 m/s current against the first leg (S -> A, along +x) makes it late;
    # from A only the diagonal A -> D still fits the remaining time (the cross
    # current stays below the 0.5 m/s sway limit on every leg)
    world = open_water({"kind": "uniform", "u": -0.45, "v": 0.0})
    net = square_network()
    res = harness(world, net).run(seed=3)
    assert res.plans[0].route == (0, 1, 2, 3)
    assert res.mission_replans == 1
    replan = res.plans[1]
    assert replan.start == 1 and replan.route[0] == 1
    assert replan.route == (1, 3)
    # the traversed edge is gone from the re-planned network: the new route never uses it
    assert (0, 1) not in set(zip(replan.route, replan.route[1:], strict=False))
    late = [e for e in res.events if e.kind is EventKind.MISSION_REPLAN]
    assert len(late) == 1 and late[0].node == 1
    # the first leg took the closed-form time against the current: 2000 / (2.5 - 0.45)
    assert res.legs[0].path_time == pytest.approx(2000 / 2.05, rel=5e-3)
    assert res.success and res.route == (0, 1, 3)


@pytest.mark.parametrize("trigger, replans", [("slack", 0), ("late", 1)])
def test_a_late_leg_the_plan_can_absorb_replans_only_on_the_strict_trigger(trigger, replans):
    # the same late first leg, with 600 s more: the route ahead, projected at the speed
    # observed on it, still ends by T_nabla
    world = open_water({"kind": "uniform", "u": -0.45, "v": 0.0})
    res = harness(world, square_network(budget=3400.0), replan_trigger=trigger).run(seed=3)
    assert res.plans[0].route == (0, 1, 2, 3)
    assert res.legs[0].late and res.late_legs >= 1
    assert res.mission_replans == replans and res.success
    if trigger == "slack":  # the first plan is flown to its end
        assert res.route == (0, 1, 2, 3)
    else:  # re-planned at A, on the slower observed speed
        assert res.plans[1].start == 1


def test_benign_world_keeps_the_first_plan():
    world = open_water()
    net = square_network()
    res = harness(world, net).run(seed=1)
    assert res.mission_replans == 0
    assert res.route == res.plans[0].route == (0, 1, 2, 3)
    assert not any(e.kind is EventKind.MISSION_REPLAN for e in res.events)
    assert res.success


@pytest.mark.parametrize(
    "mission, motion",
    [("milp-cpsat", "nlp-ipopt"), ("pso", "bbo"), ("de", "de")],
)
def test_solver_pairs_run_through_the_same_loop(mission, motion):
    world = open_water({"kind": "uniform", "u": 0.3, "v": -0.2})
    net = square_network(budget=3400.0)
    res = harness(world, net, mission=mission, motion=motion).run(seed=5)
    check_successful_run(res, net)
    assert res.mission_solver == mission and res.motion_solver == motion


def check_successful_run(res, net):
    assert res.success, res.message
    assert res.route_time <= res.budget
    assert res.collisions == 0
    assert check_route(net, list(res.route)) == []
    # time accounting: planning waits (7-2), leg travel and task time add up to T_R
    total = sum(lg.elapsed for lg in res.legs) + sum(p.wait_time for p in res.plans)
    assert total == pytest.approx(res.route_time, rel=1e-9)
    assert [lg.i for lg in res.legs] + [res.legs[-1].j] == list(res.route)
    assert res.tasks == sum(lg.has_task for lg in res.legs)
    assert math.isfinite(res.total_cost)


def test_determinism_by_seed_sequential_and_concurrent():
    world = build_world(
        {
            "map": {"source": "none", "width_km": 4.0, "height_km": 4.0},
            "current": {"kind": "vortices", "count": 5, "speed_max": 0.4},
            "obstacles": {"n_static": 1, "n_buoyant": 1},
        }
    )
    net = square_network(budget=3400.0)
    # CPU seconds in the clock vary from run to run; keep them out to compare runs
    fixed = {"planning_time_in_clock": False}
    for concurrent in (False, True):
        a = harness(world, net, mission="de", concurrent=concurrent, **fixed).run(seed=11)
        b = harness(world, net, mission="de", concurrent=concurrent, **fixed).run(seed=11)
        assert a.route == b.route and a.route_time == b.route_time
        assert [p.route for p in a.plans] == [p.route for p in b.plans]
        assert all(np.array_equal(x.path, y.path) for x, y in zip(a.legs, b.legs, strict=True))
        c = harness(world, net, mission="de", concurrent=concurrent, **fixed).run(seed=12)
        assert any(
            not np.array_equal(x.path, y.path) for x, y in zip(a.legs, c.legs, strict=False)
        )


def test_concurrent_mode_reports_its_waiting_time():
    world = open_water()
    net = square_network()
    seq = harness(world, net, concurrent=False).run(seed=2)
    con = harness(world, net, concurrent=True).run(seed=2)
    assert con.concurrent and not seq.concurrent
    # the concurrent run only waits for the first leg's plan and whatever is not hidden
    assert 0 <= con.waiting_time and 0 < seq.waiting_time
    assert con.route == seq.route


def test_event_timeline_is_ordered_and_json_ready(tmp_path):
    import json

    world = open_water({"kind": "uniform", "u": -0.45, "v": 0.0})
    res = harness(world, square_network()).run(seed=3)
    times = [e.time for e in res.events]
    assert times == sorted(times)
    kinds = [e.kind for e in res.events]
    assert kinds[0] is EventKind.MISSION_PLAN and kinds[-1] is EventKind.SUCCESS
    assert kinds.count(EventKind.ARRIVAL) == len(res.legs)
    path = res.save_json(tmp_path / "m.json")
    data = json.loads(path.read_text())
    assert data["mission_replans"] == 1 and len(data["legs"]) == len(res.legs)


def test_unknown_solver_name_lists_the_registered_ones():
    with pytest.raises(UnknownNameError, match="milp-cpsat"):
        harness(open_water(), square_network(), mission="cplex")
    with pytest.raises(UnknownNameError, match="nlp-ipopt"):
        harness(open_water(), square_network(), motion="rrt")


def test_budget_that_cannot_reach_destination_is_rejected_before_running():
    with pytest.raises(ConfigError, match="budget"):
        harness(open_water(), square_network(budget=500.0))


def test_start_on_land_is_rejected():
    world = build_world({"obstacles": {"n_static": 0, "n_buoyant": 0}})  # Whitsunday map
    land = np.argwhere(world.grid.values == 0)[0]
    x0, y0 = world.grid.origin
    xy = (
        x0 + (land[1] + 0.5) * world.grid.resolution,
        y0 + (land[0] + 0.5) * world.grid.resolution,
    )
    water = np.argwhere(world.grid.values == 1)[0]
    wxy = (
        x0 + (water[1] + 0.5) * world.grid.resolution,
        y0 + (water[0] + 0.5) * world.grid.resolution,
    )
    net = OperationNetwork([(*xy, 10), (*wxy, 10)], [(0, 1)], start=0, end=1, budget=1e5)
    with pytest.raises(ConfigError, match="start"):
        Synchron(world, net)


def test_time_reserve_is_withheld_from_the_mission_planner():
    # S-A-B-D takes 2700 s of the 2800 s model budget; a 5 % reserve leaves 2660 s
    world = open_water()
    res = harness(world, square_network(), time_reserve=0.05).run(seed=1)
    assert res.plans[0].route != (0, 1, 2, 3)
    assert res.plans[0].route_time <= 0.95 * 2800
    assert res.success


def test_reserve_floor_is_withheld_when_the_fraction_is_smaller():
    # no fractional reserve, but 150 s always held back: S-A-B-D (2700 s) no longer fits
    world = open_water()
    res = harness(world, square_network(), time_reserve=0.0, reserve_min=150.0).run(seed=1)
    assert res.plans[0].route != (0, 1, 2, 3)
    assert res.plans[0].route_time <= 2800 - 150
    assert res.success


def test_objective_follows_the_mission_solver_capabilities():
    # the loop asks for the book's C_R; CP-SAT certifies the orienteering objective only
    h = harness(open_water(), square_network(), objective="book")
    assert h.objective == "orienteering"
    assert (
        harness(open_water(), square_network(), mission="de", objective="book").objective == "book"
    )


def test_unknown_solver_setting_names_the_field():
    with pytest.raises(ConfigError, match="popsize"):
        Synchron(open_water(), square_network(), mission_options={"popsize": 3})


def test_a_leg_with_no_collision_free_path_fails_before_departure_and_is_replanned():
    # a land wall across the whole map at x = 2 km: A (and B) cannot be reached from S
    # without crossing it, so the vehicle must not set out; the mission goes S -> D
    from dataclasses import replace

    from armpa_opt.world.grid import GridMap

    world = open_water()
    values = np.ones(world.grid.shape)
    values[:, 195:205] = 0.0
    world = replace(world, grid=GridMap(values, origin=world.grid.origin,
                                        resolution=world.grid.resolution))
    res = harness(world, square_network(5000.0), retry_wait=60.0).run(seed=2)
    failed = [e for e in res.events if e.kind is EventKind.LEG_FAILED]
    assert failed and failed[0].node == 0 and failed[0].detail["to"] == 1
    assert failed[0].detail["reason"].startswith("no collision-free path: the coast by")
    # planned again twice (the default leg_retries) after a minute's wait each, then given up
    retries = [e for e in res.events if e.kind is EventKind.LEG_RETRY]
    assert [e.detail["attempt"] for e in retries] == [1, 2]
    assert all(e.detail["reason"].startswith("no collision-free path") for e in retries)
    assert failed[0].time >= retries[-1].time + 60.0 >= retries[0].time + 120.0
    assert res.legs[0].wait_time >= 120.0
    assert res.collisions == 0 and not any(lg.collision for lg in res.legs)
    assert res.route == (0, 3) and res.success
    # without retries the leg fails at once
    res0 = harness(world, square_network(5000.0), leg_retries=0).run(seed=2)
    assert not any(e.kind is EventKind.LEG_RETRY for e in res0.events)
    assert res0.legs[0].wait_time < 60.0 and res0.success


def test_a_leg_planned_again_after_a_wait_is_flown(monkeypatch):
    # the first plan of the first leg is made to cross a sensed obstacle; the plan made
    # after the wait is the planner's own, and the vehicle sets out along it
    from dataclasses import replace

    from armpa_opt.synchron import legs

    real = legs.LegPlanner.plan
    calls = []

    def plan(self, index, a, b, t0, truth, current, attempt=0):
        res = real(self, index, a, b, t0, truth, current, attempt)
        calls.append((index, t0, attempt))
        if index == 0 and attempt == 0:
            metrics = {**res.metrics, "min_clearance_obstacles": -25.0}
            res = replace(res, metrics=metrics)
        return res

    monkeypatch.setattr(legs.LegPlanner, "plan", plan)
    res = harness(open_water(), square_network(4000.0), retry_wait=90.0).run(seed=3)
    kinds = [e.kind for e in res.events]
    first = kinds.index(EventKind.LEG_RETRY)
    assert kinds[first + 1] is EventKind.LEG_START
    assert kinds.count(EventKind.LEG_RETRY) == 1 and EventKind.LEG_FAILED not in kinds
    assert calls[0][0] == 0 and calls[1][0] == 0 and calls[1][2] == 1
    assert calls[1][1] >= calls[0][1] + 90.0
    assert res.legs[0].wait_time >= 90.0 and not res.legs[0].failure
    assert res.success


def test_a_failed_leg_with_no_way_on_goes_home_through_visited_waypoints(monkeypatch):
    # S -> A carries the task; from A the only edge onward (A -> D) cannot be planned
    # clear, and A's other edge leads back to S, already visited: the way home revisits S
    from dataclasses import replace

    from armpa_opt.synchron import legs

    real = legs.LegPlanner.plan

    def plan(self, index, a, b, t0, truth, current, attempt=0):
        res = real(self, index, a, b, t0, truth, current, attempt)
        if np.allclose(a, [1000, 3000, 50]) and np.allclose(b, [3000, 1000, 50]):
            res = replace(res, metrics={**res.metrics, "min_clearance_obstacles": -30.0})
        return res

    monkeypatch.setattr(legs.LegPlanner, "plan", plan)
    pos = [(1000, 1000, 50), (1000, 3000, 50), (3000, 1000, 50)]
    tasks = [Task(priority=9, risk=10, duration=100), None, None]
    net = OperationNetwork(pos, [(0, 1), (1, 2), (0, 2)], start=0, end=2, budget=5000.0,
                           speed=2.5, tasks=tasks)
    res = harness(open_water(), net, leg_retries=0).run(seed=4)
    assert res.plans[0].route == (0, 1, 2)
    failed = [e for e in res.events if e.kind is EventKind.LEG_FAILED]
    assert [(e.node, e.detail["to"]) for e in failed] == [(1, 2)]
    fallback = [e for e in res.events if e.kind is EventKind.FALLBACK]
    assert fallback and fallback[0].detail["route"] == [1, 0, 2]
    assert not any(e.kind is EventKind.FAILURE for e in res.events)
    assert res.success and res.route[-3:] == (1, 0, 2)
    assert res.tasks == 1


def test_a_leg_whose_path_arrives_too_late_is_given_up_before_departure(monkeypatch):
    # the first leg's plan is made to take 3000 s: arriving at A then leaves no time for
    # its task and the way on (A -> D, 1131 s) within 2800 s, while S -> D (800 s) fits
    from dataclasses import replace

    from armpa_opt.synchron import legs

    real = legs.LegPlanner.plan

    def plan(self, index, a, b, t0, truth, current, attempt=0):
        res = real(self, index, a, b, t0, truth, current, attempt)
        if index == 0:
            p = res.solution
            slow = p.times[0] + (p.times - p.times[0]) * 3000.0 / p.duration
            res = replace(res, solution=replace(p, times=slow))
        return res

    monkeypatch.setattr(legs.LegPlanner, "plan", plan)
    res = harness(open_water(), square_network()).run(seed=3)
    assert res.plans[0].route == (0, 1, 2, 3)
    failed = [e for e in res.events if e.kind is EventKind.LEG_FAILED]
    assert [(e.node, e.detail["to"]) for e in failed] == [(0, 1)]
    assert failed[0].detail["reason"].startswith("given up: arriving at 3")
    starts = [e for e in res.events if e.kind is EventKind.LEG_START]
    assert [e.detail["to"] for e in starts] == [3]  # it never set out towards A
    assert res.route == (0, 3) and res.success
    # with the option off the vehicle sets out along the slow plan
    res_off = harness(open_water(), square_network(), abandon_late_legs=False).run(seed=3)
    assert not any(e.kind is EventKind.LEG_FAILED for e in res_off.events)
    assert res_off.legs[0].j == 1


def test_a_collision_is_an_event_and_the_message_names_the_leg(monkeypatch):
    # a rock on the straight way S -> A that the sonar (1 m range) never sees
    from armpa_opt.synchron import legs
    from armpa_opt.world.obstacles import Obstacle, ObstacleSet

    rock = ObstacleSet([Obstacle("static", [0.0], [[2000.0, 1000.0, 50.0]], radius=150.0)])
    real = legs.LegPlanner.truth

    def truth(self, index, a, b, t0):
        on_sa = np.allclose(a, [1000, 1000, 50]) and np.allclose(b, [3000, 1000, 50])
        return rock if on_sa else real(self, index, a, b, t0)

    monkeypatch.setattr(legs.LegPlanner, "truth", truth)
    world = build_world({
        "map": {"source": "none", "width_km": 4.0, "height_km": 4.0},
        "current": {"kind": "none"},
        "obstacles": {"n_static": 0, "n_buoyant": 0, "sonar_range": 1.0},
    })
    res = harness(world, square_network(4000.0)).run(seed=3)
    assert res.legs[0].i == 0 and res.legs[0].j == 1 and res.legs[0].collision
    assert res.legs[0].min_clearance_obstacles < 0.0
    hits = [e for e in res.events if e.kind is EventKind.COLLISION]
    assert hits and hits[0].node == 1
    assert not res.success and res.collisions >= 1
    depth = -res.legs[0].min_clearance_obstacles
    assert res.message.startswith(f"collision on leg 0->1 (an obstacle by {depth:.1f} m)")

