"""Homotopy signatures: which side of each feature a path passes."""

import numpy as np

from armpa_opt.motion.homotopy import features, sides_differ, signature, winding
from armpa_opt.motion.problem import make_leg_problem
from armpa_opt.world import GridMap, Obstacle, ObstacleSet


def _arc(a, b, bulge, m=80):
    u = np.linspace(0.0, 1.0, m)
    d = np.asarray(b, float) - np.asarray(a, float)
    n = np.array([-d[1], d[0]]) / np.linalg.norm(d)
    return np.asarray(a, float) + u[:, None] * d + (bulge * np.sin(np.pi * u))[:, None] * n


def test_winding_of_a_square():
    sq = np.array([[0, 0], [2, 0], [2, 2], [0, 2]], float)
    assert winding(sq, np.array([1.0, 1.0])) == 1
    assert winding(sq[::-1], np.array([1.0, 1.0])) == -1
    assert winding(sq, np.array([3.0, 1.0])) == 0


def test_sides_of_an_obstacle_and_an_island_differ_and_agree():
    values = np.ones((200, 300))
    values[90:110, 195:205] = 0.0  # an island at about (2000, 1000)
    grid = GridMap(values, resolution=10.0, origin=(0.0, 0.0))
    obs = ObstacleSet([Obstacle.static([1000.0, 1000.0, 30.0], 50.0)])
    p = make_leg_problem([200, 1000, 30], [2800, 1000, 30], grid=grid, obstacles=obs)
    f = features(p)
    assert len(f) == 2  # the obstacle, the island (the map edge is no feature)
    left, right = _arc(p.start[:2], p.goal[:2], 300), _arc(p.start[:2], p.goal[:2], -300)
    left2 = _arc(p.start[:2], p.goal[:2], 500)
    assert sides_differ(left, right, f) == [0, 1]
    assert sides_differ(left, left2, f) == []
    # a path weaving between them: left of the obstacle, right of the island
    u = np.linspace(0, 1, 200)
    weave = np.column_stack([200 + 2600 * u, 1000 + 300 * np.sin(2 * np.pi * u)])
    assert sides_differ(left, weave, f) == [1]
    # the chord signature names a class while no feature lies on the chord
    q = p.replace(obstacles=ObstacleSet([Obstacle.static([1000.0, 1200.0, 30.0], 50.0)]))
    assert signature(q, left) != signature(q, right)
