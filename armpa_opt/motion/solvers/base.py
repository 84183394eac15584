"""Shared pieces of every motion solver: the base class and result assembly."""

from __future__ import annotations

import traceback
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any, ClassVar

import numpy as np

from armpa_opt.core.errors import InputError
from armpa_opt.core.result import SolveResult, SolverStats, Status
from armpa_opt.core.solver import Solver, SolverConfig, Timer
from armpa_opt.motion.metrics import Path, make_path, path_metrics
from armpa_opt.motion.problem import LegProblem


@dataclass(frozen=True, kw_only=True)
class MotionSolverConfig(SolverConfig):
    """Settings common to the motion solvers."""


class MotionSolver(Solver):
    """Base of the motion-layer solvers: ``solve`` never raises on solver outcomes.

    Subclasses implement :meth:`_solve`, returning the best decision vector and
    effort counters; this class evaluates the path with the common metrics and
    picks the status.
    """

    layer: ClassVar[str] = "motion"
    objectives: ClassVar[tuple[str, ...]] = ("time", "length")
    budget_field: ClassVar[str] = "iterations"
    """Config field that :meth:`with_budget` overrides."""

    def with_budget(self, budget: int | None) -> MotionSolver:
        """A copy of this solver limited to ``budget`` iterations (``None``: unchanged)."""
        if budget is None:
            return self
        return type(self)(replace(self.config, **{self.budget_field: int(budget)}))

    def solve(
        self,
        problem: LegProblem,
        *,
        seed: int | None = None,
        time_limit: float | None = None,
        warm_start: np.ndarray | Path | None = None,
    ) -> SolveResult:
        """Plan a path for ``problem``.

        Args:
            problem: The leg problem.
            seed: Seed of every random choice of the run.
            time_limit: Wall-clock limit in seconds (checked between iterations).
            warm_start: A decision vector or :class:`Path` to start from (its
                control points must belong to ``problem``'s leg; see
                :func:`armpa_opt.motion.replan.reproject`).

        Returns:
            A :class:`SolveResult` whose ``solution`` is a :class:`Path` (or ``None``
            on error) and whose ``metrics`` come from :func:`path_metrics`.
        """
        self.check_available()
        rng = np.random.default_rng(seed)
        x0 = None
        if warm_start is not None:
            x0 = warm_start.x if isinstance(warm_start, Path) else np.asarray(warm_start, float)
            x0 = np.clip(x0.reshape(-1), problem.lower, problem.upper)
            if x0.size != problem.n_var:
                raise InputError(
                    f"warm_start: expected {problem.n_var} values, got {x0.size}"
                )
        with Timer() as timer:
            try:
                out = self._solve(problem, rng, time_limit, x0)
            except Exception as exc:  # failures are data: report, do not raise
                out = None
                err = f"{type(exc).__name__}: {exc}"
                tb = traceback.format_exc(limit=3)
        if out is None:
            return SolveResult(
                solver=self.name,
                status=Status.ERROR,
                message=err,
                stats=SolverStats(wall_time=timer.wall, cpu_time=timer.cpu),
                extra={"traceback": tb},
            )
        return self._result(problem, out, timer)

    def _solve(
        self,
        problem: LegProblem,
        rng: np.random.Generator,
        time_limit: float | None,
        x0: np.ndarray | None,
    ) -> RunOutcome:
        raise NotImplementedError

    def _result(self, problem: LegProblem, out: RunOutcome, timer: Timer) -> SolveResult:
        path = make_path(problem, out.x)
        metrics = path_metrics(problem, path.x)
        if out.status is not None:
            status = out.status
        elif not metrics["feasible"]:
            status = Status.INFEASIBLE
        elif out.stopped == "time_limit":
            status = Status.TIME_LIMIT
        else:
            status = Status.FEASIBLE
        message = out.message or (
            "" if metrics["feasible"] else "best path found violates a constraint"
        )
        return SolveResult(
            solver=self.name,
            status=status,
            objective=float(metrics["cost"]),
            solution=path,
            metrics=metrics,
            stats=SolverStats(
                wall_time=timer.wall,
                cpu_time=timer.cpu,
                iterations=out.iterations,
                evaluations=out.evaluations,
                history=tuple(float(h) for h in out.history),
            ),
            message=message,
            extra=dict(out.extra),
        )


@dataclass
class RunOutcome:
    """What a solver backend hands back to :class:`MotionSolver`."""

    x: np.ndarray
    evaluations: int = 0
    iterations: int = 0
    history: tuple[float, ...] = ()
    stopped: str = "iterations"
    status: Status | None = None
    """Forced status (backends that know better, e.g. IPOPT failures)."""
    message: str = ""
    extra: dict[str, Any] | None = None

    def __post_init__(self) -> None:
        if self.extra is None:
            self.extra = {}


def counted(fun: Callable[[np.ndarray], np.ndarray]) -> tuple[Callable, list[int]]:
    """Wrap a population cost so that the number of evaluated rows is counted."""
    count = [0]

    def wrapped(X: np.ndarray) -> np.ndarray:
        X = np.atleast_2d(X)
        count[0] += len(X)
        return fun(X)

    return wrapped, count


def initial_population(
    problem: LegProblem,
    rng: np.random.Generator,
    pop_size: int,
    x0: np.ndarray | None,
    *,
    straight: bool = True,
    spread: float = 0.05,
    warm_fraction: float = 0.5,
) -> np.ndarray:
    """Seed rows for a population: the warm start and perturbations of it, the straight line.

    With a warm start, ``warm_fraction`` of the population are Gaussian
    perturbations of it (standard deviation ``spread`` × the box width); the
    straight leg is added when ``straight`` is set. The engine fills the rest
    with uniform random individuals.
    """
    rows = []
    lo, hi = problem.lower, problem.upper
    if x0 is not None:
        rows.append(x0)
        k = max(int(warm_fraction * pop_size) - 1, 0)
        noise = rng.normal(0.0, spread, size=(k, problem.n_var)) * (hi - lo)
        rows.extend(np.clip(x0 + noise, lo, hi))
    if straight:
        rows.append(problem.straight())
    if not rows:
        return np.empty((0, problem.n_var))
    return np.array(rows)[:pop_size]
