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
steps (plan, fly a leg, check lateness, re-plan, fall back): the mission layer's
steps are :class:`~armpa_opt.synchron.mission_planner.MissionPlanner`'s, a leg's
flight is :class:`~armpa_opt.synchron.leg_runner.LegRunner`'s; the motion layer
of a leg, with the concurrent mode's prefetch, is in :mod:`armpa_opt.synchron.legs`,
C_nabla (7-3) in :mod:`armpa_opt.synchron.cost` and the named seed streams in
:mod:`armpa_opt.synchron.seeds`.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from contextlib import nullcontext
from typing import Any

import numpy as np

from armpa_opt.core.errors import ConfigError
from armpa_opt.mission.network import OperationNetwork
from armpa_opt.mission.solvers import REGISTRY as MISSION_REGISTRY
from armpa_opt.motion.solvers import REGISTRY as MOTION_REGISTRY
from armpa_opt.synchron.cost import total_cost, with_plan_costs
from armpa_opt.synchron.events import Event, EventKind
from armpa_opt.synchron.forecast import CurrentKnowledge, Hadcp
from armpa_opt.synchron.leg_runner import LegRunner
from armpa_opt.synchron.legs import LegPlanner, Prefetcher
from armpa_opt.synchron.mission_planner import MissionPlanner
from armpa_opt.synchron.result import MissionResult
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
        self.planner = MissionPlanner(network, self.mission, self.config, self.objective)
        self.runner = LegRunner(network, self.config, self.planner)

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
            self.planner.plan_route(state, seeds, knowledge, "initial")
            while state.route is not None and not state.at_destination:
                if not self.runner.fly(state, planner, prefetch):
                    if state.route is None:
                        break
                    self._drop(prefetch)
                    last = state.legs[-1]
                    reason = f"failed leg {last.i}->{last.j}"
                    self.planner.plan_route(state, seeds, knowledge, reason)
                    continue
                late = self.planner.lateness(state)
                if late is not None:
                    self._drop(prefetch)
                    last = state.legs[-1]
                    reason = f"late leg {last.i}->{last.j} (+{late:.0f} s)"
                    self.planner.plan_route(state, seeds, knowledge, reason, state.route_ahead)
                elif state.fallback and not state.at_destination:
                    # a fallback is not for good: try to plan tasks again at each waypoint
                    if self.planner.resume(state, seeds, knowledge):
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










