"""Study specifications (``studies/NAME.toml``), validated before anything runs.

A study is one cell kind (``task``) × a grid of factors × replicates, with the
metrics to record and the tables and figures to draw. Every replicate ``r``
has one seed, ``SeedSequence(root_seed, spawn_key=(r,))``, shared by all
combinations of the other factors, so every solver meets the same instances
(common random numbers) and any cell can be re-run alone.
"""

from __future__ import annotations

import hashlib
import itertools
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from armpa_opt.core.errors import ConfigError, InputError
from armpa_opt.core.rng import derive_seed

__all__ = [
    "Cell",
    "ClaimSpec",
    "DesignSpec",
    "FigureSpec",
    "QuickSpec",
    "StudySpec",
    "TableSpec",
    "expand_cells",
    "find_spec",
    "load_spec",
    "replicate_seed",
]

SET_PREFIX = "set."
"""Factors named ``set.KEY`` sweep the solver setting ``KEY``."""


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class DesignSpec(_Strict):
    """How the study's cells pair up, which decides the tests its pages use.

    ``paired`` (the default, and the truth for every study whose groups share the
    replicates' seeds): a block is one instance, the same for every group, so a
    ranking uses Friedman's test and Holm-adjusted Wilcoxon signed-rank tests
    (:mod:`armpa_opt.studies.stats`). A block is identified by ``blocks`` plus every
    factor other than the one compared. ``paired = false``: the groups meet
    different instances; Kruskal–Wallis and Mann–Whitney U, said on the page.
    """

    paired: bool = True
    blocks: list[str] = Field(default_factory=lambda: ["replicate"], min_length=1)


Where = dict[str, list[Any]]
"""Factor -> the levels kept (a table, figure or claim over a part of the study)."""


class TableSpec(_Strict):
    """One Markdown table of the study's page.

    ``summary``: median, IQR and mean ± 95 % CI of each metric per group.
    ``ranking``: per metric, our best-to-worst order of the groups in tiers of groups
    the post-hoc tests cannot tell apart (paired designs: Friedman across groups,
    Holm-adjusted Wilcoxon signed-rank per pair; see :class:`DesignSpec`), the
    book's order from the spec's ranking claims beside it, and a table of the
    paired differences with their bootstrap intervals.

    ``listing``: one row per ``by`` group (e.g. per instance) with each metric's
    median over the replicates (and the range when there are several), in a column
    group per level of the factor ``columns`` (e.g. per solver); rows sorted by
    the metric ``sort``.
    """

    kind: Literal["summary", "ranking", "listing"]
    title: str = ""
    metrics: list[str] = Field(min_length=1)
    by: list[str] = Field(default_factory=lambda: ["solver"], min_length=1)
    columns: str | None = Field(
        None, description="listing: a factor whose levels become column groups")
    sort: str | None = Field(
        None, description="listing: the metric the rows are sorted by (ascending)")
    where: Where = Field(default_factory=dict, description="keep only these factor levels")
    value: Literal["mean", "median"] = Field(
        "mean", description="ranking: the statistic shown beside each group")
    control: str | None = Field(
        None, description="ranking: compare every group with this level only (many-to-one)")
    worst: Literal["", "min", "max"] = Field(
        "", description="summary: add the worst value per group (the smallest or largest)")
    book: dict[str, str] = Field(
        default_factory=dict, description="metric -> the book's number or ranking, as text"
    )
    higher_is_better: dict[str, bool] = Field(
        default_factory=dict, description="ranking direction per metric (default: lower)"
    )
    caption: str = ""


class FigureSpec(_Strict):
    """One figure of the study's page (PNG).

    ``boxplot``: ``metric`` per ``by`` group (Figs 5.6-5.8, 7.3-7.7).
    ``line``: median ``metric`` (IQR band) against the factor ``x`` per ``by`` group (Fig 5.5).
    ``convergence``: median best objective per iteration per ``by`` group (Fig 6.10).
    ``profiles``: surge, sway and yaw rate along the path (median and IQR per ``by``
    group) against the vehicle's limits (Fig 6.12); ``metric`` is a motion ``profiles``.
    ``paths``: the paths of the first replicate, one per ``by`` group, with the
    obstacles at departure (Figs 6.8-6.9); ``metric`` is a motion ``path``.
    ``differences``: the paired differences of ``metric`` between every two ``by``
    groups over the blocks, with the median and its bootstrap 95 % interval.
    ``pareto``: W_R against T_R / T_∇ on the cells ``where`` selects (one instance):
    each multi-objective solver's final front (``metric`` = a mission ``pareto``)
    and every other solver's route as a point.
    """

    kind: Literal["boxplot", "line", "convergence", "profiles", "paths", "differences",
                  "pareto"]
    metric: str
    by: str = "solver"
    where: Where = Field(default_factory=dict, description="keep only these factor levels")
    label: str = Field("", description="the axis label: the metric's name and unit")
    higher_is_better: bool = False
    x: str | None = None
    title: str = ""
    book: str = Field("", description="the book's figure this one stands beside, e.g. 'Fig 5.6'")
    file: str = Field(pattern=r"^[A-Za-z0-9_.-]+\.png$")


class ClaimSpec(_Strict):
    """One claim of the book that the study touches, set beside what the store says.

    ``ranking``: the book's best-to-worst ``order`` of the ``by`` groups on
    ``metric``; the verdict is computed (*agrees* when every pair it orders is
    significantly ordered the same way here). ``interval``: the book's value or
    range ``[low, high]`` of ``stat`` of ``metric`` (per ``by`` group, or pooled
    with ``by = ""``); *agrees* when each bootstrap (or Wilson) 95 % interval
    overlaps it. ``value``: the toolkit's figure is computed the same way, the
    ``verdict`` is given here (e.g. *not comparable*: MATLAB seconds against
    Python's). Every verdict other than *agrees* needs its ``why``: the cause and
    the evidence (a diagnostic table of the same page, a formula, a modelling
    decision in docs/formulations.md).
    """

    claim: str = Field(min_length=1)
    book: str = Field(min_length=1, description="the book's number or ranking, as it states it")
    kind: Literal["ranking", "interval", "value"]
    metric: str
    by: str = "solver"
    where: Where = Field(default_factory=dict)
    order: str = Field("", description="ranking: 'a > b > c' (best first)")
    higher_is_better: bool = False
    stat: Literal["mean", "median", "share"] = "mean"
    low: float | None = None
    high: float | None = None
    scale: float = Field(1.0, gt=0, description="multiply the toolkit's value (e.g. 100 for %)")
    unit: str = ""
    verdict: Literal["agrees", "differs", "not comparable"] | None = None
    why: str = ""

    @field_validator("order")
    @classmethod
    def _order(cls, value: str) -> str:
        if value and any(not p.strip() for p in value.split(">")):
            raise ValueError(f"order {value!r}: expected 'a > b > c'")
        return value

    def ordered(self) -> list[str]:
        """The ranking's groups, best first."""
        return [p.strip() for p in self.order.split(">")] if self.order else []


class QuickSpec(_Strict):
    """A small version of the study for tests and quick looks (``--quick``)."""

    replicates: int | None = Field(None, ge=1, le=100_000)
    formulation: str | None = None
    factors: dict[str, list[Any]] = Field(default_factory=dict)
    sampled: dict[str, tuple[int, int]] = Field(default_factory=dict)
    settings: dict[str, dict[str, Any]] = Field(default_factory=dict)
    options: dict[str, Any] = Field(default_factory=dict)


class StudySpec(_Strict):
    """A validated study specification."""

    name: str = Field(pattern=r"^[a-z0-9_]+$")
    title: str
    description: str = ""
    book: str = Field("", description="what the book reports, shown on the page")
    task: str
    formulation: str | None = None
    root_seed: int = Field(2024, ge=0, lt=2**63)
    replicates: int = Field(1, ge=1, le=100_000)
    factors: dict[str, list[Any]] = Field(default_factory=dict)
    sampled: dict[str, tuple[int, int]] = Field(
        default_factory=dict,
        description="factor -> [low, high]: an integer drawn per replicate from its seed",
    )
    settings: dict[str, dict[str, Any]] = Field(
        default_factory=dict, description="solver name -> settings over the formulation's"
    )
    options: dict[str, Any] = Field(
        default_factory=dict, description="task options fixed for every cell"
    )
    metrics: list[str] = Field(min_length=1)
    design: DesignSpec = Field(default_factory=DesignSpec)
    tables: list[TableSpec] = Field(default_factory=list)
    figures: list[FigureSpec] = Field(default_factory=list)
    claims: list[ClaimSpec] = Field(
        default_factory=list, description="the book's claims the study touches, with why")
    quick: QuickSpec | None = None
    mixed_code: str = Field(
        "", description="why the store may hold cells of several code versions: the page "
        "then reports them together and says why; empty: such a store is refused")

    @field_validator("factors")
    @classmethod
    def _non_empty(cls, value: dict[str, list[Any]]) -> dict[str, list[Any]]:
        for name, levels in value.items():
            if not levels:
                raise ValueError(f"factor {name!r} has no levels")
            if len({repr(v) for v in levels}) != len(levels):
                raise ValueError(f"factor {name!r} repeats a level")
        return value

    @field_validator("sampled")
    @classmethod
    def _ranges(cls, value: dict[str, tuple[int, int]]) -> dict[str, tuple[int, int]]:
        for name, (lo, hi) in value.items():
            if hi < lo:
                raise ValueError(f"sampled factor {name!r}: high {hi} < low {lo}")
        return value

    @property
    def factor_names(self) -> list[str]:
        """Grid factors then sampled factors, in spec order."""
        return [*self.factors, *(n for n in self.sampled if n not in self.factors)]

    def spec_hash(self) -> str:
        """A stable hash of everything that decides the cells and their results."""
        from armpa_opt.core.jsonio import dumps

        keep = self.model_dump(
            include={"task", "formulation", "root_seed", "replicates", "factors", "sampled",
                     "settings", "options", "metrics"}
        )
        return hashlib.sha256(dumps(keep).encode()).hexdigest()[:16]

    def quick_version(self) -> StudySpec:
        """The ``[quick]`` variant: its counts, levels and settings over the full ones."""
        if self.quick is None:
            return self
        q = self.quick
        settings = {k: dict(v) for k, v in self.settings.items()}
        for solver, table in q.settings.items():
            settings[solver] = {**settings.get(solver, {}), **table}
        data = self.model_dump()
        data.update(
            replicates=q.replicates or self.replicates,
            formulation=q.formulation or self.formulation,
            factors={**self.factors, **q.factors},
            sampled={**self.sampled, **q.sampled},
            settings=settings,
            options={**self.options, **q.options},
            claims=[],  # the book's claims are judged on the full study only
            quick=None,
        )
        factors = data["factors"]
        for t in data["tables"]:  # a control the quick version does not fly: all pairs
            if t.get("control") is not None and t["control"] not in map(
                    str, factors.get(t["by"][0], [])):
                t["control"] = None
        return StudySpec.model_validate(data)


@dataclass(frozen=True)
class Cell:
    """One independent task of a study: its factors and the replicate's seed."""

    key: str
    index: int
    replicate: int
    seed: int
    factors: dict[str, Any]


def replicate_seed(root: int, replicate: int) -> int:
    """The seed of replicate ``r``: ``SeedSequence(root, spawn_key=(r,))`` as a uint32."""
    return derive_seed(root, replicate)


def _sampled_levels(spec: StudySpec, replicate: int) -> dict[str, int]:
    # a stream of its own (spawn key (r, 1)), apart from the cell seed (spawn key (r,))
    ss = np.random.SeedSequence(spec.root_seed, spawn_key=(replicate, 1))
    rng = np.random.default_rng(ss)
    return {name: int(rng.integers(lo, hi + 1)) for name, (lo, hi) in spec.sampled.items()}


def cell_key(factors: dict[str, Any], replicate: int) -> str:
    """The identity of a cell in a store: a hash of its factors and replicate."""
    from armpa_opt.core.jsonio import dumps

    text = dumps({"factors": dict(sorted(factors.items())), "replicate": replicate})
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def expand_cells(spec: StudySpec, expand: Any = None) -> list[Cell]:
    """Every cell of the study, replicate by replicate, in a fixed order.

    Args:
        spec: The study.
        expand: Optional ``f(factors) -> list[factors]`` of the task kind, which may
            turn one combination into several (e.g. every budget with a known optimum).
    """
    names = list(spec.factors)
    cells: list[Cell] = []
    for r in range(spec.replicates):
        seed = replicate_seed(spec.root_seed, r)
        sampled = _sampled_levels(spec, r)
        for combo in itertools.product(*(spec.factors[n] for n in names)):
            base = {**dict(zip(names, combo, strict=True)), **sampled}
            for factors in expand(base) if expand else [base]:
                cells.append(Cell(cell_key(factors, r), len(cells), r, seed, factors))
    return cells


def find_spec(name_or_path: str | Path) -> Path:
    """A spec file by path, or by name: in ``./studies/``, then the shipped specs.

    Raises:
        InputError: If neither exists (the message lists the specs found).
    """
    from armpa_opt.core.resources import builtin_study_spec, list_study_specs

    p = Path(name_or_path)
    if p.is_file():
        return p
    if p.is_dir():
        raise InputError(f"{p}: is a folder; give a study TOML file")
    stem = p.name.removesuffix(".toml")
    candidate = Path("studies") / f"{stem}.toml"
    if p.suffix in ("", ".toml") and len(p.parts) == 1:
        if candidate.is_file():
            return candidate
        shipped = builtin_study_spec(stem)
        if shipped is not None:
            return shipped
    known = sorted({q.stem for q in Path("studies").glob("*.toml")} | set(list_study_specs()))
    hint = f" (known studies: {', '.join(known)})" if known else ""
    raise InputError(f"{p}: study spec does not exist{hint}")


def load_spec(path: str | Path, *, quick: bool = False) -> StudySpec:
    """Read, validate and check a study spec against the task kinds and registries.

    Raises:
        InputError: For a missing or unreadable file or invalid TOML.
        ConfigError: Naming the field of an unknown key, task, factor, metric,
            solver or formulation, or an out-of-range value.
    """
    from armpa_opt.core.io import read_toml
    from armpa_opt.world.config import validation_to_config_error

    data = read_toml(find_spec(path))
    try:
        spec = StudySpec.model_validate(data)
    except ValidationError as exc:
        raise validation_to_config_error(exc, StudySpec, "") from None
    check_spec(spec)
    if quick:
        if spec.quick is None:
            raise ConfigError("quick", f"study {spec.name!r} has no [quick] table")
        spec = spec.quick_version()
        check_spec(spec)
    return spec


def check_spec(spec: StudySpec) -> None:
    """Semantic checks: the task kind knows every factor, metric, solver and table column.

    Raises:
        ConfigError: Naming the field.
    """
    from armpa_opt.studies.tasks import TASKS

    if spec.task not in TASKS:
        raise ConfigError("task", f"unknown task kind {spec.task!r}; known: {', '.join(TASKS)}")
    task = TASKS.get(spec.task)
    _check_factors(spec, task)
    columns = {*spec.factor_names, "replicate", "seed", "status"}
    _check_tables(spec, columns)
    _check_claims(spec, columns)
    _check_figures(spec, columns)
    task.check(spec)


def _check_factors(spec: StudySpec, task: Any) -> None:
    """Every factor is the task's (or a swept setting), every required one is there."""
    for name in spec.factor_names:
        if name.startswith(SET_PREFIX):
            if not re.fullmatch(r"[a-z_][a-z0-9_]*", name[len(SET_PREFIX):]):
                raise ConfigError(f"factors.{name}", "malformed setting name")
            continue
        if name not in task.factors:
            raise ConfigError(
                f"factors.{name}",
                f"not a factor of task {task.name!r}; known: {', '.join(sorted(task.factors))}"
                f" (or {SET_PREFIX}SETTING to sweep a solver setting)",
            )
    missing = [f for f in task.required if f not in spec.factor_names]
    if missing:
        raise ConfigError(f"factors.{missing[0]}", f"task {task.name!r} needs this factor")
    for i, metric in enumerate(spec.metrics):
        if task.metrics is not None and metric not in task.metrics:
            raise ConfigError(
                f"metrics[{i}]",
                f"unknown metric {metric!r} of task {task.name!r}; known: "
                f"{', '.join(sorted(task.metrics))}",
            )


def _check_tables(spec: StudySpec, columns: set[str]) -> None:
    """Every table's metrics, groups, columns and control are the study's."""
    for i, table in enumerate(spec.tables):
        for j, metric in enumerate(table.metrics):
            if metric not in spec.metrics:
                raise ConfigError(f"tables[{i}].metrics[{j}]",
                                  f"{metric!r} is not among the study's metrics")
        for j, col in enumerate(table.by):
            summary_by = table.kind in ("summary", "listing") and col in spec.metrics
            if col not in columns and not summary_by:
                raise ConfigError(f"tables[{i}].by[{j}]", f"{col!r} is not a factor"
                                  + (" or a metric" if table.kind != "ranking" else ""))
        if table.kind == "listing":
            if table.columns is not None and table.columns not in columns:
                raise ConfigError(f"tables[{i}].columns", f"{table.columns!r} is not a factor")
            if table.sort is not None and table.sort not in spec.metrics:
                raise ConfigError(f"tables[{i}].sort",
                                  f"{table.sort!r} is not among the study's metrics")
        elif table.columns is not None or table.sort is not None:
            raise ConfigError(f"tables[{i}].columns", "columns and sort are for listing tables")
        if table.control is not None:
            levels = [str(v) for v in spec.factors.get(table.by[0], [])]
            if table.kind != "ranking" or table.control not in levels:
                raise ConfigError(f"tables[{i}].control", f"must be a level of "
                                  f"{table.by[0]!r} in a ranking table; levels: "
                                  f"{', '.join(levels) or 'none'}")


def _check_claims(spec: StudySpec, columns: set[str]) -> None:
    """Every claim of the book is stated so the store can test it."""
    for i, claim in enumerate(spec.claims):
        where = f"claims[{i}]"
        if claim.metric not in spec.metrics:
            raise ConfigError(f"{where}.metric", f"{claim.metric!r} is not among the study's "
                              "metrics")
        if claim.by and claim.by not in columns:
            raise ConfigError(f"{where}.by", f"{claim.by!r} is not a factor")
        if claim.kind == "ranking":
            if not claim.by or len(claim.ordered()) < 2:
                raise ConfigError(f"{where}.order", "a ranking claim needs by = a factor and "
                                  "order = 'a > b' of at least two of its levels")
            levels = spec.factors.get(claim.by)
            unknown = [g for g in claim.ordered() if levels and g not in map(str, levels)]
            if unknown:
                raise ConfigError(f"{where}.order", f"{unknown[0]!r} is not a level of "
                                  f"{claim.by!r}; levels: {', '.join(map(str, levels))}")
        if claim.kind == "interval" and claim.low is None:
            raise ConfigError(f"{where}.low", "an interval claim needs low (and high for a "
                              "range)")
        if claim.kind == "value" and claim.verdict is None:
            raise ConfigError(f"{where}.verdict", "a value claim states its verdict: agrees, "
                              "differs or not comparable")
        if claim.kind != "value" and claim.verdict is not None:
            raise ConfigError(f"{where}.verdict", f"a {claim.kind} claim's verdict is "
                              "computed from the store; give it only for kind = 'value'")
        if claim.verdict in ("differs", "not comparable") and not claim.why.strip():
            raise ConfigError(f"{where}.why", f"verdict {claim.verdict!r} needs its why: the "
                              "cause and the evidence")


def _check_figures(spec: StudySpec, columns: set[str]) -> None:
    """Every figure's axes, and every ``where`` and block, name the study's columns."""
    for name, table in [*((f"tables[{i}]", t) for i, t in enumerate(spec.tables)),
                        *((f"figures[{i}]", f) for i, f in enumerate(spec.figures)),
                        *((f"claims[{i}]", c) for i, c in enumerate(spec.claims))]:
        for col in table.where:
            if col not in columns:
                raise ConfigError(f"{name}.where.{col}", f"{col!r} is not a factor")
    for j, col in enumerate(spec.design.blocks):
        if col not in columns:
            raise ConfigError(f"design.blocks[{j}]", f"{col!r} is not a factor or 'replicate'")
    for i, fig in enumerate(spec.figures):
        history = fig.kind == "convergence"
        if not history and fig.metric not in spec.metrics:
            raise ConfigError(f"figures[{i}].metric",
                              f"{fig.metric!r} is not among the study's metrics")
        if fig.by not in columns:
            raise ConfigError(f"figures[{i}].by", f"{fig.by!r} is not a factor")
        if fig.kind == "differences" and not spec.design.paired:
            raise ConfigError(f"figures[{i}].kind", "paired differences need a paired design "
                              "([design] paired = true)")
        if fig.kind == "line" and (fig.x is None or fig.x not in columns):
            raise ConfigError(f"figures[{i}].x", f"a line figure needs x = a factor, "
                              f"got {fig.x!r}")
