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
4. The loop ends at D, or when no route fits the time left: the vehicle then
   heads for D along the fastest route (tasks skipped) and the overrun is
   reported.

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
from typing import Any

import networkx as nx

from armpa_opt.core.errors import ArmpaError, ConfigError
from armpa_opt.core.result import SolveResult
from armpa_opt.mission.network import OperationNetwork
from armpa_opt.mission.problem import MissionProblem
from armpa_opt.mission.solvers import REGISTRY as MISSION_REGISTRY
from armpa_opt.motion.replan import LegExecution
from armpa_opt.motion.solvers import REGISTRY as MOTION_REGISTRY
from armpa_opt.synchron.cost import total_cost, with_plan_costs
from armpa_opt.synchron.events import Event, EventKind
from armpa_opt.synchron.legs import Leg, LegPlanner, Prefetcher, leg_record, planned_duration
from armpa_opt.synchron.result import MissionResult, PlanRecord
from armpa_opt.synchron.seeds import SeedStreams, Stream
from armpa_opt.synchron.settings import SynchronConfig
from armpa_opt.synchron.state import MissionState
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
        planner = LegPlanner(self.world, self.motion, self.config, seeds)
        with Prefetcher(planner) if self.config.concurrent else nullcontext() as prefetch:
            self._plan_route(state, seeds, "initial")
            while state.route is not None and not state.at_destination:
                if not self._fly_leg(state, planner, prefetch):
                    break
                late = self._lateness(state)
                if late is not None:
                    if prefetch is not None:
                        prefetch.drop()
                    last = state.legs[-1]
                    reason = f"late leg {last.i}->{last.j} (+{late:.0f} s)"
                    self._plan_route(state, seeds, reason, state.route_ahead)
        success = self._conclude(state)
        return self._result(state, seed, success, t_wall)

    # ------------------------------------------------------------------ mission layer
    def _plan_route(
        self, state: MissionState, seeds: SeedStreams, reason: str, hint: tuple[int, ...] = ()
    ) -> None:
        """Plan (or re-plan) the mission from the current waypoint and follow the new route.

        When no route fits the time left the vehicle falls back to the fastest way to D;
        when not even the network can be restricted the state is left without a route.
        """
        net = self._remaining_network(state)
        if net is None:
            state.adopt(None)
            return
        res = self._solve_mission(state, net, hint, seeds)
        if res is not None and res.status.has_solution and res.metrics.get("remaining", -1) >= 0:
            state.adopt(self._record_plan(state, res, reason))
        else:
            state.adopt(self._fall_back(state, net, res))

    def _remaining_network(self, state: MissionState) -> OperationNetwork | None:
        """The network left to plan on: from the current waypoint, within the time left.

        Traversed edges and visited waypoints are removed and a share of the time left is
        held back; ``None`` (with a FAILURE event) if no such network exists.
        """
        cfg, net0 = self.config, self.network
        usable = (net0.budget - state.time) * (1.0 - cfg.time_reserve)
        try:
            net = net0.restrict(
                start=state.node,
                budget=max(usable, 1e-6),
                removed_edges=state.traversed,
                removed_nodes=[n for n in set(state.flown) if n != state.node],
            )
            # the mission model's t_ij = d/|v| + delta ignores currents and detours: plan
            # with the effective speed the vehicle has shown on the legs flown so far
            kappa = state.slowdown(cfg.adapt_speed)
            if kappa != 1.0:
                net = net.replace(speed=net0.speed / kappa)
            state.plan_speed = net.speed
        except ArmpaError as exc:
            state.emit(Event(state.time, EventKind.FAILURE, state.node, {"reason": str(exc)}))
            return None
        return net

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
        problem = MissionProblem(
            net,
            objective=self.objective,
            phi=self.config.phi,
            hints=(hint,) if len(hint) > 1 else (),
        )
        res = self.mission.solve(
            problem,
            seed=seeds.seed(Stream.MISSION, index),
            time_limit=self.config.mission_time_limit,
        )
        state.cpu_mission += res.stats.cpu_time
        return res

    def _record_plan(self, state: MissionState, res: SolveResult, reason: str) -> tuple[int, ...]:
        """Record an accepted mission plan (plan record and event); its route."""
        route = tuple(int(n) for n in res.solution)
        remaining = self.network.budget - state.time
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
            )
        )
        detail = {
            "reason": reason,
            "route": list(route),
            "budget": remaining,
            "route_time": float(res.metrics["route_time"]),
            "cpu": res.stats.cpu_time,
        }
        state.emit(Event(state.time, kind, state.node, detail))
        return route

    def _fall_back(
        self, state: MissionState, net: OperationNetwork, res: SolveResult | None
    ) -> tuple[int, ...]:
        """Nothing fits the time left: the fastest way to D, tasks skipped; its route."""
        net0 = self.network
        state.fallback = True
        route = tuple(nx.dijkstra_path(net.graph, state.node, net0.end, weight="length"))
        travel = (
            sum(
                net0.lengths[net0.edge_index[(u, v)]]
                for u, v in zip(route, route[1:], strict=False)
            )
            / net0.speed
        )
        remaining = net0.budget - state.time
        state.plans.append(
            PlanRecord(
                index=len(state.plans),
                start=state.node,
                start_time=state.time,
                budget=remaining,
                route=route,
                route_time=travel,
                weight=0.0,
                cost=math.nan,
                status=res.status.value if res is not None else "not_run",
                cpu_time=res.stats.cpu_time if res is not None else 0.0,
                reason="fallback",
            )
        )
        detail = {"route": list(route), "budget": remaining, "travel_time": travel}
        state.emit(Event(state.time, EventKind.FALLBACK, state.node, detail))
        return route

    # ------------------------------------------------------------------ motion layer
    def _fly_leg(
        self, state: MissionState, planner: LegPlanner, prefetch: Prefetcher | None
    ) -> bool:
        """Plan (or collect) the next leg's path, fly it and move on; whether it reached j."""
        leg = state.next_leg()
        w0 = time.perf_counter()
        truth, initial = planner.initial(leg, prefetch)
        state.waiting += time.perf_counter() - w0
        detail = {"to": leg.j, "expected": leg.expected, "planned_time": planned_duration(initial)}
        state.emit(Event(leg.start_time, EventKind.LEG_START, leg.i, detail))
        if prefetch is not None and state.position + 2 < len(state.route):
            # plan the next leg while this one is flown (book: layers run concurrently)
            j2 = state.route[state.position + 2]
            t_next = leg.start_time + planned_duration(initial) + leg.task_time
            b2 = self.network.positions[j2]
            prefetch.submit(leg.index + 1, leg.j, j2, leg.goal, b2, t_next)
        ex = planner.fly(leg, truth, initial)
        state.cpu_motion += ex.cpu_time
        _emit_flight(state, leg, ex)
        state.complete(leg_record(leg, ex))
        if not ex.reached:
            state.message = f"leg {leg.i}->{leg.j} did not reach its goal"
        return ex.reached

    def _lateness(self, state: MissionState) -> float | None:
        """Seconds the last leg ran over T_eps if that makes it late, else ``None``.

        Lateness only counts on the way: not at D, and not on the fallback route.
        """
        if state.at_destination or state.fallback:
            return None
        last = state.legs[-1]
        if last.total_time > last.expected_time + self.config.late_tolerance:
            return last.total_time - last.expected_time
        return None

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
            state.message = "time overrun" if state.time > net0.budget else "collision on the way"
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


def _emit_flight(state: MissionState, leg: Leg, ex: LegExecution) -> None:
    """The timeline of a flown leg: adopted motion re-plans, collision, arrival, task."""
    for ev in ex.events:
        if ev.reason != "initial" and ev.adopted:
            detail = {
                "reason": ev.reason,
                "previous_cost": ev.previous_cost,
                "new_cost": ev.new_cost,
            }
            state.emit(Event(ev.time, EventKind.MOTION_REPLAN, leg.j, detail))
    t_arrive = leg.start_time + ex.path_time
    if not ex.collision_free:
        detail = {
            "min_clearance_coast": ex.min_clearance_coast,
            "min_clearance_obstacles": ex.min_clearance_obstacles,
        }
        state.emit(Event(t_arrive, EventKind.COLLISION, leg.j, detail))
    state.emit(Event(t_arrive, EventKind.ARRIVAL, leg.j, {"path_time": ex.path_time}))
    if leg.has_task:
        detail = {"edge": [leg.i, leg.j], "duration": leg.task_time, "weight": leg.weight}
        state.emit(Event(t_arrive + leg.task_time, EventKind.TASK_DONE, leg.j, detail))
