"""The loop's motion layer: a leg's initial path, planned now or ahead, and its flight.

In concurrent mode (book 7.2: the layers run at the same time) the next leg's
initial path is planned in a worker while the current leg is flown; a
:class:`LegPrefetch` is that plan in flight. Paths are planned on what the
vehicle knows of the current (:mod:`armpa_opt.synchron.forecast`) and flown
in the true one (:mod:`armpa_opt.synchron.flight`).
"""

from __future__ import annotations

import math
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from armpa_opt.core.errors import ArmpaError
from armpa_opt.core.result import SolveResult
from armpa_opt.motion.problem import make_leg_problem
from armpa_opt.motion.replan import LegExecution
from armpa_opt.synchron.flight import (
    LegDeadline,
    LegFlight,
    clear_as_flown,
    collision_free_alternative,
    executed_cost,
    fly,
)
from armpa_opt.synchron.forecast import CurrentKnowledge
from armpa_opt.synchron.result import LegRecord
from armpa_opt.synchron.seeds import SeedStreams, Stream
from armpa_opt.synchron.settings import SynchronConfig

if TYPE_CHECKING:
    from armpa_opt.motion.solvers.base import MotionSolver
    from armpa_opt.world.current import CurrentField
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
        start_time: Simulated time at ``i`` when the leg's path is planned (the vehicle
            departs once the plan is ready, see ``wait_time`` of the record).
        has_task: Whether the edge's task is carried out (tasks are skipped on a fallback).
        task_time: Duration of that task (0 without one).
        expected: T_eps = t_ij the current plan expects for the leg (travel + task).
        model_travel: The mission model's travel time for the edge before the plan's
            observed-speed factor (what that factor is learnt against).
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
    model_travel: float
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
    future: Future[SolveResult | ArmpaError]


@dataclass(frozen=True)
class LegPlanner:
    """The motion layer of one run: true obstacles, initial path and flight of each leg.

    Attributes:
        world: Map, true current, obstacle model, vehicle and sonar.
        motion: The motion solver.
        settings: Loop settings (path model, sampling, update period, re-plan budget).
        seeds: The run's seed streams.
        knowledge: What the planners know of the current (shared with the mission layer).
    """

    world: World
    motion: MotionSolver
    settings: SynchronConfig
    seeds: SeedStreams
    knowledge: CurrentKnowledge

    def problem_options(self) -> dict[str, Any]:
        """Leg-problem settings shared by initial plans and in-leg re-plans."""
        cfg = self.settings
        return {
            "kinematics": cfg.kinematics,
            "samples": cfg.samples,
            "obstacle_margin": cfg.obstacle_margin,
            "current_sampling": cfg.current_sampling,
        }

    def flight(self) -> LegFlight:
        """The settings of a leg's flight."""
        cfg = self.settings
        return LegFlight(
            world=self.world, knowledge=self.knowledge, motion=self.motion,
            update_period=cfg.update_period, budget=cfg.replan_iterations,
            problem_options=self.problem_options(), obstacle_trigger=cfg.obstacle_trigger,
        )

    def truth(self, index: int, a: np.ndarray, b: np.ndarray, t0: float) -> ObstacleSet:
        """The true obstacles of the ``index``-th leg ``a -> b`` starting at ``t0``."""
        return self.world.leg_obstacles(a, b, self.seeds.seed(Stream.OBSTACLES, index), t0)

    def plan(
        self,
        index: int,
        a: np.ndarray,
        b: np.ndarray,
        t0: float,
        truth: ObstacleSet,
        current: CurrentField,
        attempt: int = 0,
    ) -> SolveResult | ArmpaError:
        """The leg's initial path on ``current``, with what the sonar sees from ``a`` at ``t0``.

        ``attempt`` numbers a leg planned again after a wait (its own seeds).

        A path across a sensed obstacle or the coast (checked as it would be flown,
        between its samples too) is replaced by a collision-free one from a
        differential-evolution re-plan when that finds one. A leg that cannot be
        planned at all (e.g. the current beats the vehicle over the whole window) is
        returned as its error.
        """
        rng = np.random.default_rng(self.seeds.seed(Stream.SENSING, index, attempt))
        sensed = self.world.sonar.sense(truth, a, t0, rng)
        try:
            problem = make_leg_problem(
                a, b, t0=t0, grid=self.world.grid, current=current, obstacles=sensed,
                vehicle=self.world.vehicle, **self.problem_options(),
            )
        except ArmpaError as exc:
            return exc
        res = self.motion.solve(problem, seed=self.seeds.seed(Stream.MOTION, index, attempt))
        # clear as the vehicle would fly it, the chords between the samples included
        if res.solution is not None and clear_as_flown(problem, res.solution.points):
            return replace(res, metrics={**res.metrics, "clear_as_flown": True})
        alt_seed = self.seeds.seed(Stream.ALTERNATIVE, index, attempt)
        return collision_free_alternative(problem, res, alt_seed)

    def initial(
        self, leg: Leg, prefetch: Prefetcher | None
    ) -> tuple[ObstacleSet, SolveResult | ArmpaError]:
        """The leg's true obstacles and initial path: prefetched if planned ahead, else now."""
        ahead = prefetch.take(leg.i, leg.j) if prefetch is not None else None
        if ahead is not None:
            return ahead.truth, ahead.future.result()
        truth = self.truth(leg.index, leg.start, leg.goal, leg.start_time)
        self.knowledge.update(leg.start_time)
        res = self.plan(
            leg.index, leg.start, leg.goal, leg.start_time, truth, self.knowledge.field
        )
        return truth, res

    def retry(
        self, leg: Leg, truth: ObstacleSet, t0: float, attempt: int
    ) -> SolveResult | ArmpaError:
        """The leg planned again for departure at ``t0`` (after a wait at its waypoint)."""
        self.knowledge.update(t0)
        return self.plan(
            leg.index, leg.start, leg.goal, t0, truth, self.knowledge.field, attempt=attempt
        )

    def fly(
        self, leg: Leg, truth: ObstacleSet, initial: SolveResult, depart: float,
        deadline: LegDeadline | None = None,
    ) -> LegExecution:
        """Fly the leg from ``depart`` on while the world evolves, re-planning inside it.

        With a ``deadline`` the leg may be given up on the way (see :class:`LegDeadline`).
        """
        rng = np.random.default_rng(self.seeds.seed(Stream.FLIGHT, leg.index))
        return fly(self.flight(), leg.start, leg.goal, depart, initial, truth, rng, deadline)

    def fly_back(
        self, leg: Leg, position: np.ndarray, t: float
    ) -> tuple[LegExecution | None, str]:
        """Fly from where a failed leg ended back to its start waypoint ``i``.

        Returns:
            The flight (``None`` if no path could be planned) and why it failed, if it did.
        """
        index = RETURN_OFFSET + leg.index
        truth = self.truth(index, position, leg.start, t)
        self.knowledge.update(t)
        res = self.plan(index, position, leg.start, t, truth, self.knowledge.field)
        if isinstance(res, ArmpaError) or res.solution is None:
            return None, f"no path back to waypoint {leg.i}: {_why(res)}"
        rng = np.random.default_rng(self.seeds.seed(Stream.FLIGHT, index))
        ex = fly(self.flight(), position, leg.start, t, res, truth, rng)
        return ex, ex.info.get("failure", "")


RETURN_OFFSET = 1_000_000
"""Seed index offset of the flight back after a failed leg (legs keep their own streams)."""


def _why(res: SolveResult | ArmpaError) -> str:
    """The reason a leg could not be planned."""
    if isinstance(res, ArmpaError):
        return str(res)
    return f"{res.status.value} {res.message}".strip()


class Prefetcher:
    """The concurrent mode's worker: plans at most one leg ahead of the one being flown.

    A context manager; leaving it waits for the worker and cancels queued plans.
    """

    def __init__(self, planner: LegPlanner) -> None:
        self.planner = planner
        self.pending: LegPrefetch | None = None
        self._pool = ThreadPoolExecutor(max_workers=1)

    def submit(self, index: int, i: int, j: int, a: np.ndarray, b: np.ndarray, t0: float) -> None:
        """Start planning the ``index``-th leg ``i -> j`` (positions ``a``, ``b``) for ``t0``.

        The leg is planned on the current as known now (the forecast is immutable).
        """
        truth = self.planner.truth(index, a, b, t0)
        current = self.planner.knowledge.field
        future = self._pool.submit(self.planner.plan, index, a, b, t0, truth, current)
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


def leg_record(
    leg: Leg, ex: LegExecution, *, wait: float, cost: float, violations: dict[str, float],
    failure: str = "",
) -> LegRecord:
    """The record of a flown leg: (6-14) cost and violations of the executed path.

    Args:
        leg: The leg as planned.
        ex: Its flight (for a failed leg, out and back).
        wait: Planning time the vehicle waited for at ``i`` before departing.
        cost: Motion cost C_p (6-14) of the executed path.
        violations: Its violations by kind.
        failure: Why the leg did not reach ``j`` (empty when it did).
    """
    t0 = leg.start_time + wait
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
    planned = float(ex.initial.metrics.get("cost", math.nan)) if ex.initial else math.nan
    reached = not failure
    return LegRecord(
        plan=leg.plan,
        i=leg.i,
        j=leg.j,
        start_time=leg.start_time,
        wait_time=wait,
        path_time=ex.path_time,
        task_time=leg.task_time if reached else 0.0,
        expected_time=leg.expected,
        weight=leg.weight if reached else 0.0,
        has_task=leg.has_task and reached,
        motion_replans=ex.n_replans,
        motion_cost=cost,
        planned_cost=planned,
        collision=not ex.collision_free,
        violations=violations,
        cpu_time=ex.cpu_time,
        reached=reached,
        failure=failure,
        path=ex.trajectory,
        path_times=ex.times,
        planned_paths=tuple(p.points for p in ex.plans),
        obstacles=obs,
        min_clearance_coast=float(ex.min_clearance_coast),
        min_clearance_obstacles=float(ex.min_clearance_obstacles),
    )


def flown_cost(planner: LegPlanner, a: np.ndarray, b: np.ndarray, t0: float,
               ex: LegExecution) -> tuple[float, dict[str, float]]:
    """(6-14) cost and violations of a flight's executed path, in the true world."""
    return executed_cost(planner.flight(), a, b, t0, ex)
