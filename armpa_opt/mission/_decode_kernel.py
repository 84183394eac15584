"""Compiled depth-first priority decoding (private; see :mod:`armpa_opt.mission.decode`).

The same walk as :func:`armpa_opt.mission.decode.decode_batch`, one key vector
after another: step to the unvisited neighbour of highest key (the first such
node on ties, as ``argmax``), backtrack one node at a dead end.
"""

from __future__ import annotations

import numpy as np

from armpa_opt.world._kernels import jit


@jit(inline="always")
def _walk_buffers(n, k, width):
    """Node stacks ``(n, width)`` and depths (1) of ``n`` walks, visited flags of ``k`` nodes."""
    stack = np.zeros((n, width), dtype=np.int64)
    depth = np.ones(n, dtype=np.int64)
    visited = np.zeros(k, dtype=np.bool_)
    return stack, depth, visited


@jit(inline="always")
def _start_walk(visited, stack, i, start):
    """Walk ``i`` stands at ``start``, the only node it has visited."""
    visited[:] = False
    visited[start] = True
    stack[i, 0] = start


@jit
def decode_walks(adj, keys, s, d):
    """``(routes, lengths, ok)``; ``ok`` is False when a walk ran out of nodes."""
    n, k = keys.shape
    stack, depth, visited = _walk_buffers(n, k, k)
    for i in range(n):
        _start_walk(visited, stack, i, s)
        cur = s
        dep = 1
        for _ in range(2 * k + 1):
            if cur == d:
                break
            # argmax of the scores (key of an unvisited neighbour, -inf otherwise)
            best = 0
            best_score = -np.inf
            first = True
            for j in range(k):
                score = keys[i, j] if (adj[cur, j] and not visited[j]) else -np.inf
                if first or score > best_score:
                    best = j
                    best_score = score
                    first = False
            if adj[cur, best] and not visited[best]:
                stack[i, dep] = best
                dep += 1
                visited[best] = True
                cur = best
            else:  # dead end: backtrack one node
                dep -= 1
                if dep == 0:
                    return stack, depth, False
                cur = stack[i, dep - 1]
        depth[i] = dep
    return stack, depth, True


@jit
def decode_tours(adj, keys, s, d):
    """Depot tours (``s == d``): the depot competes with its key (see ``decode``)."""
    n, k = keys.shape
    stack, depth, visited = _walk_buffers(n, k, k + 1)
    for i in range(n):
        _start_walk(visited, stack, i, d)
        cur = d
        dep = 1
        for _ in range(2 * k + 2):
            best = -1
            best_score = -np.inf
            for j in range(k):
                if adj[cur, j] and not visited[j] and (best < 0 or keys[i, j] > best_score):
                    best = j
                    best_score = keys[i, j]
            if dep == 1 or (dep >= 3 and adj[cur, d]):
                if best < 0 or keys[i, d] > best_score:
                    if dep > 1:
                        stack[i, dep] = d
                        dep += 1
                    break
            if best >= 0:
                stack[i, dep] = best
                dep += 1
                visited[best] = True
                cur = best
            else:  # dead end: backtrack one node (the depot itself never dead-ends)
                dep -= 1
                cur = stack[i, dep - 1]
        depth[i] = dep
    return stack, depth, True
