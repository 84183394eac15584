import numpy as np
import pytest

from armpa_opt.core.errors import ConfigError, InputError
from armpa_opt.world import (
    Z98,
    GridMap,
    Obstacle,
    ObstacleSet,
    Sonar,
    UniformCurrent,
    drift_trajectory,
    generate_leg_obstacles,
)


def test_static_boundary_grows_linearly():
    o = Obstacle.static([100.0, 200.0, 30.0], radius=50.0, growth=0.02, t0=100.0)
    assert o.kind == "static"
    assert o.radius_at(100.0) == 50.0
    assert o.radius_at(600.0) == pytest.approx(60.0)
    assert o.radius_at(0.0) == 50.0  # no shrinking before the reference time
    assert np.allclose(o.radius_at(np.array([100.0, 1100.0, 2100.0])), [50.0, 70.0, 90.0])
    c = o.centre_at(np.array([[0.0, 10.0], [20.0, 5000.0]]))
    assert c.shape == (2, 2, 3) and np.all(c == [100.0, 200.0, 30.0])


def test_buoyant_drifts_with_uniform_current():
    cur = UniformCurrent(0.4, -0.3, 0.0)
    start = np.array([1000.0, 2000.0, 20.0])
    times, track = drift_trajectory(start, cur, 0.0, 1800.0)
    o = Obstacle("buoyant", times, track, radius=30.0, growth=0.01)
    for t in (0.0, 5.0, 777.0, 1800.0, 2500.0):  # 2500 s: constant-velocity extrapolation
        assert np.allclose(o.centre_at(t), start + t * np.array([0.4, -0.3, 0.0]))
    assert np.allclose(o.velocity_at(100.0), [0.4, -0.3, 0.0])


def test_generated_buoyant_drift_is_current_plus_self_motion():
    cur = UniformCurrent(0.5, 0.1)
    obs = generate_leg_obstacles((0, 0, 10), (3000, 0, 10), cur, 0, 3, rng=1,
                                 self_speed_sigma=0.0)
    for o in obs:
        assert o.kind == "buoyant"
        assert np.allclose(o.centre_at(1000.0) - o.centre_at(0.0), [500.0, 100.0, 0.0])
    moving = generate_leg_obstacles((0, 0, 10), (3000, 0, 10), None, 0, 3, rng=1)
    speeds = [np.linalg.norm(o.velocity_at(0.0)) for o in moving]
    assert max(speeds) > 0  # self-propelled


def test_generated_obstacles_sit_between_leg_ends_and_are_seeded():
    a, b = np.array([1000.0, 1000.0, 20.0]), np.array([5000.0, 4000.0, 60.0])
    obs = generate_leg_obstacles(a, b, None, 20, 0, rng=3)
    assert len(obs) == 20 and len(obs.of_kind("static")) == 20
    d = b - a
    s = np.array([np.dot(o.centre_at(0.0) - a, d) / np.dot(d, d) for o in obs])
    assert np.all((s > -0.3) & (s < 1.3)) and 0.3 < s.mean() < 0.7
    r = np.array([o.radius for o in obs])
    assert np.all((r >= 40.0) & (r <= 120.0 + Z98 * 20.0))
    again = generate_leg_obstacles(a, b, None, 20, 0, rng=3)
    other = generate_leg_obstacles(a, b, None, 20, 0, rng=4)
    assert np.array_equal(obs.centres_at(0.0), again.centres_at(0.0))
    assert not np.allclose(obs.centres_at(0.0), other.centres_at(0.0))


def test_generated_centres_kept_in_water():
    v = np.ones((100, 100))
    v[:, 40:60] = 0.0  # a north-south strip of land across the leg's middle
    grid = GridMap(v)
    obs = generate_leg_obstacles((50, 500, 10), (950, 500, 10), None, 15, 0, rng=0, grid=grid)
    assert grid.is_water(obs.centres_at(0.0)[:, :2]).all()


def test_clearance_signed_distance_vectorised():
    obs = ObstacleSet([
        Obstacle.static([0.0, 0.0, 0.0], radius=10.0),
        Obstacle.static([100.0, 0.0, 0.0], radius=20.0, growth=1.0),
    ])
    pts = np.array([[[30.0, 0.0, 0.0], [0.0, 5.0, 0.0]], [[60.0, 0.0, 0.0], [100.0, 0.0, 30.0]]])
    clr = obs.clearance(pts, 0.0)
    assert clr.shape == (2, 2)
    assert np.allclose(clr, [[20.0, -5.0], [20.0, 10.0]])
    # per-point times: the second obstacle's boundary has grown by 10 m at t = 10
    clr_t = obs.clearance(pts, np.array([[0.0, 0.0], [10.0, 10.0]]))
    assert np.allclose(clr_t, [[20.0, -5.0], [10.0, 0.0]])
    assert obs.distances(pts, 0.0).shape == (2, 2, 2)
    assert np.all(np.isinf(ObstacleSet().clearance(pts, 0.0)))


def test_moving_obstacle_clearance_uses_time_of_arrival():
    cur = UniformCurrent(1.0, 0.0)
    times, track = drift_trajectory([0.0, 0.0, 0.0], cur, 0.0, 100.0)
    obs = ObstacleSet([Obstacle("buoyant", times, track, radius=5.0)])
    p = np.array([[50.0, 0.0, 0.0]] * 2)
    assert np.allclose(obs.clearance(p, np.array([0.0, 50.0])), [45.0, -5.0])


def test_sonar_respects_range_and_noise():
    truth = ObstacleSet([
        Obstacle.static([100.0, 0.0, 0.0], radius=10.0),  # surface 90 m away
        Obstacle.static([400.0, 0.0, 0.0], radius=10.0),  # surface 390 m away
        Obstacle.static([0.0, 305.0, 0.0], radius=10.0),  # surface 295 m away
    ])
    exact = Sonar(range_m=300.0, noise_std=0.0).sense(truth, [0.0, 0.0, 0.0], 0.0, rng=0)
    assert len(exact) == 2
    assert np.allclose(exact.centres_at(0.0), [[100.0, 0.0, 0.0], [0.0, 305.0, 0.0]])
    assert np.allclose(exact.radii_at(0.0), [10.0, 10.0])
    noisy = Sonar(300.0, 5.0).sense(truth, [0.0, 0.0, 0.0], 0.0, rng=1)
    assert len(noisy) == 2
    assert not np.allclose(noisy.centres_at(0.0), exact.centres_at(0.0))
    assert np.all(noisy.radii_at(0.0) > 10.0 - 3 * 5.0 + Z98 * 5.0)
    again = Sonar(300.0, 5.0).sense(truth, [0.0, 0.0, 0.0], 0.0, rng=1)
    assert np.array_equal(noisy.centres_at(0.0), again.centres_at(0.0))
    assert len(Sonar(50.0, 0.0).sense(truth, [0.0, 0.0, 0.0], 0.0)) == 0


def test_sonar_estimates_buoyant_motion():
    cur = UniformCurrent(0.5, 0.0)
    times, track = drift_trajectory([200.0, 0.0, 0.0], cur, 0.0, 600.0)
    truth = ObstacleSet([Obstacle("buoyant", times, track, radius=10.0, growth=0.01)])
    exact = Sonar(1000.0, 0.0, velocity_noise_std=0.0, drift_uncertainty=0.0)
    o = exact.sense(truth, [0, 0, 0], 100.0)[0]
    assert o.kind == "buoyant" and o.t0 == 100.0
    assert np.allclose(o.centre_at(300.0), truth[0].centre_at(300.0))
    # a noise-free sensor in a uniform current predicts the truth exactly
    assert o.radius_at(300.0) == pytest.approx(truth[0].radius_at(100.0) + 0.01 * 200.0)
    # with velocity noise and drift uncertainty the predicted boundary grows faster
    noisy = Sonar(1000.0, 0.0, velocity_noise_std=0.05, drift_uncertainty=0.02)
    est = noisy.sense(truth, [0, 0, 0], 100.0, rng=0)[0]
    extra = 2.054 * 0.05 + 0.02
    assert est.radius_at(300.0) == pytest.approx(
        truth[0].radius_at(100.0) + (0.01 + extra) * 200.0, rel=1e-3
    )
    # a static obstacle's estimate grows only at the true rate
    static = ObstacleSet([Obstacle.static([300.0, 0.0, 0.0], 10.0, growth=0.01)])
    s = noisy.sense(static, [0, 0, 0], 100.0, rng=0)[0]
    assert s.radius_at(300.0) == pytest.approx(static[0].radius_at(100.0) + 0.01 * 200.0)


def test_bad_inputs():
    obs = ObstacleSet([Obstacle.static([0.0, 0.0, 0.0], 10.0)])
    with pytest.raises(InputError, match="points"):
        obs.clearance([np.nan, 0.0, 0.0], 0.0)
    with pytest.raises(InputError, match="t"):
        obs.clearance([0.0, 0.0, 0.0], np.nan)
    with pytest.raises(InputError, match="centre"):
        Obstacle.static([0.0, np.nan, 0.0], 10.0)
    with pytest.raises(ConfigError, match="radius"):
        Obstacle.static([0.0, 0.0, 0.0], -1.0)
    with pytest.raises(ConfigError, match="kind"):
        Obstacle("floating", [0.0], [[0.0, 0.0, 0.0]], 1.0)
    with pytest.raises(ConfigError, match="range_m"):
        Sonar(range_m=0.0)
    with pytest.raises(InputError, match="position"):
        Sonar().sense(obs, [np.nan, 0.0, 0.0], 0.0)
    with pytest.raises(InputError, match="a"):
        generate_leg_obstacles([np.nan, 0, 0], [1, 1, 1], None)
