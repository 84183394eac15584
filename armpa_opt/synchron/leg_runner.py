"""The motion layer of the Synchron loop: plan a leg's path, fly it, fail it (book 7.2).

:class:`LegRunner` takes the next leg of the route: it has the path planned (or
collects the one planned ahead), waits and plans again while the path crosses
land or a sensed obstacle, gives the leg up when its path arrives too late for
the mission, flies it in the true world with in-leg re-planning, and on failure
flies back to the leg's start; each outcome goes into the run's state and its
timeline.
"""

from __future__ import annotations

import time

import numpy as np

from armpa_opt.core.errors import ArmpaError
from armpa_opt.core.result import SolveResult
from armpa_opt.mission.network import OperationNetwork
from armpa_opt.motion.replan import LegExecution
from armpa_opt.synchron.events import Event, EventKind
from armpa_opt.synchron.flight import LegDeadline, joined, standing
from armpa_opt.synchron.legs import (
    Leg,
    LegPlanner,
    Prefetcher,
    flown_cost,
    leg_record,
    planned_duration,
)
from armpa_opt.synchron.mission_planner import MissionPlanner, fastest
from armpa_opt.synchron.settings import SynchronConfig
from armpa_opt.synchron.state import MissionState

__all__ = ["LegRunner"]


class LegRunner:
    """Flies the legs of a mission on ``network`` with the loop's settings.

    Args:
        network: The mission's operation network (positions, T_nabla, speed).
        config: The loop's settings (retries, deadlines, planning time in the clock).
        mission: The mission planner (its time reserve sets when a leg is given up).
    """

    def __init__(self, network: OperationNetwork, config: SynchronConfig,
                 mission: MissionPlanner):
        self.network, self.config, self.mission = network, config, mission

    def fly(
        self, state: MissionState, planner: LegPlanner, prefetch: Prefetcher | None
    ) -> bool:
        """Plan (or collect) the next leg's path, fly it and move on; whether it reached j.

        A leg that cannot be planned or flown fails with a LEG_FAILED event; the vehicle
        then flies back to ``i`` (the route is dropped if it cannot).
        """
        cfg = self.config
        leg = state.next_leg()
        w0 = time.perf_counter()
        truth, initial = planner.initial(leg, prefetch)
        blocked = time.perf_counter() - w0
        state.waiting += blocked
        cpu_plan = initial.stats.cpu_time if isinstance(initial, SolveResult) else 0.0
        # (7-2) the vehicle departs once its path is planned: the planner's CPU time when
        # it plans now, the time it was blocked when the path was planned ahead
        wait = (blocked if cfg.concurrent else cpu_plan) if cfg.planning_time_in_clock else 0.0
        depart = leg.start_time + wait
        # the vehicle does not set out along a path into land or a sensed obstacle: it
        # waits and plans again (obstacles move on, the pattern may change), then gives up
        why, attempt = _unplannable(initial), 0
        budget = self.network.budget
        while why and attempt < cfg.leg_retries and depart + cfg.retry_wait < budget:
            attempt += 1
            state.cpu_motion += cpu_plan
            detail = {"to": leg.j, "reason": why, "attempt": attempt, "wait": cfg.retry_wait}
            state.emit(Event(depart, EventKind.LEG_RETRY, leg.i, detail))
            initial = planner.retry(leg, truth, depart + cfg.retry_wait, attempt)
            cpu_plan = initial.stats.cpu_time if isinstance(initial, SolveResult) else 0.0
            step = cfg.retry_wait + (cpu_plan if cfg.planning_time_in_clock else 0.0)
            wait += step
            depart += step
            why = _unplannable(initial)
        if why:
            state.cpu_motion += cpu_plan
            self._fail(state, planner, leg, why, depart, wait)
            return False
        deadline = self._deadline(state, leg) if cfg.abandon_late_legs else None
        if deadline is not None:
            # a path that already arrives too late for the mission is not set out on
            why = deadline.abandon(depart, leg.start, leg.start,
                                   depart + planned_duration(initial))
            if why:
                state.cpu_motion += cpu_plan
                self._fail(state, planner, leg, why, depart, wait)
                return False
        detail = {"to": leg.j, "expected": leg.expected, "planned_time": planned_duration(initial)}
        state.emit(Event(depart, EventKind.LEG_START, leg.i, detail))
        if prefetch is not None and state.position + 2 < len(state.route):
            # plan the next leg while this one is flown (book: layers run concurrently)
            j2 = state.route[state.position + 2]
            t_next = depart + planned_duration(initial) + leg.task_time
            b2 = self.network.positions[j2]
            prefetch.submit(leg.index + 1, leg.j, j2, leg.goal, b2, t_next)
        ex = planner.fly(leg, truth, initial, depart, deadline)
        state.cpu_motion += ex.cpu_time
        _emit_flight(state, leg, ex, depart)
        if not ex.reached:
            reason = ex.info.get("failure") or "goal not reached"
            self._fail(state, planner, leg, reason, depart, wait, ex)
            return False
        cost, viol = flown_cost(planner, leg.start, leg.goal, depart, ex)
        record = leg_record(leg, ex, wait=wait, cost=cost, violations=viol)
        state.complete(record, leg.model_travel)
        _emit_arrival(state, leg, depart + ex.path_time)
        return True

    def _deadline(self, state: MissionState, leg: Leg) -> LegDeadline:
        """When the leg about to be flown is given up (see :class:`LegDeadline`).

        The ways on and round are the fastest by the current plan's edge times, failed
        legs' edges left out; the way back to ``i`` is timed at |v| over the plan's
        observed-speed factor.
        """
        net, net0 = state.plan_net, self.network
        skip = {frozenset(e) for e in state.blocked}
        onward, _ = fastest(net, leg.j, net0.end, skip)
        around, _ = fastest(net, leg.i, net0.end, skip | {frozenset((leg.i, leg.j))})
        reserve = self.mission.reserve(net0.budget - state.time)
        return LegDeadline(
            arrive_by=net0.budget - leg.task_time - onward,
            back_by=net0.budget - reserve - around,
            speed=net0.speed / max(state.kappa, 1e-9),
        )

    def _fail(
        self,
        state: MissionState,
        planner: LegPlanner,
        leg: Leg,
        reason: str,
        depart: float,
        wait: float,
        ex: LegExecution | None = None,
    ) -> None:
        """A leg that cannot be made good: its event, the flight back to ``i``, the record."""
        planner_pos = np.asarray(
            ex.info.get("final_position", leg.start) if ex is not None else leg.start, float
        )
        t_stop = depart + (ex.path_time if ex is not None else 0.0)
        detail = {"to": leg.j, "reason": reason, "position": planner_pos.tolist()}
        state.emit(Event(t_stop, EventKind.LEG_FAILED, leg.i, detail))
        back, why = True, ""
        flight = ex
        if ex is not None and np.linalg.norm(planner_pos - leg.start) > 1.0:
            ret, why = planner.fly_back(leg, planner_pos, t_stop)
            back = ret is not None and ret.reached
            if ret is not None:
                state.cpu_motion += ret.cpu_time
                flight = joined(ex, ret)
        if not back:
            state.message = f"leg {leg.i}->{leg.j} failed ({reason}); {why}"
        if flight is None:
            truth = planner.truth(leg.index, leg.start, leg.goal, leg.start_time)
            flight = standing(leg.start, depart, truth)
        cost, viol = flown_cost(planner, leg.start, leg.goal, depart, flight)
        record = leg_record(leg, flight, wait=wait, cost=cost, violations=viol, failure=reason)
        state.abort(record, back)
        if back:
            state.emit(Event(state.time, EventKind.ARRIVAL, leg.i, {"returned": True}))


def _unplannable(initial: SolveResult | ArmpaError) -> str:
    """Why a leg's initial path cannot be flown, or ``""`` if it can."""
    if isinstance(initial, ArmpaError) or initial.solution is None:
        why = str(initial) if isinstance(initial, ArmpaError) else initial.status.value
        return f"no path could be planned: {why}"
    crossing = _crossing(initial)
    return f"no collision-free path: {crossing}" if crossing else ""


def _crossing(res: SolveResult) -> str:
    """What a planned path crosses (the coast, a sensed obstacle), or ``""`` if nothing."""
    what = []
    for key, name in (("min_clearance_coast", "the coast"),
                      ("min_clearance_obstacles", "a sensed obstacle")):
        clearance = res.metrics.get(key)
        if clearance is not None and float(clearance) < 0:
            what.append(f"{name} by {-float(clearance):.0f} m")
    if not what and res.metrics.get("clear_as_flown") is False:
        what.append("the coast or a sensed obstacle between its samples")
    return " and ".join(what)


def _emit_flight(state: MissionState, leg: Leg, ex: LegExecution, depart: float) -> None:
    """The timeline of a flight: adopted motion re-plans and a collision."""
    for ev in ex.events:
        if ev.reason != "initial" and ev.adopted:
            detail = {
                "reason": ev.reason,
                "previous_cost": ev.previous_cost,
                "new_cost": ev.new_cost,
            }
            state.emit(Event(ev.time, EventKind.MOTION_REPLAN, leg.j, detail))
    if not ex.collision_free:
        detail = {
            "min_clearance_coast": ex.min_clearance_coast,
            "min_clearance_obstacles": ex.min_clearance_obstacles,
        }
        state.emit(Event(depart + ex.path_time, EventKind.COLLISION, leg.j, detail))


def _emit_arrival(state: MissionState, leg: Leg, t_arrive: float) -> None:
    """Arrival at ``j`` and the task done there."""
    state.emit(Event(t_arrive, EventKind.ARRIVAL, leg.j, {"path_time": t_arrive - leg.start_time}))
    if leg.has_task:
        detail = {"edge": [leg.i, leg.j], "duration": leg.task_time, "weight": leg.weight}
        state.emit(Event(t_arrive + leg.task_time, EventKind.TASK_DONE, leg.j, detail))
