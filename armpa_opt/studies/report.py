"""Tables, figures and the Markdown page of a study, from its store (pandas, scipy, matplotlib).

Numbers per group: n, median, IQR (25th-75th percentile), mean ± the 95 %
t-interval half-width. A ranking table orders the groups best to worst in tiers
the tests cannot separate, and says which test: for the paired designs of every
study here, Friedman across the groups blocked by instance and Holm-adjusted
Wilcoxon signed-rank tests per pair, with the paired differences' medians and
bootstrap intervals beside them (:mod:`armpa_opt.studies.stats`). The page also
sets the book's claims beside the store's (:mod:`armpa_opt.studies.claims`) and
says which code computed its cells.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from armpa_opt.core.errors import InputError
from armpa_opt.studies import stats
from armpa_opt.studies.frames import (
    _numeric,
    _ok,
    block_columns,
    comparison,
    describe,
    frame,
    group_levels,
    paired_wide,
    select,
)
from armpa_opt.studies.markdown import _fmt, markdown_table
from armpa_opt.studies.spec import FigureSpec, StudySpec, TableSpec
from armpa_opt.studies.store import Store

__all__ = ["ranking_table", "render_table", "summary_table", "write_report"]


class UnexplainedClaimError(InputError):
    """A claim of the book that the store does not reproduce has no why in the spec."""


def summary_table(df: Any, table: TableSpec) -> str:
    """Median, IQR and mean ± 95 % CI of each metric per group (plus the book's value)."""
    df = select(_ok(df), table.where)
    book = bool(table.book)
    header = [*table.by, "metric", "n", "median", "IQR", "mean ± 95 % CI"]
    if table.worst:
        header.append(f"worst ({table.worst})")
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
            if table.worst:
                v = _numeric(sub[metric])
                row.append((v.max() if table.worst == "max" else v.min()) if len(v)
                           else math.nan)
            if book:
                row.append(table.book.get(metric, ""))
            rows.append(row)
    align = (["l"] * (len(table.by) + 1) + ["r"] * (4 + bool(table.worst))
             + (["l"] if book else []))
    return markdown_table(header, rows, align)


def _p(x: float) -> str:
    return "–" if not math.isfinite(x) else "< 1e-4" if x < 1e-4 else f"{x:.2g}"


def _book_orders(spec: StudySpec, by: str, table: TableSpec) -> dict[str, str]:
    orders: dict[str, list[str]] = {}
    for c in spec.claims:
        if c.kind == "ranking" and c.by == by and c.where == table.where:
            orders.setdefault(c.metric, []).append(c.order)
    return {**table.book, **{m: "; ".join(o) for m, o in orders.items()}}


def ranking_table(df: Any, table: TableSpec, spec: StudySpec) -> str:
    """Per metric: our tiers of groups (best first) beside the book's order, and the tests.

    Paired designs: Friedman across the groups, Holm-adjusted Wilcoxon signed-rank per
    pair, and a second table of every pair's paired differences (wins / ties / losses,
    the median difference with its bootstrap 95 % interval, Â12). Unpaired:
    Kruskal–Wallis and Mann–Whitney U.
    """
    df = select(_ok(df), table.where)
    by = table.by[0]
    if df.empty or by not in df:
        return "_no completed cells_"
    book = _book_orders(spec, by, table)
    paired = spec.design.paired
    omnibus = "Friedman" if paired else "Kruskal–Wallis"
    post = "Wilcoxon signed-rank" if paired else "Mann–Whitney U"
    header = ["metric", "book (best → worst)",
              f"ours (each against {table.control}; {table.value} beside each)"
              if table.control else
              f"ours (best → worst by mean rank; {table.value} beside each)",
              f"{omnibus} p" + (" (blocks)" if paired else ""),
              f"pairs that differ at 5 % ({post}, Holm)"]
    rows, diff_rows = [], []
    for metric in table.metrics:
        if metric not in df:
            continue
        high = table.higher_is_better.get(metric, False)
        cmp = comparison(df, spec, by, metric, higher_is_better=high, control=table.control)
        ours = stats.ranking_text(cmp, _fmt, table.value)
        real = [f"{r.better} > {r.b if r.better == r.a else r.a}"
                for r in cmp.pairs.values() if r.better is not None]
        n = f"{_p(cmp.omnibus_p)} ({cmp.n_blocks}" + (
            f", {cmp.dropped_blocks} incomplete dropped" if cmp.dropped_blocks else "") + ")" \
            if paired else _p(cmp.omnibus_p)
        rows.append([metric, book.get(metric, ""), ours, n, ", ".join(real) or "none"])
        if paired:
            for r in cmp.pairs.values():
                diff_rows.append([metric, f"{r.a} − {r.b}", f"{r.wins} / {r.ties} / {r.losses}",
                                  f"{_fmt(r.median_diff)} [{_fmt(r.ci_low)}, {_fmt(r.ci_high)}]",
                                  f"{r.a12:.2f}", _p(r.p)])
    out = markdown_table(header, rows, ["l", "l", "l", "r", "l"])
    direction = ", ".join(f"{m}: {'higher' if table.higher_is_better.get(m) else 'lower'}"
                          for m in table.metrics if m in df)
    rule = (f"Each group is tested against {table.control} only (Holm over those "
            "pairs); better / same / worse at 5 %. " if table.control else
            f"Groups joined by `=` are pairwise indistinguishable by the {post} test at 5 % "
            "(Holm); `>` starts the next tier at the first group that differs significantly "
            "from a member of the tier before. ")
    out += ("\n\n" + f"Better is {direction}. " + rule
            + ("Blocks: one instance (" + ", ".join(block_columns(spec, by, df))
               + ") planned by every group; ties within "
               f"{stats.REL_TIE:g} of the metric's scale count as ties."
               if paired else "The groups meet different instances (an unpaired design)."))
    if diff_rows:
        out += "\n\n" + markdown_table(
            ["metric", "pair A − B", "A better / tie / B better", "median A − B [95 % CI]",
             "Â12 = P(A > B)", "Wilcoxon p (Holm)"], diff_rows,
            ["l", "l", "r", "r", "r", "r"])
        out += ("\n\nPer block (instance): which of the two did better; the median of the "
                "paired differences with its percentile-bootstrap 95 % interval over the "
                f"blocks ({stats.BOOTSTRAP} resamples, fixed seed); the Vargha–Delaney Â12 of "
                "the two samples.")
    return out


def listing_table(df: Any, table: TableSpec) -> str:
    """One row per ``by`` group, a column per (``columns`` level, metric): median [range]."""
    df = select(_ok(df), table.where)
    if df.empty:
        return "_no completed cells_"
    col_levels = [None] if table.columns is None else list(
        dict.fromkeys(df[table.columns].tolist()))
    header = list(table.by)
    for level in col_levels:
        for metric in table.metrics:
            header.append(metric if level is None else f"{level}: {metric}")
    keyed = []
    for group, sub in df.groupby(table.by, sort=True, dropna=False):
        group = group if isinstance(group, tuple) else (group,)
        row: list[Any] = list(group)
        for level in col_levels:
            part = sub if level is None else sub[sub[table.columns] == level]
            for metric in table.metrics:
                row.append(_cell_value(part[metric]) if metric in part else "")
        order = _numeric(sub[table.sort]) if table.sort is not None else np.array([])
        keyed.append((float(np.nanmedian(order)) if order.size else 0.0, row))
    rows = [r for _, r in sorted(keyed, key=lambda kr: kr[0])]
    align = ["l"] * len(table.by) + ["r"] * (len(header) - len(table.by))
    return markdown_table(header, rows, align)


def _cell_value(series: Any) -> str:
    """The median of a column's values (their range too when they differ); text kept as is."""
    v = _numeric(series)
    if v.size == 0:
        texts = [str(x) for x in series.tolist() if x is not None]
        return ", ".join(dict.fromkeys(texts)) if texts else "–"
    med = float(np.median(v))
    if v.size > 1 and v.min() != v.max():
        return f"{_fmt(med)} [{_fmt(v.min())}–{_fmt(v.max())}]"
    return _fmt(med)


def render_table(df: Any, table: TableSpec, spec: StudySpec) -> str:
    """One table of a spec as Markdown (a summary, a ranking or a listing)."""
    if table.kind == "listing":
        return listing_table(df, table)
    return summary_table(df, table) if table.kind == "summary" else ranking_table(df, table,
                                                                                  spec)


def _groups(df: Any, by: str) -> list[tuple[str, Any]]:
    return [(str(g), sub) for g, sub in df.groupby(by, sort=True)]


def metric_label(spec: StudySpec | None, metric: str) -> str:
    """An axis label: the metric's name and what it is, with its unit, from its task."""
    if spec is None:
        return metric
    from armpa_opt.studies.tasks import TASKS

    known = TASKS.get(spec.task).metrics or {}
    text = known.get(metric)
    return f"{metric}: {text}" if text and metric != "history" else metric


def _wrap(text: str, width: int = 42) -> str:
    import textwrap

    return "\n".join(textwrap.wrap(text, width)) or text


def _tick_labels(ax: Any, labels: list[str]) -> None:
    """Group names under the boxes, slanted when they would run into each other."""
    ax.set_xticks(range(1, len(labels) + 1), labels)
    if sum(len(t) for t in labels) > 48 or max((len(t) for t in labels), default=0) > 14:
        for t in ax.get_xticklabels():
            t.set_rotation(25)
            t.set_horizontalalignment("right")


def _ordered_groups(df: Any, by: str, spec: StudySpec | None) -> list[tuple[str, Any]]:
    if spec is None:
        return _groups(df, by)
    subs = {str(g): sub for g, sub in df.groupby(df[by].map(str), sort=False)}
    return [(g, subs[g]) for g in group_levels(spec, by, df) if g in subs]


def _draw_differences(ax: Any, df: Any, fig_spec: FigureSpec, spec: StudySpec) -> None:
    """Every pair's paired differences A − B over the complete blocks (box + points)."""
    wide = paired_wide(df, spec, fig_spec.by, fig_spec.metric).dropna()
    groups = list(wide.columns)
    pairs = [(a, b) for i, a in enumerate(groups) for b in groups[i + 1:]]
    data = [(wide[a] - wide[b]).to_numpy(dtype=float) for a, b in pairs]
    ax.axhline(0.0, color="k", lw=0.8)
    ax.boxplot(data, showfliers=False)
    rng = np.random.default_rng(0)
    for i, d in enumerate(data, start=1):
        ax.plot(i + rng.uniform(-0.15, 0.15, len(d)), d, ".", color="C0", alpha=0.35, ms=3)
        med, lo, hi = stats.bootstrap_median(d)
        ax.errorbar([i + 0.3], [med], yerr=[[med - lo], [hi - med]], fmt="D", color="C3",
                    ms=4, capsize=3)
    _tick_labels(ax, [f"{a} − {b}" for a, b in pairs])
    better = "higher" if fig_spec.higher_is_better else "lower"
    ax.set_ylabel(_wrap(fig_spec.label or f"{metric_label(spec, fig_spec.metric)}: A − B"))
    ax.set_xlabel(f"pair A − B over {len(wide)} blocks; {better} is better for A "
                  "(red: median, bootstrap 95 % CI)")


def _draw_pareto(ax: Any, df: Any, fig_spec: FigureSpec, spec: StudySpec | None) -> None:
    """Fronts of the multi-objective solvers and the other solvers' routes, one instance."""
    if df.empty:
        return
    first = df.iloc[0]
    keys = [c for c in (spec.design.blocks if spec else ["replicate"]) if c in df]
    keys += [f for f in (spec.factor_names if spec else []) if f != fig_spec.by and f in df
             and f not in keys]
    for k in keys:  # one instance: the first block of the selection
        df = df[df[k].map(str) == str(first[k])]
    for i, (name, sub) in enumerate(_ordered_groups(df, fig_spec.by, spec)):
        row = sub.iloc[0]
        budget = float(row["budget"]) if "budget" in sub and row["budget"] else math.nan
        front = row.get(fig_spec.metric)
        if isinstance(front, list) and front:
            pts = sorted((p["route_time"] / budget, p["weight"]) for p in front)
            ax.plot(*zip(*pts, strict=True), "o-", color=f"C{i}", ms=4,
                    label=f"{name} (front, {len(pts)} routes)")
        elif "weight" in sub and "route_time" in sub:
            ax.plot([float(row["route_time"]) / budget], [float(row["weight"])], "s",
                    color=f"C{i}", ms=7, label=name)
    ax.axvline(1.0, color="k", lw=0.8, ls="--")
    ax.set_xlabel("use of the budget T_R / T_∇ (dashed: the budget)")
    ax.set_ylabel("collected weight W_R")
    ax.set_title("")
    ax.legend(fontsize="small")
    where = ", ".join(f"{k} {first[k]}" for k in keys)
    ax.text(0.01, 0.01, where, transform=ax.transAxes, fontsize="x-small", va="bottom")


def draw_figure(df: Any, fig_spec: FigureSpec, path: Path, spec: StudySpec | None = None
                ) -> Path:
    """Draw one figure of the spec to ``path`` (a matplotlib Figure, no pyplot)."""
    from matplotlib.figure import Figure

    df = select(_ok(df), fig_spec.where)
    if fig_spec.kind in ("profiles", "paths"):
        fig = Figure(figsize=(6.4, 6.4 if fig_spec.kind == "profiles" else 5.2),
                     layout="constrained")
        draw = _draw_profiles if fig_spec.kind == "profiles" else _draw_paths
        draw(fig, df, fig_spec)
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=110)
        return path
    fig = Figure(figsize=(7.2, 5.0) if fig_spec.kind == "differences" else (6.4, 4.2),
                 layout="constrained")
    ax = fig.add_subplot()
    metric = fig_spec.metric
    label = fig_spec.label or metric_label(spec, metric)
    if fig_spec.kind == "boxplot":
        groups = _ordered_groups(df, fig_spec.by, spec)
        data = [_numeric(sub[metric]) for _, sub in groups]
        ax.boxplot(data, showfliers=True)
        _tick_labels(ax, [g for g, _ in groups])
        ax.set_xlabel(fig_spec.by)
        ax.set_ylabel(label)
    elif fig_spec.kind == "pareto":
        _draw_pareto(ax, df, fig_spec, spec)
    elif fig_spec.kind == "differences":
        if spec is None or not spec.design.paired:
            raise InputError(f"figure {fig_spec.file}: paired differences need a paired "
                             "design")
        _draw_differences(ax, df, fig_spec, spec)
    elif fig_spec.kind == "line":
        for name, sub in _ordered_groups(df, fig_spec.by, spec):
            xs, med, lo, hi = [], [], [], []
            for x, part in sorted(sub.groupby(fig_spec.x), key=lambda t: t[0]):
                v = _numeric(part[metric])
                if len(v):
                    xs.append(x)
                    q = np.percentile(v, [25, 50, 75])
                    lo.append(q[0])
                    med.append(q[1])
                    hi.append(q[2])
            ax.plot(xs, med, marker="o", label=name)
            ax.fill_between(xs, lo, hi, alpha=0.2)
        ax.set_xlabel(fig_spec.x)
        ax.set_ylabel(_wrap(f"{label} (median, IQR band)"))
        ax.legend(title=fig_spec.by)
    else:  # convergence: median and IQR of the best objective against evaluations
        drawn = False
        for i, (name, sub) in enumerate(_ordered_groups(df, fig_spec.by, spec)):
            curves = [np.asarray(h, dtype=float) for h in sub[metric] if isinstance(h, list)
                      and h]
            if not curves:
                continue
            n = min(len(c) for c in curves)
            stack = np.vstack([c[:n] for c in curves])
            q = np.nanpercentile(stack, [25, 50, 75], axis=0)
            evals = _numeric(sub["evaluations"]) if "evaluations" in sub else np.array([])
            x = (np.arange(1, n + 1) * float(np.median(evals)) / n) if len(evals) \
                else np.arange(n)
            ax.plot(x, q[1], color=f"C{i}", label=f"{name} ({len(curves)} runs)")
            ax.fill_between(x, q[0], q[2], color=f"C{i}", alpha=0.15)
            drawn = True
        evaluations = "evaluations" in df and df["evaluations"].notna().any()
        ax.set_xlabel("cost evaluations (each run's total spread evenly over its iterations)"
                      if evaluations else "iteration")
        ax.set_ylabel(_wrap(f"{label} (median, IQR band)"))
        if drawn:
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
    broken = [f"run {r['id']} was interrupted after {r['cells_run']} cells" for r in runs
              if r["status"] == "interrupted"]
    return (f"{sum(r['cells_run'] for r in runs)} cells run in {len(runs)} run(s), "
            f"{wall / 60:.1f} min wall time in total ({'; '.join(parts)}; package "
            f"{runs[-1]['version']})." + (f" {'; '.join(broken).capitalize()} (its stored "
                                          "cells are kept)."
                                          if broken else ""))


def write_report(spec: StudySpec, store_path: str | Path, out: str | Path,
                 spec_file: str | None = None, *, allow_mixed: bool = False,
                 strict: bool = False, store_label: str | None = None) -> Path:
    """Write the study's Markdown page and its figures (next to it, in ``NAME/``).

    Args:
        spec: The study (its tables, figures and claims).
        store_path: Its store.
        out: The Markdown page to write.
        spec_file: The spec's path as the page's "Reproduce" lines show it.
        allow_mixed: Report cells computed by different code versions together (the
            page says so); otherwise such a store is refused unless the spec's
            ``mixed_code`` says why it may mix them.
        strict: Fail when a claim of the book the store does not reproduce has no why.
        store_label: The store's path as the page's "Reproduce" lines show it (default:
            the path given, or its name if absolute).

    Raises:
        InputError: If the store is missing or holds another study.
        MixedCodeError: For cells of several code versions without ``allow_mixed``.
        UnexplainedClaimError: With ``strict``, naming the claims without a why.
    """
    from armpa_opt.studies.claims import book_section, check_mixed, provenance_section

    with Store.for_reading(store_path) as store:
        meta = store.meta()
        if meta.get("study") != spec.name:
            raise InputError(f"--store {store_path}: holds study {meta.get('study')!r}, "
                             f"not {spec.name!r}")
        df = frame(store, spec, scalars=True)
        check_mixed(df, store_path, allow_mixed=allow_mixed or bool(spec.mixed_code))
        timing = _timing(store)
        provenance = provenance_section(store, df, spec)
        quick = meta.get("quick") == "true"
        stale = meta.get("spec_hash") != spec.spec_hash() and not quick
    book_lines, unexplained = book_section(df, spec)
    if strict and unexplained:
        raise UnexplainedClaimError(
            f"{spec_file or spec.name}: the store does not reproduce these claims of the "
            f"book and the spec gives no why: {'; '.join(unexplained)} (add why = \"...\" "
            "with the cause and its evidence to each [[claims]] entry)")
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    n_ok = int((df["status"] == "ok").sum()) if len(df) else 0
    n_err = int((df["status"] == "error").sum()) if len(df) else 0
    from armpa_opt.studies.runner import plan_cells

    total = len(plan_cells(spec))
    lines = [f"# {spec.title}", "",
             "<!-- generated by `armpa study report`; do not edit by hand -->", ""]
    if spec.description:
        from armpa_opt.studies.values import fill

        lines += [fill(spec.description.strip(), df, f"{spec.name}: description"), ""]
    if spec.book:
        lines += ["**The book:** " + spec.book.strip(), ""]
    status = (f"{n_ok} cells completed, {n_err} failed, of {total} in the full study"
              + (" (a quick version of the study)" if quick else "")
              + (" — **the store was written by another version of this spec**" if stale
                 else "") + ".")
    lines += [f"**Results:** {status} {timing}", ""]
    src = spec_file or f"studies/{spec.name}.toml"
    shown = store_label or (Path(store_path) if not Path(store_path).is_absolute()
                            else Path(store_path).name)
    lines += ["**Reproduce:**", "", "```bash",
              f"armpa study run {src} --workers 2 --store {shown}",
              f"armpa study report {src} --store {shown}",
              "```", ""]
    lines += book_lines
    for table in spec.tables:
        title = table.title or ("Summary" if table.kind == "summary" else "Ranking")
        lines += [f"## {title}", ""]
        lines += [render_table(df, table, spec), ""]
        if table.caption:
            from armpa_opt.studies.values import fill

            lines += [fill(table.caption, df, f"{spec.name}: table {title!r} caption"), ""]
    fig_dir = out.parent / out.stem
    from armpa_opt.studies.tasks import TASKS

    lines += TASKS.get(spec.task).report_sections(df, spec, fig_dir)
    for fig_spec in spec.figures:
        path = draw_figure(df, fig_spec, fig_dir / fig_spec.file, spec)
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
    lines += provenance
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
