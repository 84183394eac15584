"""What the vehicle knows and lives through: forecast and HADCP, fallbacks, failed legs, clock."""

from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np
import pytest

from armpa_opt.mission.network import OperationNetwork, Task
from armpa_opt.synchron import EventKind
from armpa_opt.synchron.edgetimes import TimedNetwork, current_travel_times
from armpa_opt.synchron.flight import FLIGHT_STEP
from armpa_opt.synchron.forecast import CurrentKnowledge, ForecastCurrent, Hadcp
from armpa_opt.world.current import CurrentField, TimeVariation, UniformCurrent

from .test_harness import harness, open_water, square_network


@dataclass(frozen=True)
class SwitchOn(CurrentField):
    """Still water until ``t_on``, then a head current in the band ``y < y_edge``."""

    time_variation: ClassVar[TimeVariation] = TimeVariation.CONTINUOUS
    t_on: float = 300.0
    u: float = -1.6
    y_edge: float = 1400.0

    def _velocity(self, pts, t):
        out = np.zeros(pts.shape)
        out[..., 0] = np.where((t >= self.t_on) & (pts[..., 1] < self.y_edge), self.u, 0.0)
        return out


@dataclass(frozen=True)
class Wall(CurrentField):
    """A band ``x0 <= x <= x1`` across the whole map where the current beats the vehicle."""

    time_variation: ClassVar[TimeVariation] = TimeVariation.STEADY
    x0: float = 1800.0
    x1: float = 2200.0
    u: float = -3.0

    def _velocity(self, pts, t):
        out = np.zeros(pts.shape)
        out[..., 0] = np.where((pts[..., 0] >= self.x0) & (pts[..., 0] <= self.x1), self.u, 0.0)
        return out


def one_leg(budget=4000.0):
    pos = [(500, 1000, 50), (3500, 1000, 50)]
    return OperationNetwork(pos, [(0, 1)], start=0, end=1, budget=budget, speed=2.5)


def with_current(field):
    """Open water with a scripted true current."""
    return replace(open_water(), current=field)


def test_forecast_holds_the_last_pattern_and_takes_in_hadcp_profiles():
    truth = SwitchOn(t_on=0.0)
    know = CurrentKnowledge(truth, hadcp=Hadcp(noise=0.0), threshold=0.1)
    assert know.field is truth  # nothing known before the first pattern
    know.update(0.0)
    p = np.array([[1500.0, 1000.0, 50.0]])
    assert isinstance(know.field, ForecastCurrent)
    assert know.field.time_variation is TimeVariation.STEADY
    np.testing.assert_allclose(know.field.velocity(p), [[-1.6, 0, 0]])  # pattern = truth at 0
    late = SwitchOn(t_on=100.0)
    know = CurrentKnowledge(late, hadcp=Hadcp(noise=0.0), threshold=0.1)
    know.update(0.0)
    np.testing.assert_allclose(know.field.velocity(p, 500.0), 0.0)  # persistence
    departure = know.measure(np.array([1000.0, 1000.0, 50.0]), np.array([1.0, 0, 0]), 500.0,
                             np.random.default_rng(0))
    assert departure == pytest.approx(1.6)
    # at a measured bin the forecast now reads close to the truth; far away it is unchanged
    assert know.field.velocity(p)[0, 0] < -1.2
    np.testing.assert_allclose(know.field.velocity(np.array([[1500.0, 5000.0, 50.0]])), 0.0,
                               atol=1e-6)
    foresight = CurrentKnowledge(late, mode="foresight")
    foresight.update(0.0)
    assert foresight.field is late
    assert foresight.measure(p[0], np.array([1.0, 0, 0]), 500.0, np.random.default_rng(0)) == 0


def test_current_switched_on_mid_leg_is_learnt_from_the_hadcp_and_the_leg_arrives():
    world = with_current(SwitchOn())
    net = one_leg()
    res = harness(world, net, motion="de", planning_time_in_clock=False).run(seed=4)
    assert res.success, res.message
    leg = res.legs[0]
    # planned on still water (the pattern at departure), flown against the current
    start = next(e for e in res.events if e.kind is EventKind.LEG_START)
    assert start.detail["planned_time"] == pytest.approx(3000 / 2.5, rel=0.05)
    assert leg.path_time > 1.1 * start.detail["planned_time"]
    replans = [e for e in res.events if e.kind is EventKind.MOTION_REPLAN]
    assert replans and all(e.time >= 300.0 for e in replans)
    assert any("current measured" in e.detail["reason"] for e in replans)
    assert not any("current step" in e.detail["reason"] for e in replans)
    # with foresight the same leg is planned on the switched-on current from the start
    seen = harness(world, net, motion="de", planning_time_in_clock=False,
                   current_knowledge="foresight").run(seed=4)
    assert seen.success
    assert not any("current measured" in e.detail.get("reason", "") for e in seen.events)


def resume_world():
    return with_current(UniformCurrent(u=0.8))


def resume_network(budget=1250.0):
    """S -> A -> D along a following current; a task on the detour A -> B -> D."""
    pos = [(500, 2000, 50), (2500, 2000, 50), (3500, 2000, 50), (3000, 2300, 50)]
    edges = [(0, 1), (1, 2), (1, 3), (3, 2)]
    tasks = [None, None, Task(priority=9, risk=10, duration=100), None]
    return OperationNetwork(pos, edges, start=0, end=2, budget=budget, speed=2.5, tasks=tasks)


def test_a_fallback_is_retried_and_the_task_is_taken_up_again():
    world, net = resume_world(), resume_network()
    # the mission model (mean of both directions along the current) says nothing fits
    timed = TimedNetwork(net, current_travel_times(net, world.current, 0.0, 2.5))
    assert timed.shortest_time() > net.budget
    res = harness(world, net, planning_time_in_clock=False).run(seed=1)
    kinds = [e.kind for e in res.events]
    assert kinds.index(EventKind.FALLBACK) < kinds.index(EventKind.TASK_DONE)
    assert res.plans[0].reason == "fallback"
    assert res.plans[1].reason == "resume after fallback" and res.plans[1].start == 1
    assert res.success, res.message
    assert res.tasks == 1 and res.route == (0, 1, 3, 2)


def test_a_leg_the_current_makes_impossible_fails_with_its_event():
    world = with_current(Wall())
    net = one_leg()
    res = harness(world, net, motion="de", planning_time_in_clock=False).run(seed=2)
    assert not res.success
    failed = [e for e in res.events if e.kind is EventKind.LEG_FAILED]
    assert len(failed) == 1
    assert "current" in failed[0].detail["reason"]
    # the vehicle stopped at the wall, not past it, and flew back to S
    assert failed[0].detail["position"][0] <= Wall.x0 + FLIGHT_STEP
    leg = res.legs[0]
    assert not leg.reached and leg.failure and leg.weight == 0
    assert np.all(leg.path[:, 0] <= Wall.x0 + FLIGHT_STEP)
    assert np.linalg.norm(leg.path[-1] - net.positions[0]) < 1.0
    assert res.events[-1].kind is EventKind.FAILURE
    assert "failed" in res.message


@pytest.mark.parametrize("on", [True, False])
def test_planning_time_advances_the_clock_only_when_on(on):
    world, net = open_water(), square_network()
    res = harness(world, net, planning_time_in_clock=on).run(seed=1)
    assert res.success
    flown = sum(lg.path_time + lg.task_time for lg in res.legs)
    if on:
        # sequential: the vehicle waits for each plan's CPU time at its waypoint (7-2)
        cpu_waited = res.cpu_mission + sum(lg.wait_time for lg in res.legs)
        assert res.planning_wait == pytest.approx(cpu_waited, rel=1e-9)
        assert res.planning_wait > 0
        assert res.route_time == pytest.approx(flown + res.planning_wait, rel=1e-9)
    else:
        assert res.planning_wait == 0
        assert res.route_time == pytest.approx(flown, rel=1e-9)


def test_leg_motion_cost_is_the_flown_paths():
    # the switched-on current makes the flight slower than the plan made on still water
    world = with_current(SwitchOn())
    res = harness(world, one_leg(), motion="de", planning_time_in_clock=False).run(seed=4)
    leg = res.legs[0]
    penalties = leg.motion_cost - leg.path_time
    assert penalties >= 0 and leg.motion_cost > leg.planned_cost
    assert set(leg.violations) >= {"pitch", "ground_speed", "obstacle"}


def test_loop_factor_of_the_study_task_overrides_and_validates():
    from armpa_opt.core.errors import ConfigError
    from armpa_opt.studies.tasks.loop import _loop_overrides, _with_loop
    from armpa_opt.synchron.settings import SynchronConfig

    assert _loop_overrides("default") == {}
    parsed = _loop_overrides("edge_times=still_water; planning_time_in_clock=false; "
                             "update_period=120")
    assert parsed == {"edge_times": "still_water", "planning_time_in_clock": False,
                      "update_period": 120.0}
    loop = _with_loop(SynchronConfig(), parsed)
    assert loop.edge_times == "still_water" and not loop.planning_time_in_clock
    with pytest.raises(ConfigError, match="unknown"):
        _with_loop(SynchronConfig(), {"nope": 1.0})
    with pytest.raises(ConfigError):
        _with_loop(SynchronConfig(), {"current_knowledge": "psychic"})
