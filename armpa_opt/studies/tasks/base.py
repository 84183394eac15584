"""The contract of a cell kind and the registry the specs name them by."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, ClassVar

from armpa_opt.core.errors import ConfigError
from armpa_opt.core.registry import Registry

__all__ = ["TASKS", "CellInput", "StudyTask", "check_solver_settings", "solver_name",
           "solver_settings"]


@dataclass(frozen=True)
class CellInput:
    """Everything a worker needs to run one cell (picklable, no open resources).

    Attributes:
        task: Task kind name.
        key: Cell identity in the store.
        seed: The replicate's seed; every random choice of the cell derives from it.
        factors: The cell's factor levels.
        formulation: The spec's formulation (a built-in name or a file path).
        settings: Solver name -> settings of the spec.
        options: Task options fixed for every cell.
    """

    task: str
    key: str
    seed: int
    factors: dict[str, Any]
    formulation: str | None = None
    settings: dict[str, dict[str, Any]] = field(default_factory=dict)
    options: dict[str, Any] = field(default_factory=dict)

    def param(self, name: str, default: Any = None) -> Any:
        """A factor level, else the spec's fixed option, else ``default``."""
        if name in self.factors:
            return self.factors[name]
        return self.options.get(name, default)

    def swept_settings(self) -> dict[str, Any]:
        """Solver settings swept as ``set.KEY`` factors."""
        return {k[4:]: v for k, v in self.factors.items() if k.startswith("set.")}


class StudyTask:
    """A kind of study cell: which factors it reads, which metrics it returns.

    Subclasses set the class attributes and implement :meth:`run`, which returns
    one flat row (the same keys as the CLI's ``--json`` output of that solve);
    the spec's metrics are read from it.
    """

    name: ClassVar[str]
    factors: ClassVar[dict[str, str]]
    """Factor (or option) name -> what it means."""
    required: ClassVar[tuple[str, ...]] = ()
    metrics: ClassVar[dict[str, str] | None]
    """Metric name -> meaning and unit; ``None`` accepts any name the rows carry."""

    @classmethod
    def check(cls, spec: Any) -> None:
        """Task-specific checks of a spec (solver names, formulation); raise ConfigError."""

    @classmethod
    def preflight(cls) -> None:
        """Checks at run start (e.g. an optional module); raise ConfigError."""

    @classmethod
    def expander(cls, spec: Any) -> Callable[[dict[str, Any]], list[dict[str, Any]]] | None:
        """An optional function turning one factor combination into several."""
        return None

    @classmethod
    def run(cls, cell: CellInput) -> dict[str, Any]:
        raise NotImplementedError

    @classmethod
    def report_sections(cls, df: Any, spec: Any, fig_dir: Any) -> list[str]:
        """Markdown lines of the task's own on its study's page (after the spec's tables).

        For what the spec's table and figure kinds cannot say; ``df`` is the study's
        frame (:func:`armpa_opt.studies.frames.frame`), figures go into ``fig_dir``
        (a :class:`~pathlib.Path`, linked as ``fig_dir.name/FILE``). Default: none.
        """
        return []

    @classmethod
    def docs_page(cls, store_path: Any) -> tuple[str, str] | None:
        """A page of the docs the task writes from its study's store, or None.

        ``(path under docs/, Markdown)``: ``armpa docs build`` writes it beside the
        study's own page (the perf study writes ``performance.md``). Default: none.
        """
        return None


TASKS: Registry[type[StudyTask]] = Registry("study task")


def solver_settings(cell: CellInput, solver: str, base: dict[str, Any] | None = None,
                    key: str | None = None) -> dict[str, Any]:
    """Settings of ``solver`` in a cell: formulation's, then the spec's, then swept ones."""
    return {**(base or {}), **cell.settings.get(key or solver, {}), **cell.swept_settings()}


def levels(spec: Any, name: str) -> list[Any]:
    """All levels a factor (or option) takes in a spec."""
    if name in spec.factors:
        return list(spec.factors[name])
    if name in spec.options:
        return [spec.options[name]]
    return []


VARIANT = "@"
"""``NAME@LABEL`` names solver ``NAME`` with the settings ``[settings."NAME@LABEL"]`` (a
variant of a solver beside the solver itself, e.g. ``de@trial``), where a task allows it."""


def solver_name(level: str) -> str:
    """The registry name of a solver level (``de@trial`` -> ``de``)."""
    return level.split(VARIANT, 1)[0]


def check_solver_names(spec: Any, factor: str, registry: Any, *,
                       variants: bool = False) -> None:
    """Every level of ``factor`` names a solver of ``registry``.

    With ``variants``, ``NAME@LABEL`` names solver ``NAME`` too.
    """
    for i, name in enumerate(levels(spec, factor)):
        if name is None or name == "none":
            continue
        if variants and isinstance(name, str) and VARIANT in name:
            if solver_name(name) in registry and name.split(VARIANT, 1)[1]:
                continue
        if not isinstance(name, str) or name not in registry:
            where = f"factors.{factor}[{i}]" if factor in spec.factors else f"options.{factor}"
            raise ConfigError(where, f"unknown {registry.kind} {name!r}; registered: "
                              f"{', '.join(registry)}")


def check_solver_settings(spec: Any, registry: Any, prefix: str = "") -> None:
    """Every ``[settings.NAME]`` table names a solver and settings it accepts."""
    for name, table in spec.settings.items():
        solver = solver_name(name.removeprefix(prefix) if prefix else name)
        if prefix and not name.startswith(prefix):
            continue
        registry.build(solver, table, where=f"settings.{name}")


def check_options(spec: Any, task: type[StudyTask]) -> None:
    """Every fixed option is a known factor name."""
    for name in spec.options:
        if name not in task.factors:
            raise ConfigError(f"options.{name}", f"not an option of task {task.name!r}; known: "
                              f"{', '.join(sorted(task.factors))}")


def check_formulation(spec: Any, loader: Callable[[Any], Any], required: bool) -> Any:
    """Resolve and load the spec's formulation; errors name the ``formulation`` field."""
    from armpa_opt.core.errors import ArmpaError
    from armpa_opt.core.resources import formulation_path

    if spec.formulation is None:
        if required:
            raise ConfigError("formulation", f"task {spec.task!r} needs a formulation")
        return None
    try:
        return loader(formulation_path(spec.formulation, option="formulation"))
    except ConfigError as exc:
        raise ConfigError(f"formulation ({spec.formulation}) {exc.field}",
                          str(exc).removeprefix(f"{exc.field}: ")) from None
    except ArmpaError as exc:
        raise ConfigError("formulation", str(exc).removeprefix("formulation ")) from None


def metric_row(row: dict[str, Any]) -> dict[str, Any]:
    """A solve row with the solver's status renamed ``solve_status`` (``status`` is the cell's)."""
    out = dict(row)
    if "status" in out:
        out["solve_status"] = out.pop("status")
    return out
