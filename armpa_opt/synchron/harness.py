"""The Synchron module: ARMPA's closed loop of mission and motion planning (book 7.2).

1. The mission planner plans a route from the current waypoint within the
   remaining available time T_nabla.
2. Each leg i -> j is planned by the motion planner in the leg's window at the
   current simulated time and flown while the world evolves (current steps,
   obstacles move, sonar pings), with in-leg motion re-planning (SPEC 3.5).
3. On reaching j the leg's time T_p (+ task duration) is compared with the
   mission model's expectation T_eps = t_ij. A late leg triggers a mission
   re-plan from j with the elapsed time subtracted and the traversed edges and
   visited waypoints removed.
4. The loop ends at D. When no route fits the time left the vehicle heads
   for D along the fastest route (tasks skipped), but it tries to plan again
   at every waypoint on the way and takes tasks up again when a route fits.
   A leg the vehicle cannot make good against the current fails: it flies
   back to the leg's start, the edge is left out and the mission is re-planned
   (or falls back) from there.

What the planners know of the current is kept apart from the truth
(:mod:`armpa_opt.synchron.forecast`): by default they plan on the last pattern
corrected by the HADCP, and the mission model's t_ij are the forecast current's
travel times along the edges (:mod:`armpa_opt.synchron.edgetimes`). Planning time
counts in the mission clock (7-2): the vehicle waits at a waypoint for its
mission re-plan and its next leg's path.

The harness only knows solvers through the layer registries, so any mission
solver runs with any motion solver. A run's state is a
:class:`~armpa_opt.synchron.state.MissionState` stepped by the harness's small
steps (plan, fly a leg, check lateness, re-plan, fall back); the motion layer of
a leg, with the concurrent mode's prefetch, is in :mod:`armpa_opt.synchron.legs`,
C_nabla (7-3) in :mod:`armpa_opt.synchron.cost` and the named seed streams in
:mod:`armpa_opt.synchron.seeds`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from contextlib import nullcontext
from dataclasses import replace
from typing import Any

import networkx as nx
import numpy as np

from armpa_opt.core.errors import ArmpaError, ConfigError
from armpa_opt.core.result import SolveResult
from armpa_opt.mission.evaluate import check_structure
from armpa_opt.mission.network import OperationNetwork
from armpa_opt.mission.problem import MissionProblem
from armpa_opt.mission.solvers import REGISTRY as MISSION_REGISTRY
from armpa_opt.motion.replan import LegExecution
from armpa_opt.motion.solvers import REGISTRY as MOTION_REGISTRY
from armpa_opt.synchron.cost import total_cost, with_plan_costs
from armpa_opt.synchron.edgetimes import TimedNetwork
from armpa_opt.synchron.events import Event, EventKind
from armpa_opt.synchron.flight import LegDeadline, joined, standing
from armpa_opt.synchron.forecast import CurrentKnowledge, Hadcp
from armpa_opt.synchron.legs import (
    Leg,
    LegPlanner,
    Prefetcher,
    flown_cost,
    leg_record,
    planned_duration,
)
from armpa_opt.synchron.result import MissionResult, PlanRecord
from armpa_opt.synchron.seeds import SeedStreams, Stream
from armpa_opt.synchron.settings import SynchronConfig
from armpa_opt.synchron.state import MissionState
from armpa_opt.synchron.timing import KAPPA_RANGE, timed_network
from armpa_opt.world.world import World

__all__ = ["Synchron", "SynchronConfig"]



class Synchron:
    """Runs one ARMPA mission in simulation.

    Args:
        world: Map, true current, obstacle model, vehicle and sonar.
        network: Operation network with S, D and T_nabla (its ``budget``).
        mission_solver: Registry name of the mission planner.
        motion_solver: Registry name of the motion planner.
        config: Loop settings.
        mission_options: Configuration overrides of the mission solver.
        motion_options: Configuration overrides of the motion solver.
    """

    def __init__(
        self,
        world: World,
        network: OperationNetwork,
        *,
        mission_solver: str = "de",
        motion_solver: str = "de",
        config: SynchronConfig | None = None,
        mission_options: dict[str, Any] | None = None,
        motion_options: dict[str, Any] | None = None,
    ):
        self.world = world
        self.network = network
        self.config = config or SynchronConfig()
        self.mission_name, self.motion_name = mission_solver, motion_solver
        self.mission = MISSION_REGISTRY.get(mission_solver)(**(mission_options or {}))
        self.motion = MOTION_REGISTRY.get(motion_solver)(**(motion_options or {}))
        self.mission.check_available()
        self.motion.check_available()
        self._validate()
        # the objective comes from the solver's capabilities: the exact MILPs certify the
        # orienteering objective only, so they plan with it whatever the loop asks for
        supported = type(self.mission).objectives
        self.objective = (
            self.config.objective if self.config.objective in supported else supported[0]
        )

    def _validate(self) -> None:
        net, grid = self.network, self.world.grid
        for name, node in (("start", net.start), ("destination", net.end)):
            p = net.positions[node]
            if not bool(grid.contains(p[:2])) or not bool(grid.is_water(p[:2])):
                raise ConfigError(
                    name, f"waypoint {node} at ({p[0]:.0f}, {p[1]:.0f}) is not in open water"
                )
        # a current defined over data only (a gridded field) must last the mission
        for label, field in (("current", self.world.current), ("forecast", self.world.forecast)):
            if field is not None:
                field.check_covers(times=(0.0, float(net.budget)),
                                   what=f"the mission's T_nabla ({label})")
        fastest = net.shortest_time()
        if fastest > net.budget:
            raise ConfigError(
                "budget",
                f"T_nabla = {net.budget:g} s cannot reach the destination: the fastest "
                f"route takes {fastest:.0f} s",
            )

    # ------------------------------------------------------------------ the loop
    def run(
        self, seed: int | None = 0, *, on_event: Callable[[Event], None] | None = None
    ) -> MissionResult:
        """Simulate the mission; every random draw derives from ``seed``.

        A run keeps its state to itself, so one harness can run any number of
        missions, one after the other, each as a fresh harness would.

        Args:
            seed: Root seed of the run (mission plans, leg obstacles, sensing, motion plans).
            on_event: Called with each timeline event as it happens (progress display).
        """
        t_wall = time.perf_counter()
        seeds = SeedStreams(seed)
        state = MissionState.begin(self.network, on_event)
        knowledge = self._knowledge(seeds)
        knowledge.update(0.0)
        planner = LegPlanner(self.world, self.motion, self.config, seeds, knowledge)
        with Prefetcher(planner) if self.config.concurrent else nullcontext() as prefetch:
            self._plan_route(state, seeds, knowledge, "initial")
            while state.route is not None and not state.at_destination:
                if not self._fly_leg(state, planner, prefetch):
                    if state.route is None:
                        break
                    self._drop(prefetch)
                    last = state.legs[-1]
                    self._plan_route(state, seeds, knowledge, f"failed leg {last.i}->{last.j}")
                    continue
                late = self._lateness(state)
                if late is not None:
                    self._drop(prefetch)
                    last = state.legs[-1]
                    reason = f"late leg {last.i}->{last.j} (+{late:.0f} s)"
                    self._plan_route(state, seeds, knowledge, reason, state.route_ahead)
                elif state.fallback and not state.at_destination:
                    # a fallback is not for good: try to plan tasks again at each waypoint
                    if self._resume(state, seeds, knowledge):
                        self._drop(prefetch)
        success = self._conclude(state)
        return self._result(state, seed, success, t_wall)

    def _knowledge(self, seeds: SeedStreams) -> CurrentKnowledge:
        """What the run's planners know of the current at the start."""
        cfg = self.config
        return CurrentKnowledge(
            self.world.current,
            mode=cfg.current_knowledge,
            hadcp=Hadcp(range=cfg.hadcp_range, noise=cfg.hadcp_noise),
            threshold=cfg.replan_threshold,
            forecast_error=cfg.forecast_error,
            rng=np.random.default_rng(seeds.seed(Stream.FORECAST, 0)),
            forecast=self.world.forecast,
        )

    @staticmethod
    def _drop(prefetch: Prefetcher | None) -> None:
        if prefetch is not None:
            prefetch.drop()

    # ------------------------------------------------------------------ mission layer
    def _plan_route(
        self,
        state: MissionState,
        seeds: SeedStreams,
        knowledge: CurrentKnowledge,
        reason: str,
        hint: tuple[int, ...] = (),
    ) -> None:
        """Plan (or re-plan) the mission from the current waypoint and follow the new route.

        When no route fits the time left the vehicle falls back to the fastest way to D;
        when no way to D is left without revisiting a waypoint (e.g. the only edge onward
        failed), that fastest way may go back through waypoints already visited; when not
        even that exists the state is left without a route.
        """
        net = self._remaining_network(state, knowledge)
        if net is None:
            home = self._remaining_network(state, knowledge, revisit=True)
            if home is None:
                state.adopt(None)
            else:
                state.adopt(self._fall_back(state, home, None))
            return
        res = self._solve_mission(state, net, hint, seeds)
        if _fits(res):
            state.fallback = False
            state.adopt(self._record_plan(state, res, reason, net))
        else:
            state.adopt(self._fall_back(state, net, res))

    def _resume(
        self, state: MissionState, seeds: SeedStreams, knowledge: CurrentKnowledge
    ) -> bool:
        """On the fallback route: plan again from here; whether a route with tasks fits.

        A plan that still does not fit is dropped (the fallback route is kept and no
        new record is made); its CPU time counts all the same.
        """
        net = self._remaining_network(state, knowledge)
        if net is None:
            return False
        res = self._solve_mission(state, net, state.route_ahead, seeds)
        if not _fits(res):
            if res is not None:  # the attempt's time is booked on the fallback plan
                cpu = res.stats.cpu_time
                wait = cpu if self.config.planning_time_in_clock else 0.0
                p = state.plans[-1]
                state.plans[-1] = replace(
                    p, cpu_time=p.cpu_time + cpu, wait_time=p.wait_time + wait
                )
            return False
        state.fallback = False
        state.adopt(self._record_plan(state, res, "resume after fallback", net))
        return True

    def _remaining_network(
        self, state: MissionState, knowledge: CurrentKnowledge, *, revisit: bool = False
    ) -> TimedNetwork | None:
        """The network left to plan on: from the current waypoint, within the time left.

        Traversed edges, failed legs' edges and visited waypoints are removed, a share of
        the time left is held back, and the edges are timed by the mission model
        (``edge_times``) scaled by the observed-speed factor; ``None`` if no such network
        exists. ``revisit`` keeps the visited waypoints and traversed edges (only failed
        legs' edges are removed): the network of a way home; its ``None`` comes with a
        FAILURE event.
        """
        cfg, net0 = self.config, self.network
        usable = (net0.budget - state.time) - self._reserve(net0.budget - state.time)
        removed_edges = list(state.blocked) if revisit else [*state.traversed, *state.blocked]
        removed_nodes = [] if revisit else [n for n in set(state.flown) if n != state.node]
        try:
            net = net0.restrict(
                start=state.node,
                budget=max(usable, 1e-6),
                removed_edges=removed_edges,
                removed_nodes=removed_nodes,
            )
        except ArmpaError as exc:
            if not revisit:
                return None
            state.emit(Event(state.time, EventKind.FAILURE, state.node, {"reason": str(exc)}))
            if not state.message:
                failed = ", ".join(f"{i}->{j}" for i, j in state.blocked)
                state.message = f"leg {failed} failed; {exc}" if failed else str(exc)
            return None
        return timed_network(net, state, knowledge, cfg)

    def _reserve(self, remaining: float) -> float:
        """Seconds of the ``remaining`` time withheld from the mission planner."""
        cfg = self.config
        return min(max(cfg.time_reserve * remaining, cfg.reserve_min), max(remaining, 0.0))

    def _solve_mission(
        self,
        state: MissionState,
        net: OperationNetwork,
        hint: tuple[int, ...],
        seeds: SeedStreams,
    ) -> SolveResult | None:
        """The mission planner's result on ``net`` (``None`` once the plan limit is reached)."""
        index = len(state.plans)
        if index >= self.config.max_mission_plans:
            return None
        problem = MissionProblem(net, objective=self.objective, phi=self.config.phi)
        # the rest of the previous plan seeds the search where it is still a route of
        # the re-planning network (a node it passes may have been dropped since)
        usable = len(hint) > 1 and not check_structure(net, hint)
        res = self.mission.solve(
            problem,
            seed=seeds.seed(Stream.MISSION, index),
            time_limit=self.config.mission_time_limit,
            warm_start=hint if usable else None,
        )
        state.cpu_mission += res.stats.cpu_time
        if self.config.planning_time_in_clock:
            # (7-2) the vehicle waits at its waypoint for the mission planner
            state.wait(res.stats.cpu_time)
        return res

    def _record_plan(
        self, state: MissionState, res: SolveResult, reason: str, net: TimedNetwork
    ) -> tuple[int, ...]:
        """Record an accepted mission plan made on ``net`` (plan record and event); its route."""
        state.plan_net = net
        route = tuple(int(n) for n in res.solution)
        remaining = self.network.budget - state.time
        state.plan_deadline = self.network.budget - self._reserve(remaining)
        kind = EventKind.MISSION_PLAN if not state.plans else EventKind.MISSION_REPLAN
        state.plans.append(
            PlanRecord(
                index=len(state.plans),
                start=state.node,
                start_time=state.time,
                budget=remaining,
                route=route,
                route_time=float(res.metrics["route_time"]),
                weight=float(res.metrics["weight"]),
                cost=float(res.metrics["cost"]),
                status=res.status.value,
                cpu_time=res.stats.cpu_time,
                reason=reason,
                wait_time=res.stats.cpu_time if self.config.planning_time_in_clock else 0.0,
            )
        )
        detail = {
            "reason": reason,
            "kappa": state.kappa,
            "route": list(route),
            "budget": remaining,
            "route_time": float(res.metrics["route_time"]),
            "cpu": res.stats.cpu_time,
        }
        state.emit(Event(state.time, kind, state.node, detail))
        return route

    def _fall_back(
        self, state: MissionState, net: TimedNetwork, res: SolveResult | None
    ) -> tuple[int, ...]:
        """Nothing fits the time left: the fastest way to D, tasks skipped; its route."""
        net0 = self.network
        state.fallback = True
        state.plan_net = net
        travel_time, route = _fastest(net, state.node, net0.end)
        remaining = net0.budget - state.time
        cpu = res.stats.cpu_time if res is not None else 0.0
        state.plans.append(
            PlanRecord(
                index=len(state.plans),
                start=state.node,
                start_time=state.time,
                budget=remaining,
                route=route,
                route_time=travel_time,
                weight=0.0,
                cost=math.nan,
                status=res.status.value if res is not None else "not_run",
                cpu_time=cpu,
                reason="fallback",
                wait_time=cpu if self.config.planning_time_in_clock else 0.0,
            )
        )
        detail = {"route": list(route), "budget": remaining, "travel_time": travel_time}
        state.emit(Event(state.time, EventKind.FALLBACK, state.node, detail))
        return route

    # ------------------------------------------------------------------ motion layer
    def _fly_leg(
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
        onward, _ = _fastest(net, leg.j, net0.end, skip)
        around, _ = _fastest(net, leg.i, net0.end, skip | {frozenset((leg.i, leg.j))})
        reserve = self._reserve(net0.budget - state.time)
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

    def _lateness(self, state: MissionState) -> float | None:
        """Seconds the last leg ran over T_eps if that re-plans the mission, else ``None``.

        A leg is late when T_p + delta exceeds T_eps by more than ``late_tolerance``; with
        ``replan_trigger = "slack"`` a late leg re-plans only once the route ahead, at the
        plan's t_ij, would end after the plan's deadline. Lateness only counts on the way:
        not at D, and not on the fallback route (where the loop tries to plan again anyway).
        """
        if state.at_destination or state.fallback:
            return None
        last = state.legs[-1]
        overrun = last.total_time - last.expected_time
        if overrun <= self.config.late_tolerance:
            return None
        if self.config.replan_trigger == "slack" and self._route_ahead_fits(state):
            return None
        return overrun

    def _route_ahead_fits(self, state: MissionState) -> bool:
        """Whether the route ahead still ends by the plan's deadline.

        Its travel times are the plan's, rescaled from the plan's observed-speed factor
        to the one observed now (so legs that keep running late are projected late).
        """
        net, ahead = state.plan_net, state.route_ahead
        low, high = KAPPA_RANGE
        rescale = state.slowdown(self.config.adapt_speed, low, high) / state.kappa
        needed = 0.0
        for u, v in zip(ahead, ahead[1:], strict=False):
            e = net.edge_index[(u, v)]
            needed += float(net.travel[e]) * max(rescale, 1.0) + float(net.durations[e])
        return state.time + needed <= state.plan_deadline

    # ------------------------------------------------------------------ the outcome
    def _conclude(self, state: MissionState) -> bool:
        """Whether the mission succeeded; the closing event and the message of a failure."""
        net0 = self.network
        reached = state.at_destination
        success = (
            reached
            and state.time <= net0.budget + 1e-9
            and not any(lg.collision for lg in state.legs)
        )
        if reached:
            kind = EventKind.SUCCESS if success else EventKind.FAILURE
            detail = {"route_time": state.time, "budget": net0.budget}
            state.emit(Event(state.time, kind, state.node, detail))
        elif not state.message:
            state.message = "the destination was not reached"
        if not success and not state.message:
            state.message = "; ".join(_shortfalls(state, net0.budget))
        return success

    def _result(
        self, state: MissionState, seed: int | None, success: bool, t_wall: float
    ) -> MissionResult:
        """The immutable record of a finished run."""
        cfg, net0, legs = self.config, self.network, state.legs
        weight = float(sum(lg.weight for lg in legs))  # W_R of what was actually done
        cost = total_cost(
            budget=net0.budget,
            phi=cfg.phi,
            cpu_weight=cfg.cpu_weight,
            weight=weight,
            route_time=state.time,
            legs=legs,
            cpu_time=state.cpu_mission + state.cpu_motion,
        )
        return MissionResult(
            success=success,
            budget=net0.budget,
            route_time=state.time,
            route=tuple(state.flown),
            start=net0.start,
            end=net0.end,
            weight=weight,
            tasks=sum(1 for lg in legs if lg.has_task),
            collisions=sum(lg.collision for lg in legs),
            mission_solver=self.mission_name,
            motion_solver=self.motion_name,
            seed=seed,
            cpu_mission=state.cpu_mission,
            cpu_motion=state.cpu_motion,
            wall_time=time.perf_counter() - t_wall,
            total_cost=cost,
            plans=with_plan_costs(state.plans, legs, cfg.cpu_weight),
            legs=tuple(legs),
            events=tuple(state.events),
            concurrent=cfg.concurrent,
            objective=self.objective,
            waiting_time=state.waiting,
            message=state.message,
        )


def _fastest(net: TimedNetwork, source: int, target: int,
             avoid: set[frozenset[int]] | frozenset = frozenset()
             ) -> tuple[float, tuple[int, ...]]:
    """Fastest way from ``source`` to ``target`` by ``net``'s travel times (tasks skipped).

    Edges in ``avoid`` are left out; ``(inf, ())`` when no way is left.
    """
    def weight(u: int, v: int, _d: Any) -> float | None:
        if frozenset((u, v)) in avoid:
            return None
        return float(net.travel[net.edge_index[(u, v)]])

    try:
        length, route = nx.single_source_dijkstra(net.graph, source, target, weight=weight)
    except nx.NetworkXNoPath:
        return math.inf, ()
    return float(length), tuple(int(n) for n in route)


def _shortfalls(state: MissionState, budget: float) -> list[str]:
    """What made a mission that reached D fail: each collision, a time overrun."""
    out = []
    for lg in state.legs:
        if lg.collision:
            hit = [f"{name} by {-c:.1f} m" for name, c in (
                ("the coast", lg.min_clearance_coast),
                ("an obstacle", lg.min_clearance_obstacles)) if c < 0]
            out.append(f"collision on leg {lg.i}->{lg.j}"
                       + (f" ({' and '.join(hit)})" if hit else ""))
    if state.time > budget:
        out.append(f"time overrun by {state.time - budget:.0f} s")
    return out or ["the mission failed"]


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


def _fits(res: SolveResult | None) -> bool:
    """Whether a mission plan has a route that fits the time left."""
    return res is not None and res.status.has_solution and res.metrics.get("remaining", -1) >= 0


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
