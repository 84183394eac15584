"""The compiled neighbourhood scan prices and picks the moves of the numpy local search."""

import numpy as np
import pytest

from armpa_opt.mission import localsearch as LS
from armpa_opt.mission.tsplib import load_oplib, oplib_path
from armpa_opt.world import _kernels

from .conftest import scored_tour, small_network, tour_network

pytestmark = pytest.mark.skipif(not _kernels.AVAILABLE, reason="numba not installed")

CONFIGS = [
    LS.LocalSearchConfig(),
    LS.LocalSearchConfig(max_insert=1, max_release=5),
    LS.LocalSearchConfig(max_insert=0, max_release=1, two_opt=False),
    LS.LocalSearchConfig(max_insert=2, max_release=0, relocate=False),
]


def _random_routes(net, rng, n):
    """Simple routes of the network (random walks S -> D or depot circuits), some over budget."""
    adj = np.asarray(net.adjacency)
    out = []
    while len(out) < n:
        r, seen = [net.start], {net.start}
        for _ in range(int(rng.integers(1, net.n_nodes))):
            nxt = [v for v in np.flatnonzero(adj[r[-1]]) if v not in seen]
            if not nxt:
                break
            v = int(rng.choice(nxt))
            r.append(v)
            seen.add(v)
            if v == net.end:
                break
        if net.is_tour:
            if len(r) >= 3 and adj[r[-1], net.start]:
                out.append(r + [net.start])
        elif r[-1] == net.end:
            out.append(r)
    return out


NETWORKS = {
    "path": lambda: small_network(5, 25),
    "tour": lambda: tour_network(small_network(6, 20)),
    "complete": lambda: scored_tour(3, 40),
    "oplib": lambda: load_oplib(oplib_path("eil51-gen2")),
}


@pytest.mark.parametrize("name", NETWORKS)
def test_compiled_scan_gives_the_numpy_moves(name):
    net = NETWORKS[name]()
    rng = np.random.default_rng(11)
    g = LS._graph(net)
    routes = _random_routes(net, rng, 25)
    for r, cfg in ((r, c) for r in routes for c in CONFIGS):
        # the route's own slack, and the route taken as over budget and as well within it
        for slack in (net.budget - g.time(r), -1.0 - 0.1 * g.time(r), 0.5 * g.time(r)):
            fast = LS._compiled_moves(g, r, slack, cfg)
            ref = [
                LS._reroute(g, r, slack, cfg),
                LS._two_opt(g, r, slack) if cfg.two_opt else None,
                LS._relocate(g, r, slack) if cfg.relocate else None,
            ]
            for f, m in zip(fast, ref, strict=True):
                assert (f is None) == (m is None), (name, r, cfg, f, m)
                if m is not None:
                    assert (f.route, f.gain_w, f.gain_t) == (m.route, m.gain_w, m.gain_t)


@pytest.mark.parametrize("name", NETWORKS)
def test_compiled_scan_bars_the_same_nodes_as_numpy(name):
    """With nodes barred (a scatter kick's refill) both scans give the same re-route,
    and it passes through none of them."""
    net = NETWORKS[name]()
    rng = np.random.default_rng(23)
    g = LS._graph(net)
    cfg = LS.LocalSearchConfig()
    for r in _random_routes(net, rng, 25):
        blocked = rng.random(net.n_nodes) < 0.3
        blocked[r] = False
        slack = net.budget - g.time(r)
        fast = LS._compiled_moves(g, r, slack, cfg, blocked)[0]
        ref = LS._reroute(g, r, slack, cfg, blocked)
        assert (fast is None) == (ref is None)
        if ref is not None:
            assert (fast.route, fast.gain_w, fast.gain_t) == (ref.route, ref.gain_w, ref.gain_t)
            assert not blocked[fast.route].any()


@pytest.mark.parametrize("name", NETWORKS)
def test_improve_is_the_same_with_and_without_the_kernel(name, monkeypatch):
    net = NETWORKS[name]()
    rng = np.random.default_rng(5)
    routes = _random_routes(net, rng, 6)
    fast = [LS.improve(net, r) for r in routes]
    monkeypatch.setattr(_kernels, "ENABLED", False)
    ref = [LS.improve(net, r) for r in routes]
    assert fast == ref
    assert any(res.moves > 0 for res in ref)
