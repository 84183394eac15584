"""A leg flown in the true world by a planner that knows only what it has sensed.

The vehicle follows its path through the *true* current; every update period
it pings the sonar, profiles the water ahead with its HADCP and checks for a
new current pattern, and the motion planner re-plans on its *knowledge*
(:class:`~armpa_opt.synchron.forecast.CurrentKnowledge`) when one of them has
changed (SPEC 3.5, book 6.4, Figs 6.7–6.8). The re-plan itself is
:func:`armpa_opt.motion.replan.replan` (warm start from the path ahead, adopted
only if it improves on it), with one more rule: a path across a sensed obstacle
or the coast is never taken over one that is clear of them.

Two things end a leg early instead of bending the physics:

* a segment the vehicle cannot make good in the true current (the current
  beats it, or it cannot crab across) stops the vehicle where the segment
  starts; it re-plans from there, and if no path it can fly is found the leg
  fails with its reason (no creeping ahead at a floor speed);
* the update limit (``max_steps`` periods) is reached.

The true current is integrated over pieces of at most :data:`FLIGHT_STEP`
metres, and the flown trajectory is checked for collisions on a resampling
finer than both the map's cells and the smallest true obstacle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from armpa_opt.core.errors import ArmpaError
from armpa_opt.core.result import SolveResult
from armpa_opt.motion.cost import coast_clearance, evaluate_points
from armpa_opt.motion.kinematics import march
from armpa_opt.motion.metrics import PlannedPath
from armpa_opt.motion.problem import LegProblem, make_leg_problem
from armpa_opt.motion.replan import LegExecution, ReplanEvent, remaining_points, replan
from armpa_opt.motion.solvers import REGISTRY as MOTION_REGISTRY
from armpa_opt.synchron.forecast import CurrentKnowledge
from armpa_opt.world.obstacles import ObstacleSet

__all__ = ["LegFlight", "dense_clearances", "fly", "joined", "standing"]

STOP_DISTANCE = 100.0
"""No re-planning closer than this to the goal (m)."""
MAX_STEPS = 200
"""Update periods after which a leg is given up."""
MAX_STALLS = 2
"""Re-plans in a row that leave the vehicle unable to make way before the leg fails."""
FLIGHT_STEP = 20.0
"""Longest straight piece (m) the flight integrates the true current over: the planner's
samples can be hundreds of metres apart where a spline stretches, too coarse to meet a
narrow band of strong current."""


def densify(points: np.ndarray, step: float = FLIGHT_STEP) -> np.ndarray:
    """``points`` with every segment longer than ``step`` split evenly (ends kept)."""
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    n = np.maximum(np.ceil(seg / step).astype(int), 1)
    if np.all(n == 1):
        return points
    frac = np.concatenate([np.arange(k) / k for k in n])
    idx = np.repeat(np.arange(len(seg)), n)
    out = points[idx] + frac[:, None] * (points[idx + 1] - points[idx])
    return np.vstack([out, points[-1:]])


@dataclass(frozen=True, kw_only=True)
class LegFlight:
    """What a leg's flight needs besides its path: the world, the planner and their settings.

    Attributes:
        world: Map, true current, vehicle and sonar.
        knowledge: What the planner knows of the current (updated during the flight).
        motion: The motion solver (re-plans are warm-started).
        update_period: Seconds between environment updates.
        budget: Iteration budget of a re-plan (``None``: the solver's own).
        problem_options: Keyword arguments of :func:`make_leg_problem`.
        obstacle_trigger: "conflict": a sonar measurement re-plans when the path ahead
            does not keep its margins from what is sensed; "change": also when the
            number of obstacles in view changes.
    """

    world: Any
    knowledge: CurrentKnowledge
    motion: Any
    update_period: float
    budget: int | None
    problem_options: dict[str, Any]
    obstacle_trigger: str = "conflict"

    def problem(
        self, pos: np.ndarray, goal: np.ndarray, t: float, sensed: ObstacleSet
    ) -> LegProblem:
        """The leg problem from ``pos`` at ``t`` on what the planner knows."""
        w = self.world
        return make_leg_problem(
            pos, goal, t0=t, grid=w.grid, current=self.knowledge.field, obstacles=sensed,
            vehicle=w.vehicle, **self.problem_options,
        )


def dense_clearances(
    world: Any, truth: ObstacleSet, traj: np.ndarray, times: np.ndarray
) -> tuple[float, float, int]:
    """Smallest coast and obstacle clearance along a flown trajectory, and the samples used.

    Straight segments between the flown positions are resampled at half the
    smaller of a map cell and the smallest true obstacle radius.
    """
    spacing = 0.5 * (world.grid.resolution if world.grid is not None else 10.0)
    if len(truth):
        radii = np.concatenate([np.atleast_1d(truth.radii_at(t)) for t in (times[0], times[-1])])
        spacing = min(spacing, max(0.5 * float(radii.min()), 0.5))
    seg = np.linalg.norm(np.diff(traj, axis=0), axis=1)
    n = np.maximum(np.ceil(seg / spacing).astype(int), 1)
    frac = np.concatenate([np.arange(k) / k for k in n] + [np.zeros(1)])
    idx = np.concatenate([np.full(k, i) for i, k in enumerate(n)] + [[len(traj) - 2]])
    last = np.zeros(len(frac), dtype=bool)
    last[-1] = True
    frac[-1] = 1.0
    pts = traj[idx] + frac[:, None] * (traj[idx + 1] - traj[idx])
    tt = times[idx] + frac * (times[idx + 1] - times[idx])
    clr_c = (world.grid.clearance_at(pts[:, :2]) if world.grid is not None
             else np.full(len(pts), np.inf))
    clr_o = truth.clearance(pts, tt) if len(truth) else np.full(len(pts), np.inf)
    return float(clr_c.min()), float(clr_o.min()), len(pts)


def clear_as_flown(problem: LegProblem, points: np.ndarray, *, margins: bool = False) -> bool:
    """Whether a path keeps off the coast and the sensed obstacles of ``problem``.

    ``points`` are checked as the vehicle flies them: the straight segments between
    them resampled at half a map cell (a long detour has samples hundreds of metres
    apart, and a segment between two clear samples can cross an obstacle). Every
    resample must be clear by :data:`CHORD_FLOOR` resampling steps: a point of a
    segment is within half a step of a resample, and the interpolated clearance
    falls by at most √2 per metre, so the whole segment is clear. With ``margins``
    the path must keep the problem's coast and obstacle margins as well.
    """
    return _Clearance.of(problem, points).clear(margins)


@dataclass(frozen=True)
class _Clearance:
    """Smallest coast and obstacle clearance of a path as flown, and what it must keep."""

    problem: LegProblem
    coast: float
    obstacles: float
    floor: float

    @classmethod
    def of(cls, problem: LegProblem, points: np.ndarray) -> _Clearance:
        step = 0.5 * problem.grid.resolution if problem.grid is not None else 5.0
        pts = densify(points, step)[None]
        if len(problem.obstacles):  # the obstacles' clearance needs the times: the march
            ev = evaluate_points(problem, pts)
            coast, obstacles = ev.coast_clearance.min(), ev.obstacle_clearance.min()
        else:
            coast, obstacles = coast_clearance(problem, pts).min(), math.inf
        return cls(problem, float(coast), float(obstacles), CHORD_FLOOR * step)

    def clear(self, margins: bool = False) -> bool:
        """Whether the path is clear (keeping the problem's margins with ``margins``)."""
        p = self.problem
        coast, obstacle = (p.coast_margin, p.obstacle_margin) if margins else (0.0, 0.0)
        return self.coast >= max(coast, self.floor) and self.obstacles >= max(obstacle, self.floor)


CHORD_FLOOR = 0.75
"""Clearance (in resampling steps) every resample of a path checked as flown must keep."""


@dataclass
class _Flown:
    """The running state of one leg's flight."""

    path: PlannedPath
    plans: list
    traj: list
    times: list
    events: list
    pos: np.ndarray
    t: float
    n_sensed: int
    cpu: float
    evals: int
    reached: bool = False
    failure: str = ""
    stalls: int = 0


@dataclass(frozen=True)
class LegDeadline:
    """When a leg is not worth finishing: it would end the mission late, a way round fits.

    Attributes:
        arrive_by: Latest arrival at the goal from which the leg's task and the fastest
            way on to D still end by T_nabla.
        back_by: Latest return to the start from which the fastest way to D avoiding the
            leg still ends in time, the reserve kept (``-inf``: there is no such way).
        speed: Speed assumed for the way back to the start, m/s.
    """

    arrive_by: float
    back_by: float
    speed: float

    def abandon(self, t: float, position: np.ndarray, start: np.ndarray, arrival: float
                ) -> str:
        """Why the leg is given up at ``t`` with the goal reached at ``arrival`` ("" if not)."""
        if arrival <= self.arrive_by:
            return ""
        back = t + float(np.linalg.norm(np.asarray(position) - start)) / self.speed
        if back > self.back_by:
            return ""
        return (f"given up: arriving at {arrival:.0f} s leaves no time for the way on "
                f"(latest {self.arrive_by:.0f} s), a way round fits from the start by "
                f"{self.back_by:.0f} s")


def fly(
    flight: LegFlight,
    start: np.ndarray,
    goal: np.ndarray,
    t0: float,
    initial: SolveResult,
    truth: ObstacleSet,
    rng: np.random.Generator,
    deadline: LegDeadline | None = None,
) -> LegExecution:
    """Fly a leg from ``start`` at ``t0`` along ``initial``'s path, re-planning on the way.

    With a ``deadline`` the leg is given up at an in-leg re-plan whose path would arrive
    too late for the mission while a way round still fits (the caller flies back).

    Returns:
        The flight; ``info["failure"]`` says why a leg that did not reach ``goal`` ended.
    """
    a, b = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    st = _Flown(
        path=initial.solution, plans=[initial.solution], traj=[a.copy()], times=[float(t0)],
        events=[ReplanEvent(t0, tuple(a), "initial", True, math.nan, float(initial.objective),
                            initial.stats.evaluations, initial.stats.cpu_time,
                            initial.status.value)],
        pos=a.copy(), t=float(t0), n_sensed=len(flight.world.sonar.sense(truth, a, t0, rng)),
        cpu=initial.stats.cpu_time, evals=initial.stats.evaluations,
    )
    for _ in range(MAX_STEPS):
        stuck, ahead, j = _fly_period(flight, st)
        if st.reached or st.failure:
            break
        if not stuck and np.linalg.norm(b - st.pos) < STOP_DISTANCE:
            continue
        heading = ahead[min(j + 1, len(ahead) - 1)] - st.pos
        reasons, sensed, built = _replan_reasons(flight, st, b, truth, heading, stuck, rng)
        if reasons and _replan(flight, st, b, sensed, reasons, stuck, rng, built):
            break
        if reasons and deadline is not None:
            st.failure = deadline.abandon(st.t, st.pos, a, float(st.path.times[-1]))
            if st.failure:
                break
    else:
        st.failure = f"the goal was not reached within {MAX_STEPS} update periods"
    return _execution(flight.world, st, initial, truth, t0)


def _fly_period(flight: LegFlight, st: _Flown) -> tuple[bool, np.ndarray, int]:
    """Follow the path in the true current for one update period (or to where it is stuck)."""
    world = flight.world
    model = flight.problem_options.get("kinematics", "crab")
    ahead = densify(remaining_points(st.path, st.pos))
    kin = march(ahead[None], world.current, st.t, world.vehicle.speed, model)
    tt, blocked = kin.times[0], kin.infeasible[0]
    j = max(int(np.searchsorted(tt, st.t + flight.update_period, side="right")) - 1, 1)
    j = min(j, len(ahead) - 1)
    stuck = bool(blocked[:j].any())
    if stuck:  # it stops where the first segment it cannot make good begins
        j = int(np.argmax(blocked[:j]))
    st.traj.extend(ahead[1 : j + 1])
    st.times.extend(tt[1 : j + 1])
    if not stuck and j == len(ahead) - 1:
        st.reached = True
        return stuck, ahead, j
    if j > 0:
        st.pos, st.t = ahead[j].copy(), float(tt[j])
        st.stalls = 0
    if stuck:
        st.stalls += 1
        if st.stalls > MAX_STALLS:
            st.failure = "the current beats the vehicle on every path tried"
    return stuck, ahead, j


def _replan_reasons(flight: LegFlight, st: _Flown, goal: np.ndarray, truth: ObstacleSet,
                    heading: np.ndarray, stuck: bool, rng: np.random.Generator
                    ) -> tuple[list[str], ObstacleSet, LegProblem | None]:
    """Why the vehicle re-plans now (if at all) and what its sonar sees.

    Also the leg problem on what is sensed, when one was built to check the path ahead
    (a re-plan then reuses it), else ``None``.
    """
    know = flight.knowledge
    reasons = ["cannot make good"] if stuck else []
    if know.update(st.t):
        reasons.append("current step")
    if know.measure(st.pos, heading, st.t, rng) > know.threshold:
        reasons.append("current measured")
    sensed = flight.world.sonar.sense(truth, st.pos, st.t, rng)
    # a measurement re-plans when the path ahead does not keep its margins from what is
    # sensed now (and, with the "change" trigger, whenever an obstacle enters or leaves
    # the sonar's view)
    built = None
    if flight.obstacle_trigger == "change" and len(sensed) != st.n_sensed:
        reasons.append("obstacle measurement")
    elif len(sensed) > 0:
        try:
            built = flight.problem(st.pos, goal, st.t, sensed)
        except ArmpaError:  # the re-plan builds it again and reports why it cannot
            reasons.append("obstacle measurement")
        else:
            if not clear_as_flown(built, remaining_points(st.path, st.pos), margins=True):
                reasons.append("obstacle measurement")
    return reasons, sensed, built


def _replan(flight: LegFlight, st: _Flown, goal: np.ndarray, sensed: ObstacleSet,
            reasons: list[str], stuck: bool, rng: np.random.Generator,
            built: LegProblem | None = None) -> bool:
    """Re-plan from where the vehicle is (on ``built`` if given); ``True`` when it failed."""
    try:
        problem_now = built if built is not None else flight.problem(st.pos, goal, st.t, sensed)
    except ArmpaError as exc:  # e.g. the forecast current beats the vehicle everywhere
        st.events.append(ReplanEvent(st.t, tuple(st.pos), f"skipped: {exc}", False))
        if stuck:
            st.failure = f"no path can be planned from where the vehicle is stuck: {exc}"
        return stuck
    out = replan(problem_now, st.path, flight.motion, seed=int(rng.integers(2**31 - 1)),
                 budget=flight.budget)
    st.n_sensed = len(problem_now.obstacles)
    st.cpu += out.result.stats.cpu_time
    st.evals += out.result.stats.evaluations
    adopted = out.adopted
    # each candidate path is checked as flown once, with and without margins
    rest = _Clearance.of(problem_now, remaining_points(st.path, st.pos))
    new = _Clearance.of(problem_now, remaining_points(out.path, st.pos)) if adopted else rest
    if adopted and not new.clear():
        # a path across what the sonar sees (between its samples too) is never taken
        # over a clear one
        adopted = not rest.clear()
    result, new_cost, path = out.result, out.new_cost, out.path
    ahead = new if adopted else rest
    if not ahead.clear(margins=True):
        # the path the vehicle would follow does not keep its margins from what is
        # sensed: a full re-plan from scratch, taken if it does (or if it is clear where
        # that path is not)
        alt = MOTION_REGISTRY.get("de")().solve(problem_now, seed=int(rng.integers(2**31 - 1)))
        st.cpu += alt.stats.cpu_time
        st.evals += alt.stats.evaluations
        alt_c = (_Clearance.of(problem_now, alt.solution.points) if alt.solution is not None
                 else None)
        if alt_c is not None and alt_c.clear() and (alt_c.clear(margins=True)
                                                   or not ahead.clear()):
            adopted, result, path = True, alt, alt.solution
            new_cost = float(alt.metrics["cost"])
            reasons = [*reasons, "full re-plan"]
    st.events.append(ReplanEvent(st.t, tuple(st.pos), " + ".join(reasons), adopted,
                                 out.previous_cost, new_cost,
                                 result.stats.evaluations, result.stats.cpu_time,
                                 result.status.value))
    if adopted:
        st.path = path
        st.plans.append(st.path)
    elif stuck and not bool(out.result.metrics.get("feasible", False)):
        st.failure = "no path the vehicle can make good against the current"
        return True
    return False


def collision_free_alternative(problem: LegProblem, first: SolveResult, seed: int
                               ) -> SolveResult:
    """A DE plan from scratch for a leg whose plan ``first`` is not clear as flown.

    The alternative is taken if it is clear as flown (:func:`clear_as_flown`); otherwise
    the better of the two by cost. Its CPU time is added to the result taken, and its
    metrics say whether it is clear as flown (``clear_as_flown``).
    """
    alt = MOTION_REGISTRY.get("de")().solve(problem, seed=seed)
    cpu = first.stats.cpu_time + alt.stats.cpu_time
    alt_clear = alt.solution is not None and clear_as_flown(problem, alt.solution.points)
    take_alt = alt.solution is not None and (
        alt_clear or first.solution is None or float(alt.objective) < float(first.objective)
    )
    chosen = alt if take_alt else first
    return replace(chosen, stats=replace(chosen.stats, cpu_time=cpu),
                   metrics={**chosen.metrics, "clear_as_flown": bool(take_alt and alt_clear)})


def _execution(world, st: _Flown, initial: SolveResult, truth: ObstacleSet, t0: float
               ) -> LegExecution:
    """The flown leg as a :class:`LegExecution`, its clearances checked densely."""
    traj_arr, times_arr = np.array(st.traj), np.array(st.times)
    if len(traj_arr) == 1:  # stuck at the start: a zero-length trajectory
        traj_arr, times_arr = np.vstack([traj_arr, traj_arr]), np.r_[times_arr, times_arr]
    clr_c, clr_o, n_dense = dense_clearances(world, truth, traj_arr, times_arr)
    return LegExecution(
        trajectory=traj_arr, times=times_arr, path_time=float(times_arr[-1] - t0),
        reached=st.reached, events=tuple(st.events), plans=tuple(st.plans), initial=initial,
        collision_free=bool(clr_c >= 0 and clr_o >= 0),
        min_clearance_coast=clr_c, min_clearance_obstacles=clr_o,
        truth=truth, cpu_time=st.cpu, evaluations=st.evals,
        info={"failure": st.failure, "dense_samples": n_dense, "final_position": st.pos.tolist()},
    )


def executed_cost(
    flight: LegFlight, start: np.ndarray, goal: np.ndarray, t0: float,
    ex: LegExecution,
) -> tuple[float, dict[str, float]]:
    """Cost (6-14) and violations of the flown trajectory in the true world.

    The trajectory is evaluated as a sampled path through the true current, with
    the leg's true obstacles, so its time is the flown ``T_p`` and its
    violations those of the flight.
    """
    w = flight.world
    problem = make_leg_problem(
        start, goal, t0=t0, grid=w.grid, current=w.current, obstacles=ex.truth,
        vehicle=w.vehicle, check_reachable=False, **flight.problem_options,
    )
    pts = ex.trajectory
    keep = np.r_[True, np.linalg.norm(np.diff(pts, axis=0), axis=1) > 1e-9]
    pts = pts[keep] if keep.sum() >= 2 else pts
    ev = evaluate_points(problem, pts[None])
    viol = {k: float(v[0]) for k, v in ev.violations.items()}
    # the time is the flown one (a vehicle stopped by the current has no march time)
    cost = float(ev.cost[0] - ev.base[0]) + ex.path_time
    return cost, viol


def joined(out: LegExecution, back: LegExecution) -> LegExecution:
    """A failed leg's flight out followed by its flight back."""
    return replace(
        out,
        trajectory=np.vstack([out.trajectory, back.trajectory[1:]]),
        times=np.concatenate([out.times, back.times[1:]]),
        path_time=out.path_time + back.path_time,
        reached=False,
        events=out.events + back.events,
        plans=out.plans + back.plans,
        collision_free=out.collision_free and back.collision_free,
        min_clearance_coast=min(out.min_clearance_coast, back.min_clearance_coast),
        min_clearance_obstacles=min(out.min_clearance_obstacles, back.min_clearance_obstacles),
        cpu_time=out.cpu_time + back.cpu_time,
        evaluations=out.evaluations + back.evaluations,
    )


def standing(position: np.ndarray, t: float, truth: ObstacleSet) -> LegExecution:
    """The flight of a leg that could not even be planned: the vehicle stays where it is."""
    return LegExecution(
        trajectory=np.vstack([position, position]),
        times=np.array([t, t]),
        path_time=0.0,
        reached=False,
        events=(),
        plans=(),
        initial=None,
        collision_free=True,
        min_clearance_coast=math.inf,
        min_clearance_obstacles=math.inf,
        truth=truth,
        cpu_time=0.0,
        evaluations=0,
    )
