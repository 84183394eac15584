"""The ``motion_multimodal`` page's own sections: route rates, paired tests, fields, figures.

Every solver meets the same fields with the same seeds, so the study is a
block design with one block per (field, replicate) (SPEC §6.5, Demšar 2006):

* **better route** (a yes/no per cell): the rate with its Wilson 95 % interval;
  across solvers Cochran's Q, between two solvers McNemar's exact test on the
  blocks where exactly one of them found it;
* **gap** to the better route's reference: Friedman across solvers (Kendall's
  W beside it), between two solvers the Wilcoxon signed-rank test with the
  zero differences split between the signs, and the matched-pairs
  rank-biserial correlation with a bootstrap 95 % interval over the blocks.
  Gaps are compared at :data:`TIE` percentage points: closer ones are ties.

Pairwise p-values are Holm-adjusted within each test. The bootstrap draws from
a fixed seed, so the page rebuilds byte for byte from the store.
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path
from typing import Any

import numpy as np

from armpa_opt.studies import stats
from armpa_opt.studies.markdown import markdown_table
from armpa_opt.studies.stats import cochran_q, holm, rank_biserial, wilson

__all__ = ["sections", "wilson"]

TIE = 0.01
"""Gaps (percentage points) closer than this are ties: 1e-4 of the time, above the march's
resolution error at the problem's 120 samples (at most 6e-5 in the study)."""
BOOTSTRAP = 2000
BLOCK = ["kind", "current", "field", "replicate"]


def _rate(values: Any) -> str:
    v = np.asarray([bool(x) for x in values])
    k, n = int(v.sum()), len(v)
    lo, hi = wilson(k, n)
    return f"{k}/{n} = {100 * k / n:.0f} % [{100 * lo:.0f}, {100 * hi:.0f}]" if n else "–"


def _pct(x: float) -> str:
    return "–" if not math.isfinite(x) else f"{x:.3f}" if abs(x) < 10 else f"{x:.2f}"


def _p(x: float) -> str:
    return "–" if not math.isfinite(x) else "< 1e-4" if x < 1e-4 else f"{x:.4f}"


def _ok(df: Any) -> Any:
    return df[(df["status"] == "ok") & df["gap_pct"].notna()] if len(df) else df


def _solvers(df: Any, spec: Any) -> list[str]:
    listed = [s for s in spec.factors.get("solver", []) if s in set(df["solver"])]
    return listed or sorted(set(df["solver"]))


def route_table(df: Any, solvers: list[str], by: list[str] | None = None) -> str:
    """Per solver (and group): the better-route rate, the gap and the CPU time."""
    by = by or []
    header = [*by, "solver", "n", "better route (95 % CI)", "straight side",
              "gap % median", "gap % IQR", "gap % worst", "side gap % median",
              "feasible", "CPU s median"]
    rows = []
    groups = df.groupby(by, sort=True) if by else [((), df)]
    for key, sub in groups:
        key = key if isinstance(key, tuple) else (key,)
        for solver in solvers:
            s = sub[sub["solver"] == solver]
            if s.empty:
                continue
            gap = s["gap_pct"].astype(float).to_numpy()
            q1, med, q3 = np.percentile(gap, [25, 50, 75])
            rows.append([*key, solver, len(s), _rate(s["better_side"]),
                         f"{int(s['straight_side'].sum())}/{len(s)}", _pct(med),
                         f"{_pct(q1)} – {_pct(q3)}", _pct(float(gap.max())),
                         _pct(float(np.median(s["side_gap_pct"].astype(float)))),
                         f"{int(s['feasible'].sum())}/{len(s)}",
                         f"{float(np.median(s['cpu_time'].astype(float))):.2f}"])
    align = ["l"] * (len(by) + 1) + ["r"] * 9
    return markdown_table(header, rows, align)


def _blocks(df: Any, solvers: list[str], metric: str) -> np.ndarray:
    """``(blocks, solvers)`` of ``metric`` over the blocks where every solver has a value."""
    wide = df.pivot_table(index=BLOCK, columns="solver", values=metric, aggfunc="first")
    wide = wide.reindex(columns=solvers).dropna()
    return wide.to_numpy(dtype=float)


def _wilcoxon(d: np.ndarray) -> float:
    return stats.wilcoxon(d)[2]


def paired_tables(df: Any, solvers: list[str]) -> list[str]:
    """Omnibus tests and the Holm-adjusted pairwise comparisons, as Markdown lines."""
    hit = _blocks(df.assign(hit=df["better_side"].astype(float)), solvers, "hit") > 0.5
    gap = np.round(_blocks(df, solvers, "gap_pct") / TIE) * TIE
    if len(gap) == 0:
        return ["_no complete blocks_", ""]
    q, q_p = cochran_q(hit.astype(float))
    fr = stats.friedman(gap)
    chi2, f_p, w, ranks = fr.chi2, fr.p, fr.kendall_w, fr.mean_ranks
    lines = [f"{len(gap)} complete blocks (field × replicate), {len(solvers)} solvers.", "",
             markdown_table(
                 ["test", "across solvers", "statistic", "p", "effect"],
                 [["Cochran's Q", "better route", f"Q = {q:.2f}", _p(q_p), ""],
                  ["Friedman", f"gap (ties at {TIE} pp)", f"χ² = {chi2:.2f}", _p(f_p),
                   f"Kendall's W = {w:.3f}"]], ["l", "l", "r", "r", "r"]), "",
             "Mean Friedman rank of the gap (1 = smallest): " + ", ".join(
                 f"{s} {r:.2f}" for s, r in sorted(zip(solvers, ranks, strict=True),
                                                  key=lambda t: t[1])) + ".", ""]
    pairs = list(itertools.combinations(range(len(solvers)), 2))
    rng = np.random.default_rng(0)
    boot = rng.integers(0, len(gap), size=(BOOTSTRAP, len(gap)))
    rows, p_mc, p_w = [], [], []
    for i, j in pairs:
        a_only, b_only, pm = stats.mcnemar(hit[:, i], hit[:, j])
        d = gap[:, i] - gap[:, j]
        d = np.where(np.abs(d) < 0.5 * TIE, 0.0, d)
        rb = rank_biserial(d)
        lo, hi = np.percentile([rank_biserial(d[b]) for b in boot], [2.5, 97.5])
        p_mc.append(pm)
        p_w.append(_wilcoxon(d))
        rows.append([f"{solvers[i]} – {solvers[j]}", f"{a_only} / {b_only}", None,
                     f"{int(np.sum(d < 0))} / {int(np.sum(d > 0))} / {int(np.sum(d == 0))}",
                     _pct(float(np.median(d))), None, f"{rb:+.2f} [{lo:+.2f}, {hi:+.2f}]"])
    for row, pm, pw in zip(rows, holm(p_mc), holm(p_w), strict=True):
        row[2], row[5] = _p(pm), _p(pw)
    lines += [markdown_table(
        ["pair A – B", "better route: A only / B only", "McNemar p (Holm)",
         "gap: A smaller / B smaller / tie", "median gap A − B (pp)",
         "Wilcoxon p (Holm)", "rank-biserial r (95 % CI)"],
        rows, ["l", "r", "r", "r", "r", "r", "r"]), "",
        "r > 0: A's gaps are the larger (A worse); McNemar counts the blocks where only one "
        "of the two found the better route.", ""]
    return lines


def field_table(df: Any) -> str:
    """One row per field: design, references, and the tightest cell against them."""
    header = ["field", "ℑ (m²/s)", "ℓ (m)", "peak (m/s)", "δ / L", "drift (m/s)",
              "target %", "reference %", "straight side", "T straight (s)", "T detour (s)",
              "march check", "smallest side gap %", "dense", "better route found"]
    rows = []
    for name, sub in df.groupby("field_name", sort=True):
        r = sub.iloc[0]
        t_straight = r["ref_left"] if r["straight"] == "left" else r["ref_right"]
        t_detour = r["ref_right"] if r["straight"] == "left" else r["ref_left"]
        rows.append([name, f"{r['circulation']:+.0f}", f"{r['core']:.0f}",
                     f"{r['peak_current']:.2f}", f"{r['offset']:.3f}", f"{r['drift_speed']:.2f}",
                     f"{r['target_gap_pct']:+.2f}", f"{r['reference_gap_pct']:+.2f}",
                     r["straight"], f"{t_straight:.2f}", f"{t_detour:.2f}",
                     f"{r['march_check']:.1e}",
                     f"{float(sub['side_gap_pct'].astype(float).min()):+.4f}",
                     f"{float(dense_side_gap(sub).min()):+.4f}",
                     f"{int(sub['better_side'].sum())}/{len(sub)}"])
    return markdown_table(header, rows, ["l"] + ["r"] * 7 + ["l"] + ["r"] * 6)


def dense_side_gap(df: Any) -> Any:
    """``(path_time_dense − reference of the side taken) / reference``, %."""
    ref = np.where(df["side"] == "left", df["ref_left"].astype(float),
                   df["ref_right"].astype(float))
    return 100 * (df["path_time_dense"].astype(float) - ref) / ref


def reference_check(df: Any) -> str:
    """One sentence: how close any cell came to beating the reference of its side."""
    gap = df["side_gap_pct"].astype(float)
    dense = dense_side_gap(df)
    res = (df["path_time"].astype(float) - df["path_time_dense"].astype(float)).abs() \
        / df["path_time_dense"].astype(float)
    i = int(np.argmin(gap.to_numpy()))
    return (f"Across all {len(df)} cells the smallest side gap is {gap.iloc[i]:+.5f} % at the "
            f"problem's 120 samples ({df['solver'].iloc[i]} on {df['field_name'].iloc[i]}, "
            f"whose march resolution error is {100 * res.iloc[i]:.5f} %) and "
            f"{float(dense.min()):+.5f} % with the path marched at 5 m spacing; the march's "
            f"resolution error at 120 samples is {100 * float(res.median()):.5f} % median, "
            f"{100 * float(res.max()):.5f} % at most.")


def _figure_field(df: Any) -> str | None:
    """The steady field whose cells split most evenly between the two sides."""
    steady = df[df["current"] == "steady"]
    if steady.empty:
        return None
    split = {name: min(int(s["better_side"].sum()), int((~s["better_side"].astype(bool)).sum()))
             for name, s in steady.groupby("field_name", sort=True)}
    return max(split, key=lambda n: (split[n], n))


def draw_paths(df: Any, name: str, solvers: list[str], path: Path) -> Path:
    """One field: the current, both reference tracks and every solver's paths."""
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle

    from armpa_opt.world.current import lamb_oseen

    sub = df[df["field_name"] == name]
    info = sub.iloc[0]["design"]
    xmin, xmax, ymin, ymax = info["bounds"]
    fig = Figure(figsize=(7.2, 6.0), layout="constrained")
    ax = fig.add_subplot()
    gx, gy = np.meshgrid(np.linspace(xmin, xmax, 120), np.linspace(ymin, ymax, 60))
    u, v, _ = lamb_oseen(gx, gy, np.array([info["centre"]]), np.array([info["circulation"]]),
                         np.array([info["core"]]))
    speed = np.hypot(u, v)
    im = ax.imshow(speed, origin="lower", extent=(xmin, xmax, ymin, ymax), cmap="Blues",
                   alpha=0.6, aspect="auto")
    ax.streamplot(gx, gy, u, v, color="0.55", linewidth=0.5, density=1.1, arrowsize=0.6)
    fig.colorbar(im, ax=ax, shrink=0.7, label="current speed (m/s)")
    ax.add_patch(Circle(info["centre"], info["core"], fill=False, color="k", ls=":", lw=0.8))
    ax.plot(*info["centre"], "k+", ms=10)
    handles = []
    for g, solver in enumerate(solvers):
        cells = sub[sub["solver"] == solver]
        for p in cells["path"]:
            if isinstance(p, dict):
                ax.plot(p["x"], p["y"], color=f"C{g}", lw=1.2, alpha=0.6, zorder=3)
        k = int(cells["better_side"].sum())
        handles.append(Line2D([], [], color=f"C{g}", label=f"{solver} ({k}/{len(cells)} better)"))
    better = sub.iloc[0]["better"]
    for side, ref in info["references"].items():
        style = "-" if side == better else "--"
        ax.plot(ref["x"], ref["y"], color="k", ls=style, lw=2.4, zorder=2)
        handles.append(Line2D([], [], color="k", ls=style,
                              label=f"reference, {side}: {ref['time']:.1f} s"))
    ax.plot(*info["start"], "ks", zorder=4)
    ax.annotate("start", info["start"], textcoords="offset points", xytext=(6, 6))
    ax.plot(*info["goal"], "k*", ms=12, zorder=4)
    ax.annotate("goal", info["goal"], textcoords="offset points", xytext=(6, 6))
    ax.set_xlim(xmin, xmax)
    ax.set_ylim(ymin, ymax)
    ax.set_aspect("equal", adjustable="box")
    ax.legend(handles=handles, fontsize="small", loc="best")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"Field {name}: every solver's paths (all replicates)")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    return path


def draw_rates(df: Any, solvers: list[str], path: Path) -> Path:
    """The better-route rate with its Wilson interval, per field kind and solver."""
    from matplotlib.figure import Figure

    kinds = [k for k in ("tied", "detour", "straight") if k in set(df["kind"])]
    fig = Figure(figsize=(7.2, 3.8), layout="constrained")
    ax = fig.add_subplot()
    width = 0.8 / max(len(solvers), 1)
    for g, solver in enumerate(solvers):
        xs, ys, lo, hi = [], [], [], []
        for i, kind in enumerate(kinds):
            s = df[(df["kind"] == kind) & (df["solver"] == solver)]
            k, n = int(s["better_side"].sum()), len(s)
            if not n:
                continue
            a, b = wilson(k, n)
            xs.append(i + (g - (len(solvers) - 1) / 2) * width)
            ys.append(k / n)
            lo.append(k / n - a)
            hi.append(b - k / n)
        ax.bar(xs, ys, width, yerr=[lo, hi], capsize=2, color=f"C{g}", label=solver)
    ax.set_xticks(range(len(kinds)), kinds)
    ax.set_ylim(0, 1.05)
    ax.set_xlabel("field kind")
    ax.set_ylabel("better route found (Wilson 95 % CI)")
    ax.legend(fontsize="small", loc="upper left", bbox_to_anchor=(1.0, 1.0))
    ax.set_title("How often each solver takes the faster side")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    return path


def sections(df: Any, spec: Any, fig_dir: Path) -> list[str]:
    """The page's sections after the spec's tables."""
    df = _ok(df)
    if df.empty:
        return ["_no completed cells_", ""]
    df = df.assign(better_side=df["better_side"].astype(bool),
                   straight_side=df["straight_side"].astype(bool),
                   feasible=df["feasible"].astype(bool))
    solvers = _solvers(df, spec)
    lines = ["## The better route: how often each solver finds it", "",
             "The better route is the side of the vortex whose reference (the fastest Zermelo "
             "extremal on that side) is faster; *gap* is the path's time over that reference, "
             "*side gap* over the reference of the side it took (how well it converged "
             "there). Rates with their Wilson 95 % interval.", "",
             route_table(df, solvers), "",
             "### Per field kind", "", route_table(df, solvers, ["kind"]), "",
             "### Per current", "", route_table(df, solvers, ["current"]), "",
             "## Paired comparisons", ""]
    lines += paired_tables(df, solvers)
    rates = draw_rates(df, solvers, fig_dir / "better_route.png")
    lines += [f"![Better route per field kind]({fig_dir.name}/{rates.name})", ""]
    name = _figure_field(df)
    if name is not None:
        fig = draw_paths(df, name, solvers, fig_dir / "paths.png")
        lines += ["## Paths on one field", "",
                  f"The steady field whose cells split most evenly between the sides, "
                  f"`{name}`: solid the better reference, dashed the other.", "",
                  f"![Paths on {name}]({fig_dir.name}/{fig.name})", ""]
    lines += ["## Fields and their references", "",
              "Target and reference: `(T_straight − T_detour) / min` in %, positive when the "
              "detour side is faster. *March check*: the march along each reference track "
              "against its shooting time (the larger of the two sides). *Smallest side gap*: "
              "the closest any cell came to the reference of its side, with the path's time at "
              "the problem's samples and (*dense*) marched at 5 m spacing; below zero by more "
              "than the march's resolution error would mean the reference is beaten.", "",
              field_table(df), "", reference_check(df), ""]
    return lines
