import math

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armpa_opt.core.errors import ConfigError, InputError
from armpa_opt.mission import NetworkConfig, OperationNetwork, Task, generate_network
from armpa_opt.mission.generate import segment_in_water
from armpa_opt.world import GridMap

from .conftest import toy_network


def island_map() -> GridMap:
    """2 x 2 km of water with a square island in the middle."""
    v = np.ones((200, 200))
    v[70:130, 70:130] = 0.0
    return GridMap(v)


def test_generated_network_follows_the_book_setup(water):
    net = generate_network(water, n_nodes=40, seed=3)
    assert net.n_nodes == 40
    assert net.n_tasks == 30
    g = net.graph
    assert nx.is_connected(g)
    assert net.n_edges < 40 * 39 / 2 / 4  # sparse, far from complete
    p = net.positions
    assert p[:, :2].min() >= 0 and p[:, :2].max() <= 10_000
    assert p[:, 2].min() >= 0 and p[:, 2].max() <= 100
    for t in net.tasks:
        if t is not None:
            assert 1 <= t.priority <= 10 and 0 <= t.risk <= 100 and 20 <= t.duration <= 200
    # S and D are the farthest-apart pair
    d = np.linalg.norm(p[:, None, :2] - p[None, :, :2], axis=-1)
    assert d[net.start, net.end] == pytest.approx(d.max())


def test_edge_attributes_match_5_3(water):
    net = generate_network(water, n_nodes=30, seed=5)
    p = net.positions
    for i, ((u, v), task) in enumerate(zip(net.edges, net.tasks, strict=True)):
        d = float(np.linalg.norm(p[u] - p[v]))  # 3-D Euclidean
        assert net.lengths[i] == pytest.approx(d)
        delta = 0.0 if task is None else task.duration
        assert net.times[i] == pytest.approx(d / net.speed + delta)
        w = 1.0 if task is None else task.priority / max(task.risk / 100, 0.01)
        assert net.weights[i] == pytest.approx(w)
        assert net.time_matrix[u, v] == net.time_matrix[v, u] == net.times[i]
    assert not net.adjacency[np.eye(30, dtype=bool)].any()


def test_generation_is_seeded(water):
    a = generate_network(water, n_nodes=30, seed=11)
    b = generate_network(water, n_nodes=30, seed=11)
    c = generate_network(water, n_nodes=30, seed=12)
    assert np.array_equal(a.positions, b.positions) and np.array_equal(a.edges, b.edges)
    assert a.tasks == b.tasks
    assert not np.array_equal(a.positions, c.positions)


def test_land_edges_dropped_unless_kept():
    m = island_map()
    net = generate_network(m, n_nodes=40, seed=1, n_tasks=10, neighbours_mean=6)
    p = net.positions
    assert m.is_water(p[:, :2]).all()
    assert segment_in_water(m, p[net.edges[:, 0]], p[net.edges[:, 1]], 5.0).all()
    assert nx.is_connected(net.graph)
    kept = generate_network(
        m, n_nodes=40, seed=1, n_tasks=10, neighbours_mean=6, keep_land_edges=True
    )
    pk = kept.positions
    assert not segment_in_water(m, pk[kept.edges[:, 0]], pk[kept.edges[:, 1]], 5.0).all()


def test_default_map_is_the_whitsunday_map():
    net = generate_network(n_nodes=30, seed=0)
    from armpa_opt.mission.generate import default_mission_map

    m = default_mission_map()
    assert m.is_water(net.positions[:, :2]).all()
    p = net.positions
    assert segment_in_water(m, p[net.edges[:, 0]], p[net.edges[:, 1]], 5.0).all()
    assert net.budget == 3.42e4 and net.speed == 2.5


def test_generator_config_errors(water):
    with pytest.raises(ConfigError, match="n_nodes"):
        generate_network(water, n_nodes=1)
    with pytest.raises(ConfigError, match="risk"):
        NetworkConfig(risk=(0, 150))
    with pytest.raises(InputError, match="water"):
        generate_network(GridMap(np.zeros((10, 10))), n_nodes=5, seed=0, max_tries=10)


def test_restrict_keeps_ids_and_drops_edges(water):
    net = generate_network(water, n_nodes=30, seed=2)
    route = nx.shortest_path(net.graph, net.start, net.end)
    j = route[1]
    removed = [(route[0], route[1])]
    sub = net.restrict(start=j, budget=1000.0, removed_edges=removed, removed_nodes=[route[0]])
    assert sub.n_nodes == net.n_nodes and sub.start == j and sub.end == net.end
    assert sub.budget == 1000.0
    assert not sub.adjacency[route[0]].any()
    assert sub.n_edges < net.n_edges
    assert np.array_equal(sub.positions, net.positions)
    assert net.start == route[0]  # the original is untouched


def test_restrict_errors():
    net = toy_network()
    with pytest.raises(InputError, match="not an edge"):
        net.restrict(removed_edges=[(1, 2)])
    with pytest.raises(InputError, match="start or the end"):
        net.restrict(removed_nodes=[4])
    with pytest.raises(InputError, match="not connected"):
        net.restrict(start=1, removed_edges=[(0, 1), (1, 4)])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"start": 7}, "not in the network"),
        ({"end": -1}, "not in the network"),
        ({"budget": math.nan}, "budget"),
        ({"budget": -5.0}, "budget"),
        ({"speed": 0.0}, "speed"),
    ],
)
def test_network_validation(kwargs, match):
    base = {"start": 0, "end": 2, "budget": 10.0}
    base.update(kwargs)
    with pytest.raises(InputError, match=match):
        OperationNetwork([[0, 0, 0], [1, 0, 0], [2, 0, 0]], [(0, 1), (1, 2)], **base)


def test_bad_coordinates_and_tasks():
    with pytest.raises(InputError, match="NaN"):
        OperationNetwork([[0, 0, 0], [math.nan, 0, 0]], [(0, 1)], start=0, end=1)
    with pytest.raises(InputError, match="negative depth"):
        OperationNetwork([[0, 0, 0], [1, 0, -3]], [(0, 1)], start=0, end=1)
    with pytest.raises(InputError, match="duration"):
        Task(5.0, 10.0, -1.0)
    with pytest.raises(InputError, match="duration"):
        Task(5.0, 10.0, math.nan)
    with pytest.raises(InputError, match="risk"):
        Task(5.0, 120.0, 10.0)
    with pytest.raises(InputError, match="not connected"):
        OperationNetwork(
            [[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0]], [(0, 1), (2, 3)], start=0, end=3
        )
    with pytest.raises(InputError, match="duplicate"):
        OperationNetwork([[0, 0, 0], [1, 0, 0]], [(0, 1), (1, 0)], start=0, end=1)


def test_depot_tour_network_and_explicit_times_round_trip(tmp_path):
    from armpa_opt.mission import load_network, save_network
    from armpa_opt.mission.evaluate import check_structure, route_metrics

    pos = [[0, 0, 0], [3, 0, 0], [3, 4, 0], [0, 4, 0]]
    edges = [(0, 1), (1, 2), (2, 3), (0, 3), (0, 2)]
    net = OperationNetwork(pos, edges, start=0, end=0, budget=20.0, speed=1.0,
                           scores=[5, 1, 2, 3], neutral_weight=0.0,
                           edge_times=[7, 1, 1, 1, 2])
    assert net.is_tour and net.shortest_time() == 0.0
    assert net.time_matrix[0, 1] == 7 and net.lengths[0] == 3  # times are explicit
    assert check_structure(net, [0]) == [] and check_structure(net, [0, 1, 2, 0]) == []
    assert check_structure(net, [0, 1, 0])  # one edge twice is not a tour
    assert check_structure(net, [0, 1, 2, 1, 0])
    assert route_metrics(net, [0, 2, 3, 0])["weight"] == 5 + 2 + 3  # depot once
    assert route_metrics(net, [0])["weight"] == 5
    save_network(net, tmp_path / "t.json")
    back = load_network(tmp_path / "t.json")
    assert back.is_tour and np.array_equal(back.times, net.times)
    with pytest.raises(InputError, match="edge_times"):
        net.replace(edge_times=[1, 2])
    with pytest.raises(InputError, match="edge_times"):
        net.replace(edge_times=[1, 2, 3, 4, -1])
    # leaving the depot turns the tour into a path back to it; the depot's score is spent
    sub = net.restrict(start=1, budget=13.0, removed_edges=[(0, 1)])
    assert not sub.is_tour and sub.end == 0 and sub.scores[0] == 0


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10**6), k=st.integers(2, 700), m=st.integers(1, 12))
def test_nearest_neighbours_are_a_kd_trees(seed, k, m):
    """The generator's brute-force neighbours: the same indices, in the same order, as
    scipy's k-d tree (which the planner no longer imports)."""
    from scipy.spatial import cKDTree

    from armpa_opt.mission.generate import _nearest

    xy = np.random.default_rng(seed).uniform(0, 1e4, (k, 2))
    m = min(m, k)
    _, idx = cKDTree(xy).query(xy, k=m)
    assert np.array_equal(np.asarray(idx).reshape(k, m), _nearest(xy, m))
