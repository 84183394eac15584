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
solver runs with any motion solver.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import networkx as nx
import numpy as np

from armpa_opt.core.errors import ArmpaError, ConfigError
from armpa_opt.core.result import SolveResult
from armpa_opt.mission.evaluate import CostWeights, mission_cost
from armpa_opt.mission.network import OperationNetwork
from armpa_opt.mission.problem import MissionProblem
from armpa_opt.mission.solvers import REGISTRY as MISSION_REGISTRY
from armpa_opt.motion.problem import make_leg_problem
from armpa_opt.motion.replan import LegExecution, simulate_leg
from armpa_opt.motion.solvers import REGISTRY as MOTION_REGISTRY
from armpa_opt.synchron.events import Event, EventKind
from armpa_opt.synchron.result import LegRecord, MissionResult, PlanRecord
from armpa_opt.world.world import World


@dataclass(frozen=True, kw_only=True)
class SynchronConfig:
    """Settings of the closed loop (solver settings live with the solvers).

    Attributes:
        objective: Mission objective handed to the mission planner ("book" or "orienteering").
        late_tolerance: Seconds a leg may exceed T_eps before it counts as late.
        time_reserve: Fraction of the remaining time withheld from the mission planner: the
            mission model's t_ij ignores currents and detours, so a route planned to the
            last second of T_nabla overruns it.
        adapt_speed: Re-plan with the effective speed observed on the legs flown so far
            (travel time over straight-line time at |v|), so the new plan's t_ij anticipate
            what the first plan's could not.
        obstacle_margin: Clearance (m) the motion planner keeps from sensed obstacle boundaries.
        update_period: Seconds between environment updates inside a leg.
        replan_iterations: Iteration budget of an in-leg motion re-plan (warm-started).
        mission_time_limit: Wall-clock limit of one mission plan (exact solvers).
        max_mission_plans: Safety bound on the number of mission plans.
        kinematics: Motion kinematics model ("crab" or "book").
        samples: Sample points per leg path.
        concurrent: Plan the next leg in a worker while the current one is flown.
        phi: Mission cost factors (5-5); Phi5 = 1000 makes overstepping T_nabla by 0.1 %
            double C_R, the "big penalty" the book asks for.
        cpu_weight: Weight of CPU seconds (relative to T_nabla) in C_nabla (7-3).
    """

    objective: str = "book"
    late_tolerance: float = 0.0
    time_reserve: float = 0.03
    adapt_speed: bool = True
    obstacle_margin: float = 20.0
    update_period: float = 120.0
    replan_iterations: int | None = 40
    mission_time_limit: float | None = 20.0
    max_mission_plans: int = 25
    kinematics: str = "crab"
    samples: int = 80
    concurrent: bool = False
    phi: CostWeights = field(default_factory=lambda: CostWeights(phi5=1000.0))
    cpu_weight: float = 1.0

    def __post_init__(self) -> None:
        if self.objective not in ("book", "orienteering"):
            raise ConfigError(
                "objective", f"must be 'book' or 'orienteering', got {self.objective!r}"
            )
        if not 0.0 <= self.time_reserve < 1.0:
            raise ConfigError("time_reserve", f"must lie in [0, 1), got {self.time_reserve!r}")
        for name in ("late_tolerance", "cpu_weight", "obstacle_margin"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ConfigError(name, f"must be a finite number >= 0, got {v!r}")
        if not (math.isfinite(self.update_period) and self.update_period > 0):
            raise ConfigError("update_period", f"must be > 0 seconds, got {self.update_period!r}")
        if self.max_mission_plans < 1:
            raise ConfigError("max_mission_plans", "must be >= 1")


def _seed(root: int | None, kind: int, index: int) -> int:
    """Independent seed of the ``index``-th draw of a kind (0 mission, 1 leg, 2 obstacles)."""
    ss = np.random.SeedSequence(root, spawn_key=(kind, index))
    return int(ss.generate_state(1, dtype=np.uint32)[0])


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

    # ------------------------------------------------------------------ mission layer
    def _plan(self, net: OperationNetwork, hint: tuple[int, ...], index: int) -> SolveResult:
        problem = MissionProblem(
            net,
            objective=self.objective,
            phi=self.config.phi,
            hints=(hint,) if len(hint) > 1 else (),
        )
        return self.mission.solve(
            problem, seed=_seed(self._root, 0, index), time_limit=self.config.mission_time_limit
        )

    # ------------------------------------------------------------------ motion layer
    def _truth(self, leg: int, a: np.ndarray, b: np.ndarray, t0: float):
        return self.world.leg_obstacles(a, b, _seed(self._root, 2, leg), t0)

    def _plan_leg(self, leg: int, a, b, t0: float, truth) -> SolveResult:
        """The leg's initial path, planned with what the sonar sees from ``a`` at ``t0``."""
        rng = np.random.default_rng(_seed(self._root, 3, leg))
        sensed = self.world.sonar.sense(truth, a, t0, rng)
        problem = make_leg_problem(
            a,
            b,
            t0=t0,
            grid=self.world.grid,
            current=self.world.current,
            obstacles=sensed,
            vehicle=self.world.vehicle,
            **self._leg_options(),
        )
        return self.motion.solve(problem, seed=_seed(self._root, 4, leg))

    def _leg_options(self) -> dict[str, Any]:
        cfg = self.config
        return {
            "kinematics": cfg.kinematics,
            "samples": cfg.samples,
            "obstacle_margin": cfg.obstacle_margin,
        }

    def _fly(self, leg: int, a, b, t0: float, truth, initial: SolveResult | None) -> LegExecution:
        return simulate_leg(
            self.world,
            a,
            b,
            t0,
            self.motion,
            self.world.sonar,
            self.config.update_period,
            rng=_seed(self._root, 1, leg),
            truth=truth,
            initial=initial,
            budget=self.config.replan_iterations,
            problem_options=self._leg_options(),
        )

    # ------------------------------------------------------------------ the loop
    def run(
        self, seed: int | None = 0, *, on_event: Callable[[Event], None] | None = None
    ) -> MissionResult:
        """Simulate the mission; every random draw derives from ``seed``.

        Args:
            seed: Root seed of the run (mission plans, leg obstacles, sensing, motion plans).
            on_event: Called with each timeline event as it happens (progress display).
        """
        self._root = seed
        cfg, net0 = self.config, self.network
        t_wall = time.perf_counter()
        events: list[Event] = []

        def emit(event: Event) -> None:
            events.append(event)
            if on_event is not None:
                on_event(event)

        plans: list[PlanRecord] = []
        legs: list[LegRecord] = []
        pos = net0.positions
        node, t = net0.start, 0.0
        flown: list[int] = [node]
        traversed: list[tuple[int, int]] = []
        cpu_mission = cpu_motion = waiting = 0.0
        fallback = False
        message = ""
        pool = ThreadPoolExecutor(max_workers=1) if cfg.concurrent else None
        prefetch: tuple[int, int, float, Any, Future] | None = None

        plan_speed = [net0.speed]  # speed the current plan's leg times t_ij assume

        def slowdown() -> float:
            """Observed travel time over straight-line time at |v| on the legs flown so far."""
            if not cfg.adapt_speed or not legs:
                return 1.0
            straight = sum(float(net0.lengths[net0.edge_index[(lg.i, lg.j)]]) for lg in legs)
            ratio = sum(lg.path_time for lg in legs) / (straight / net0.speed)
            return min(max(ratio, 0.5), 3.0)

        def new_plan(reason: str, hint: tuple[int, ...]) -> tuple[int, ...] | None:
            nonlocal cpu_mission, fallback
            remaining = net0.budget - t
            usable = remaining * (1.0 - cfg.time_reserve)
            try:
                net = net0.restrict(
                    start=node,
                    budget=max(usable, 1e-6),
                    removed_edges=traversed,
                    removed_nodes=[n for n in set(flown) if n != node],
                )
                # the mission model's t_ij = d/|v| + delta ignores currents and detours: plan
                # with the effective speed the vehicle has shown on the legs flown so far
                kappa = slowdown()
                if kappa != 1.0:
                    net = net.replace(speed=net0.speed / kappa)
                plan_speed[0] = net.speed
            except ArmpaError as exc:
                emit(Event(t, EventKind.FAILURE, node, {"reason": str(exc)}))
                return None
            res = self._plan(net, hint, len(plans)) if len(plans) < cfg.max_mission_plans else None
            if res is not None:
                cpu_mission += res.stats.cpu_time
            if (
                res is not None
                and res.status.has_solution
                and res.metrics.get("remaining", -1) >= 0
            ):
                route = tuple(int(n) for n in res.solution)
                kind = EventKind.MISSION_PLAN if not plans else EventKind.MISSION_REPLAN
                plans.append(
                    PlanRecord(
                        index=len(plans),
                        start=node,
                        start_time=t,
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
                emit(
                    Event(
                        t,
                        kind,
                        node,
                        {
                            "reason": reason,
                            "route": list(route),
                            "budget": remaining,
                            "route_time": float(res.metrics["route_time"]),
                            "cpu": res.stats.cpu_time,
                        },
                    )
                )
                return route
            # nothing fits the time left: fastest way to D, tasks skipped
            fallback = True
            g = net.graph
            route = tuple(nx.dijkstra_path(g, node, net0.end, weight="length"))
            travel = (
                sum(
                    net0.lengths[net0.edge_index[(u, v)]]
                    for u, v in zip(route, route[1:], strict=False)
                )
                / net0.speed
            )
            plans.append(
                PlanRecord(
                    index=len(plans),
                    start=node,
                    start_time=t,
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
            emit(
                Event(
                    t,
                    EventKind.FALLBACK,
                    node,
                    {
                        "route": list(route),
                        "budget": remaining,
                        "travel_time": travel,
                    },
                )
            )
            return route

        route = new_plan("initial", ())
        k = 0  # position along the current route
        try:
            while route is not None and node != net0.end:
                j = route[k + 1]
                e = net0.edge_index[(node, j)]
                do_task = bool(net0.has_task[e]) and not fallback
                task_time = float(net0.durations[e]) if do_task else 0.0
                # T_eps: the time the current plan expects for this leg
                expected = float(net0.lengths[e] / plan_speed[0] + task_time)
                a, b = pos[node], pos[j]
                leg_i = len(legs)
                # initial path: prefetched in the worker, or planned now
                w0 = time.perf_counter()
                initial = None
                if prefetch is not None and prefetch[:2] == (node, j):
                    truth, fut = prefetch[3], prefetch[4]
                    initial = fut.result()
                else:
                    truth = self._truth(leg_i, a, b, t)
                    initial = self._plan_leg(leg_i, a, b, t, truth)
                waiting += time.perf_counter() - w0
                prefetch = None
                emit(
                    Event(
                        t,
                        EventKind.LEG_START,
                        node,
                        {
                            "to": j,
                            "expected": expected,
                            "planned_time": _duration(initial),
                        },
                    )
                )
                if pool is not None and k + 2 < len(route):
                    # plan the next leg while this one is flown (book: layers run concurrently)
                    j2 = route[k + 2]
                    t_next = t + _duration(initial) + task_time
                    truth2 = self._truth(leg_i + 1, b, pos[j2], t_next)
                    fut = pool.submit(self._plan_leg, leg_i + 1, b, pos[j2], t_next, truth2)
                    prefetch = (j, j2, t_next, truth2, fut)
                ex = self._fly(leg_i, a, b, t, truth, initial)
                cpu_motion += ex.cpu_time
                for ev in ex.events:
                    if ev.reason != "initial" and ev.adopted:
                        emit(
                            Event(
                                ev.time,
                                EventKind.MOTION_REPLAN,
                                j,
                                {
                                    "reason": ev.reason,
                                    "previous_cost": ev.previous_cost,
                                    "new_cost": ev.new_cost,
                                },
                            )
                        )
                t_arrive = t + ex.path_time
                if not ex.collision_free:
                    emit(
                        Event(
                            t_arrive,
                            EventKind.COLLISION,
                            j,
                            {
                                "min_clearance_coast": ex.min_clearance_coast,
                                "min_clearance_obstacles": ex.min_clearance_obstacles,
                            },
                        )
                    )
                emit(Event(t_arrive, EventKind.ARRIVAL, j, {"path_time": ex.path_time}))
                if do_task:
                    emit(
                        Event(
                            t_arrive + task_time,
                            EventKind.TASK_DONE,
                            j,
                            {
                                "edge": [node, j],
                                "duration": task_time,
                                "weight": float(net0.weights[e]),
                            },
                        )
                    )
                # a skipped task earns nothing; an edge without a task its neutral weight
                earned = 0.0 if (net0.has_task[e] and not do_task) else float(net0.weights[e])
                legs.append(
                    _leg_record(
                        len(plans) - 1, node, j, t, ex, task_time, expected, earned, do_task
                    )
                )
                t = t_arrive + task_time
                traversed.append((node, j))
                node = j
                flown.append(j)
                k += 1
                if not ex.reached:
                    message = f"leg {legs[-1].i}->{j} did not reach its goal"
                    break
                if node == net0.end or fallback:
                    continue
                if legs[-1].total_time > expected + cfg.late_tolerance:
                    late = legs[-1].total_time - expected
                    prefetch = None
                    route = new_plan(f"late leg {legs[-1].i}->{j} (+{late:.0f} s)", route[k:])
                    k = 0
        finally:
            if pool is not None:
                pool.shutdown(wait=True, cancel_futures=True)
        reached = node == net0.end
        success = reached and t <= net0.budget + 1e-9 and not any(lg.collision for lg in legs)
        route_flown = tuple(flown)
        done = [(lg.i, lg.j) for lg in legs if lg.has_task]
        weight = float(sum(lg.weight for lg in legs))  # W_R of what was actually done
        if reached:
            emit(
                Event(
                    t,
                    EventKind.SUCCESS if success else EventKind.FAILURE,
                    node,
                    {
                        "route_time": t,
                        "budget": net0.budget,
                    },
                )
            )
        elif not message:
            message = "the destination was not reached"
        if not success and not message:
            message = "time overrun" if t > net0.budget else "collision on the way"
        result_plans = _with_costs(plans, legs, cfg)
        total = _total_cost(net0, cfg, weight, t, legs, cpu_mission, cpu_motion)
        return MissionResult(
            success=success,
            budget=net0.budget,
            route_time=t,
            route=route_flown,
            start=net0.start,
            end=net0.end,
            weight=weight,
            tasks=len(done),
            collisions=sum(lg.collision for lg in legs),
            mission_solver=self.mission_name,
            motion_solver=self.motion_name,
            seed=seed,
            cpu_mission=cpu_mission,
            cpu_motion=cpu_motion,
            wall_time=time.perf_counter() - t_wall,
            total_cost=total,
            plans=tuple(result_plans),
            legs=tuple(legs),
            events=tuple(events),
            concurrent=cfg.concurrent,
            objective=self.objective,
            waiting_time=waiting,
            message=message,
        )


def _duration(res: SolveResult) -> float:
    return float(res.solution.duration) if res.solution is not None else math.nan


def _leg_record(plan, i, j, t0, ex: LegExecution, task_time, expected, weight, has_task):
    obs = tuple(
        {
            "kind": o.kind,
            "centre_start": np.asarray(o.centre_at(t0)).tolist(),
            "centre_end": np.asarray(o.centre_at(t0 + ex.path_time)).tolist(),
            "radius_start": float(o.radius_at(t0)),
            "radius_end": float(o.radius_at(t0 + ex.path_time)),
        }
        for o in ex.truth
    )
    cost = float(ex.initial.metrics.get("cost", ex.path_time)) if ex.initial else ex.path_time
    viol = (
        {
            k[len("violation_") :]: float(v)
            for k, v in ex.initial.metrics.items()
            if k.startswith("violation_")
        }
        if ex.initial
        else {}
    )
    return LegRecord(
        plan=plan,
        i=i,
        j=j,
        start_time=t0,
        path_time=ex.path_time,
        task_time=task_time,
        expected_time=expected,
        weight=weight,
        has_task=has_task,
        motion_replans=ex.n_replans,
        motion_cost=cost,
        collision=not ex.collision_free,
        violations=viol,
        cpu_time=ex.cpu_time,
        path=ex.trajectory,
        path_times=ex.times,
        planned_paths=tuple(p.points for p in ex.plans),
        obstacles=obs,
    )


def _motion_factor(legs) -> float:
    """f(C_p) of (7-3): executed leg cost over the mission model's expectation."""
    if not legs:
        return 1.0
    return sum(lg.motion_cost + lg.task_time for lg in legs) / sum(lg.expected_time for lg in legs)


def _total_cost(net, cfg, weight, t, legs, cpu_mission, cpu_motion) -> float:
    """C_nabla (7-3) = C_R(flown route, actual time) * f(C_p) + CPU terms / T_nabla."""
    if not legs:
        return math.nan
    c_r = float(mission_cost(t, weight, net.budget, cfg.phi))
    return c_r * _motion_factor(legs) + cfg.cpu_weight * (cpu_mission + cpu_motion) / net.budget


def _with_costs(plans, legs, cfg):
    out = []
    from dataclasses import replace

    for p in plans:
        mine = [lg for lg in legs if lg.plan == p.index]
        c = p.cost * _motion_factor(mine) + cfg.cpu_weight * (
            p.cpu_time + sum(lg.cpu_time for lg in mine)
        ) / max(p.budget, 1e-9)
        out.append(replace(p, legs_flown=len(mine), total_cost=float(c)))
    return out
