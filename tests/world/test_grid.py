import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armpa_opt.core.errors import ConfigError, InputError
from armpa_opt.world import WATER_MIN, GridMap


def block_map():
    """50 x 40 cells of 10 m, a 10 x 10 land block at columns 20-29, rows 10-19."""
    v = np.ones((40, 50))
    v[10:20, 20:30] = 0.0
    v[0, 0] = 0.5
    return GridMap(v, origin=(100.0, 200.0), resolution=10.0)


def test_geometry_and_lookup():
    g = block_map()
    assert g.shape == (40, 50)
    assert g.extent == (100.0, 600.0, 200.0, 600.0)
    # row 0 is south, column 0 west
    assert g.value_at([105.0, 205.0]) == 0.5
    assert g.value_at([100 + 25 * 10 + 1, 200 + 15 * 10 + 1]) == 0.0
    pts = np.array([[[350.0, 300.0], [99.0, 300.0]], [[601.0, 300.0], [300.0, 599.9]]])
    vals = g.value_at(pts)
    assert vals.shape == (2, 2)
    assert vals[0, 1] == 0.0 and vals[1, 0] == 0.0  # outside the map
    assert vals[1, 1] == 1.0
    assert g.is_water(pts).tolist() == [[False, False], [False, True]]
    assert g.contains(pts).tolist() == [[True, False], [False, True]]
    assert g.land_fraction == pytest.approx(100 / 2000)
    assert g.uncertain_fraction == pytest.approx(1 / 2000)
    assert WATER_MIN <= 1.0


def test_values_are_read_only_and_validated():
    g = block_map()
    with pytest.raises(ValueError):
        g.values[0, 0] = 1.0
    with pytest.raises(InputError, match="values"):
        GridMap(np.full((3, 3), 1.5))
    with pytest.raises(InputError, match="values"):
        GridMap(np.ones(5))
    with pytest.raises(ConfigError, match="resolution"):
        GridMap(np.ones((3, 3)), resolution=0.0)


@pytest.mark.parametrize("bad", [[np.nan, 1.0], [[1.0, 2.0], [3.0, np.inf]]])
def test_nan_coordinates_rejected(bad):
    g = block_map()
    for fn in (g.value_at, g.is_water, g.clearance_at, g.contains):
        with pytest.raises(InputError, match="xy"):
            fn(bad)


def test_wrong_shape_rejected():
    with pytest.raises(InputError, match=r"\(\.\.\., 2\)"):
        block_map().value_at([1.0, 2.0, 3.0])


def test_clearance_matches_geometry():
    g = block_map()
    c = g.clearance
    # a water cell centre 5 cells west of the block: centre-to-centre 50 m, edge at 45 m
    assert c[15, 15] == pytest.approx(45.0)
    # diagonal from the block's corner cell
    assert c[5, 15] == pytest.approx(np.hypot(50, 50) - 5.0)
    assert c[15, 25] < 0 and c[15, 24] == pytest.approx(-45.0)
    # the uncertain cell is not water
    assert c[0, 0] < 0
    assert not c.flags.writeable
    assert g.clearance is c  # cached


def test_clearance_at_is_bilinear_and_continuous():
    g = block_map()
    xc, yc = g.x_centres, g.y_centres
    # at cell centres it returns the array
    pts = np.stack(np.meshgrid(xc[10:14], yc[30:33]), axis=-1)
    assert np.allclose(g.clearance_at(pts), g.clearance[30:33, 10:14])
    # half-way between two centres: the mean
    mid = [0.5 * (xc[12] + xc[13]), yc[30]]
    assert g.clearance_at(mid) == pytest.approx(0.5 * (g.clearance[30, 12] + g.clearance[30, 13]))
    # zero crossing at the block's west edge (x = 100 + 200)
    assert g.clearance_at([300.0, 355.0]) == pytest.approx(0.0, abs=1e-9)
    # outside the map it decreases with distance
    inside = g.clearance_at([100.0, 400.0])
    assert g.clearance_at([90.0, 400.0]) == pytest.approx(inside - 10.0)


def test_clearance_all_water_is_finite():
    g = GridMap.all_water(500.0, 300.0)
    assert np.isfinite(g.clearance).all() and (g.clearance > 0).all()
    assert np.isfinite(g.clearance_at([[0.0, 0.0], [250.0, 150.0]])).all()


def test_window_snaps_and_clips():
    g = block_map()
    w = g.window(155.0, 305.0, 195.0, 251.0)
    assert w.origin == (150.0, 200.0)
    assert w.shape == (6, 16)
    assert np.array_equal(w.values, g.values[0:6, 5:21])
    with pytest.raises(InputError, match="window"):
        g.window(300.0, 200.0, 0.0, 1.0)
    with pytest.raises(InputError, match="overlap"):
        g.window(1e5, 2e5, 1e5, 2e5)


def test_leg_bounds_rule():
    g = GridMap.all_water(10_000.0, 10_000.0)
    # short leg: the 3.5 km square centred on the leg
    assert g.leg_bounds((5000, 5000), (5200, 5000)) == pytest.approx((3350, 6850, 3250, 6750))
    # a long leg along x: the box grown by half the leg (2 km) per side on both axes,
    # so the window keeps a width across the leg
    b = g.leg_bounds((2000, 5000, 30), (6000, 5000, 30))
    assert b == pytest.approx((0.0, 8000.0, 3000.0, 7000.0))
    # clipped to the map
    b = g.leg_bounds((500, 500), (1000, 9500))
    assert b[0] == 0.0 and b[2] == 0.0 and b[3] == 10_000.0
    w = g.leg_window((2000, 5000), (6000, 5000))
    assert w.extent == pytest.approx((0.0, 8000.0, 3000.0, 7000.0))
    assert w.shape == (400, 800)


def test_save_load_roundtrip(tmp_path):
    g = block_map()
    p = tmp_path / "m.npz"
    g.save(p)
    h = GridMap.load(p)
    assert np.array_equal(h.values, g.values) and h.origin == g.origin
    with pytest.raises(InputError, match="does not exist"):
        GridMap.load(tmp_path / "missing.npz")
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(InputError):
        GridMap.load(tmp_path / "junk.npz")


coords = st.floats(0.0, 10_000.0, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(ax=coords, ay=coords, bx=coords, by=coords)
def test_leg_window_contains_leg_and_has_width(ax, ay, bx, by):
    g = GridMap.all_water(10_000.0, 10_000.0, resolution=50.0)
    xmin, xmax, ymin, ymax = g.leg_bounds((ax, ay), (bx, by))
    assert xmin <= min(ax, bx) and xmax >= max(ax, bx)
    assert ymin <= min(ay, by) and ymax >= max(ay, by)
    # never narrower than the 3.5 km square, unless the map clips it
    assert xmax - xmin >= 1750.0 - 1e-9 and ymax - ymin >= 1750.0 - 1e-9
    w = g.leg_window((ax, ay), (bx, by))
    assert w.contains(np.array([[ax, ay], [bx, by]]) * (1 - 1e-12)).all()


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_clearance_sign_matches_water(seed):
    from armpa_opt.world import synthetic_map

    g = synthetic_map(600.0, 400.0, land_fraction=0.3, smoothness=60.0, seed=seed)
    pts = np.stack(np.meshgrid(g.x_centres, g.y_centres), axis=-1)
    assert np.array_equal(g.clearance_at(pts) > 0, g.is_water(pts))
