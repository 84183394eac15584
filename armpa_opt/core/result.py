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
        """The solver-level part of a result row (see :func:`solve_row`)."""
        row: dict[str, Any] = {
            "solver": self.solver,
            "status": self.status.value,
            "objective_value": self.objective,
            "sense": self.sense,
            "bound": self.bound,
            "gap": self.gap,
        }
        for key, value in self.metrics.items():
            if isinstance(value, int | float | bool | str) or value is None:
                row[key] = value
        row.update(
            wall_time=self.stats.wall_time,
            cpu_time=self.stats.cpu_time,
            iterations=self.stats.iterations,
            evaluations=self.stats.evaluations,
            message=self.message,
        )
        return row


def settings_dict(config: Any) -> dict[str, Any]:
    """A solver configuration (frozen dataclass, possibly nested) as a plain dict."""
    import dataclasses

    if config is None:
        return {}
    if hasattr(config, "model_dump"):  # a pydantic model (e.g. a whole ARMPA configuration)
        return config.model_dump(mode="json")
    if dataclasses.is_dataclass(config):
        return {f.name: settings_dict(getattr(config, f.name)) if dataclasses.is_dataclass(
            getattr(config, f.name)) else getattr(config, f.name)
            for f in dataclasses.fields(config)}
    return dict(config)


def settings_hash(config: Any) -> str:
    """A short, stable hash of a solver configuration (12 hex digits)."""
    import hashlib

    from armpa_opt.core.jsonio import dumps

    text = dumps({"type": type(config).__name__, "settings": settings_dict(config)})
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def row_header(
    *, layer: str, solver: str, instance: str, seed: int | None, settings: Any = None
) -> dict[str, Any]:
    """The keys every row kind starts with (solve, leg and mission rows)."""
    return {
        "layer": layer,
        "solver": solver,
        "instance": instance,
        "seed": seed,
        "settings_hash": settings_hash(settings) if settings is not None else None,
        "settings": settings_dict(settings),
    }


def solve_row(
    result: SolveResult,
    *,
    layer: str,
    instance: str,
    seed: int | None,
    settings: Any = None,
    problem: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """The one flat row of a solve: what ``--json`` prints and a store keeps.

    Keys: ``layer``, ``solver``, ``instance``, ``seed``, ``settings_hash``,
    ``settings`` (the full configuration), the problem's own facts (e.g.
    ``objective`` name and ``budget``), then :meth:`SolveResult.to_row`
    (status, ``objective_value``, ``sense``, ``bound``, ``gap``, the layer's
    metrics, ``wall_time``, ``cpu_time``, ``iterations``, ``evaluations``,
    ``message``) and the package ``version``. Units are SI (seconds, metres)
    and are listed once in ``docs/cli.md``.
    """
    from armpa_opt.core.version import __version__

    row = row_header(layer=layer, solver=result.solver, instance=instance, seed=seed,
                     settings=settings)
    row.update(problem or {})
    row.update(result.to_row())
    row["version"] = __version__
    return row


def relative_gap(objective: float, bound: float) -> float:
    """Relative gap between an objective and a bound (0 when they agree)."""
    if not (math.isfinite(objective) and math.isfinite(bound)):
        return math.nan
    return abs(bound - objective) / max(abs(objective), 1e-9)
