import math

import numpy as np
import pytest

from armpa_opt.core.errors import ConfigError
from armpa_opt.mission import CostWeights, check_route, mission_cost, route_metrics

from .conftest import toy_network


def test_metrics_by_hand():
    net = toy_network(budget=40.0)
    route = [0, 2, 3, 4]
    m = route_metrics(net, route)
    # times: 0-2 = 10, 2-3 = 10 + 1 (task), 3-4 = hypot(10, 10)
    t = 10 + 11 + math.hypot(10, 10)
    w = 1 + 9 / 0.10 + 1
    assert m["route_time"] == pytest.approx(t)
    assert m["weight"] == pytest.approx(w)
    assert m["tasks"] == 1 and m["nodes"] == 4
    assert m["remaining"] == pytest.approx(40 - t)
    assert m["penalty"] == 0.0 and m["feasible"]
    phi = CostWeights()
    # (5-5) with the normalised time term
    assert m["cost"] == pytest.approx(phi.phi1 * abs(t - 40) / 40 + phi.phi2 / w)


def test_penalty_over_budget():
    net = toy_network(budget=20.0)
    m = route_metrics(net, [0, 2, 3, 4])
    lam = 1 - 20 / m["route_time"]
    assert m["penalty"] == pytest.approx(lam)
    base = abs(m["route_time"] - 20) / 20 + 10 / m["weight"]
    assert m["cost"] == pytest.approx(base * (1 + 10 * lam))
    assert not m["feasible"]
    assert check_route(net, [0, 2, 3, 4]) == ["over budget"]


def test_validity_rules():
    net = toy_network()
    assert check_route(net, [0, 1, 4]) == []
    assert any("starts" in p for p in check_route(net, [1, 4]))
    assert any("ends" in p for p in check_route(net, [0, 1]))
    assert any("non-existent" in p for p in check_route(net, [0, 3, 4]))
    assert any("node twice" in p for p in check_route(net, [0, 1, 0, 4]))
    assert any("edge twice" in p for p in check_route(net, [0, 1, 0, 1, 4]))


def test_phi_scaling_and_errors():
    c1 = mission_cost(np.array([50.0]), np.array([10.0]), 100.0, CostWeights(phi3=2.0))
    assert c1[0] == pytest.approx(0.5 + 10 / 20)
    assert math.isinf(mission_cost(10.0, 0.0, 100.0)[()])
    with pytest.raises(ConfigError, match="phi2"):
        CostWeights(phi2=-1)
