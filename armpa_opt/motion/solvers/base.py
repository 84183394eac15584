"""Shared pieces of every motion solver: the base class and result assembly."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from armpa_opt.core.errors import ConfigError, InputError
from armpa_opt.core.registry import Registry
from armpa_opt.core.result import SolveResult, SolverStats, Status
from armpa_opt.core.solver import Solver, SolverConfig, Timer
from armpa_opt.motion.metrics import PlannedPath, make_path, path_metrics
from armpa_opt.motion.problem import LegProblem


@dataclass(frozen=True, kw_only=True)
class MotionSolverConfig(SolverConfig):
    """Settings common to the motion solvers."""


REGISTRY: Registry[type[MotionSolver]] = Registry("motion solver")
"""All motion solvers by name (``armpa motion solve --solver NAME``)."""


class MotionSolver(Solver):
    """Base of the motion-layer solvers: warm starts, path metrics and status.

    A warm start is a decision vector or a :class:`PlannedPath` of the same leg
    (re-project an older path with :func:`armpa_opt.motion.replan.reproject`).
    Subclasses implement :meth:`_solve`, returning the best decision vector and
    effort counters; this class evaluates the path with the common metrics and
    picks the status.
    """

    layer: ClassVar[str] = "motion"
    objectives: ClassVar[tuple[str, ...]] = ("time", "length")
    supports_warm_start: ClassVar[bool] = True
    budget_field: ClassVar[str] = "iterations"
    """Config field that :meth:`with_budget` overrides."""

    def with_budget(self, budget: int | None) -> MotionSolver:
        """A copy of this solver limited to ``budget`` iterations (``None``: unchanged)."""
        if budget is None:
            return self
        return type(self)(self.config, **{self.budget_field: int(budget)})

    def prepare(self, problem: LegProblem) -> LegProblem:
        """The leg problem, checked to be one."""
        if not isinstance(problem, LegProblem):
            raise InputError(f"problem: expected a LegProblem, got {type(problem).__name__}")
        if problem.objective not in self.objectives:
            raise ConfigError("objective", f"solver {self.name!r} supports "
                              f"{', '.join(self.objectives)}, not {problem.objective!r}")
        return problem

    def prepare_warm_start(self, problem: LegProblem, warm_start: np.ndarray | PlannedPath
                           ) -> np.ndarray:
        """The warm start as a decision vector inside the leg's box."""
        x0 = warm_start.x if isinstance(warm_start, PlannedPath) else np.asarray(warm_start, float)
        x0 = x0.reshape(-1)
        if x0.size != problem.n_var:
            raise InputError(f"warm_start: expected {problem.n_var} values, got {x0.size}")
        if not np.all(np.isfinite(x0)):
            raise InputError("warm_start: values must be finite")
        return np.clip(x0, problem.lower, problem.upper)

    def run(self, problem: LegProblem, *, seed: int | None, time_limit: float | None,
            warm_start: np.ndarray | None, timer: Timer) -> SolveResult:
        """Run :meth:`_solve` with the seed's generator and assemble the result."""
        out = self._solve(problem, np.random.default_rng(seed), time_limit, warm_start)
        return self._result(problem, out)

    def _solve(
        self,
        problem: LegProblem,
        rng: np.random.Generator,
        time_limit: float | None,
        x0: np.ndarray | None,
    ) -> RunOutcome:
        raise NotImplementedError

    def _result(self, problem: LegProblem, out: RunOutcome) -> SolveResult:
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
