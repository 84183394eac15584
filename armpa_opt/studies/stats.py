"""Statistics for comparing solvers on the same instances (block designs).

Every study meets every solver with the same instances (a replicate's seed, the
same networks or legs), so the comparisons are *paired*: the practice of the
field (Demšar 2006, *J. Mach. Learn. Res.* 7:1–30; García & Herrera 2008,
*J. Mach. Learn. Res.* 9:2677–2694) is

* an omnibus **Friedman** test across the k solvers, blocked by instance, with
  the Iman–Davenport F form beside it and Kendall's W as its effect size;
* post-hoc **Wilcoxon signed-rank** tests for every pair, the zero differences
  split between the signs (Demšar's recommendation), Holm-adjusted;
* effect sizes: the **median paired difference** with a percentile bootstrap
  95 % interval over the blocks, the matched-pairs **rank-biserial**
  correlation, the within-block wins / ties / losses, and the
  **Vargha–Delaney Â12** (the probability that a value of A exceeds one of B).

Unpaired designs (different instances per group) get Kruskal–Wallis and
Holm-adjusted Mann–Whitney U instead; a page says which it used.

Differences no larger than :data:`REL_TIE` of the metric's scale count as
zero (ties), so floating-point noise never makes a ranking. The bootstrap draws
from a fixed seed, so a page rebuilds byte for byte from its store.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = [
    "ALPHA",
    "Comparison",
    "PairResult",
    "bootstrap_median",
    "cochran_q",
    "compare",
    "friedman",
    "holm",
    "honest_ranking",
    "mcnemar",
    "rank_biserial",
    "vargha_delaney",
    "wilcoxon",
    "wilson",
]

ALPHA = 0.05
REL_TIE = 1e-9
"""Paired differences within this fraction of the metric's scale are ties."""
BOOTSTRAP = 2000
BOOTSTRAP_SEED = 20061
Z95 = 1.959963984540054


def holm(pvalues: Sequence[float]) -> list[float]:
    """Holm's step-down adjustment of a family of p-values (same order as given)."""
    p = [1.0 if not math.isfinite(x) else float(x) for x in pvalues]
    order = sorted(range(len(p)), key=lambda i: p[i])
    adjusted = [1.0] * len(p)
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (len(p) - rank) * p[i]))
        adjusted[i] = running
    return adjusted


@dataclass(frozen=True)
class FriedmanResult:
    """Friedman's test on an ``(n blocks, k groups)`` table (rank 1 = smallest value)."""

    chi2: float
    p: float
    iman_davenport_f: float
    iman_davenport_p: float
    kendall_w: float
    mean_ranks: np.ndarray
    n_blocks: int


def friedman(x: np.ndarray, *, tie_correction: bool = True) -> FriedmanResult:
    """Friedman's χ² (tie-corrected as scipy computes it, or Demšar's plain formula).

    Args:
        x: ``(n blocks, k groups)`` values; ranks are taken within each row, mid-ranks
            for ties.
        tie_correction: Divide by ``1 - Σ(t³ - t) / (n k (k² - 1))`` as
            :func:`scipy.stats.friedmanchisquare` does; ``False`` gives Demšar's (2006)
            eq. for χ²_F exactly.
    """
    from scipy import stats

    x = np.asarray(x, dtype=float)
    n, k = x.shape
    ranks = stats.rankdata(x, axis=1)
    mean_ranks = ranks.mean(axis=0)
    if n < 2 or k < 2:
        return FriedmanResult(0.0, 1.0, 0.0, 1.0, 0.0, mean_ranks, n)
    chi2 = 12.0 * n / (k * (k + 1)) * (float(np.sum(mean_ranks**2)) - k * (k + 1) ** 2 / 4.0)
    if tie_correction:
        ties = 0.0
        for row in ranks:
            _, counts = np.unique(row, return_counts=True)
            ties += float(np.sum(counts**3 - counts))
        denom = 1.0 - ties / (n * k * (k * k - 1))
        chi2 = chi2 / denom if denom > 0 else 0.0
    p = float(stats.chi2.sf(chi2, k - 1)) if chi2 > 0 else 1.0
    if n * (k - 1) - chi2 > 0:
        f = (n - 1) * chi2 / (n * (k - 1) - chi2)
        f_p = float(stats.f.sf(f, k - 1, (k - 1) * (n - 1))) if f > 0 else 1.0
    else:
        f, f_p = math.inf, 0.0
    return FriedmanResult(float(chi2), p, float(f), f_p, float(chi2 / (n * (k - 1))),
                          mean_ranks, n)


def wilcoxon(d: np.ndarray) -> tuple[float, float, float]:
    """Two-sided Wilcoxon signed-rank test of paired differences, zeros split.

    Returns:
        ``(R+, R-, p)``: the rank sums of the positive and the negative differences
        (each zero difference's rank half to each, Demšar 2006 §3.1.3) and scipy's
        p-value (exact for small samples without ties, else the normal approximation).
    """
    from scipy import stats

    d = np.asarray(d, dtype=float)
    if len(d) == 0 or np.all(d == 0):
        return 0.0, 0.0, 1.0
    r = stats.rankdata(np.abs(d))
    zero = 0.5 * float(r[d == 0].sum())
    plus, minus = float(r[d > 0].sum()) + zero, float(r[d < 0].sum()) + zero
    p = float(stats.wilcoxon(d, zero_method="zsplit").pvalue)
    return plus, minus, p


def rank_biserial(d: np.ndarray) -> float:
    """Matched-pairs rank-biserial correlation ``(R+ - R-) / (R+ + R-)`` (zeros split)."""
    plus, minus, _ = wilcoxon(d)
    total = plus + minus
    return 0.0 if total == 0 else (plus - minus) / total


def vargha_delaney(a: np.ndarray, b: np.ndarray) -> float:
    """Vargha–Delaney Â12: P(A > B) + ½ P(A = B) over all pairs of one value of each."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if len(a) == 0 or len(b) == 0:
        return math.nan
    greater = (a[:, None] > b[None, :]).sum()
    equal = (a[:, None] == b[None, :]).sum()
    return float((greater + 0.5 * equal) / (len(a) * len(b)))


def _bootstrap(x: np.ndarray, statistic: Any, resamples: int,
               seed: int) -> tuple[float, float, float]:
    """``statistic`` of ``x`` and scipy's percentile bootstrap 95 % interval, seeded.

    Args:
        x: The sample (any array-like of numbers).
        statistic: A numpy reduction (``np.median``, ``np.mean``).
        resamples: Bootstrap resamples.
        seed: Seed of the resampling generator.

    Returns:
        ``(estimate, low, high)``: all NaN for an empty sample, all the estimate for
        a sample of one value or of equal values.
    """
    import inspect

    from scipy import stats

    x = np.asarray(x, dtype=float)
    if len(x) == 0:
        return math.nan, math.nan, math.nan
    estimate = float(statistic(x))
    if len(x) < 2 or np.ptp(x) == 0:
        return estimate, estimate, estimate
    rng = np.random.default_rng(seed)
    # scipy >= 1.15 names the generator ``rng``; older releases ``random_state``
    key = "rng" if "rng" in inspect.signature(stats.bootstrap).parameters else "random_state"
    res = stats.bootstrap((x,), statistic, confidence_level=0.95, n_resamples=resamples,
                          method="percentile", **{key: rng})
    return estimate, float(res.confidence_interval.low), float(res.confidence_interval.high)


def bootstrap_median(d: np.ndarray, *, resamples: int = BOOTSTRAP,
                     seed: int = BOOTSTRAP_SEED) -> tuple[float, float, float]:
    """The median of ``d`` and its percentile-bootstrap 95 % interval (scipy.stats.bootstrap)."""
    return _bootstrap(d, np.median, resamples, seed)


def bootstrap_mean(x: np.ndarray, *, resamples: int = BOOTSTRAP,
                   seed: int = BOOTSTRAP_SEED) -> tuple[float, float, float]:
    """The mean of ``x`` and its percentile-bootstrap 95 % interval."""
    return _bootstrap(x, np.mean, resamples, seed)


def wilson(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score 95 % interval of a proportion ``k / n``."""
    if n == 0:
        return math.nan, math.nan
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def cochran_q(x: np.ndarray) -> tuple[float, float]:
    """Cochran's Q and its p-value for ``(blocks, k)`` successes (0/1)."""
    from scipy import stats

    x = np.asarray(x, dtype=float)
    n_blocks, k = x.shape
    cols, rows, total = x.sum(axis=0), x.sum(axis=1), x.sum()
    den = k * total - float((rows**2).sum())
    if n_blocks == 0 or den == 0:
        return 0.0, 1.0
    q = (k - 1) * (k * float((cols**2).sum()) - total**2) / den
    return float(q), float(stats.chi2.sf(q, k - 1))


def mcnemar(a: np.ndarray, b: np.ndarray) -> tuple[int, int, float]:
    """McNemar's exact test: blocks where only A succeeds, only B, and the p-value."""
    from scipy import stats

    a, b = np.asarray(a, dtype=bool), np.asarray(b, dtype=bool)
    only_a, only_b = int(np.sum(a & ~b)), int(np.sum(b & ~a))
    n = only_a + only_b
    return only_a, only_b, 1.0 if n == 0 else float(stats.binomtest(only_a, n, 0.5).pvalue)


@dataclass(frozen=True)
class PairResult:
    """One pair (A, B) of a comparison; differences are A − B."""

    a: str
    b: str
    p: float
    """Holm-adjusted p-value (Wilcoxon signed-rank, or Mann–Whitney U when unpaired)."""
    p_raw: float
    median_diff: float
    ci_low: float
    ci_high: float
    a12: float
    wins: int
    """Blocks where A is better (paired designs; 0 when unpaired)."""
    ties: int
    losses: int
    better: str | None
    """The significantly better group at :data:`ALPHA`, or ``None``."""


@dataclass(frozen=True)
class Comparison:
    """Groups compared on one metric."""

    metric: str
    groups: list[str]
    paired: bool
    higher_is_better: bool
    n_blocks: int
    """Complete blocks used (paired), or the smallest group size (unpaired)."""
    dropped_blocks: int
    omnibus: str
    omnibus_stat: float
    omnibus_p: float
    kendall_w: float
    mean_ranks: dict[str, float]
    """Mean rank per group, 1 = best (paired: Friedman ranks within blocks)."""
    means: dict[str, float]
    medians: dict[str, float]
    pairs: dict[tuple[str, str], PairResult] = field(default_factory=dict)
    control: str | None = None

    def pair(self, a: str, b: str) -> PairResult | None:
        """The result of ``(a, b)`` in either order (differences then B − A)."""
        return self.pairs.get((a, b)) or self.pairs.get((b, a))

    def significant(self, a: str, b: str) -> bool:
        """Whether the post-hoc test separates ``a`` and ``b`` at :data:`ALPHA`."""
        r = self.pair(a, b)
        return r is not None and r.better is not None


def _zero_ties(d: np.ndarray, scale: float) -> np.ndarray:
    tol = REL_TIE * max(scale, 1e-300)
    return np.where(np.abs(d) <= tol, 0.0, d)


def compare(wide: Any, metric: str, *, higher_is_better: bool = False, paired: bool = True,
            alpha: float = ALPHA, control: str | None = None) -> Comparison:
    """Compare the columns of ``wide`` on ``metric``.

    Args:
        wide: Paired: a DataFrame, one row per block and one column per group (NaN where
            a group has no value; incomplete blocks are dropped and counted). Unpaired:
            a dict group -> values.
        metric: The metric's name (carried into the result).
        higher_is_better: The metric's direction (ranks, wins and "better" follow it).
        paired: Friedman + Wilcoxon (True) or Kruskal–Wallis + Mann–Whitney U.
        alpha: The level at which a pair is called different (after Holm).
        control: Compare every group with this one only (many-to-one, Holm over the
            k − 1 pairs, as Demšar 2006 §3.2.2 recommends against a control).
    """
    from scipy import stats

    sign = -1.0 if higher_is_better else 1.0
    if paired:
        full = wide.dropna()
        groups = [str(c) for c in wide.columns]
        x = full.to_numpy(dtype=float)
        dropped = len(wide) - len(full)
        columns = {g: x[:, i] for i, g in enumerate(groups)}
    else:
        groups = [str(g) for g in wide]
        columns = {str(g): np.asarray(v, dtype=float)[~np.isnan(np.asarray(v, float))]
                   for g, v in wide.items()}
        dropped = 0
    scale = max((float(np.max(np.abs(v))) for v in columns.values() if len(v)), default=1.0)
    means = {g: float(np.mean(v)) if len(v) else math.nan for g, v in columns.items()}
    medians = {g: float(np.median(v)) if len(v) else math.nan for g, v in columns.items()}
    if paired:
        x_t = np.column_stack([columns[g] for g in groups]) if len(groups) else x
        # rounding away floating-point noise before ranking: within-block ties stay ties
        q = np.round(sign * x_t / (REL_TIE * max(scale, 1e-300))) if len(x_t) else x_t
        fr = friedman(q) if len(x_t) and len(groups) >= 2 else None
        n_blocks = len(x_t)
        omnibus = "Friedman"
        stat, p_omni = (fr.chi2, fr.p) if fr else (math.nan, math.nan)
        w = fr.kendall_w if fr else math.nan
        mean_ranks = ({g: float(r) for g, r in zip(groups, fr.mean_ranks, strict=True)}
                      if fr else {})
    else:
        present = [columns[g] for g in groups if len(columns[g])]
        n_blocks = min((len(v) for v in present), default=0)
        omnibus = "Kruskal–Wallis"
        pooled = np.concatenate(present) if present else np.array([])
        if len(present) < 2 or np.ptp(pooled) == 0:
            stat, p_omni = 0.0, 1.0
        else:
            res = stats.kruskal(*present)
            stat, p_omni = float(res.statistic), float(res.pvalue)
        w = math.nan
        ranks = stats.rankdata(sign * pooled) if len(pooled) else pooled
        mean_ranks, start = {}, 0
        for g in groups:
            n = len(columns[g])
            mean_ranks[g] = float(ranks[start:start + n].mean()) if n else math.nan
            start += n
    raw, rows = [], []
    if control is not None and control not in groups:
        raise ValueError(f"control {control!r} is not among the groups {groups}")
    todo = ([(control, g) for g in groups if g != control] if control is not None
            else list(itertools.combinations(groups, 2)))
    for a, b in todo:
        va, vb = columns[a], columns[b]
        p, med, lo, hi, wins, ties, losses = _pair_test(va, vb, paired, sign, scale)
        raw.append(p)
        rows.append((a, b, med, lo, hi, vargha_delaney(va, vb), wins, ties, losses))
    pairs = {}
    for (a, b, med, lo, hi, a12, wins, ties, losses), p_raw, p in zip(rows, raw, holm(raw),
                                                                    strict=True):
        better = None
        if p < alpha:
            if paired:  # the side of the signed-rank sums
                a_better = sign * rank_biserial(_zero_ties(columns[a] - columns[b], scale)) < 0
            else:
                a_better = (a12 > 0.5) == higher_is_better
            better = a if a_better else b
        pairs[(a, b)] = PairResult(a, b, p, p_raw, med, lo, hi, a12, wins, ties, losses,
                                   better)
    return Comparison(metric, groups, paired, higher_is_better, n_blocks, dropped, omnibus,
                      stat, p_omni, w, mean_ranks, means, medians, pairs, control)


def _pair_test(va: np.ndarray, vb: np.ndarray, paired: bool, sign: float, scale: float
               ) -> tuple[float, float, float, float, int, int, int]:
    """``(p, median difference, its interval, wins, ties, losses)`` of one pair.

    Paired: Wilcoxon's signed-rank test on the block differences (rounding noise
    zeroed), a bootstrap interval of their median and the blocks each side wins.
    Unpaired: Mann–Whitney U and the difference of the medians (no interval, no wins).
    """
    from scipy import stats

    if paired:
        d = _zero_ties(va - vb, scale)
        _, _, p = wilcoxon(d)
        med, lo, hi = bootstrap_median(d)
        wins, losses = int((sign * d < 0).sum()), int((sign * d > 0).sum())
        return p, med, lo, hi, wins, int((d == 0).sum()), losses
    both = np.concatenate([va, vb])
    p = 1.0 if len(va) == 0 or len(vb) == 0 or np.ptp(both) == 0 else float(
        stats.mannwhitneyu(va, vb, alternative="two-sided").pvalue)
    med = float(np.median(va) - np.median(vb)) if len(va) and len(vb) else math.nan
    return p, med, math.nan, math.nan, 0, 0, 0


def honest_ranking(cmp: Comparison) -> list[list[str]]:
    """Tiers of groups, best first, ordered by mean rank.

    A group joins the current tier when the post-hoc test separates it from no
    member of the tier, so the members of a tier are pairwise indistinguishable
    (shown ``a = b``); a new tier starts at the first group that differs
    significantly from some member of the tier before (shown ``>``). Equal mean
    ranks never order groups: the groups of a tier are listed by mean rank, then
    in the spec's order.
    """
    order = sorted(cmp.groups, key=lambda g: (cmp.mean_ranks.get(g, math.inf),
                                               cmp.groups.index(g)))
    tiers: list[list[str]] = []
    for g in order:
        if tiers and not any(cmp.significant(g, m) for m in tiers[-1]):
            tiers[-1].append(g)
        else:
            tiers.append([g])
    return tiers


def ranking_text(cmp: Comparison, fmt: Any = str, value: str = "mean") -> str:
    """``de (12.9) = bbo (12.8) > pso (12.5)``: the tiers with each group's ``value``.

    Against a control: ``better than default (v): a (…); same: b (…); worse: c (…)``.
    """
    values = cmp.means if value == "mean" else cmp.medians
    if cmp.control is not None:
        parts: dict[str, list[str]] = {"better": [], "same": [], "worse": []}
        for g in cmp.groups:
            if g == cmp.control:
                continue
            r = cmp.pair(cmp.control, g)
            side = "same" if r.better is None else "better" if r.better == g else "worse"
            parts[side].append(f"{g} ({fmt(values[g])})")
        return f"against {cmp.control} ({fmt(values[cmp.control])}): " + "; ".join(
            f"{k}: {', '.join(v)}" for k, v in parts.items() if v)
    return " > ".join(" = ".join(f"{g} ({fmt(values[g])})" for g in tier)
                      for tier in honest_ranking(cmp))


def order_agreement(cmp: Comparison, claimed: Sequence[str]) -> tuple[str, list[str]]:
    """Whether a claimed best-to-worst order holds here.

    Returns:
        ``("agrees", [])`` if every pair the claim orders is significantly ordered the
        same way; otherwise ``("differs", notes)`` naming each pair that is reversed
        (significantly) or not separated.
    """
    notes = []
    for i, a in enumerate(claimed):
        for b in claimed[i + 1:]:
            r = cmp.pair(a, b)
            if r is None:
                notes.append(f"{a}/{b} not compared")
            elif r.better is None:
                notes.append(f"{a} = {b} (Holm p = {r.p:.2g})")
            elif r.better != a:
                notes.append(f"{b} > {a} (Holm p = {r.p:.2g})")
    return ("agrees" if not notes else "differs"), notes
