import json

import numpy as np
import pytest

from armpa_opt.core.errors import InputError
from armpa_opt.mission import (
    generate_network,
    load_network,
    load_orienteering,
    network_to_dict,
    parse_orienteering,
    save_network,
)

from .conftest import DATA


def test_json_round_trip(tmp_path, water):
    net = generate_network(water, n_nodes=25, seed=4)
    path = tmp_path / "net.json"
    save_network(net, path)
    data = json.loads(path.read_text())
    assert {"nodes", "edges", "start", "end", "budget", "speed"} <= set(data)
    assert sum("task" in e for e in data["edges"]) == net.n_tasks
    back = load_network(path)
    assert np.array_equal(back.positions, net.positions)
    assert np.array_equal(back.edges, net.edges)
    assert back.tasks == net.tasks
    assert np.allclose(back.times, net.times) and np.allclose(back.weights, net.weights)
    assert (back.start, back.end, back.budget) == (net.start, net.end, net.budget)
    assert load_network(path, budget=123.0).budget == 123.0


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("{not json", "not valid JSON"),
        ("[1, 2]", "JSON object"),
        ('{"nodes": [[0,0,0],[1,0,0]], "edges": [], "start": 0}', "missing field 'end'"),
        (
            '{"nodes": [[0,0,0],[1,0,0]], "edges": [{"u": 0}], "start": 0, "end": 1}',
            "edges\\[0\\]",
        ),
        (
            '{"nodes": [[0,0,0],[1,0,0]], "edges": [{"u": 0, "v": 1, "task": {"priority": 1, '
            '"risk": 5, "duration": -3}}], "start": 0, "end": 1}',
            "duration",
        ),
        (
            '{"nodes": [[0,0,0],[1,0,0]], "edges": [{"u": 0, "v": 1}], "start": 0, "end": 5}',
            "not in the network",
        ),
        ('{"nodes": [[0,0,0],[1,"a",0]], "edges": [], "start": 0, "end": 1}', "nodes"),
    ],
)
def test_malformed_json(tmp_path, text, match):
    path = tmp_path / "bad.json"
    path.write_text(text)
    with pytest.raises(InputError, match=match):
        load_network(path)


def test_orienteering_import_tsiligirides():
    net = load_orienteering(DATA / "tsiligirides_2.txt")
    assert net.n_nodes == 21 and net.n_edges == 21 * 20 // 2
    assert net.start == 0 and net.end == 20
    assert net.budget == 45.0 and net.speed == 1.0
    assert net.scores[0] == 0 and net.scores.sum() == pytest.approx(450.0)
    assert np.all(net.weights == 0)
    p = net.positions
    assert net.time_matrix[0, 1] == pytest.approx(np.hypot(*(p[0, :2] - p[1, :2])))
    assert load_orienteering(DATA / "tsiligirides_2.txt", budget=15).budget == 15


def test_orienteering_endpoints():
    text = "10 1\n0 0 0\n5 0 0\n1 1 10\n2 2 20\n"
    chao = parse_orienteering(text, endpoints="first-second")
    assert (chao.start, chao.end) == (0, 1)
    tsil = parse_orienteering(text)
    assert (tsil.start, tsil.end) == (0, 3)
    d = network_to_dict(chao)
    assert d["scores"][3] == 20


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("", "empty"),
        ("abc 1\n0 0 0\n1 1 0\n", "line 1"),
        ("10 1\n0 0 0\n1 1\n", "line 3"),
        ("10 1\n0 0 0\n1 x 3\n", "non-numeric"),
        ("10 1\n0 0 0\n1 nan 3\n", "NaN"),
        ("10 1\n0 0 0\n1 1 -3\n", "negative score"),
        ("10 1\n0 0 0\n", "at least two"),
    ],
)
def test_malformed_orienteering(text, match):
    with pytest.raises(InputError, match=match):
        parse_orienteering(text)
