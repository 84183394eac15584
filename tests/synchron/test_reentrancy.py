"""A harness keeps no state between runs: runs on one instance equal runs on fresh ones."""

import numpy as np
import pytest

from armpa_opt.mission.network import OperationNetwork, Task
from armpa_opt.synchron import Synchron, SynchronConfig
from armpa_opt.world.world import build_world

CPU_KEYS = ("cpu",)  # event details that hold CPU seconds, which vary run to run


def late_leg_world():
    # a 0.45 m/s current against S -> A makes the first leg late, so the run re-plans;
    # the obstacles make the obstacle and sensing streams matter
    return build_world(
        {
            "map": {"source": "none", "width_km": 4.0, "height_km": 4.0},
            "current": {"kind": "uniform", "u": -0.45, "v": 0.0},
            "obstacles": {"n_static": 1, "n_buoyant": 1},
        }
    )


def square_network():
    pos = [(1000, 1000, 50), (3000, 1000, 50), (3000, 3000, 50), (1000, 3000, 50)]
    edges = [(0, 1), (1, 2), (2, 3), (1, 3), (0, 3)]
    task = Task(priority=8, risk=10, duration=100)
    tasks = [task, task, task, None, None]
    return OperationNetwork(pos, edges, start=0, end=3, budget=2800.0, speed=2.5, tasks=tasks)


def make_harness(world, net, concurrent):
    return Synchron(
        world,
        net,
        mission_solver="de",
        motion_solver="de",
        config=SynchronConfig(
            objective="orienteering",
            late_tolerance=1.0,
            time_reserve=0.0,
            reserve_min=0.0,
            samples=40,
            concurrent=concurrent,
            # CPU seconds in the clock vary from run to run; keep them out to compare runs
            planning_time_in_clock=False,
        ),
        mission_options={"pop_size": 20, "iterations": 15},
        motion_options={"pop_size": 16, "iterations": 12},
    )


def outcome(res):
    """Everything a run decides, CPU and wall-clock fields left out."""
    events = [{k: v for k, v in e.to_dict().items() if k not in CPU_KEYS} for e in res.events]
    plans = [(p.start, p.start_time, p.budget, p.route, p.cost, p.reason) for p in res.plans]
    legs = [
        (lg.plan, lg.i, lg.j, lg.start_time, lg.path_time, lg.motion_cost, lg.motion_replans)
        for lg in res.legs
    ]
    return {
        "route": res.route,
        "route_time": res.route_time,
        "weight": res.weight,
        "success": res.success,
        "message": res.message,
        "plans": plans,
        "legs": legs,
        "events": events,
    }


def same_paths(a, b):
    return len(a.legs) == len(b.legs) and all(
        np.array_equal(x.path, y.path) for x, y in zip(a.legs, b.legs, strict=True)
    )


@pytest.mark.parametrize("concurrent", [False, True], ids=["sequential", "concurrent"])
def test_runs_on_one_harness_equal_a_fresh_harness(concurrent):
    world, net = late_leg_world(), square_network()
    fresh = make_harness(world, net, concurrent).run(seed=11)
    assert fresh.mission_replans >= 1  # the run exercises the re-plan step

    reused = make_harness(world, net, concurrent)
    first = reused.run(seed=11)
    other = reused.run(seed=12)  # a different mission in between must leave nothing behind
    again = reused.run(seed=11)

    assert outcome(first) == outcome(fresh)
    assert outcome(again) == outcome(fresh)
    assert same_paths(first, fresh) and same_paths(again, fresh)
    assert first.seed == again.seed == 11 and other.seed == 12
    assert not same_paths(other, fresh)
