"""The mission layer of the Synchron loop: plan, re-plan, resume and fall back (book 7.2).

:class:`MissionPlanner` owns the mission solver. From the vehicle's waypoint it
cuts the network left to plan on (traversed edges, failed legs' edges and
visited waypoints removed, a reserve of the time left held back, the edges timed
by the mission model), asks the solver for a route, records the plan, and when
nothing fits falls back to the fastest way to D; it also decides whether a late
leg calls for a re-plan (:meth:`MissionPlanner.lateness`).
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import networkx as nx

from armpa_opt.core.errors import ArmpaError
from armpa_opt.core.result import SolveResult
from armpa_opt.mission.evaluate import check_structure
from armpa_opt.mission.network import OperationNetwork
from armpa_opt.mission.problem import MissionProblem
from armpa_opt.synchron.edgetimes import TimedNetwork
from armpa_opt.synchron.events import Event, EventKind
from armpa_opt.synchron.forecast import CurrentKnowledge
from armpa_opt.synchron.result import PlanRecord
from armpa_opt.synchron.seeds import SeedStreams, Stream
from armpa_opt.synchron.settings import SynchronConfig
from armpa_opt.synchron.state import MissionState
from armpa_opt.synchron.timing import KAPPA_RANGE, timed_network

__all__ = ["MissionPlanner", "fastest"]


class MissionPlanner:
    """The loop's mission planner on ``network`` with ``solver`` and the loop's settings.

    Args:
        network: The mission's operation network (S, D, T_nabla).
        solver: A mission solver instance.
        config: The loop's settings (reserve, plan limit, time limit, Φ, triggers).
        objective: The objective the solver plans with.
    """

    def __init__(self, network: OperationNetwork, solver: Any, config: SynchronConfig,
                 objective: str):
        self.network, self.solver, self.config, self.objective = (
            network, solver, config, objective)

    def plan_route(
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
        net = self.remaining_network(state, knowledge)
        if net is None:
            home = self.remaining_network(state, knowledge, revisit=True)
            if home is None:
                state.adopt(None)
            else:
                state.adopt(self._fall_back(state, home, None))
            return
        res = self._solve(state, net, hint, seeds)
        if _fits(res):
            state.fallback = False
            state.adopt(self._record_plan(state, res, reason, net))
        else:
            state.adopt(self._fall_back(state, net, res))

    def resume(
        self, state: MissionState, seeds: SeedStreams, knowledge: CurrentKnowledge
    ) -> bool:
        """On the fallback route: plan again from here; whether a route with tasks fits.

        A plan that still does not fit is dropped (the fallback route is kept and no
        new record is made); its CPU time counts all the same.
        """
        net = self.remaining_network(state, knowledge)
        if net is None:
            return False
        res = self._solve(state, net, state.route_ahead, seeds)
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

    def remaining_network(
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
        usable = (net0.budget - state.time) - self.reserve(net0.budget - state.time)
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

    def reserve(self, remaining: float) -> float:
        """Seconds of the ``remaining`` time withheld from the mission planner."""
        cfg = self.config
        return min(max(cfg.time_reserve * remaining, cfg.reserve_min), max(remaining, 0.0))

    def _solve(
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
        res = self.solver.solve(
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
        state.plan_deadline = self.network.budget - self.reserve(remaining)
        kind = EventKind.MISSION_PLAN if not state.plans else EventKind.MISSION_REPLAN
        self._append_plan(state, route, float(res.metrics["route_time"]),
                          weight=float(res.metrics["weight"]), cost=float(res.metrics["cost"]),
                          status=res.status.value, cpu=res.stats.cpu_time, reason=reason)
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

    def _append_plan(self, state: MissionState, route: tuple[int, ...], route_time: float, *,
                     weight: float, cost: float, status: str, cpu: float, reason: str) -> None:
        """The plan record of a route planned now from the vehicle's waypoint."""
        state.plans.append(PlanRecord(
            index=len(state.plans), start=state.node, start_time=state.time,
            budget=self.network.budget - state.time, route=route, route_time=route_time,
            weight=weight, cost=cost, status=status, cpu_time=cpu, reason=reason,
            wait_time=cpu if self.config.planning_time_in_clock else 0.0,
        ))

    def _fall_back(
        self, state: MissionState, net: TimedNetwork, res: SolveResult | None
    ) -> tuple[int, ...]:
        """Nothing fits the time left: the fastest way to D, tasks skipped; its route."""
        net0 = self.network
        state.fallback = True
        state.plan_net = net
        travel_time, route = fastest(net, state.node, net0.end)
        remaining = net0.budget - state.time
        cpu = res.stats.cpu_time if res is not None else 0.0
        self._append_plan(state, route, travel_time, weight=0.0, cost=math.nan,
                          status=res.status.value if res is not None else "not_run", cpu=cpu,
                          reason="fallback")
        detail = {"route": list(route), "budget": remaining, "travel_time": travel_time}
        state.emit(Event(state.time, EventKind.FALLBACK, state.node, detail))
        return route

    def lateness(self, state: MissionState) -> float | None:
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


def fastest(net: TimedNetwork, source: int, target: int,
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


def _fits(res: SolveResult | None) -> bool:
    """Whether a mission plan has a route that fits the time left."""
    return res is not None and res.status.has_solution and res.metrics.get("remaining", -1) >= 0
