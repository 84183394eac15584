"""Compiled neighbourhood scan of the route local search (private).

One call prices every re-route (drop, through one node, through two nodes),
2-opt and relocate move of a route, as :mod:`armpa_opt.mission.localsearch`
does with numpy, and returns the best move of each neighbourhood. The numpy
code stays the reference: candidates are enumerated in the same order, priced
with the same sums in the same association, and picked by the same rule
(:func:`_pick`: weight first within 1e-9, then time saved, the first such
candidate), so both give the same move, bit for bit (tested).

The numpy version builds ``(pairs x nodes)`` arrays per step; here the
candidates go into buffers reused within the call, which makes a scan of a
complete 400-node OPLib instance some tens of times cheaper.
"""

from __future__ import annotations

import numpy as np

from armpa_opt.world._kernels import jit

EPS_W = 1e-9
EPS_T = 1e-9

NONE, DROP, ONE, TWO, TWO_OPT, RELOCATE = 0, 1, 2, 3, 4, 5
"""Move kinds in the ``kind`` column of :func:`best_moves`' integer output."""


@jit
def _pick(gw, gt, ok, m, over):
    """Index of the best admissible of the first ``m`` candidates, or -1 (see localsearch)."""
    any_ok = False
    for c in range(m):
        if ok[c]:
            any_ok = True
            break
    if not any_ok:
        return -1
    if over:
        best = -1
        key = -np.inf
        for c in range(m):
            v = gt[c] if ok[c] else -np.inf
            if best < 0 or v > key:
                best, key = c, v
        return best if key > EPS_T else -1
    top = -np.inf
    for c in range(m):
        if ok[c] and gw[c] > top:
            top = gw[c]
    best = -1
    key = -np.inf
    for c in range(m):
        if top > EPS_W:
            tie = ok[c] and gw[c] >= top - EPS_W
        else:
            tie = ok[c] and abs(gw[c]) <= EPS_W and gt[c] > EPS_T
        v = gt[c] if tie else -np.inf
        if best < 0 or v > key:
            best, key = c, v
    if top <= EPS_W and key == -np.inf:
        return -1
    return best


@jit
def _better(gw, gt, bw, bt, over):
    """Whether a move ``(gw, gt)`` replaces the best so far ``(bw, bt)`` (``_choose``)."""
    if over:
        return gt > bt
    if gw > bw + EPS_W:
        return True
    return abs(gw - bw) <= EPS_W and gt > bt + EPS_T


@jit
def best_moves(T, TT, W, WT, s, r, slack, budget, tour, max_insert, max_release, two_opt,
               relocate, blocked):
    """Best re-route, 2-opt and relocate move of route ``r`` (node ids, int64).

    ``TT`` and ``WT`` are the transposes of ``T`` and ``W`` (C-contiguous), so
    that the one-node re-route reads ``T[x, b]`` along a row. No re-route passes
    through a node where ``blocked`` (bool, one per node) is True.

    Returns:
        ``(ints, gains)``: rows 0 (re-route), 1 (2-opt), 2 (relocate); ``ints[m]``
        is ``(kind, i, j, x, y)`` with ``kind`` 0 where the neighbourhood has no
        admissible move, ``gains[m]`` is ``(gain_w, gain_t)``.
    """
    k = T.shape[0]
    n = r.shape[0]
    over = slack < 0
    lim = -slack - 1e-9 * budget
    ints = np.zeros((3, 5), dtype=np.int64)
    gains = np.zeros((3, 2))
    on = np.zeros(k, dtype=np.bool_)
    pos = np.full(k, -1, dtype=np.int64)
    for q in range(n):
        on[r[q]] = True
        if pos[r[q]] < 0:
            pos[r[q]] = q
    cum_t = np.zeros(n)
    cum_w = np.zeros(n)
    cum_s = np.zeros(n + 1)
    for q in range(n - 1):
        cum_t[q + 1] = cum_t[q] + T[r[q], r[q + 1]]
        cum_w[q + 1] = cum_w[q] + W[r[q], r[q + 1]]
    for q in range(n):
        cum_s[q + 1] = cum_s[q] + s[r[q]]
    # ---- re-route pairs (i, j), i ascending, then j
    n_pairs = 0
    for i in range(n - 1):
        n_pairs += min(n, i + max_release + 2) - (i + 1)
    pi = np.empty(n_pairs, dtype=np.int64)
    pj = np.empty(n_pairs, dtype=np.int64)
    c = 0
    for i in range(n - 1):
        for j in range(i + 1, min(n, i + max_release + 2)):
            pi[c] = i
            pj[c] = j
            c += 1
    found = False
    bw = 0.0
    bt = 0.0
    if n_pairs > 0:
        old_t = np.empty(n_pairs)
        old_w = np.empty(n_pairs)
        kept = np.empty(n_pairs, dtype=np.int64)
        for p in range(n_pairs):
            i, j = pi[p], pj[p]
            old_t[p] = cum_t[j] - cum_t[i]
            old_w[p] = cum_w[j] - cum_w[i] + (cum_s[j] - cum_s[i + 1])
            kept[p] = n - (j - i - 1)
        gw = np.empty(n_pairs)
        gt = np.empty(n_pairs)
        ok = np.empty(n_pairs, dtype=np.bool_)
        # drop: the edge a-b replaces the inner nodes
        for p in range(n_pairs):
            a, b = r[pi[p]], r[pj[p]]
            nt = T[a, b]
            good = np.isfinite(nt) and pj[p] - pi[p] >= 2 and (not tour or kept[p] != 3)
            gt[p] = old_t[p] - (nt if good else 0.0)
            gw[p] = (W[a, b] if good else 0.0) - old_w[p]
            ok[p] = good and (over or gt[p] >= lim)
        idx = _pick(gw, gt, ok, n_pairs, over)
        if idx >= 0:
            found = True
            bw, bt = gw[idx], gt[idx]
            ints[0, 0], ints[0, 1], ints[0, 2] = DROP, pi[idx], pj[idx]
        # through one node x: a-x-b; two passes over the candidates (no buffer):
        # the best gain first, then the pick among the ties (the rule of _pick)
        if max_insert >= 1:
            any_ok = False
            top = -np.inf
            sel = -1
            key = -np.inf
            for phase in range(2):
                if phase == 1 and not (any_ok and (not over or top > EPS_T)):
                    break
                for p in range(n_pairs):
                    a, b = r[pi[p]], r[pj[p]]
                    if (tour and kept[p] + 1 == 3) or a == b:
                        continue
                    i, j, ot, ow = pi[p], pj[p], old_t[p], old_w[p]
                    for x in range(k):
                        nt = T[a, x] + TT[b, x]  # TT[b, x] is T[x, b], read along a row
                        if not np.isfinite(nt) or blocked[x] or (
                                on[x] and not (pos[x] > i and pos[x] < j)):
                            continue
                        t1 = ot - nt
                        if not (over or t1 >= lim):
                            continue
                        w1 = (W[a, x] + WT[b, x] + s[x]) - ow
                        if phase == 0:
                            any_ok = True
                            v = t1 if over else w1
                            if v > top:
                                top = v
                            continue
                        if over:
                            tie = t1 == top
                        elif top > EPS_W:
                            tie = w1 >= top - EPS_W
                        else:
                            tie = abs(w1) <= EPS_W and t1 > EPS_T
                        if tie and (sel < 0 or t1 > key):
                            sel, key = p * k + x, t1
            if sel >= 0:
                p, x = sel // k, sel % k
                a, b = r[pi[p]], r[pj[p]]
                t1 = old_t[p] - (T[a, x] + TT[b, x])
                w1 = (W[a, x] + WT[b, x] + s[x]) - old_w[p]
                if not found or _better(w1, t1, bw, bt, over):
                    found = True
                    bw, bt = w1, t1
                    ints[0, 0], ints[0, 1], ints[0, 2], ints[0, 3] = ONE, pi[p], pj[p], x
        # through two nodes x, y: a-x-y-b (x, y free somewhere, next to the route)
        if max_insert >= 2:
            released = np.zeros(k, dtype=np.bool_)
            for p in range(n_pairs):
                for q in range(pi[p] + 1, pj[p]):
                    released[r[q]] = True
            cand = np.empty(k, dtype=np.int64)
            nc = 0
            for v in range(k):
                near = False
                for q in range(n):
                    if np.isfinite(T[r[q], v]):
                        near = True
                        break
                if near and ((not on[v]) or released[v]) and not blocked[v]:
                    cand[nc] = v
                    nc += 1
            if nc >= 2:
                size2 = n_pairs * nc * nc
                gw2 = np.empty(size2)
                gt2 = np.empty(size2)
                ok2 = np.empty(size2, dtype=np.bool_)
                for p in range(n_pairs):
                    a, b = r[pi[p]], r[pj[p]]
                    allow = not tour or kept[p] + 2 != 3
                    for xi in range(nc):
                        x = cand[xi]
                        fx = (not on[x]) or (pos[x] > pi[p] and pos[x] < pj[p])
                        for yi in range(nc):
                            y = cand[yi]
                            c = (p * nc + xi) * nc + yi
                            fy = (not on[y]) or (pos[y] > pi[p] and pos[y] < pj[p])
                            nt = T[a, x] + T[x, y] + T[y, b]
                            good = allow and fx and fy and xi != yi and np.isfinite(nt)
                            gt2[c] = old_t[p] - (nt if good else 0.0)
                            nw = (W[a, x] + s[x]) + W[x, y] + (W[y, b] + s[y])
                            gw2[c] = (nw if good else 0.0) - old_w[p]
                            ok2[c] = good and (over or gt2[c] >= lim)
                idx = _pick(gw2, gt2, ok2, size2, over)
                if idx >= 0 and (not found or _better(gw2[idx], gt2[idx], bw, bt, over)):
                    found = True
                    bw, bt = gw2[idx], gt2[idx]
                    p, rest = idx // (nc * nc), idx % (nc * nc)
                    ints[0, 0], ints[0, 1], ints[0, 2] = TWO, pi[p], pj[p]
                    ints[0, 3], ints[0, 4] = cand[rest // nc], cand[rest % nc]
    if found:
        gains[0, 0], gains[0, 1] = bw, bt
    # ---- 2-opt: reverse r[i..j], 1 <= i < j <= n - 2
    if two_opt and n >= 4:
        m = 0
        for i in range(1, n - 2):
            m += n - 2 - i
        if m > 0:
            gw = np.empty(m)
            gt = np.empty(m)
            ok = np.empty(m, dtype=np.bool_)
            c = 0
            for i in range(1, n - 2):
                for j in range(i + 1, n - 1):
                    p, q, u, v = r[i - 1], r[i], r[j], r[j + 1]
                    nt = T[p, u] + T[q, v]
                    good = np.isfinite(nt)
                    gt[c] = T[p, q] + T[u, v] - (nt if good else 0.0)
                    gw[c] = ((W[p, u] + W[q, v]) if good else 0.0) - (W[p, q] + W[u, v])
                    ok[c] = good and (over or gt[c] >= lim)
                    c += 1
            idx = _pick(gw, gt, ok, m, over)
            if idx >= 0:
                c = 0
                for i in range(1, n - 2):
                    for j in range(i + 1, n - 1):
                        if c == idx:
                            ints[1, 0], ints[1, 1], ints[1, 2] = TWO_OPT, i, j
                        c += 1
                gains[1, 0], gains[1, 1] = gw[idx], gt[idx]
    # ---- relocate r[p] to between r[q] and r[q + 1]
    if relocate and n >= 4:
        m = (n - 2) * (n - 1)
        gw = np.empty(m)
        gt = np.empty(m)
        ok = np.empty(m, dtype=np.bool_)
        code = np.empty(m, dtype=np.int64)
        c = 0
        for p in range(1, n - 1):
            x, prev, nxt = r[p], r[p - 1], r[p + 1]
            rem_t = T[prev, nxt] - T[prev, x] - T[x, nxt]
            rem_w = W[prev, nxt] - W[prev, x] - W[x, nxt]
            for q in range(n - 1):
                if q == p or q == p - 1:
                    continue
                a, b = r[q], r[q + 1]
                ins_t = T[a, x] + T[x, b] - T[a, b]
                ins_w = W[a, x] + W[x, b] - W[a, b]
                good = np.isfinite(rem_t) and np.isfinite(ins_t)
                gt[c] = -((rem_t + ins_t) if good else 0.0)
                gw[c] = (rem_w + ins_w) if good else 0.0
                ok[c] = good and (over or gt[c] >= lim)
                code[c] = p * n + q
                c += 1
        idx = _pick(gw, gt, ok, c, over)
        if idx >= 0:
            ints[2, 0], ints[2, 1], ints[2, 2] = RELOCATE, code[idx] // n, code[idx] % n
            gains[2, 0], gains[2, 1] = gw[idx], gt[idx]
    return ints, gains
