"""The book's claims beside the store's numbers, and where each number came from.

``## The book and this toolkit`` lists every claim of the book a study touches
(``[[claims]]`` of its spec): the book's figure, the toolkit's with its 95 %
interval, a verdict and, for every verdict but *agrees*, the cause and its
evidence. Ranking and interval verdicts are computed from the store, so a
re-run that changes them changes the page; a computed *differs* without a
``why`` is shown as unexplained, and ``armpa docs build --strict`` fails on it.

``## Provenance`` groups the cells by the code version that computed them
(:func:`armpa_opt.core.provenance.code_id`) and lists the dependency versions
and machines; :func:`check_mixed` refuses a store that mixes code versions
unless the caller allows it.
"""

from __future__ import annotations

import math
from collections import Counter
from typing import Any

import numpy as np

from armpa_opt.core.errors import InputError
from armpa_opt.studies import stats
from armpa_opt.studies.spec import ClaimSpec, StudySpec
from armpa_opt.studies.values import fill

__all__ = ["MixedCodeError", "book_section", "check_mixed", "provenance_section"]


class MixedCodeError(InputError):
    """A store's cells were computed by more than one code version."""


def _num(v: Any) -> float:
    return float(v) if isinstance(v, int | float | np.number | np.bool_) and v == v \
        else math.nan


def _fmt(x: float) -> str:
    if not math.isfinite(x):
        return "–"
    a = abs(x)
    if a >= 1000:
        return f"{x:,.0f}".replace(",", " ")
    if a >= 100:
        return f"{x:.0f}"
    if a >= 10:
        return f"{x:.1f}"
    if a >= 0.01 or a == 0:
        return f"{x:.3g}" if a < 1 else f"{x:.2f}"
    return f"{x:.2g}"


def _estimate(values: np.ndarray, claim: ClaimSpec) -> tuple[str, float, float]:
    """The toolkit's figure as text, and its 95 % interval (scaled)."""
    s = claim.scale
    u = f" {claim.unit}" if claim.unit else ""
    if claim.stat == "share":
        k, n = int(np.sum(values > 0.5)), len(values)
        lo, hi = stats.wilson(k, n)
        return (f"{k}/{n} = {_fmt(s * k / n)}{u} [{_fmt(s * lo)}, {_fmt(s * hi)}]" if n
                else "–"), s * lo, s * hi
    est = stats.bootstrap_mean if claim.stat == "mean" else stats.bootstrap_median
    mid, lo, hi = est(values)
    return (f"{claim.stat} {_fmt(s * mid)}{u} [{_fmt(s * lo)}, {_fmt(s * hi)}] (n {len(values)})"
            if len(values) else "–"), s * lo, s * hi


def _evaluate(df: Any, spec: StudySpec, claim: ClaimSpec) -> tuple[str, str, str]:
    """(toolkit text, verdict, automatic notes) of one claim."""
    from armpa_opt.studies.frames import _ok, comparison, group_levels, select

    df = select(_ok(df), claim.where)
    if df.empty or claim.metric not in df:
        return "no completed cells", "not comparable", "no data in the store"
    if claim.kind == "ranking":
        cmp = comparison(df, spec, claim.by, claim.metric,
                         higher_is_better=claim.higher_is_better)
        verdict, notes = stats.order_agreement(cmp, claim.ordered())
        text = stats.ranking_text(cmp, _fmt, "mean")
        tail = f"Friedman p {cmp.omnibus_p:.2g}" if cmp.paired else \
            f"Kruskal–Wallis p {cmp.omnibus_p:.2g}"
        return f"{text} ({tail}, {cmp.n_blocks} blocks)", verdict, "; ".join(notes)
    groups = group_levels(spec, claim.by, df) if claim.by else [""]
    parts, inside = [], []
    for g in groups:
        sub = df[df[claim.by].map(str) == g] if claim.by else df
        values = np.array([_num(v) for v in sub[claim.metric]])
        values = values[np.isfinite(values)]
        text, lo, hi = _estimate(values, claim)
        parts.append(f"{g}: {text}" if g else text)
        if claim.kind == "interval" and len(values):
            low = claim.low
            high = claim.high if claim.high is not None else low
            inside.append(hi >= low - 1e-12 and lo <= high + 1e-12)
    if claim.kind == "interval":
        verdict = "agrees" if inside and all(inside) else "differs"
    else:
        verdict = claim.verdict or "not comparable"
    return "; ".join(parts), verdict, ""


def book_section(df: Any, spec: StudySpec) -> tuple[list[str], list[str]]:
    """The page's ``## The book and this toolkit`` lines, and the unexplained claims."""
    if not spec.claims:
        return [], []
    rows, unexplained = [], []
    for claim in spec.claims:
        toolkit, verdict, notes = _evaluate(df, spec, claim)
        why = fill(claim.why.strip(), df, f"claims: {claim.claim!r}: why")
        if verdict != "agrees" and not why:
            unexplained.append(claim.claim)
            why = "**unexplained**" + (f" ({notes})" if notes else "")
        elif verdict != "agrees" and notes:
            why = f"{why} (here: {notes})"
        rows.append([claim.claim, claim.book, toolkit, verdict, why if verdict != "agrees"
                     else why or ""])
    from armpa_opt.studies.markdown import markdown_table

    lines = ["## The book and this toolkit", "",
             "Each claim of the book this study touches, with the toolkit's figure from the "
             "store: a mean or median with its percentile-bootstrap 95 % interval, a share "
             "with its Wilson 95 % interval, a ranking in tiers the paired tests separate "
             "(`=`: not separated at 5 %, Holm). Ranking verdicts: *agrees* when every pair "
             "the book orders is significantly ordered the same way here; interval "
             "verdicts: *agrees* when the interval meets the book's value or range.", "",
             markdown_table(["claim", "book", "this toolkit (95 % CI)", "verdict", "why"],
                            rows, ["l", "l", "l", "l", "l"]), ""]
    return lines, unexplained


def codes(df: Any) -> Counter:
    """Cells per code version."""
    return Counter(df["code"]) if len(df) and "code" in df else Counter()


def check_mixed(df: Any, store_path: Any, *, allow_mixed: bool) -> None:
    """Refuse cells from more than one code version unless ``allow_mixed``.

    Raises:
        MixedCodeError: Naming the versions and their cell counts.
    """
    found = codes(df)
    if len(found) > 1 and not allow_mixed:
        listed = ", ".join(f"{c} ({n} cells)" for c, n in sorted(found.items()))
        raise MixedCodeError(
            f"--store {store_path}: its cells come from {len(found)} code versions: {listed}; "
            "re-run the study at one version (--force, or a fresh --store), or pass "
            "--allow-mixed to report them together (the page then says so)")


def provenance_section(store: Any, df: Any, spec: Any = None) -> list[str]:
    """``## Provenance``: the code versions, dependency versions and machines of the cells.

    When the cells come from several code versions, the page says so, gives the
    spec's ``mixed_code`` reason and, per version, which factor levels its cells hold.
    """
    from armpa_opt.studies.markdown import markdown_table

    by_code: dict[str, dict[str, Any]] = {}
    for c in store.cells():
        entry = by_code.setdefault(c.code, {"n": 0, "first": c.finished, "last": c.finished,
                                            "machines": Counter(), "packages": None,
                                            "levels": {}})
        entry["n"] += 1
        entry["first"] = min(entry["first"], c.finished)
        entry["last"] = max(entry["last"], c.finished)
        for name, value in c.factors.items():
            entry["levels"].setdefault(name, Counter())[str(value)] += 1
        p = c.provenance or {}
        if p:
            entry["machines"][f"{p.get('cpu')} × {p.get('cores')} cores"] += 1
            entry["packages"] = entry["packages"] or p.get("packages")
    lines = ["## Provenance", ""]
    mixed = len(by_code) > 1
    if mixed:
        why = getattr(spec, "mixed_code", "") if spec is not None else ""
        lines += [f"**This page mixes {len(by_code)} code versions** "
                  + (f"(the spec's `mixed_code`): {why.strip()}" if why
                     else "(reported with `--allow-mixed`); compare their cells with care."),
                  ""]
    rows = []
    for code, e in sorted(by_code.items(), key=lambda t: t[1]["first"]):
        machines = "; ".join(f"{m} ({n})" for m, n in e["machines"].items()) or "not recorded"
        pkgs = ", ".join(f"{k} {v}" for k, v in (e["packages"] or {}).items()) \
            or "not recorded"
        label = code if code != "unrecorded" else \
            "not recorded (stored before cells recorded their code; the commit that added " \
            "the store says which code ran)"
        row = [label, e["n"], f"{e['first']} – {e['last']}", machines, pkgs]
        if mixed:
            row.insert(2, _levels_held(e["levels"], by_code))
        rows.append(row)
    head = ["code (git commit)", "cells", "finished", "machine", "packages"]
    if mixed:
        head.insert(2, "cells of")
    lines += [markdown_table(head, rows, ["l", "r"] + ["l"] * (len(head) - 2)), ""]
    return lines


def _levels_held(levels: dict[str, Counter], by_code: dict[str, dict[str, Any]]) -> str:
    """The factor levels one code version's cells hold, where versions differ.

    For each factor whose levels differ between versions: each level with its
    count, or the count of levels when there are more than six.
    """
    parts = []
    for name, counts in levels.items():
        seen = [set(e["levels"].get(name, {})) for e in by_code.values()]
        if all(s == seen[0] for s in seen):
            continue
        if len(counts) > 6:
            parts.append(f"{name}: {len(counts)} levels")
        else:
            parts.append(f"{name}: " + ", ".join(f"{v} ({n})" for v, n in sorted(counts.items())))
    return "; ".join(parts) or "the same factor levels"

