"""The loop's motion layer: a leg's initial path, planned now or ahead, and its flight.

In concurrent mode (book 7.2: the layers run at the same time) the next leg's
initial path is planned in a worker while the current leg is flown; a
:class:`LegPrefetch` is that plan in flight.
"""

from __future__ import annotations

import math
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from armpa_opt.core.result import SolveResult
from armpa_opt.motion.problem import make_leg_problem
from armpa_opt.motion.replan import LegExecution, simulate_leg
from armpa_opt.synchron.result import LegRecord
from armpa_opt.synchron.seeds import SeedStreams, Stream
from armpa_opt.synchron.settings import SynchronConfig

if TYPE_CHECKING:
    from armpa_opt.motion.solvers.base import MotionSolver
    from armpa_opt.world.obstacles import ObstacleSet
    from armpa_opt.world.world import World


@dataclass(frozen=True, kw_only=True)
class Leg:
    """A leg about to be flown, as the current mission plan sees it.

    Attributes:
        index: Position of the leg in the mission (0 for the first); indexes its seeds.
        plan: Index of the mission plan the leg belongs to.
        i: Waypoint left.
        j: Waypoint to reach.
        start: Position of ``i``.
        goal: Position of ``j``.
        start_time: Simulated departure time.
        has_task: Whether the edge's task is carried out (tasks are skipped on a fallback).
        task_time: Duration of that task (0 without one).
        expected: T_eps = t_ij the current plan expects for the leg (travel + task).
        weight: Weight the leg earns (a skipped task earns nothing).
    """

    index: int
    plan: int
    i: int
    j: int
    start: np.ndarray
    goal: np.ndarray
    start_time: float
    has_task: bool
    task_time: float
    expected: float
    weight: float


@dataclass(frozen=True)
class LegPrefetch:
    """A leg's initial path being planned in the worker while the previous leg is flown.

    Attributes:
        i: Waypoint the prefetched leg leaves.
        j: Waypoint it goes to.
        start_time: Departure time the path is planned for: the current leg's planned end.
        truth: The leg's true obstacles.
        future: The motion planner's result.
    """

    i: int
    j: int
    start_time: float
    truth: ObstacleSet
    future: Future[SolveResult]


@dataclass(frozen=True)
class LegPlanner:
    """The motion layer of one run: true obstacles, initial path and flight of each leg.

    Attributes:
        world: Map, true current, obstacle model, vehicle and sonar.
        motion: The motion solver.
        settings: Loop settings (path model, sampling, update period, re-plan budget).
        seeds: The run's seed streams.
    """

    world: World
    motion: MotionSolver
    settings: SynchronConfig
    seeds: SeedStreams

    def problem_options(self) -> dict[str, Any]:
        """Leg-problem settings shared by initial plans and in-leg re-plans."""
        cfg = self.settings
        return {
            "kinematics": cfg.kinematics,
            "samples": cfg.samples,
            "obstacle_margin": cfg.obstacle_margin,
        }

    def truth(self, index: int, a: np.ndarray, b: np.ndarray, t0: float) -> ObstacleSet:
        """The true obstacles of the ``index``-th leg ``a -> b`` starting at ``t0``."""
        return self.world.leg_obstacles(a, b, self.seeds.seed(Stream.OBSTACLES, index), t0)

    def plan(
        self, index: int, a: np.ndarray, b: np.ndarray, t0: float, truth: ObstacleSet
    ) -> SolveResult:
        """The leg's initial path, planned with what the sonar sees from ``a`` at ``t0``."""
        rng = np.random.default_rng(self.seeds.seed(Stream.SENSING, index))
        sensed = self.world.sonar.sense(truth, a, t0, rng)
        problem = make_leg_problem(
            a,
            b,
            t0=t0,
            grid=self.world.grid,
            current=self.world.current,
            obstacles=sensed,
            vehicle=self.world.vehicle,
            **self.problem_options(),
        )
        return self.motion.solve(problem, seed=self.seeds.seed(Stream.MOTION, index))

    def initial(self, leg: Leg, prefetch: Prefetcher | None) -> tuple[ObstacleSet, SolveResult]:
        """The leg's true obstacles and initial path: prefetched if planned ahead, else now."""
        ahead = prefetch.take(leg.i, leg.j) if prefetch is not None else None
        if ahead is not None:
            return ahead.truth, ahead.future.result()
        truth = self.truth(leg.index, leg.start, leg.goal, leg.start_time)
        return truth, self.plan(leg.index, leg.start, leg.goal, leg.start_time, truth)

    def fly(self, leg: Leg, truth: ObstacleSet, initial: SolveResult) -> LegExecution:
        """Fly the leg while the world evolves, re-planning inside it (SPEC 3.5)."""
        cfg = self.settings
        return simulate_leg(
            self.world,
            leg.start,
            leg.goal,
            leg.start_time,
            self.motion,
            self.world.sonar,
            cfg.update_period,
            rng=self.seeds.seed(Stream.FLIGHT, leg.index),
            truth=truth,
            initial=initial,
            budget=cfg.replan_iterations,
            problem_options=self.problem_options(),
        )


class Prefetcher:
    """The concurrent mode's worker: plans at most one leg ahead of the one being flown.

    A context manager; leaving it waits for the worker and cancels queued plans.
    """

    def __init__(self, planner: LegPlanner) -> None:
        self.planner = planner
        self.pending: LegPrefetch | None = None
        self._pool = ThreadPoolExecutor(max_workers=1)

    def submit(self, index: int, i: int, j: int, a: np.ndarray, b: np.ndarray, t0: float) -> None:
        """Start planning the ``index``-th leg ``i -> j`` (positions ``a``, ``b``) for ``t0``."""
        truth = self.planner.truth(index, a, b, t0)
        future = self._pool.submit(self.planner.plan, index, a, b, t0, truth)
        self.pending = LegPrefetch(i, j, t0, truth, future)

    def take(self, i: int, j: int) -> LegPrefetch | None:
        """The pending plan if it is for leg ``i -> j``; the pending plan is dropped either way."""
        ahead, self.pending = self.pending, None
        if ahead is not None and (ahead.i, ahead.j) == (i, j):
            return ahead
        return None

    def drop(self) -> None:
        """Forget the pending plan (the route it was for has been replaced)."""
        self.pending = None

    def __enter__(self) -> Prefetcher:
        return self

    def __exit__(self, *exc: object) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)


def planned_duration(res: SolveResult) -> float:
    """Travel time of a motion plan's path (NaN without a path)."""
    return float(res.solution.duration) if res.solution is not None else math.nan


def leg_record(leg: Leg, ex: LegExecution) -> LegRecord:
    """The record of a flown leg; motion cost and violations are the initial plan's."""
    t0 = leg.start_time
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
        plan=leg.plan,
        i=leg.i,
        j=leg.j,
        start_time=t0,
        path_time=ex.path_time,
        task_time=leg.task_time,
        expected_time=leg.expected,
        weight=leg.weight,
        has_task=leg.has_task,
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
