"""The compiled world kernels equal the numpy reference code."""

import numpy as np
import pytest

from armpa_opt.world import _kernels
from armpa_opt.world.current import VortexCurrent
from armpa_opt.world.obstacles import Obstacle, ObstacleSet

pytestmark = pytest.mark.skipif(not _kernels.AVAILABLE, reason="numba not installed")


def _points(rng, n=4000):
    pts = np.column_stack([
        rng.uniform(-2000, 12_000, n), rng.uniform(-2000, 12_000, n), rng.uniform(-20, 130, n)
    ])
    pts[:50, 2] = 50.0  # exactly on a layer
    pts[50:100, 2] = 0.0
    return pts


@pytest.mark.parametrize("n_layers,gamma", [(3, 0.02), (1, 0.02), (4, 0.0)])
def test_vortex_kernel_matches_numpy(n_layers, gamma):
    field = VortexCurrent.random(n_layers=n_layers, gamma=gamma, horizon=3000.0, seed=3)
    rng = np.random.default_rng(0)
    pts = _points(rng)
    pts[100:106, :2] = field.centres[0, 0]  # on a vortex centre (r = 0)
    t = rng.uniform(-500.0, 5000.0, len(pts))  # before 0, inside and past the horizon
    assert _kernels.enabled()
    fast = field.velocity(pts, t)
    ref = field._velocity_numpy(pts, t)
    scale = np.abs(ref).max()
    np.testing.assert_allclose(fast, ref, rtol=1e-12, atol=1e-14 * scale)
    # one time for all points, and a grid-shaped input
    np.testing.assert_allclose(field.velocity(pts.reshape(40, 100, 3), 900.0),
                               field._velocity_numpy(pts.reshape(40, 100, 3),
                                                     np.full((40, 100), 900.0)),
                               rtol=1e-12, atol=1e-14 * scale)


def test_switch_off_gives_numpy(monkeypatch):
    field = VortexCurrent.random(seed=1)
    pts = _points(np.random.default_rng(1), 300)
    monkeypatch.setattr(_kernels, "ENABLED", False)
    assert not _kernels.enabled()
    np.testing.assert_array_equal(field.velocity(pts, 100.0),
                                  field._velocity_numpy(pts, np.full(len(pts), 100.0)))


def test_obstacle_kernel_matches_numpy():
    track_t = np.linspace(100.0, 900.0, 9)
    track = np.column_stack([np.linspace(0, 800, 9), np.sin(track_t / 200) * 300,
                             np.linspace(10, 60, 9)])
    obs = ObstacleSet([
        Obstacle.static((500.0, 500.0, 20.0), 80.0, growth=0.01, t0=50.0),
        Obstacle("buoyant", track_t, track, 60.0, growth=0.02, t0=100.0),
        Obstacle("buoyant", np.array([0.0, 1.0]), np.array([[0, 0, 0], [1, 1, 0]]), 30.0),
    ])
    rng = np.random.default_rng(2)
    pts = np.column_stack([rng.uniform(-500, 1500, 3000), rng.uniform(-500, 1500, 3000),
                           rng.uniform(0, 100, 3000)])
    t = rng.uniform(-200.0, 1500.0, 3000)
    t[:9] = track_t  # exactly on the samples
    fast = obs.clearance(pts, t)
    ref = obs.distances(pts, t).min(axis=0)
    np.testing.assert_allclose(fast, ref, rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize("n_layers", [3, 1])
def test_compiled_drift_equals_the_numpy_integration(monkeypatch, n_layers):
    # objects carried by the vortex field across several snapshots, some pushed past the
    # depth range: the compiled Heun steps give the numpy integration's numbers exactly
    from armpa_opt.world import obstacles

    field = VortexCurrent.random(n_layers=n_layers, horizon=6000.0, seed=11)
    rng = np.random.default_rng(4)
    starts = np.column_stack([rng.uniform(0, 10_000, 6), rng.uniform(0, 10_000, 6),
                              rng.uniform(0, 100, 6)])
    own = rng.normal(0.0, 0.3, (6, 3))
    own[0, 2] = 0.5  # climbs into the clip
    args = (starts, field, 250.0, 4000.0, own)
    assert obstacles._compiled_drift(field)
    t_fast, fast = obstacles.drift_trajectory(*args, depth_range=(5.0, 95.0))
    monkeypatch.setattr(obstacles, "_compiled_drift", lambda current: False)
    t_ref, ref = obstacles.drift_trajectory(*args, depth_range=(5.0, 95.0))
    assert np.array_equal(t_fast, t_ref)
    assert np.array_equal(fast, ref)
    assert fast[0, -1, 2] == 95.0 and fast.shape == (6, 401, 3)
