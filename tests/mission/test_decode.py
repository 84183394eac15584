import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from armpa_opt.core.errors import InputError
from armpa_opt.mission import (
    MissionProblem,
    OperationNetwork,
    check_structure,
    decode,
    decode_batch,
    encode,
    generate_network,
    route_metrics,
    routes_from_batch,
)
from armpa_opt.mission.evaluate import batch_metrics
from armpa_opt.world import GridMap

from .conftest import small_network

NETS = [generate_network(GridMap.all_water(), n_nodes=k, seed=s) for k, s in ((15, 1), (40, 2))]


def test_highest_key_first():
    # path 0-1-2-3 with a branch 1-4 (dead end): keys prefer the branch
    net = OperationNetwork(
        [[i, 0, 0] for i in range(5)], [(0, 1), (1, 2), (2, 3), (1, 4)], start=0, end=3, speed=1.0
    )
    keys = np.array([0.0, 50.0, 10.0, 0.0, 90.0])
    # the walk enters 4, finds a dead end, backtracks to 1 and continues
    assert decode(net, keys) == [0, 1, 2, 3]
    r, n = decode_batch(net, keys[None])
    assert routes_from_batch(r, n) == [(0, 1, 2, 3)]


def test_priority_order_at_a_junction():
    net = OperationNetwork(
        [[0, 0, 0], [1, 1, 0], [1, -1, 0], [2, 0, 0]],
        [(0, 1), (0, 2), (1, 3), (2, 3)],
        start=0,
        end=3,
    )
    assert decode(net, [0, 5, 7, 0]) == [0, 2, 3]
    assert decode(net, [0, 8, 7, 0]) == [0, 1, 3]


@settings(max_examples=150, deadline=None)
@given(data=st.data())
def test_any_keys_decode_to_a_valid_route(data):
    net = data.draw(st.sampled_from(NETS))
    keys = data.draw(
        arrays(np.float64, (3, net.n_nodes), elements=st.floats(-100, 100, allow_nan=False))
    )
    routes, lengths = decode_batch(net, keys)
    m = batch_metrics(net, routes, lengths)
    for i, route in enumerate(routes_from_batch(routes, lengths)):
        assert check_structure(net, route) == []
        assert list(route) == decode(net, keys[i])
        direct = route_metrics(net, route)
        t = sum(net.time_matrix[u, v] for u, v in zip(route[:-1], route[1:], strict=True))
        w = sum(net.weight_matrix[u, v] for u, v in zip(route[:-1], route[1:], strict=True))
        assert direct["route_time"] == pytest.approx(t)
        assert direct["weight"] == pytest.approx(w)
        for key in ("weight", "route_time", "cost", "penalty", "tasks", "nodes"):
            assert m[key][i] == pytest.approx(direct[key])


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_encode_round_trip(seed):
    net = NETS[1]
    rng = np.random.default_rng(seed)
    route = decode(net, rng.uniform(-100, 100, net.n_nodes))
    assert decode(net, encode(net, route, rng)) == route
    assert decode(net, encode(net, route)) == route


def test_initial_keys_are_feasible_where_possible():
    net = small_network(3, 20, frac=0.15)
    problem = MissionProblem(net)
    X = problem.initial_keys(30, np.random.default_rng(0))
    m, _, _ = problem.evaluate(X)
    assert X.shape == (30, 20)
    assert np.all(m["route_time"] <= net.budget)
    assert np.all((X >= -100) & (X <= 100))


def test_bad_keys():
    with pytest.raises(InputError, match="one key per node"):
        decode(NETS[0], np.zeros(3))
    with pytest.raises(InputError, match="NaN"):
        decode_batch(NETS[0], np.full((2, 15), np.nan))
