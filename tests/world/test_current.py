import numpy as np
import pytest

from armpa_opt.core.errors import ConfigError, InputError
from armpa_opt.world import NoCurrent, ShearCurrent, UniformCurrent, VortexCurrent, lamb_oseen


def single_vortex(x0=1000.0, y0=2000.0, gamma_c=3000.0, ell=400.0, w_scale=0.0):
    return VortexCurrent(
        depths=[0.0], centres=[[[[x0, y0]]]], circulation=[[[gamma_c]]], radius=[[[ell]]],
        update_period=600.0, gamma=w_scale,
    )


def closed_form(x, y, x0, y0, g, ell):
    r2 = (x - x0) ** 2 + (y - y0) ** 2
    fac = g * (1 - np.exp(-r2 / ell**2)) / (2 * np.pi * r2)
    return -(y - y0) * fac, (x - x0) * fac


def test_lamb_oseen_matches_closed_form():
    f = single_vortex()
    rng = np.random.default_rng(0)
    pts = np.column_stack([rng.uniform(-2000, 4000, 200), rng.uniform(0, 4000, 200),
                           rng.uniform(0, 100, 200)])
    vel = f.velocity(pts, 0.0)
    u, v = closed_form(pts[:, 0], pts[:, 1], 1000.0, 2000.0, 3000.0, 400.0)
    assert np.allclose(vel[:, 0], u, rtol=1e-12, atol=1e-15)
    assert np.allclose(vel[:, 1], v, rtol=1e-12, atol=1e-15)
    assert np.all(vel[:, 2] == 0.0)


def test_lamb_oseen_core_is_finite_and_peak_speed_known():
    f = single_vortex()
    assert np.allclose(f.velocity([1000.0, 2000.0, 0.0]), 0.0)
    # near the centre: solid-body rotation with angular speed Γ/(2πℓ²)
    eps = 1e-3
    v = f.velocity([1000.0 + eps, 2000.0, 0.0])[1]
    assert v == pytest.approx(3000.0 / (2 * np.pi * 400.0**2) * eps, rel=1e-6)
    # the tangential speed peaks at r ≈ 1.12091 ℓ with 0.638 Γ/(2πℓ)
    r = np.linspace(1.0, 1.3, 3001) * 400.0
    pts = np.column_stack([1000.0 + r, np.full_like(r, 2000.0), np.zeros_like(r)])
    speed = f.velocity(pts)[:, 1]
    assert r[np.argmax(speed)] / 400.0 == pytest.approx(1.12091, abs=1e-3)
    assert speed.max() == pytest.approx(0.638161 * 3000.0 / (2 * np.pi * 400.0), rel=1e-4)


def test_divergence_free():
    f = VortexCurrent.random(n_vortices=7, n_layers=1, horizon=0.0, seed=4)
    rng = np.random.default_rng(1)
    pts = np.column_stack([rng.uniform(0, 10_000, 300), rng.uniform(0, 10_000, 300),
                           np.zeros(300)])
    h = 0.05
    ex, ey = np.array([h, 0.0, 0.0]), np.array([0.0, h, 0.0])
    dudx = (f.velocity(pts + ex)[:, 0] - f.velocity(pts - ex)[:, 0]) / (2 * h)
    dvdy = (f.velocity(pts + ey)[:, 1] - f.velocity(pts - ey)[:, 1]) / (2 * h)
    # typical velocity gradient: peak speed over a core radius, ~1e-3 1/s
    scale = np.abs(dudx).max()
    assert scale > 1e-6
    assert np.abs(dudx + dvdy).max() < 1e-7 * max(scale, 1.0)


def test_uniform_and_shear_exact():
    pts = np.random.default_rng(2).uniform(0, 5000, (4, 5, 3))
    assert np.array_equal(NoCurrent().velocity(pts, 3.0), np.zeros((4, 5, 3)))
    vel = UniformCurrent(0.3, -0.2, 0.01).velocity(pts, np.arange(5.0))
    assert np.array_equal(vel[..., 0], np.full((4, 5), 0.3))
    assert np.array_equal(vel[..., 2], np.full((4, 5), 0.01))
    sh = ShearCurrent(0.002).velocity(pts, 0.0)
    assert np.allclose(sh[..., 0], 0.002 * pts[..., 1], rtol=0, atol=1e-15)
    assert np.array_equal(sh[..., 1:], np.zeros((4, 5, 2)))
    assert ShearCurrent(0.001, y0=1000).velocity([0.0, 1000.0, 0.0])[0] == 0.0


def test_depth_interpolation_is_linear_between_layers():
    f = VortexCurrent.random(n_layers=3, depth_max=100.0, layer_noise=1.0, seed=3)
    assert np.allclose(f.depths, [0.0, 50.0, 100.0])
    xy = np.array([[3000.0, 4000.0], [7000.0, 2000.0]])
    at = {z: f.velocity(np.column_stack([xy, np.full(2, z)]), 100.0) for z in (0, 20, 50, 120)}
    assert np.allclose(at[20], 0.6 * at[0] + 0.4 * at[50])
    assert np.allclose(at[120], f.velocity(np.column_stack([xy, np.full(2, 100.0)]), 100.0))
    assert not np.allclose(at[0], at[50])  # layers differ


def test_time_steps_piecewise_constant_and_seeded():
    f = VortexCurrent.random(update_period=300.0, horizon=1200.0, noise=0.5, seed=11)
    assert f.n_snapshots == 5 and f.horizon == 1200.0
    p = np.array([[2500.0, 2500.0, 10.0], [8000.0, 6000.0, 80.0]])
    assert np.array_equal(f.velocity(p, 0.0), f.velocity(p, 299.9))
    assert not np.allclose(f.velocity(p, 0.0), f.velocity(p, 300.0))
    assert np.array_equal(f.velocity(p, 1200.0), f.velocity(p, 1e6))  # last snapshot holds
    assert np.array_equal(f.velocity(p, -5.0), f.velocity(p, 0.0))
    assert f.snapshot_index(650.0) == 2
    assert np.array_equal(f.snapshot_index([0.0, 310.0, 5000.0]), [0, 1, 4])
    # mixed times per point equal per-time evaluation
    mixed = f.velocity(p, np.array([0.0, 900.0]))
    assert np.allclose(mixed[0], f.velocity(p[0], 0.0))
    assert np.allclose(mixed[1], f.velocity(p[1], 900.0))
    g = VortexCurrent.random(update_period=300.0, horizon=1200.0, noise=0.5, seed=11)
    h = VortexCurrent.random(update_period=300.0, horizon=1200.0, noise=0.5, seed=12)
    assert np.array_equal(f.centres, g.centres) and np.array_equal(f.circulation, g.circulation)
    assert not np.allclose(f.velocity(p, 600.0), h.velocity(p, 600.0))


def test_strength_scaled_to_speed_max():
    f = VortexCurrent.random(speed_max=0.8, seed=5)
    fine = f.speed_max_estimate(depths=tuple(f.depths), times=tuple(f.snapshot_times), n=120)
    assert 0.7 <= fine <= 0.85


def test_layers_expose_parameters_for_symbolic_rewrite():
    f = VortexCurrent.random(n_vortices=5, n_layers=2, seed=9)
    k = f.snapshot_index(1300.0)
    lay = f.layers(k)
    assert lay.centres.shape == (2, 5, 2) and lay.circulation.shape == (2, 5)
    x, y = np.array([1234.0, 5678.0]), np.array([4321.0, 8765.0])
    u, v, w = lamb_oseen(x, y, lay.centres[0], lay.circulation[0], lay.radius[0], lay.gamma)
    vel = f.velocity(np.column_stack([x, y, np.zeros(2)]), 1300.0)
    assert np.allclose(vel, np.column_stack([u, v, w]))
    with pytest.raises(ConfigError, match="k"):
        f.layers(f.n_snapshots)


def test_vertical_component_small():
    f = VortexCurrent.random(gamma=0.02, seed=1)
    pts = np.random.default_rng(0).uniform(0, 10_000, (500, 3))
    pts[:, 2] = 0.0
    vel = f.velocity(pts)
    assert np.abs(vel[:, 2]).max() < 0.05 * np.hypot(vel[:, 0], vel[:, 1]).max() + 1e-12
    assert np.abs(vel[:, 2]).max() > 0


def test_broadcasting_shapes():
    f = VortexCurrent.random(seed=0)
    pts = np.zeros((4, 6, 3))
    assert f.velocity(pts, 0.0).shape == (4, 6, 3)
    assert f.velocity(pts, np.linspace(0, 3000, 6)).shape == (4, 6, 3)
    assert f.velocity([1.0, 2.0, 3.0], 5.0).shape == (3,)
    assert f.velocity(np.zeros((0, 3)), 0.0).shape == (0, 3)


@pytest.mark.parametrize("field", [NoCurrent(), UniformCurrent(0.1), ShearCurrent(0.001),
                                   VortexCurrent.random(seed=0)])
def test_bad_inputs(field):
    with pytest.raises(InputError, match="points"):
        field.velocity([np.nan, 0.0, 0.0], 0.0)
    with pytest.raises(InputError, match="points"):
        field.velocity([0.0, 0.0], 0.0)
    with pytest.raises(InputError, match="t"):
        field.velocity([0.0, 0.0, 0.0], np.nan)
    with pytest.raises(InputError, match="t"):
        field.velocity(np.zeros((3, 3)), np.zeros(4))


def test_bad_parameters():
    with pytest.raises(ConfigError, match="n_vortices"):
        VortexCurrent.random(n_vortices=0)
    with pytest.raises(ConfigError, match="update_period"):
        VortexCurrent.random(update_period=0.0)
    with pytest.raises(ConfigError, match="radius"):
        single_vortex(ell=-1.0)
    with pytest.raises(ConfigError, match="u"):
        UniformCurrent(float("nan"))
