"""The one result type every solver of every layer returns."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum
from types import MappingProxyType
from typing import Any


class Status(Enum):
    """Outcome of a solver run, common to all layers and backends."""

    OPTIMAL = "optimal"
    """A solution proven optimal (exact solvers only)."""
    FEASIBLE = "feasible"
    """A solution satisfying every constraint, optimality not proven."""
    INFEASIBLE = "infeasible"
    """Proven that no feasible solution exists, or none satisfying the constraints was found."""
    TIME_LIMIT = "time_limit"
    """The time limit was hit; ``solution`` holds the best feasible point found, if any."""
    ITERATION_LIMIT = "iteration_limit"
    """A local solver stopped on its iteration limit; the point may be infeasible."""
    NUMERICAL_ERROR = "numerical_error"
    """The backend failed for numerical reasons (e.g. IPOPT restoration failure)."""
    ERROR = "error"
    """The run raised or the backend reported an unexpected failure; see ``message``."""

    @property
    def has_solution(self) -> bool:
        """Whether a result with this status carries a usable solution."""
        return self in (Status.OPTIMAL, Status.FEASIBLE, Status.TIME_LIMIT)


@dataclass(frozen=True, kw_only=True)
class SolverStats:
    """Effort spent by a solver run."""

    wall_time: float = 0.0
    cpu_time: float = 0.0
    iterations: int = 0
    evaluations: int = 0
    history: tuple[float, ...] = ()
    """Best objective after each iteration (convergence curve)."""


@dataclass(frozen=True, kw_only=True)
class SolveResult:
    """Immutable outcome of one solver run.

    Attributes:
        solver: Registry name of the solver.
        status: Common status; backends map their own codes onto it.
        objective: Value of the objective the solver optimised (minimised or
            maximised as ``sense`` says), ``nan`` without a solution.
        solution: The decoded solution (a route of node ids, control points, ...).
        metrics: Layer-specific scalar metrics recomputed from ``solution``.
        bound: Best proven bound on the objective (exact solvers), else ``nan``.
        gap: Relative optimality gap ``|bound - objective| / max(|objective|, 1e-9)``.
        stats: Effort (times, iterations, evaluations, convergence history).
        message: Free text from the backend (error text, return code).
        extra: Anything else a solver wants to return (Pareto fronts, raw codes).
    """

    solver: str
    status: Status
    objective: float = math.nan
    sense: str = "min"
    solution: Any = None
    metrics: MappingProxyType | dict = field(default_factory=dict)
    bound: float = math.nan
    gap: float = math.nan
    stats: SolverStats = field(default_factory=SolverStats)
    message: str = ""
    extra: MappingProxyType | dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "metrics", MappingProxyType(dict(self.metrics)))
        object.__setattr__(self, "extra", MappingProxyType(dict(self.extra)))

    def to_row(self) -> dict[str, Any]:
        """Flat record (scalars only) for a results store or a JSON line."""
        row: dict[str, Any] = {
            "solver": self.solver,
            "status": self.status.value,
            "objective": _finite_or_none(self.objective),
            "sense": self.sense,
            "bound": _finite_or_none(self.bound),
            "gap": _finite_or_none(self.gap),
            "wall_time": self.stats.wall_time,
            "cpu_time": self.stats.cpu_time,
            "iterations": self.stats.iterations,
            "evaluations": self.stats.evaluations,
            "message": self.message,
        }
        for key, value in self.metrics.items():
            row[key] = _finite_or_none(value) if isinstance(value, float) else value
        return row


def _finite_or_none(x: float) -> float | None:
    return None if x is None or (isinstance(x, float) and not math.isfinite(x)) else x


def relative_gap(objective: float, bound: float) -> float:
    """Relative gap between an objective and a bound (0 when they agree)."""
    if not (math.isfinite(objective) and math.isfinite(bound)):
        return math.nan
    return abs(bound - objective) / max(abs(objective), 1e-9)
