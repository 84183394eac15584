"""Tables, figures and the Markdown page of a study, from its store (pandas, scipy, matplotlib).

Numbers per group: n, median, IQR (25th-75th percentile), mean ± the 95 %
t-interval half-width. A ranking table orders the groups best to worst by
median, shows the book's order next to ours, and tests whether the groups
differ: Kruskal–Wallis across all groups, then Mann–Whitney U for each pair
(Holm-adjusted), so a page only calls a difference real when it is.
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path
from typing import Any

import numpy as np

from armpa_opt.core.errors import InputError
from armpa_opt.studies.spec import FigureSpec, StudySpec, TableSpec
from armpa_opt.studies.store import Store

__all__ = ["frame", "markdown_table", "ranking_table", "render_table", "summary_table",
           "write_report"]

ALPHA = 0.05


def frame(store: Store, spec: StudySpec | None = None) -> Any:
    """One DataFrame row per stored cell: factors, replicate, seed, status, metrics, times.

    With ``spec``, only the spec's cells are kept (and its metrics as columns).
    """
    import pandas as pd

    records = []
    for c in store.cells():
        rec: dict[str, Any] = {"key": c.key, "replicate": c.replicate, "seed": c.seed,
                               "status": c.status, "message": c.message}
        rec.update(c.factors)
        row = c.metrics if spec is None else {m: c.row.get(m) for m in spec.metrics}
        rec.update({k: v for k, v in row.items() if k not in rec})
        rec.update(cell_cpu_time=c.cpu_time, cell_wall_time=c.wall_time, version=c.version,
                   host=c.host, spec_hash=c.spec_hash, finished=c.finished)
        records.append(rec)
    return pd.DataFrame.from_records(records)


def _fmt(x: Any) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "–"
    if isinstance(x, bool | np.bool_):
        return "yes" if x else "no"
    if isinstance(x, int | np.integer):
        return str(int(x))
    if isinstance(x, float | np.floating):
        a = abs(float(x))
        if a != 0 and (a >= 1e5 or a < 1e-3):
            return f"{float(x):.3g}"
        return f"{float(x):.4g}" if a < 100 else f"{float(x):.0f}"
    return str(x)


def markdown_table(header: list[str], rows: list[list[Any]], align: list[str] | None = None
                   ) -> str:
    """A GitHub Markdown table (``align``: ``l`` or ``r`` per column)."""
    align = align or ["l"] + ["r"] * (len(header) - 1)
    out = ["| " + " | ".join(header) + " |",
           "|" + "|".join("---" if a == "l" else "---:" for a in align) + "|"]
    out += ["| " + " | ".join(_fmt(v) for v in r) + " |" for r in rows]
    return "\n".join(out)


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


def summary_table(df: Any, table: TableSpec) -> str:
    """Median, IQR and mean ± 95 % CI of each metric per group (plus the book's value)."""
    df = _ok(df)
    book = bool(table.book)
    header = [*table.by, "metric", "n", "median", "IQR", "mean ± 95 % CI"]
    if book:
        header.append("book")
    rows = []
    if df.empty:
        return "_no completed cells_"
    for metric in table.metrics:
        if metric not in df:
            continue
        for group, sub in df.groupby(table.by, sort=True, dropna=False):
            group = group if isinstance(group, tuple) else (group,)
            d = describe(_numeric(sub[metric]))
            iqr = f"{_fmt(d['q1'])} – {_fmt(d['q3'])}"
            mean = f"{_fmt(d['mean'])} ± {_fmt(d['ci'])}"
            row = [*group, metric, d["n"], d["median"], iqr, mean]
            if book:
                row.append(table.book.get(metric, ""))
            rows.append(row)
    align = ["l"] * (len(table.by) + 1) + ["r"] * 4 + (["l"] if book else [])
    return markdown_table(header, rows, align)


def _holm(pvalues: list[float]) -> list[float]:
    order = sorted(range(len(pvalues)), key=lambda i: pvalues[i])
    adjusted = [1.0] * len(pvalues)
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (len(pvalues) - rank) * pvalues[i]))
        adjusted[i] = running
    return adjusted


def compare_groups(groups: dict[str, np.ndarray]) -> dict[str, Any]:
    """Kruskal–Wallis across the groups and Holm-adjusted pairwise Mann–Whitney U."""
    from scipy import stats

    names = [g for g, v in groups.items() if len(v) > 0]
    out: dict[str, Any] = {"kruskal_p": math.nan, "pairs": {}}
    if len(names) < 2:
        return out
    values = [groups[n] for n in names]
    pooled = np.concatenate(values)
    if np.ptp(pooled) == 0:
        out["kruskal_p"] = 1.0
    else:
        out["kruskal_p"] = float(stats.kruskal(*values).pvalue)
    pairs = list(itertools.combinations(names, 2))
    raw = []
    for a, b in pairs:
        if np.ptp(np.concatenate([groups[a], groups[b]])) == 0:
            raw.append(1.0)
        else:
            raw.append(float(stats.mannwhitneyu(groups[a], groups[b],
                                                alternative="two-sided").pvalue))
    out["pairs"] = dict(zip(pairs, _holm(raw), strict=True))
    return out


def ranking_table(df: Any, table: TableSpec) -> str:
    """Per metric: the book's best-to-worst order, ours (by median), and the tests."""
    df = _ok(df)
    by = table.by[0]
    header = ["metric", "book (best → worst)", "ours (best → worst, median)",
              "Kruskal–Wallis p", "differences at 5 % (Mann–Whitney U, Holm)"]
    rows = []
    for metric in table.metrics:
        if metric not in df:
            continue
        groups = {str(g): _numeric(sub[metric]) for g, sub in df.groupby(by, sort=True)}
        med = {g: float(np.median(v)) for g, v in groups.items() if len(v)}
        high = table.higher_is_better.get(metric, False)
        order = sorted(med, key=lambda g: -med[g] if high else med[g])
        ours = " > ".join(f"{g} ({_fmt(med[g])})" for g in order)
        tests = compare_groups(groups)
        real = [f"{a} ≠ {b}" for (a, b), p in tests["pairs"].items() if p < ALPHA]
        rows.append([metric, table.book.get(metric, ""), ours, tests["kruskal_p"],
                     ", ".join(real) or "none"])
    return markdown_table(header, rows, ["l", "l", "l", "r", "l"])


def render_table(df: Any, table: TableSpec) -> str:
    """One table of a spec as Markdown (a summary or a ranking)."""
    return summary_table(df, table) if table.kind == "summary" else ranking_table(df, table)


def _groups(df: Any, by: str) -> list[tuple[str, Any]]:
    return [(str(g), sub) for g, sub in df.groupby(by, sort=True)]


def draw_figure(df: Any, fig_spec: FigureSpec, path: Path) -> Path:
    """Draw one figure of the spec to ``path`` (a matplotlib Figure, no pyplot)."""
    from matplotlib.figure import Figure

    df = _ok(df)
    if fig_spec.kind in ("profiles", "paths"):
        fig = Figure(figsize=(6.4, 6.4 if fig_spec.kind == "profiles" else 5.2),
                     layout="constrained")
        draw = _draw_profiles if fig_spec.kind == "profiles" else _draw_paths
        draw(fig, df, fig_spec)
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=110)
        return path
    fig = Figure(figsize=(6.4, 4.0), layout="constrained")
    ax = fig.add_subplot()
    metric = fig_spec.metric
    if fig_spec.kind == "boxplot":
        groups = _groups(df, fig_spec.by)
        data = [_numeric(sub[metric]) for _, sub in groups]
        ax.boxplot(data, tick_labels=[g for g, _ in groups], showfliers=True)
        ax.set_xlabel(fig_spec.by)
        ax.set_ylabel(metric)
    elif fig_spec.kind == "line":
        for label, sub in _groups(df, fig_spec.by):
            xs, med, lo, hi = [], [], [], []
            for x, part in sorted(sub.groupby(fig_spec.x), key=lambda t: t[0]):
                v = _numeric(part[metric])
                if len(v):
                    xs.append(x)
                    q = np.percentile(v, [25, 50, 75])
                    lo.append(q[0])
                    med.append(q[1])
                    hi.append(q[2])
            ax.plot(xs, med, marker="o", label=label)
            ax.fill_between(xs, lo, hi, alpha=0.2)
        ax.set_xlabel(fig_spec.x)
        ax.set_ylabel(f"{metric} (median, IQR)")
        ax.legend(title=fig_spec.by)
    else:  # convergence: median best objective per iteration
        for label, sub in _groups(df, fig_spec.by):
            curves = [np.asarray(h, dtype=float) for h in sub[metric] if isinstance(h, list)
                      and h]
            if not curves:
                continue
            n = min(len(c) for c in curves)
            stack = np.vstack([c[:n] for c in curves])
            ax.plot(np.arange(n), np.nanmedian(stack, axis=0), label=label)
        ax.set_xlabel("iteration")
        ax.set_ylabel(f"{metric} (median over cells)")
        ax.legend(title=fig_spec.by)
    title = fig_spec.title or f"{metric} by {fig_spec.by}"
    ax.set_title(f"{title} (cf. book {fig_spec.book})" if fig_spec.book else title)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    return path


def _title(fig_spec: FigureSpec, default: str) -> str:
    title = fig_spec.title or default
    return f"{title} (cf. book {fig_spec.book})" if fig_spec.book else title


_PROFILE_PANELS = (("surge", "s", "surge u (m/s)", "u_max", False),
                   ("sway", "s", "sway v (m/s)", "sway_max", True),
                   ("yaw_rate", "s_yaw", "yaw rate (rad/s)", "yaw_rate_max", True))


def _draw_profiles(fig: Any, df: Any, fig_spec: FigureSpec) -> None:
    """Median and IQR of each profile over the group's cells, on a common path fraction."""
    axes = fig.subplots(len(_PROFILE_PANELS), 1, sharex=True)
    grid = np.linspace(0.0, 1.0, 101)
    limits: dict[str, float] = {}
    for g, (label, sub) in enumerate(_groups(df, fig_spec.by)):
        cells = [p for p in sub[fig_spec.metric] if isinstance(p, dict)]
        for ax, (key, s_key, _, lim, _) in zip(axes, _PROFILE_PANELS, strict=True):
            curves = [np.interp(grid, p[s_key], p[key]) for p in cells
                      if len(p.get(s_key, ())) > 1 and len(p[s_key]) == len(p[key])]
            if not curves:
                continue
            q = np.percentile(np.vstack(curves), [25, 50, 75], axis=0)
            ax.plot(grid, q[1], color=f"C{g}", label=label)
            ax.fill_between(grid, q[0], q[2], color=f"C{g}", alpha=0.15)
            values = [p[lim] for p in cells if p.get(lim) is not None]
            if values:
                limits[lim] = float(np.min(values))
    for ax, (_, _, ylabel, lim, both) in zip(axes, _PROFILE_PANELS, strict=True):
        if lim in limits:
            for sign in (1, -1) if both else (1,):
                ax.axhline(sign * limits[lim], color="k", ls="--", lw=0.8)
        ax.set_ylabel(ylabel)
    axes[0].legend(title=fig_spec.by, fontsize="small")
    axes[-1].set_xlabel("fraction of the path (median, IQR; dashed: the vehicle's limits)")
    axes[0].set_title(_title(fig_spec, "Profiles along the path"))


def _draw_paths(fig: Any, df: Any, fig_spec: FigureSpec) -> None:
    """The first replicate's leg: every group's path, the obstacles, start and goal."""
    from matplotlib.patches import Circle

    ax = fig.add_subplot()
    first = df[df["replicate"] == df["replicate"].min()] if len(df) else df
    ends = None
    for g, (label, sub) in enumerate(_groups(first, fig_spec.by)):
        for p in sub[fig_spec.metric]:
            if not isinstance(p, dict):
                continue
            ax.plot(p["x"], p["y"], color=f"C{g}", label=label)
            if ends is None:
                ends = p
            break
    if ends is not None:
        land = ends.get("land")
        if land:
            mask = np.array([[c == "1" for c in row] for row in land["rows"]], dtype=float)
            ax.imshow(np.ma.masked_equal(mask, 0), origin="lower", extent=land["extent"],
                      cmap="Greys", vmin=0, vmax=2.5, interpolation="nearest")
        for x, y, r in ends.get("obstacles", []):
            ax.add_patch(Circle((x, y), r, color="tab:red", alpha=0.35, zorder=3))
        ax.plot(*ends["start"], "ks")
        ax.plot(*ends["goal"], "k*", ms=10)
        ax.legend(title=fig_spec.by, fontsize="small")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(_title(fig_spec, "Paths of the first leg"))


def _runs_with_cells(store: Store) -> list[dict[str, Any]]:
    """The runs that stored cells.

    A run killed before it could book itself (``cells_run`` still 0) is counted from its
    cells: their number, and its start to its last cell.
    """
    from datetime import datetime

    by_run: dict[Any, list[str]] = {}
    for c in store.cells():
        by_run.setdefault(c.run_id, []).append(c.finished)
    out = []
    for r in store.runs():
        if not r["cells_run"] and by_run.get(r["id"]):
            done = by_run[r["id"]]
            wall = (datetime.fromisoformat(max(done))
                    - datetime.fromisoformat(r["started"])).total_seconds()
            r = {**r, "cells_run": len(done), "wall_time": wall}
        if r["cells_run"]:
            out.append(r)
    return out


def _timing(store: Store) -> str:
    runs = _runs_with_cells(store)
    if not runs:
        return "No run recorded."
    wall = sum(r["wall_time"] or 0.0 for r in runs)
    parts = sorted({f"{r['executor']} × {r['workers']} workers on {r['host']}" for r in runs})
    return (f"{sum(r['cells_run'] for r in runs)} cells run in {len(runs)} run(s), "
            f"{wall / 60:.1f} min wall time in total ({'; '.join(parts)}; package "
            f"{runs[-1]['version']}).")


def write_report(spec: StudySpec, store_path: str | Path, out: str | Path,
                 spec_file: str | None = None) -> Path:
    """Write the study's Markdown page and its figures (next to it, in ``NAME/``).

    Raises:
        InputError: If the store is missing or holds another study.
    """
    with Store.for_reading(store_path) as store:
        meta = store.meta()
        if meta.get("study") != spec.name:
            raise InputError(f"--store {store_path}: holds study {meta.get('study')!r}, "
                             f"not {spec.name!r}")
        df = frame(store, spec)
        timing = _timing(store)
        quick = meta.get("quick") == "true"
        stale = meta.get("spec_hash") != spec.spec_hash() and not quick
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    n_ok = int((df["status"] == "ok").sum()) if len(df) else 0
    n_err = int((df["status"] == "error").sum()) if len(df) else 0
    from armpa_opt.studies.runner import plan_cells

    total = len(plan_cells(spec))
    lines = [f"# {spec.title}", "",
             "<!-- generated by `armpa study report`; do not edit by hand -->", ""]
    if spec.description:
        lines += [spec.description.strip(), ""]
    if spec.book:
        lines += ["**The book:** " + spec.book.strip(), ""]
    status = (f"{n_ok} cells completed, {n_err} failed, of {total} in the full study"
              + (" (a quick version of the study)" if quick else "")
              + (" — **the store was written by another version of this spec**" if stale
                 else "") + ".")
    lines += [f"**Results:** {status} {timing}", ""]
    src = spec_file or f"studies/{spec.name}.toml"
    shown = Path(store_path) if not Path(store_path).is_absolute() else Path(store_path).name
    lines += ["**Reproduce:**", "", "```bash",
              f"armpa study run {src} --workers 2 --store {shown}",
              f"armpa study report {src} --store {shown}",
              "```", ""]
    for table in spec.tables:
        title = table.title or ("Summary" if table.kind == "summary" else "Ranking")
        lines += [f"## {title}", ""]
        lines += [render_table(df, table), ""]
        if table.caption:
            lines += [table.caption, ""]
    fig_dir = out.parent / out.stem
    from armpa_opt.studies.tasks import TASKS

    lines += TASKS.get(spec.task).report_sections(df, spec, fig_dir)
    for fig_spec in spec.figures:
        path = draw_figure(df, fig_spec, fig_dir / fig_spec.file)
        title = fig_spec.title or f"{fig_spec.metric} by {fig_spec.by}"
        lines += [f"## {title}" + (f" (book {fig_spec.book})" if fig_spec.book else ""), "",
                  f"![{title}]({out.stem}/{path.name})", ""]
    if n_err:
        errors = df[df["status"] == "error"]
        lines += ["## Failed cells", ""]
        factor_cols = [c for c in spec.factor_names if c in errors]
        lines += [markdown_table([*factor_cols, "replicate", "message"],
                                 [[*r[factor_cols], r["replicate"], r["message"]]
                                  for _, r in errors.iterrows()],
                                 ["l"] * (len(factor_cols) + 2)), ""]
    out.write_text("\n".join(lines).rstrip() + "\n", encoding="utf-8")
    return out


def export(store_path: str | Path, out: str | Path, fmt: str) -> tuple[Path, int]:
    """Write every stored cell as CSV or Parquet (lists and tables as JSON text).

    Raises:
        ConfigError: For an unknown format, or Parquet without pyarrow.
    """
    from armpa_opt.core.errors import ConfigError
    from armpa_opt.core.jsonio import dumps

    if fmt not in ("csv", "parquet"):
        raise ConfigError("--format", f"must be csv or parquet, got {fmt!r}")
    if fmt == "parquet":
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            raise ConfigError("--format", "parquet needs pyarrow: pip install "
                              "'armpa_opt[studies]'") from None
    with Store.for_reading(store_path) as store:
        df = frame(store)
    for col in df.columns:
        if df[col].map(lambda v: isinstance(v, list | dict)).any():
            df[col] = df[col].map(lambda v: dumps(v) if isinstance(v, list | dict) else v)
    out = Path(out)
    if fmt == "csv":
        df.to_csv(out, index=False)
    else:
        df.to_parquet(out, index=False)
    return out, len(df)
