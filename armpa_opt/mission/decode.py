"""Priority-based route decoding (book 5.2, Fig 5.2; SPEC 2.3).

A candidate is a real key per node in [-100, 100]. Decoding walks from S to
the unvisited neighbour with the highest key; a visited node is never entered
again (its key becomes -inf) and, since nodes are never revisited, no edge is
traversed twice. The book does not say what to do at a dead end: here the walk
backtracks depth-first (in key order), so the decoded route is always a
structurally valid S-D route whenever D is reachable. Every simple S-D path is
the decoding of some key vector (see :func:`encode`).

A depot tour (S = D) decodes the same way, with the depot as a candidate of
its own key: at the start it means the empty tour ``(S,)``; after one node it
is not a candidate (the tour would use the same edge twice); from the second
node on, an adjacent depot closes the tour when its key is the highest. Since
the empty tour is always available, a tour decodes for every key vector, and
every valid tour is the decoding of some key vector.

:func:`decode_batch` runs the depth-first walk for a whole population at once:
compiled with numba where available, otherwise with numpy (one step of every
walk per iteration, at most 2k iterations); both give the same routes.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from armpa_opt.core.errors import InputError
from armpa_opt.mission.network import OperationNetwork

KEY_LOW, KEY_HIGH = -100.0, 100.0
"""Bounds of the key vectors (book 5.2)."""


def decode(network: OperationNetwork, keys: Sequence[float] | np.ndarray) -> list[int]:
    """Decode one key vector into a route (reference implementation, pure Python).

    Args:
        network: The network.
        keys: One key per node, ``(k,)``.

    Returns:
        The route as node ids, from S to D.
    """
    keys = _check_keys(network, np.asarray(keys, dtype=float)[None, :])[0]
    nbrs = network.neighbours
    visited = np.zeros(network.n_nodes, dtype=bool)
    visited[network.start] = True
    stack = [network.start]
    tour, depot = network.is_tour, network.start
    while len(stack) == 1 or stack[-1] != network.end:
        cur = stack[-1]
        best, best_key = -1, -np.inf
        for j in nbrs[cur]:
            if not visited[j] and (best < 0 or keys[j] > best_key):
                best, best_key = int(j), keys[j]
        if tour and (len(stack) == 1 or (len(stack) >= 3 and network.adjacency[cur, depot])):
            if best < 0 or keys[depot] > best_key:  # close the tour (or stay: empty tour)
                return stack if len(stack) == 1 else [*stack, depot]
        if best < 0:  # dead end: backtrack (depth-first)
            stack.pop()
            if not stack:
                raise InputError("end is not reachable from start")
            continue
        visited[best] = True
        stack.append(best)
    return stack


def decode_batch(network: OperationNetwork, keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Decode a population of key vectors at once (vectorised depth-first walk).

    Args:
        network: The network.
        keys: ``(n, k)`` key vectors.

    Returns:
        ``(routes, lengths)``: ``routes`` is ``(n, k)`` with route ``i`` in
        ``routes[i, :lengths[i]]``; entries past the length are meaningless.
    """
    keys = _check_keys(network, np.atleast_2d(np.asarray(keys, dtype=float)))
    from armpa_opt.world import _kernels

    if _kernels.enabled():
        from armpa_opt.mission._decode_kernel import decode_tours, decode_walks

        adj = _kernels.frozen(network.adjacency, np.bool_)
        walk = decode_tours if network.is_tour else decode_walks
        routes, lengths, ok = walk(adj, _kernels.frozen(keys), int(network.start),
                                   int(network.end))
        if not ok:
            raise InputError("end is not reachable from start")
        return routes, lengths
    return _decode_batch_numpy(network, keys)


def _decode_batch_numpy(network: OperationNetwork, keys: np.ndarray
                        ) -> tuple[np.ndarray, np.ndarray]:
    """The numpy walk of :func:`decode_batch` (reference for the compiled one)."""
    if network.is_tour:
        return _decode_tours_numpy(network, keys)
    n, k = keys.shape
    adj = network.adjacency
    s, d = network.start, network.end
    visited, stack, depth, cur = _start_walks(n, k, s, k)
    active = np.arange(n)
    for _ in range(2 * k + 1):
        if active.size == 0:
            break
        _, _, nxt, move = _best_steps(adj, keys, visited, cur, active)
        # step forward to the highest-key unvisited neighbour
        _step_forward(visited, stack, depth, cur, active[move], nxt[move])
        # dead end: backtrack one node
        b = active[~move]
        if b.size:
            depth[b] -= 1
            if np.any(depth[b] == 0):
                raise InputError("end is not reachable from start")
            cur[b] = stack[b, depth[b] - 1]
        active = active[cur[active] != d]
    return stack, depth


def _decode_tours_numpy(network: OperationNetwork, keys: np.ndarray
                        ) -> tuple[np.ndarray, np.ndarray]:
    """The numpy walk of :func:`decode_batch` for depot tours (see the module docstring)."""
    n, k = keys.shape
    adj = network.adjacency
    d = network.start
    visited, stack, depth, cur = _start_walks(n, k, d, k + 1)
    done = np.zeros(n, dtype=bool)
    active = np.arange(n)
    for _ in range(2 * k + 2):
        if active.size == 0:
            break
        c, score, nxt, move = _best_steps(adj, keys, visited, cur, active)
        dep = depth[active]
        may_close = (dep == 1) | ((dep >= 3) & adj[c, d])
        close = may_close & (~move | (keys[active, d] > score[np.arange(active.size), nxt]))
        # close: the empty tour at depth 1, else step back to the depot
        p = active[close & (dep > 1)]
        stack[p, depth[p]] = d
        depth[p] += 1
        done[active[close]] = True
        go = move & ~close
        _step_forward(visited, stack, depth, cur, active[go], nxt[go])
        b = active[~move & ~close]  # dead end: backtrack one node (never at the depot)
        depth[b] -= 1
        cur[b] = stack[b, depth[b] - 1]
        active = active[~done[active]]
    return stack, depth


def _start_walks(n: int, k: int, start: int, width: int
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``n`` walks of a ``k``-node network standing at ``start``, room for ``width`` nodes.

    Returns:
        ``(visited, stack, depth, cur)``: ``(n, k)`` visited flags, ``(n, width)``
        node stacks, the stack depths and the current nodes (all at ``start``).
    """
    visited = np.zeros((n, k), dtype=bool)
    visited[:, start] = True
    stack = np.zeros((n, width), dtype=np.int64)
    stack[:, 0] = start
    depth = np.ones(n, dtype=np.int64)
    cur = np.full(n, start, dtype=np.int64)
    return visited, stack, depth, cur


def _best_steps(adj: np.ndarray, keys: np.ndarray, visited: np.ndarray, cur: np.ndarray,
                active: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The highest-key unvisited neighbour of each active walk's current node.

    Returns:
        ``(c, score, nxt, move)``: the current nodes, the keys of the unvisited
        neighbours (``-inf`` elsewhere), the best of them (the first on ties) and
        whether it is a neighbour at all (``False``: a dead end).
    """
    c = cur[active]
    cand = adj[c] & ~visited[active]
    score = np.where(cand, keys[active], -np.inf)
    nxt = np.argmax(score, axis=1)
    move = cand[np.arange(active.size), nxt]
    return c, score, nxt, move


def _step_forward(visited: np.ndarray, stack: np.ndarray, depth: np.ndarray, cur: np.ndarray,
                  p: np.ndarray, q: np.ndarray) -> None:
    """Walks ``p`` step to (and push) their nodes ``q``."""
    stack[p, depth[p]] = q
    depth[p] += 1
    visited[p, q] = True
    cur[p] = q


def routes_from_batch(routes: np.ndarray, lengths: np.ndarray) -> list[tuple[int, ...]]:
    """Split the output of :func:`decode_batch` into tuples of node ids."""
    return [tuple(int(x) for x in r[:m]) for r, m in zip(routes, lengths, strict=True)]


def encode(
    network: OperationNetwork,
    route: Sequence[int],
    rng: np.random.Generator | None = None,
) -> np.ndarray:
    """A key vector whose decoding is exactly ``route`` (a simple S-D path or a tour).

    Route nodes get keys decreasing from ``KEY_HIGH`` along the route; every other
    node gets a key below all of them (random if ``rng`` is given). The next route
    node is then always the best unvisited neighbour, so the walk never leaves the
    route. Used to warm-start re-planning from a previous route.
    """
    r = [int(x) for x in route]
    if network.is_tour:  # the depot's key comes after the last visited node
        r = r[1:-1] + r[:1] if len(r) > 1 else r
    k = network.n_nodes
    top = KEY_HIGH
    step = (KEY_HIGH - KEY_LOW) / (2 * max(len(r), 1))
    route_keys = top - step * np.arange(len(r))
    floor = route_keys[-1] - step
    if rng is None:
        keys = np.full(k, KEY_LOW)
    else:
        keys = rng.uniform(KEY_LOW, floor, k)
    keys[r] = route_keys
    return keys


def _check_keys(network: OperationNetwork, keys: np.ndarray) -> np.ndarray:
    if keys.ndim != 2 or keys.shape[1] != network.n_nodes:
        raise InputError(
            f"keys: expected shape (n, {network.n_nodes}) (one key per node), got {keys.shape}"
        )
    if np.any(np.isnan(keys)):
        raise InputError("keys: NaN key")
    return keys
