"""A study's store as a data frame, and the selections made from it.

:func:`frame` turns a store into one row per cell; the helpers select rows,
order the groups of a factor and pair them by block (instance, seed) for the
statistics of :mod:`armpa_opt.studies.stats`. The page writer
(:mod:`armpa_opt.studies.report`), the book's claims (:mod:`armpa_opt.studies.claims`)
and the numbers spliced into pages (:mod:`armpa_opt.studies.values`) build on these.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from armpa_opt.studies import stats
from armpa_opt.studies.spec import StudySpec
from armpa_opt.studies.store import Store

__all__ = ["at_levels", "comparison", "describe", "frame", "group_levels",
           "paired_wide", "select"]


def frame(store: Store, spec: StudySpec | None = None, *, scalars: bool = False) -> Any:
    """One DataFrame row per stored cell: factors, replicate, seed, status, metrics, times.

    With ``spec``, only the spec's cells are kept (and its metrics as columns); with
    ``scalars``, every number, text or flag of the cells' rows becomes a column too.
    """
    import pandas as pd

    records = []
    for c in store.cells():
        rec: dict[str, Any] = {"key": c.key, "replicate": c.replicate, "seed": c.seed,
                               "status": c.status, "message": c.message}
        rec.update(c.factors)
        row = c.metrics if spec is None else {m: c.row.get(m) for m in spec.metrics}
        rec.update({k: v for k, v in row.items() if k not in rec})
        for k, v in c.row.items():
            if k not in rec and (k in EXTRA_COLUMNS or scalars and (
                    v is None or isinstance(v, int | float | str | bool))):
                rec[k] = v
        rec.update(cell_cpu_time=c.cpu_time, cell_wall_time=c.wall_time, version=c.version,
                   host=c.host, spec_hash=c.spec_hash, finished=c.finished, code=c.code,
                   run_id=c.run_id)
        records.append(rec)
    return pd.DataFrame.from_records(records)


EXTRA_COLUMNS = ("evaluations", "iterations")
"""Row entries every frame carries when a cell has them (for the figures' axes)."""


def _numeric(series: Any) -> np.ndarray:
    values = [float(v) for v in series
              if isinstance(v, int | float | np.number | np.bool_) and v == v]
    return np.asarray(values, dtype=float)


def describe(values: np.ndarray) -> dict[str, float]:
    """n, median, 25th/75th percentiles, mean and the 95 % CI half-width."""
    from scipy import stats

    n = len(values)
    if n == 0:
        return {"n": 0, "median": math.nan, "q1": math.nan, "q3": math.nan, "mean": math.nan,
                "ci": math.nan}
    q1, med, q3 = np.percentile(values, [25, 50, 75])
    mean = float(values.mean())
    ci = float(stats.t.ppf(0.975, n - 1) * values.std(ddof=1) / math.sqrt(n)) if n > 1 \
        else math.nan
    return {"n": n, "median": float(med), "q1": float(q1), "q3": float(q3), "mean": mean,
            "ci": ci}


def _ok(df: Any) -> Any:
    return df[df["status"] == "ok"] if "status" in df else df


def _level_key(v: Any) -> str:
    """A level as text, numbers in one spelling (``34200``, ``34200.0``, ``3.42e4`` alike)."""
    if isinstance(v, bool | np.bool_) or str(v).lower() in ("true", "false"):
        return str(bool(v) if not isinstance(v, str) else v).lower()
    try:
        x = float(v)
    except (TypeError, ValueError):
        return str(v)
    return repr(x) if math.isfinite(x) else str(v)


def at_levels(df: Any, col: str, levels: Any) -> Any:
    """The rows where factor ``col`` takes one of ``levels`` (numbers compared as numbers)."""
    keep = {_level_key(v) for v in levels}
    return df[df[col].map(_level_key).isin(keep)]


def select(df: Any, where: dict[str, list[Any]]) -> Any:
    """The rows whose factors take the listed levels."""
    for col, levels in where.items():
        if col in df:
            df = at_levels(df, col, levels)
    return df


def block_columns(spec: StudySpec, by: str, df: Any) -> list[str]:
    """What identifies one instance: the design's blocks and every other factor."""
    cols = [*spec.design.blocks]
    cols += [f for f in spec.factor_names if f != by and f not in cols and f in df]
    return cols


def group_levels(spec: StudySpec, by: str, df: Any) -> list[str]:
    """The groups of ``by`` in the spec's order (then any others, sorted)."""
    present = {str(v) for v in df[by].dropna()} if by in df else set()
    listed = [str(v) for v in spec.factors.get(by, []) if str(v) in present]
    return listed + sorted(present - set(listed))


def _values(df: Any, metric: str, by: str) -> Any:
    return df.assign(_v=[float(v) if isinstance(v, int | float | np.number | np.bool_)
                         and v == v else math.nan for v in df[metric]],
                     _g=df[by].map(str))


def paired_wide(df: Any, spec: StudySpec, by: str, metric: str) -> Any:
    """One row per block (instance), one column per group of ``by`` (NaN: no value)."""
    df = _values(_ok(df), metric, by)
    groups = group_levels(spec, by, df)
    blocks = block_columns(spec, by, df)
    keyed = df.assign(_b=df[blocks].astype(str).agg("|".join, axis=1))
    return keyed.pivot_table(index="_b", columns="_g", values="_v", aggfunc="first",
                             dropna=False).reindex(columns=groups)


def comparison(df: Any, spec: StudySpec, by: str, metric: str, *,
               higher_is_better: bool = False, control: str | None = None
               ) -> stats.Comparison:
    """The groups of ``by`` compared on ``metric`` as the spec's design says."""
    if spec.design.paired:
        return stats.compare(paired_wide(df, spec, by, metric), metric,
                             higher_is_better=higher_is_better, control=control)
    df = _values(_ok(df), metric, by)
    values = {g: df.loc[df["_g"] == g, "_v"].to_numpy(dtype=float)
              for g in group_levels(spec, by, df)}
    return stats.compare(values, metric, higher_is_better=higher_is_better, paired=False,
                         control=control)
