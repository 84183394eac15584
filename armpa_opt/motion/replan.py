"""Online re-planning inside a leg (6.2.2, Figs 6.4–6.5, SPEC 3.5).

When the environment changes while the vehicle is on a leg — the current
steps to a new snapshot, or the sonar returns a new obstacle measurement —
the planner re-plans from the vehicle's present position and time to the
same goal. The previous path is *re-projected* onto the new leg (a
least-squares fit of the new spline, with the new start, to the part of the
old path still ahead) and handed to the solver as its warm start. The new
path is adopted only if it is feasible and cheaper than continuing on the old
one under the updated world; otherwise the vehicle keeps its old path.

:func:`simulate_leg` runs this loop while the world evolves: the vehicle
follows its path in the *true* current, the truth obstacles move on, the
sonar senses them with noise, and a re-plan is considered every
``update_period`` seconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from armpa_opt.core.errors import ArmpaError
from armpa_opt.core.result import SolveResult
from armpa_opt.core.rng import as_generator
from armpa_opt.motion.cost import evaluate_points
from armpa_opt.motion.kinematics import march
from armpa_opt.motion.metrics import KINEMATIC_TOL, PlannedPath
from armpa_opt.motion.problem import LegProblem, make_leg_problem
from armpa_opt.motion.solvers.base import MotionSolver
from armpa_opt.world.current import CurrentField
from armpa_opt.world.obstacles import ObstacleSet, Sonar


@dataclass(frozen=True)
class ReplanOutcome:
    """Result of one re-planning attempt.

    Attributes:
        adopted: Whether the new path replaces the old one.
        path: The path to follow from now on (the new one, or the old one).
        result: The solver's result on the updated problem.
        previous_cost: Cost (6-14) of continuing on the old path, updated world.
        new_cost: Cost of the new path (``inf`` without a solution).
        warm_start: The re-projected decision vector given to the solver.
    """

    adopted: bool
    path: PlannedPath
    result: SolveResult
    previous_cost: float
    new_cost: float
    warm_start: np.ndarray


def remaining_points(previous: PlannedPath, position: np.ndarray) -> np.ndarray:
    """The part of ``previous`` still ahead of ``position``, starting at ``position``."""
    pts = previous.points
    i = int(np.argmin(np.linalg.norm(pts - position, axis=1)))
    rest = pts[i + 1 :]
    if len(rest) == 0:
        rest = pts[-1:]
    return np.vstack([position[None], rest])


def reproject(previous: PlannedPath, problem: LegProblem) -> np.ndarray:
    """Re-project a previous path onto ``problem``'s leg (new start, same goal).

    Returns:
        A decision vector of ``problem`` whose spline best follows what was left
        of the previous path, clipped to the new window.
    """
    rest = remaining_points(previous, problem.start)
    if np.linalg.norm(rest[-1] - problem.goal) > 1e-6:
        rest = np.vstack([rest, problem.goal[None]])
    x = problem.basis.fit(rest, problem.start, problem.goal)
    return np.clip(x, problem.lower, problem.upper)


def replan(
    problem_now: LegProblem,
    previous_path: PlannedPath,
    solver: MotionSolver,
    *,
    seed: int | None = None,
    budget: int | None = None,
    time_limit: float | None = None,
) -> ReplanOutcome:
    """Re-plan from the vehicle's current state, seeded by the previous path (Fig 6.5).

    Args:
        problem_now: The leg problem now: start = vehicle position, ``t0`` = now,
            current and sensed obstacles as known now.
        previous_path: The path the vehicle is following.
        solver: Any motion solver (warm-started with the re-projected path).
        seed: Seed of the solver run.
        budget: Iteration budget of the re-plan (``None``: the solver's own).
        time_limit: Wall-clock limit of the re-plan, seconds.
    """
    x_warm = reproject(previous_path, problem_now)
    rest = remaining_points(previous_path, problem_now.start)
    prev_eval = evaluate_points(problem_now, rest[None])
    previous_cost = float(prev_eval.cost[0])
    result = solver.with_budget(budget).solve(
        problem_now, seed=seed, time_limit=time_limit, warm_start=x_warm
    )
    ok = result.solution is not None and bool(result.metrics.get("feasible", False))
    new_cost = float(result.metrics["cost"]) if result.solution is not None else math.inf
    previous_ok = all(float(v[0]) <= KINEMATIC_TOL for v in prev_eval.violations.values())
    # (Fig 6.5) follow the new path only if it satisfies (6-14) and improves on the old one;
    # when the new measurements make the old path itself violate (6-14) (an obstacle now
    # sensed across it), any path of lower penalised cost is the better one to follow
    adopted = new_cost < previous_cost and (ok or not previous_ok)
    return ReplanOutcome(
        adopted=adopted,
        path=result.solution if adopted else previous_path,
        result=result,
        previous_cost=previous_cost,
        new_cost=new_cost,
        warm_start=x_warm,
    )


@dataclass(frozen=True)
class ReplanEvent:
    """One entry of a leg's timeline."""

    time: float
    position: tuple[float, float, float]
    reason: str
    adopted: bool
    previous_cost: float = math.nan
    new_cost: float = math.nan
    evaluations: int = 0
    cpu_time: float = 0.0
    status: str = ""


@dataclass(frozen=True)
class LegExecution:
    """What happened on a leg executed with online re-planning.

    Attributes:
        trajectory: Positions actually visited ``(k, 3)``.
        times: Time at each position ``(k,)``.
        path_time: Executed travel time ``T_℘`` (s).
        reached: Whether the vehicle reached the goal.
        events: Initial plan and every re-planning attempt.
        plans: Every path followed (initial first, then each adopted re-plan).
        initial: The initial solver result.
        collision_free: No executed sample on a non-water cell or inside a true
            obstacle boundary.
        min_clearance_coast: Smallest coast clearance along the trajectory (m).
        min_clearance_obstacles: Smallest clearance to the true obstacles (m).
        truth: The true obstacles of the leg.
        cpu_time: Planner CPU time summed over all plans (s).
        evaluations: Cost evaluations summed over all plans.
    """

    trajectory: np.ndarray
    times: np.ndarray
    path_time: float
    reached: bool
    events: tuple[ReplanEvent, ...]
    plans: tuple[PlannedPath, ...]
    initial: SolveResult
    collision_free: bool
    min_clearance_coast: float
    min_clearance_obstacles: float
    truth: ObstacleSet
    cpu_time: float
    evaluations: int
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def n_replans(self) -> int:
        """Number of re-plans adopted."""
        return sum(e.adopted for e in self.events if e.reason != "initial")


def _snapshot(current: CurrentField, t: float) -> int:
    return int(current.snapshot_index(t))


@dataclass(frozen=True)
class _FlightSetup:
    """What stays fixed while a leg is flown: the world, the sensing, the re-planner."""

    world: Any
    sonar: Sonar
    truth: ObstacleSet
    goal: np.ndarray
    gen: np.random.Generator
    options: dict[str, Any]
    replanner: MotionSolver
    budget: int | None
    update_period: float
    stop_distance: float

    def problem_at(self, pos: np.ndarray, t: float) -> LegProblem:
        """The leg from ``pos`` at ``t`` to the goal, with the obstacles sensed now."""
        sensed = self.sonar.sense(self.truth, pos, t, self.gen)
        return make_leg_problem(
            pos, self.goal, t0=t, grid=self.world.grid, current=self.world.current,
            obstacles=sensed, vehicle=self.world.vehicle, **self.options,
        )


@dataclass
class _LegState:
    """The running state of a leg: where the vehicle is, what it follows, what happened."""

    path: PlannedPath
    pos: np.ndarray
    t: float
    snap: int
    n_sensed: int
    cpu: float
    evals: int
    plans: list[PlannedPath]
    events: list[ReplanEvent]
    traj: list[np.ndarray]
    times: list[float]
    reached: bool = False


def _start_state(leg: _FlightSetup, first: SolveResult, a: np.ndarray, t0: float,
                 n_sensed: int) -> _LegState:
    """The state at the leg's start, following the initial plan ``first``."""
    path: PlannedPath = first.solution  # type: ignore[assignment]
    event = ReplanEvent(t0, tuple(a), "initial", True, math.nan, float(first.objective),
                        first.stats.evaluations, first.stats.cpu_time, first.status.value)
    return _LegState(
        path=path, pos=a.copy(), t=float(t0), snap=_snapshot(leg.world.current, t0),
        n_sensed=n_sensed, cpu=first.stats.cpu_time, evals=first.stats.evaluations,
        plans=[path], events=[event], traj=[a.copy()], times=[float(t0)],
    )


def _advance(leg: _FlightSetup, state: _LegState) -> bool:
    """Follow the path in the true current up to the next update; ``True`` at the goal."""
    ahead = remaining_points(state.path, state.pos)
    model = leg.options.get("kinematics", "crab")
    world = leg.world
    tt = march(ahead[None], world.current, state.t, world.vehicle.speed, model).times[0]
    horizon = state.t + leg.update_period
    # advance to the last sample reached before the next update (at least one)
    j = max(int(np.searchsorted(tt, horizon, side="right")) - 1, 1)
    if j >= len(ahead) - 1:
        state.traj.extend(ahead[1:])
        state.times.extend(tt[1:])
        state.reached = True
        return True
    state.traj.extend(ahead[1 : j + 1])
    state.times.extend(tt[1 : j + 1])
    state.pos, state.t = ahead[j].copy(), float(tt[j])
    return False


def _sense_and_replan(leg: _FlightSetup, state: _LegState) -> None:
    """Sense at the vehicle's position; re-plan after a current step or with obstacles in view."""
    if np.linalg.norm(leg.goal - state.pos) < leg.stop_distance:
        return
    new_snap = _snapshot(leg.world.current, state.t)
    try:
        problem_now = leg.problem_at(state.pos, state.t)
    except ArmpaError as exc:  # e.g. the vehicle was pushed onto a non-water cell
        state.events.append(ReplanEvent(state.t, tuple(state.pos), f"skipped: {exc}", False))
        return
    reasons = []
    if new_snap != state.snap:
        reasons.append("current step")
    if len(problem_now.obstacles) > 0 or state.n_sensed > 0:
        reasons.append("obstacle measurement")
    if not reasons:
        return
    out = replan(problem_now, state.path, leg.replanner, seed=int(leg.gen.integers(2**31 - 1)),
                 budget=leg.budget)
    state.snap, state.n_sensed = new_snap, len(problem_now.obstacles)
    _record_replan(state, out, " + ".join(reasons))


def _record_replan(state: _LegState, out: ReplanOutcome, reason: str) -> None:
    """Book a re-plan's effort and event; follow its path if it was adopted."""
    stats = out.result.stats
    state.cpu += stats.cpu_time
    state.evals += stats.evaluations
    state.events.append(ReplanEvent(state.t, tuple(state.pos), reason, out.adopted,
                                    out.previous_cost, out.new_cost, stats.evaluations,
                                    stats.cpu_time, out.result.status.value))
    if out.adopted:
        state.path = out.path
        state.plans.append(state.path)


def _execution(leg: _FlightSetup, state: _LegState, first: SolveResult, t0: float) -> LegExecution:
    """The executed leg, with its clearances to the coast and to the true obstacles."""
    traj, times = np.array(state.traj), np.array(state.times)
    grid, truth = leg.world.grid, leg.truth
    clr_c = grid.clearance_at(traj[:, :2]) if grid is not None else np.full(len(traj), np.inf)
    clr_o = truth.clearance(traj, times) if len(truth) else np.full(len(traj), np.inf)
    return LegExecution(
        trajectory=traj, times=times, path_time=float(times[-1] - t0),
        reached=state.reached, events=tuple(state.events), plans=tuple(state.plans),
        initial=first, collision_free=bool(clr_c.min() >= 0 and clr_o.min() >= 0),
        min_clearance_coast=float(clr_c.min()), min_clearance_obstacles=float(clr_o.min()),
        truth=truth, cpu_time=state.cpu, evaluations=state.evals,
    )


def simulate_leg(
    world: Any,
    start: object,
    goal: object,
    t0: float,
    solver: MotionSolver,
    sonar: Sonar | None = None,
    update_period: float = 120.0,
    rng: int | np.random.Generator | None = None,
    *,
    truth: ObstacleSet | None = None,
    budget: int | None = None,
    replan_solver: MotionSolver | None = None,
    stop_distance: float = 100.0,
    max_steps: int = 200,
    problem_options: dict[str, Any] | None = None,
    initial: SolveResult | None = None,
) -> LegExecution:
    """Execute a leg while the world evolves, re-planning inside it (SPEC 3.5).

    Args:
        world: A :class:`~armpa_opt.world.World` (map, true current, vehicle, sonar).
        start: Leg start ``(x, y, z)``.
        goal: Leg goal.
        t0: Time the leg starts (s).
        solver: Planner of the initial path.
        sonar: Obstacle sensor (default: ``world.sonar``).
        update_period: Seconds between environment updates (sonar pings, checks
            for a current step).
        rng: Seed or generator of sensing noise, obstacle draws and solver seeds.
        truth: True obstacles (default: drawn with ``world.leg_obstacles``).
        budget: Iteration budget of each re-plan (``None``: the solver's own).
        replan_solver: Planner used for re-plans (default: ``solver``).
        stop_distance: No re-planning closer than this to the goal (m).
        max_steps: Safety bound on the number of update periods.
        problem_options: Extra keyword arguments of :func:`make_leg_problem`.
        initial: A path already planned for this leg (skips the initial solve).

    Raises:
        InputError: If the leg itself is invalid (see :func:`make_leg_problem`).
    """
    gen = as_generator(rng)
    opts = dict(problem_options or {})
    sonar = sonar if sonar is not None else world.sonar
    a, b = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    if truth is None:
        truth = world.leg_obstacles(a, b, gen, t0)
    leg = _FlightSetup(world=world, sonar=sonar, truth=truth, goal=b, gen=gen,
               options=opts, replanner=replan_solver or solver,
               budget=budget, update_period=update_period, stop_distance=stop_distance)
    problem = leg.problem_at(a, t0)
    seed0 = int(gen.integers(2**31 - 1))
    # a path planned ahead (e.g. by a concurrent worker) replaces the initial solve
    first = initial if initial is not None else solver.solve(problem, seed=seed0)
    if first.solution is None:
        raise ArmpaError(f"initial plan failed: {first.status.value} {first.message}")
    state = _start_state(leg, first, a, t0, len(problem.obstacles))
    for _ in range(max_steps):
        if _advance(leg, state):
            break
        _sense_and_replan(leg, state)
    return _execution(leg, state, first, t0)


def evaluations_to_reach(result: SolveResult, target: float) -> float:
    """Cost evaluations a population solver needed to reach ``target`` (``inf`` if never).

    Reads the ``evaluation_trace`` (cumulative evaluations, best cost) the book's
    engines record per generation.
    """
    for evals, best in result.extra.get("evaluation_trace", ()):
        if best <= target:
            return float(evals)
    return math.inf


def leg_row(execution: LegExecution, *, solver: Any, instance: str, seed: int | None
            ) -> dict[str, Any]:
    """The flat row of one leg flown with online re-planning (a study's leg cell).

    The common header (``layer = "leg"``, ``solver``, ``instance``, ``seed``,
    ``settings_hash``), the executed leg's outcome (``reached``, ``path_time``,
    ``collision_free``, clearances, ``replans``), the initial plan's status and
    cost, the effort over all plans and the package ``version``.
    """
    from armpa_opt.core.result import row_header
    from armpa_opt.core.version import __version__

    row = row_header(layer="leg", solver=solver.name, instance=instance, seed=seed,
                     settings=solver.config)
    first = execution.initial
    row.update(
        status="reached" if execution.reached else "not_reached",
        reached=execution.reached,
        path_time=execution.path_time,
        collision_free=execution.collision_free,
        min_clearance_coast=execution.min_clearance_coast,
        min_clearance_obstacles=execution.min_clearance_obstacles,
        replans=execution.n_replans,
        replan_attempts=sum(e.reason != "initial" for e in execution.events),
        initial_status=first.status.value,
        initial_cost=first.objective,
        cpu_time=execution.cpu_time,
        evaluations=execution.evaluations,
        version=__version__,
    )
    return row
