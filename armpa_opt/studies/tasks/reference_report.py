"""Every motion solver's gap to the ``reachability`` reference, leg by leg (paired).

Each leg of a motion study is planned by every solver and by the reference, so the
gap ``(T − T_ref) / T_ref`` is paired by leg. Per solver: the median and the worst
gap over the legs where both paths are feasible, the share within 1 % and 5 %, the
legs where the solver is more than 0.5 % faster than the reference (there the
reference failed), the legs where it passes an obstacle, vortex core or island on
the other side than the reference and is slower (a worse homotopy class), and the
Wilcoxon signed-rank test of the paired times (zero differences split between the
signs), Holm-adjusted over the solvers.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from armpa_opt.studies.markdown import markdown_table
from armpa_opt.studies.stats import holm

REFERENCE = "reachability"
BEATS = 0.5
"""Percent by which a solver must beat the reference for the reference to count as wrong."""


def _blocks(df: Any, spec: Any) -> list[str]:
    return [c for c in spec.factor_names if c != "solver" and c in df] + ["replicate"]


def _gap_rows(df: Any, spec: Any) -> tuple[Any, list[str]]:
    block = _blocks(df, spec)
    ok = df[df["status"] == "ok"]
    cols = [*block, "seed", "path_time", "feasible"] + (["path"] if "path" in ok else [])
    ref = ok[ok["solver"] == REFERENCE][cols]
    ref = ref.rename(columns={"path_time": "ref_time", "feasible": "ref_feasible",
                              "path": "ref_path", "seed": "ref_seed"})
    other = ok[ok["solver"] != REFERENCE]
    pairs = other.merge(ref, on=block, how="inner")
    pairs["other_side"] = _other_side(pairs, spec, block)
    return pairs, block


def _leg_problem(spec: Any, row: Any):
    """The leg of a cell, rebuilt from its seed and factors (what the cell planned)."""
    from armpa_opt.core.rng import spawn_seeds
    from armpa_opt.studies.tasks.base import CellInput
    from armpa_opt.studies.tasks.motion_legs import scenario_problem, zermelo_problem

    factors = {f: row[f] for f in spec.factor_names if f in row.index}
    cell = CellInput(task=spec.task, key="", seed=int(row["ref_seed"]), factors=factors,
                     formulation=spec.formulation, options=dict(spec.options))
    name = cell.param("scenario")
    if name == "zermelo":
        return zermelo_problem(cell)[0]
    return scenario_problem(cell, name, spawn_seeds(cell.seed, 2)[0])[0]


def _other_side(pairs: Any, spec: Any, block: list[str]) -> list[bool | None]:
    """Per pair: does the solver pass a feature of the leg on the other side than the reference?"""
    from armpa_opt.motion.homotopy import features, sides_differ

    if "path" not in pairs or "ref_path" not in pairs:
        return [None] * len(pairs)
    feats: dict[tuple, np.ndarray] = {}
    out: list[bool | None] = []
    for _, r in pairs.iterrows():
        a, b = r["path"], r["ref_path"]
        if not isinstance(a, dict) or not isinstance(b, dict):
            out.append(None)
            continue
        key = tuple(r[c] for c in block)  # one leg (a seed serves every scenario)
        if key not in feats:
            feats[key] = features(_leg_problem(spec, r))
        pa = np.column_stack([a["x"], a["y"]])
        pb = np.column_stack([b["x"], b["y"]])
        out.append(bool(sides_differ(pa, pb, feats[key])))
    return out


def _wilcoxon(d: np.ndarray) -> float:
    from scipy.stats import wilcoxon

    d = d[np.isfinite(d)]
    if len(d) < 5 or np.all(d == 0):
        return math.nan
    return float(wilcoxon(d, zero_method="zsplit").pvalue)


def _pct(x: float) -> str:
    return "–" if not math.isfinite(x) else f"{x:+.2f}"


def sections(df: Any, spec: Any, fig_dir: Any) -> list[str]:
    """The page's gap tables and the front figure (nothing without reference cells)."""
    if "solver" not in df or REFERENCE not in set(df["solver"]) or "path_time" not in df:
        return []
    pairs, block = _gap_rows(df, spec)
    lines = ["## Gap to the global reference (reachability)", "",
             "Every leg is also planned by `reachability`: the time-optimal front on a "
             "20 m grid, its route traced back, fitted and polished by IPOPT "
             "(docs/motion.md, *The global reference*). Gaps are "
             "`(T − T_ref) / T_ref` in percent, paired by leg, over the legs where both "
             "paths are feasible. *faster* counts legs where the solver beat the reference "
             f"by more than {BEATS} % (the reference failed there); *other side* counts legs "
             "where the solver passes an obstacle, a vortex core or an island on the other "
             "side than the reference and is slower (the loop of the two paths winds round "
             "it: `armpa_opt.motion.homotopy.sides_differ`, on the stored 60-point "
             "outlines). *p* is the Wilcoxon signed-rank test of the paired times, "
             "Holm-adjusted over the solvers.", ""]
    lines += _reference_table(df, spec)
    scen = [c for c in block if c != "replicate"]
    rows, pvals = [], []
    for key, g in pairs.groupby([*scen, "solver"], sort=True):
        key = key if isinstance(key, tuple) else (key,)
        both = g[(g["feasible"] == True) & (g["ref_feasible"] == True)]  # noqa: E712
        gap = 100.0 * (both["path_time"].to_numpy(float) / both["ref_time"].to_numpy(float) - 1)
        other = (both["other_side"] == True).to_numpy() & (gap > 0)  # noqa: E712
        n = len(gap)
        rows.append([*key, f"{n}/{len(g)}",
                     _pct(float(np.median(gap))) if n else "–",
                     _pct(float(gap.max())) if n else "–",
                     f"{int((gap <= 1).sum())}", f"{int((gap <= 5).sum())}",
                     f"{int((gap < -BEATS).sum())}", f"{int(other.sum())}"])
        pvals.append(_wilcoxon(both["path_time"].to_numpy(float)
                               - both["ref_time"].to_numpy(float)))
    adj = holm([p if math.isfinite(p) else 1.0 for p in pvals])
    for r, p, a in zip(rows, pvals, adj, strict=True):
        r.append("–" if not math.isfinite(p) else f"{a:.2g}")
    header = [*scen, "solver", "both feasible", "median gap %", "worst gap %", "≤ 1 %",
              "≤ 5 %", "faster", "other side", "p"]
    lines += ["### Gap per solver", "",
              markdown_table(header, rows, ["l"] * (len(scen) + 1) + ["r"] * 8), ""]
    fig = _front_figure(df, spec, fig_dir)
    if fig is not None:
        lines += ["### Arrival-time front of one leg", "",
                  "The leg where the solvers' feasible paths differ most. Contours: the "
                  "reference's arrival time (s from the leg's start) on its grid, drawn up to "
                  "its arrival at the goal; lines: every solver's path on the same leg.", "",
                  f"![front]({fig_dir.name}/{fig.name})", ""]
    return lines


def _reference_table(df: Any, spec: Any) -> list[str]:
    block = _blocks(df, spec)
    scen = [c for c in block if c != "replicate"]
    ref = df[(df["solver"] == REFERENCE) & (df["status"] == "ok")]
    rows = []
    for key, g in ref.groupby(scen, sort=True) if scen else [((), ref)]:
        key = key if isinstance(key, tuple) else (key,)
        feas = g[g["feasible"] == True]  # noqa: E712
        ratio = (feas["grid_time"].astype(float) / feas["path_time"].astype(float) - 1) * 100
        src = feas["reference_source"].value_counts().to_dict() if len(feas) else {}
        rows.append([*key, f"{len(feas)}/{len(g)}",
                     ", ".join(f"{k} {v}" for k, v in sorted(src.items())) or "–",
                     _pct(float(ratio.median())) if len(ratio) else "–",
                     _pct(float(ratio.min())) if len(ratio) else "–",
                     f"{float(g['front_cpu_time'].median()):.1f}",
                     f"{float(g['front_cpu_time'].max()):.1f}",
                     f"{float(g['cpu_time'].median()):.1f}", f"{float(g['cpu_time'].max()):.1f}"])
    header = [*scen, "feasible", "route / straight", "front vs path, median %",
              "front vs path, lowest %", "front CPU median s", "front CPU max s",
              "total CPU median s", "total CPU max s"]
    return ["### The reference itself", "",
            "*front vs path* is the front's (unpolished) time against the polished path's: "
            "below zero the front is a lower bound as it should be; above zero by the front's "
            "discretisation error at 20 m (see the convergence table in docs/motion.md). "
            "*straight* counts legs where the front's route could not be flown and the "
            "reference is the IPOPT polish of the straight leg instead.", "",
            markdown_table(header, rows, ["l"] * len(scen) + ["r"] * 8), ""]


def _match(frame: Any, values: dict[str, Any]) -> np.ndarray:
    """Rows of ``frame`` whose columns equal ``values``."""
    mask = np.ones(len(frame), dtype=bool)
    for c, v in values.items():
        mask &= (frame[c] == v).to_numpy()
    return mask


def pd_row(block: list[str], key: Any) -> dict[str, Any]:
    """A groupby key as ``{column: value}``."""
    key = key if isinstance(key, tuple) else (key,)
    return dict(zip(block, key, strict=True))


def _front_figure(df: Any, spec: Any, fig_dir: Any):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if "front" not in df or "path" not in df:
        return None
    block = _blocks(df, spec)
    ref = df[(df["solver"] == REFERENCE) & df["front"].notna()]
    if ref.empty:
        return None
    # the leg where the solvers' feasible paths differ most (the first such, in order)
    best_key, best_spread = None, -1.0
    for key, g in df[df["path"].notna()].groupby(block, sort=True):
        t = g.loc[g["feasible"] == True, "path_time"].astype(float)  # noqa: E712
        spread = float(t.max() / t.min() - 1) if len(t) > 1 else 0.0
        has_ref = bool(_match(ref, pd_row(block, key)).any())
        if has_ref and spread > best_spread:
            best_key, best_spread = key, spread
    if best_key is None:
        return None
    want = pd_row(block, best_key)
    first = ref[_match(ref, want)].iloc[0]
    same = np.ones(len(df), dtype=bool)
    for c in block:
        same &= (df[c] == first[c]).to_numpy()
    legs = df[same & df["path"].notna()]
    front = first["front"]
    t = np.array([[np.nan if v is None else v for v in row] for row in front["t"]], float)
    fig, ax = plt.subplots(figsize=(7.5, 5.5))
    cs = ax.contourf(front["x"], front["y"], t, levels=20, cmap="viridis", alpha=0.8)
    fig.colorbar(cs, ax=ax, label="arrival time from the leg's start, s")
    p0 = first["path"]
    land = p0.get("land")
    if land:
        rows = np.array([[c == "1" for c in r] for r in land["rows"]])
        x0, x1, y0, y1 = land["extent"]
        ax.imshow(np.where(rows, 1.0, np.nan), extent=(x0, x1, y0, y1), origin="lower",
                  cmap="Greys", vmin=0, vmax=1.5, interpolation="nearest")
    for o in p0.get("obstacles", []):
        ax.add_patch(plt.Circle((o[0], o[1]), o[2], fill=False, color="red"))
    for _, r in legs.sort_values("solver").iterrows():
        lw = 2.5 if r["solver"] == REFERENCE else 1.2
        ax.plot(r["path"]["x"], r["path"]["y"], lw=lw,
                label=f"{r['solver']} ({r['path_time']:.0f} s)")
    ax.plot(*p0["start"], "ko")
    ax.plot(*p0["goal"], "k*", ms=12)
    ax.set_aspect("equal")
    ax.set_xlabel("x, m")
    ax.set_ylabel("y, m")
    ax.legend(fontsize=7, loc="best")
    title = ", ".join(f"{c} {first[c]}" for c in block)
    ax.set_title(f"Reference front and paths: {title}", fontsize=9)
    fig_dir.mkdir(parents=True, exist_ok=True)
    out = fig_dir / "reference_front.png"
    fig.savefig(out, dpi=110, bbox_inches="tight", metadata={"Software": None})
    plt.close(fig)
    return out
