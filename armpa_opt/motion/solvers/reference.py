"""``reachability``: the global reference of a leg, the time-optimal front polished by IPOPT.

Three stages, each reported:

1. the reachability front on a grid of ``resolution`` metres
   (:func:`armpa_opt.motion.reachability.arrival_front`): the optimal arrival time at
   the goal of the relaxed problem the front solves (``grid_time``, the unpolished
   time — a lower bound on every feasible path's time up to discretisation);
2. the optimal path traced back from the front and fitted by the leg's spline
   (``fit_time``: that spline's time by the path metrics);
3. the IPOPT planner from the fitted spline (a short DE refinement first, as in
   ``nlp-ipopt``), which brings back every limit the front relaxed; the better
   feasible path of the fit and the polish is returned (``path_time``).

A leg the front cannot cross — the goal enclosed by land or obstacles, a current
stronger than the vehicle across every way — is ``INFEASIBLE`` with the reason and
no path.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np

from armpa_opt.core.checks import check_int, check_range
from armpa_opt.core.errors import ConfigError
from armpa_opt.core.result import SolveResult, Status
from armpa_opt.motion.metrics import path_metrics
from armpa_opt.motion.problem import LegProblem
from armpa_opt.motion.solvers.base import REGISTRY, MotionSolverConfig, RunOutcome
from armpa_opt.motion.solvers.nlp import CasadiSolver

RELAXED = ("depth (best current of the band's depths; obstacles block only where they "
           "block at every depth)", "yaw rate (turns are instant; a cone of headings may "
           "only be left where the current is below the sway limit)", "pitch",
           "vertical current", "ground-speed floor")
"""What the front relaxes (its time is a lower bound); the polished path honours all."""


@dataclass(frozen=True, kw_only=True)
class ReachabilityConfig(MotionSolverConfig):
    """Settings of the reference.

    Attributes:
        resolution: Node spacing of the front's grid, metres (20: the studies').
        cfl: Courant number of the front's time step.
        horizon_factor: Longest leg time marched, in straight still-water times.
        polish: Polish the fitted path with IPOPT (``False``: return the fit).
        max_iter: IPOPT iteration limit of the polish.
        refine_iterations: Generations of the DE refinement before IPOPT (0: none).
    """

    resolution: float = 20.0
    cfl: float = 0.5
    horizon_factor: float = 8.0
    polish: bool = True
    max_iter: int = 300
    refine_iterations: int = 50

    def __post_init__(self) -> None:
        check_range(self, "resolution", 0.5, 1000.0)
        check_range(self, "cfl", 0.05, 0.9)
        check_range(self, "horizon_factor", 1.0, 100.0)
        if not isinstance(self.polish, bool):
            raise ConfigError("polish", f"must be true or false, got {self.polish!r}")
        check_int(self, "max_iter", 1)
        check_int(self, "refine_iterations", 0)


@REGISTRY.register("reachability")
class Reachability(CasadiSolver):
    """Time-optimal arrival front on a fine grid, its path fitted and polished by IPOPT."""

    objectives: ClassVar[tuple[str, ...]] = ("time",)
    supports_warm_start: ClassVar[bool] = False
    Config = ReachabilityConfig

    def _solve(self, problem, rng, time_limit, x0) -> RunOutcome:
        from armpa_opt.motion.reachability import FrontTimeout, arrival_front

        cfg = self.config
        begin = time.perf_counter()
        deadline = math.inf if time_limit is None else begin + time_limit
        cpu = time.process_time()
        try:
            front = arrival_front(problem, cfg.resolution, cfl=cfg.cfl, deadline=deadline,
                                  horizon=cfg.horizon_factor * problem.distance / problem.speed)
        except FrontTimeout as stop:
            return RunOutcome(x=problem.straight(), status=Status.TIME_LIMIT, message=(
                f"time limit reached while the front was marching ({stop}); returned the "
                "straight leg"), extra={"facts": {"grid_resolution": float(cfg.resolution)}})
        facts = {"grid_resolution": float(cfg.resolution), "grid_nodes": int(front.arrival.size),
                 "grid_steps": int(front.steps), "grid_depths": len(front.depths),
                 "front_cpu_time": time.process_time() - cpu,
                 "grid_time": front.duration, "unpolished_time": front.duration}
        if not front.reached:
            return RunOutcome(x=None, status=Status.INFEASIBLE, message=front.reason,
                              extra={"facts": facts, "front": front})
        left = None if time_limit is None else max(deadline - time.perf_counter(), 1e-3)
        out = self._polish(problem, front, rng, left)
        out.extra["facts"] = {**facts, **out.extra["facts"]}
        out.extra["front"] = front
        out.extra["relaxed"] = RELAXED
        return out

    def _polish(self, problem: LegProblem, front, rng, time_limit) -> RunOutcome:
        """Fit the front's route and polish it; the best feasible path of every attempt.

        Attempts: the spline with the fewest control points that follows the route
        within the margins (the leg's own if it can), the leg's own spline from the
        same route (if that one differs and the first gave no feasible path), and the
        multistart of ``nlp-ipopt`` (straight leg and perturbations of it) on the leg's
        own spline. ``reference_source`` says which gave the path: ``route`` or
        ``straight`` (the front's route could not be flown better than a local search
        from the straight leg).
        """
        from armpa_opt.motion.reachability import backtrack

        cfg = self.config
        deadline = math.inf if time_limit is None else time.perf_counter() + time_limit
        points, _ = backtrack(problem, front)
        route, x_fit, met_fit = route_spline(problem, points)
        facts = {"fit_time": float(met_fit["path_time"]),
                 "fit_feasible": bool(met_fit["feasible"]), "n_ctrl": route.basis.n_free,
                 "samples": route.basis.samples, "polished": False,
                 "reference_source": "route"}
        if not cfg.polish:
            return RunOutcome(x=x_fit, extra={"facts": facts, "problem": route})
        tries = [(route, x_fit, met_fit)]
        if route is not problem:
            x_own = np.clip(problem.basis.fit(points, problem.start, problem.goal),
                            problem.lower, problem.upper)
            tries.append((problem, x_own, path_metrics(problem, x_own)))
        best, evals, iters = None, 0, 0
        for q, x0, met0 in tries:
            out, met = self._ipopt(q, x0, rng, deadline)
            evals, iters = evals + out.evaluations, iters + out.iterations
            for x, m, polished in ((out.x, met, True), (x0, met0, False)):
                key = (not m["feasible"], m["cost"] / q.reference)
                if best is None or key < best[0]:
                    best = (key, q, x, polished, out)
            if best[0][0] is False or time.perf_counter() >= deadline:
                break
        # the local multistart of nlp-ipopt on the leg's own spline as well: the front
        # relaxes the depth, the heading's continuity and the yaw rate, so the route it
        # traces is not always the best one a spline can fly
        if time.perf_counter() < deadline:
            out, met = self._multistart(problem, rng, deadline)
            evals, iters = evals + out.evaluations, iters + out.iterations
            key = (not met["feasible"], met["cost"] / problem.reference)
            if key < best[0]:
                best = (key, problem, out.x, True, out)
                facts["reference_source"] = "straight"
        _, q, x, polished, out = best
        facts["polished"] = bool(polished)
        facts["n_ctrl"], facts["samples"] = q.basis.n_free, q.basis.samples
        return RunOutcome(
            x=x, evaluations=evals, iterations=iters,
            status=out.status if polished else None,
            message=out.message if polished else "IPOPT did not improve the fitted front path",
            extra={**(out.extra or {}), "facts": facts, "problem": q},
        )

    def _multistart(self, problem: LegProblem, rng, deadline: float):
        from armpa_opt.motion.solvers.nlp import NLPConfig, multistart, perturbed_starts

        cfg = self.config
        left = None if deadline == math.inf else max(deadline - time.perf_counter(), 1e-3)
        nlp = NLPConfig(max_iter=cfg.max_iter, refine_iterations=cfg.refine_iterations)
        starts = [problem.straight(), *perturbed_starts(problem, rng, problem.straight(),
                                                        nlp.n_starts - 1, nlp.start_spread)]
        out = multistart(problem, nlp, starts, left, rng)
        return out, path_metrics(problem, out.x)

    def _ipopt(self, q: LegProblem, x0: np.ndarray, rng, deadline: float):
        from armpa_opt.motion.solvers.nlp import NLPConfig, multistart

        cfg = self.config
        left = None if deadline == math.inf else max(deadline - time.perf_counter(), 1e-3)
        march = 0 if q.basis.n_free <= 5 else min(q.basis.samples, 4 * (q.basis.n_free + 2))
        nlp = NLPConfig(n_starts=1, max_iter=cfg.max_iter, march_samples=march,
                        refine_iterations=cfg.refine_iterations)
        out = multistart(q, nlp, [x0], left, rng)
        return out, path_metrics(q, out.x)

    def _result(self, problem: LegProblem, out: RunOutcome) -> SolveResult:
        facts = dict(out.extra.pop("facts", {}))
        if out.x is None:  # no path exists: the reason, never a path
            return SolveResult(solver=self.name, status=out.status or Status.INFEASIBLE,
                               message=out.message, metrics=facts, extra=out.extra)
        result = super()._result(out.extra.pop("problem", problem), out)
        return replace(result, metrics={**result.metrics, **facts})


ROUTE_CTRL = (8, 12, 16, 24, 32)
"""Free control points tried, after the leg's own, for a spline that follows the route."""

SAMPLES_PER_CTRL = 10
"""Samples per control point of a richer spline (at least the leg's own count)."""


def route_spline(problem: LegProblem, points: np.ndarray):
    """The leg's problem with the fewest control points whose fit of ``points`` keeps the margins.

    The leg's own spline first, then :data:`ROUTE_CTRL`; the first fit that keeps
    the coast and obstacle margins is taken, the richest if none does (the polish
    then has to).

    Returns:
        ``(route_problem, x_fit, fit_metrics)``.
    """
    from armpa_opt.motion.spline import SplineBasis

    base = problem.basis
    best = None
    for n in (base.n_free, *(k for k in ROUTE_CTRL if k > base.n_free)):
        m = max(base.samples, SAMPLES_PER_CTRL * (n + 2))
        q = problem if n == base.n_free else problem.replace(
            basis=SplineBasis(n_free=n, degree=base.degree, samples=m))
        x = np.clip(q.basis.fit(points, q.start, q.goal), q.lower, q.upper)
        met = path_metrics(q, x)
        best = (q, x, met)
        if met["violation_coast"] == 0.0 and met["violation_obstacle"] == 0.0:
            break
    return best
