"""The contract of a cell kind and the registry the specs name them by."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, ClassVar

from armpa_opt.core.errors import ConfigError
from armpa_opt.core.registry import Registry

__all__ = ["TASKS", "CellInput", "StudyTask", "check_choices", "check_levels",
           "check_solver_settings", "check_solver_task", "expand_level", "solve_cell",
           "solver_factors", "solver_name", "solver_settings"]


Expander = Callable[[dict[str, Any]], list[dict[str, Any]]]
"""A task's ``f(factors) -> list[factors]`` turning one factor combination into several."""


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
    def expander(cls, spec: Any) -> Expander | None:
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


def solver_settings(cell: CellInput, solver: str,
                    base: dict[str, Any] | None = None) -> dict[str, Any]:
    """Settings of ``solver`` in a cell: formulation's, then the spec's, then swept ones."""
    return {**(base or {}), **cell.settings.get(solver, {}), **cell.swept_settings()}


def solver_factors(layer: str, *, variants: bool = False) -> dict[str, str]:
    """The ``solver`` and ``time_limit`` factors of a task solving with one solver a cell.

    Args:
        layer: ``mission`` or ``motion``.
        variants: The ``solver`` levels may be ``NAME@LABEL`` variants.

    Returns:
        Factor name -> what it means, to merge into a task's ``factors``.
    """
    variant = " (NAME@LABEL: a variant with its own [settings])" if variants else ""
    return {"solver": f"{layer} solver{variant}", "time_limit": "wall-clock limit per solve, s"}


def solve_cell(cell: CellInput, registry: Any, solver: str, problem: Any, *, layer: str,
               instance: str, seed: int, time_limit: float | None,
               base: dict[str, Any] | None = None,
               problem_facts: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
    """Solve ``problem`` with a solver level of the cell, under the cell's settings.

    Args:
        cell: The cell (its ``[settings]`` and swept ``set.KEY`` factors).
        registry: The layer's solver registry.
        solver: The solver level (``NAME`` or ``NAME@LABEL``).
        problem: What to solve.
        layer: ``mission`` or ``motion``, the row's ``layer``.
        instance: The row's ``instance``.
        seed: The solver's seed.
        time_limit: Wall-clock limit of the solve, s (``None``: none).
        base: Settings under the spec's (the formulation's options for the solver).
        problem_facts: The problem's facts the row carries (e.g. its ``objective``).

    Returns:
        ``(result, row)``: the solve result and its ``--json`` row (:func:`solve_row`).
    """
    from armpa_opt.core.result import solve_row

    solver_cls = registry.get(solver_name(solver))
    inst = solver_cls(**solver_settings(cell, solver, base))
    solver_cls.check_available()
    result = inst.solve(problem, seed=seed, time_limit=time_limit)
    return result, solve_row(result, layer=layer, instance=instance, seed=seed,
                             settings=inst.config, problem=problem_facts)


def expand_level(factor: str, marker: Any, values: Callable[[dict[str, Any]], Any]) -> Expander:
    """A task's expander turning the level ``marker`` of ``factor`` into several levels.

    Args:
        factor: The factor (e.g. ``instance``).
        marker: The level that stands for several (e.g. ``'all'``).
        values: The levels it stands for, from the cell's factors.

    Returns:
        ``f(factors) -> list[factors]``: the combination itself when ``factor`` is not
        ``marker``, else one combination a level of ``values``.
    """

    def expand(factors: dict[str, Any]) -> list[dict[str, Any]]:
        if factors.get(factor) != marker:
            return [factors]
        return [{**factors, factor: value} for value in values(factors)]

    return expand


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


def check_levels(spec: Any, factor: str, ok: Callable[[Any], bool],
                 message: Callable[[Any], str]) -> None:
    """Every level of ``factor`` passes ``ok``.

    Args:
        spec: The study spec.
        factor: A factor (or option) name.
        ok: Whether a level is allowed.
        message: The error text of a refused level.

    Raises:
        ConfigError: At ``factors.FACTOR[i]`` of the first refused level.
    """
    for i, value in enumerate(levels(spec, factor)):
        if not ok(value):
            raise ConfigError(f"factors.{factor}[{i}]", message(value))


def check_choices(spec: Any, factor: str, choices: tuple[str, ...]) -> None:
    """Every level of ``factor`` is one of ``choices`` (else ``must be one of ..., got X``)."""
    check_levels(spec, factor, lambda value: value in choices,
                 lambda value: f"must be one of {', '.join(choices)}, got {value!r}")


def check_solver_task(spec: Any, task: type[StudyTask], registry: Any, *,
                      loader: Callable[[Any], Any] | None = None, variants: bool = False) -> None:
    """The checks of a task that runs one solver of ``registry`` a cell.

    Args:
        spec: The study spec.
        task: The task (its options).
        registry: The solvers the ``solver`` factor and the ``[settings]`` tables name.
        loader: Reads the spec's (optional) formulation; ``None``: the task takes none.
        variants: ``NAME@LABEL`` levels of ``solver`` are allowed.

    Raises:
        ConfigError: Naming the field of an unknown option, solver or setting or of a
            formulation that does not load.
    """
    check_options(spec, task)
    if loader is not None:
        check_formulation(spec, loader, required=False)
    check_solver_names(spec, "solver", registry, variants=variants)
    check_solver_settings(spec, registry)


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
