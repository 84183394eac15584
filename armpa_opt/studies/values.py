"""Numbers in prose, filled from a study's store: no figure on a page is typed by hand.

An expression names a statistic of a column over some of the study's completed
cells::

    STAT COLUMN [FACTOR=LEVEL[,LEVEL...] ...] [| FORMAT]

* ``STAT``: ``mean``, ``median``, ``min``, ``max``, ``q1``, ``q3``, ``sum``,
  ``count`` (cells), ``nunique`` (distinct values), ``share`` (fraction of true
  values);
* ``COLUMN``: a metric, a factor or a row field of the cells, or a per-cell
  expression of them and numbers with ``* / + -``, applied left to right
  (``budget-route_time/budget``, ``cpu_time/evaluations*1e6``), optionally
  compared with ``<`` or ``>`` (1 where it holds, 0 where not:
  ``share ratio_to_ea4op<0.98``);
* ``FACTOR=LEVEL``: keep the cells at these levels (numbers compared as numbers; quote
  a level with spaces: ``loop='a=1; b=2'``);
* ``FORMAT``: a Python format spec (``.0f``, ``.1%``, ``,.0f``; thousands are
  separated by a thin space); without one, 4 significant digits.

In a spec's claim ``why`` (and captions) an expression is written ``{{EXPR}}``; in
a hand-written page ``<!--v STUDY: EXPR -->VALUE<!--/v-->``, and
``armpa docs build`` rewrites ``VALUE`` from ``docs/results/STUDY.sqlite``.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import numpy as np

from armpa_opt.core.errors import InputError

__all__ = ["INLINE", "PAGE_VALUE", "evaluate", "fill", "splice_values"]

INLINE = re.compile(r"\{\{(?P<expr>[^{}]+)\}\}")
PAGE_VALUE = re.compile(r"<!--v (?P<study>[a-z0-9_]+): (?P<expr>.*?) -->(?P<body>.*?)<!--/v-->",
                        re.S)
STATS = ("mean", "median", "min", "max", "q1", "q3", "sum", "count", "nunique", "share")


def _column(df: Any, name: str, where: str) -> np.ndarray:
    if name not in df:
        try:
            return np.full(len(df), float(name))
        except ValueError:
            known = ", ".join(sorted(c for c in df.columns if not c.startswith("_")))
            raise InputError(f"{where}: no column {name!r}; the store has {known}") from None
    return np.array([float(v) if isinstance(v, int | float | np.number | np.bool_) and v == v
                     else math.nan for v in df[name]])


def _arithmetic(df: Any, column: str, where: str) -> np.ndarray:
    """Per-cell values of ``COLUMN`` with ``* / + -`` applied left to right."""
    parts = re.split(r"([*/+]|-(?![0-9]))", column)
    values = _column(df, parts[0], where)
    for op, name in zip(parts[1::2], parts[2::2], strict=True):
        other = _column(df, name, where)
        with np.errstate(divide="ignore", invalid="ignore"):  # x/0: dropped as non-finite
            if op == "*":
                values = values * other
            elif op == "/":
                values = values / other
            elif op == "+":
                values = values + other
            else:
                values = values - other
    return values


def evaluate(df: Any, expr: str, where: str = "value") -> float:
    """The number an expression names over ``df`` (the study's frame).

    Raises:
        InputError: Naming ``where`` and the problem: an unknown statistic or column, a
            malformed filter, or no cell left after the filters.
    """
    import shlex

    from armpa_opt.studies.frames import _ok, at_levels

    try:
        body = shlex.split(expr.split("|", 1)[0])
    except ValueError as exc:
        raise InputError(f"{where}: {expr!r}: {exc}") from None
    if len(body) < 2 or body[0] not in STATS:
        raise InputError(f"{where}: {expr!r} is not 'STAT COLUMN [FACTOR=LEVEL ...]' "
                         f"(STAT one of {', '.join(STATS)})")
    stat, column, filters = body[0], body[1], body[2:]
    df = _ok(df)
    for f in filters:
        name, sep, levels = f.partition("=")
        if not sep or not levels:
            raise InputError(f"{where}: filter {f!r} is not FACTOR=LEVEL[,LEVEL...]")
        if name not in df:
            raise InputError(f"{where}: no factor {name!r} to filter on")
        df = at_levels(df, name, levels.split(","))
    if df.empty:
        raise InputError(f"{where}: no completed cell matches {expr!r}")
    sides = re.split(r"([<>])", column)
    if len(sides) > 3:
        raise InputError(f"{where}: {expr!r}: at most one comparison (< or >) per column")
    values = _arithmetic(df, sides[0], where)
    if len(sides) == 3:  # a comparison: 1 where it holds, 0 where not, nan where undefined
        other = _arithmetic(df, sides[2], where)
        with np.errstate(invalid="ignore"):
            held = values < other if sides[1] == "<" else values > other
        values = np.where(np.isfinite(values) & np.isfinite(other), held.astype(float), np.nan)
    if stat == "count":
        return float(len(values))
    if stat == "nunique":
        return float(df[column].map(str).nunique()) if column in df else math.nan
    values = values[np.isfinite(values)]
    if len(values) == 0:
        raise InputError(f"{where}: {expr!r} has no numeric values")
    if stat == "share":
        return float(np.mean(values > 0.5))
    fn = {"mean": np.mean, "median": np.median, "min": np.min, "max": np.max,
          "sum": np.sum, "q1": lambda v: np.percentile(v, 25),
          "q3": lambda v: np.percentile(v, 75)}[stat]
    return float(fn(values))


def render(value: float, expr: str) -> str:
    """``value`` in the expression's format (a thin space between thousands).

    A negative value that prints as zero prints without its sign.
    """
    spec = expr.split("|", 1)[1].strip() if "|" in expr else ""
    if not spec:
        return f"{value:.4g}"
    try:
        text = format(value, spec)
    except ValueError:
        raise InputError(f"value {expr!r}: bad format {spec!r}") from None
    if text.startswith("-") and not any(c in "123456789" for c in text.split("e")[0]):
        text = text[1:]  # a rounding residue below the printed digits (-1e-18 as "-0.00")
    return text.replace(",", "\u2009")


def fill(text: str, df: Any, where: str) -> str:
    """Replace every ``{{EXPR}}`` of ``text`` by its value over ``df``."""
    return INLINE.sub(lambda m: render(evaluate(df, m["expr"].strip(), where), m["expr"]),
                      text)


def splice_values(page: str | Path, root: str | Path = ".") -> bool:
    """Rewrite every ``<!--v STUDY: EXPR -->VALUE<!--/v-->`` of a page; whether it changed.

    Raises:
        InputError: For a study without a spec or store, or a bad expression.
    """
    from armpa_opt.studies.frames import frame
    from armpa_opt.studies.spec import load_spec
    from armpa_opt.studies.store import Store

    page, root = Path(page), Path(root)
    text = page.read_text(encoding="utf-8")
    frames: dict[str, Any] = {}

    def value(m: re.Match) -> str:
        study = m["study"]
        if study not in frames:
            spec_file = root / "studies" / f"{study}.toml"
            store = root / "docs" / "results" / f"{study}.sqlite"
            if not spec_file.is_file() or not store.is_file():
                raise InputError(f"{page.name}: value marker names study {study!r}, which has "
                                 "no spec in studies/ or no store in docs/results/")
            with Store.for_reading(store) as s:
                frames[study] = frame(s, load_spec(spec_file), scalars=True)
        expr = m["expr"].strip()
        got = render(evaluate(frames[study], expr, f"{page.name}: <!--v {study}: {expr} -->"),
                     expr)
        return f"<!--v {study}: {m['expr']} -->{got}<!--/v-->"

    new = PAGE_VALUE.sub(value, text)
    if new != text:
        page.write_text(new, encoding="utf-8")
    return new != text
