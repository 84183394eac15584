"""Gridded ocean-model currents: CF reading, interpolation, land, export (SPEC 6.2)."""

import datetime
import math

import cftime
import numpy as np
import pytest
import xarray as xr
from scipy.interpolate import RegularGridInterpolator

from armpa_opt.core.errors import ConfigError, InputError
from armpa_opt.world import _kernels
from armpa_opt.world.coastline import EARTH_RADIUS, GeoWindow
from armpa_opt.world.current import TimeVariation, UniformCurrent, VortexCurrent
from armpa_opt.world.grid import GridMap
from armpa_opt.world.gridded import (
    GriddedCurrent,
    export_netcdf,
    open_current,
    parse_current_spec,
    synthetic_pair,
    to_dataset,
)

# a small box off Cape Cod: west of Greenwich, so 0…360 and −180…180 longitudes differ
LON = np.linspace(-70.60, -70.45, 16)
LAT = np.linspace(41.00, 41.10, 11)
DEPTH = np.array([0.0, 10.0, 30.0])
HOURS = np.arange(4.0)  # hourly steps
T0 = np.datetime64("2024-03-01T00:00:00", "ns")
FRAME = GeoWindow(-70.62, 40.99, 15_000.0, 13_000.0)


def tidal(lon, lat, z, t_s):
    """A smooth tidal-like field (m/s) on lon/lat/depth/seconds, with a land patch of NaN."""
    ph = 2 * np.pi * t_s / 44_714.0
    u = 0.4 * np.cos(ph) * (1 - z / 60.0) + 0.1 * np.sin(3 * (lon + 70.6) / 0.15)
    v = 0.2 * np.sin(ph) * (1 - z / 60.0) + 0.05 * np.cos(4 * (lat - 41.0) / 0.1)
    island = np.hypot((lon + 70.52) / 0.02, (lat - 41.05) / 0.015) < 1.0
    return np.where(island, np.nan, u), np.where(island, np.nan, v)


def grids():
    t = HOURS * 3600.0
    return np.meshgrid(t, DEPTH, LAT, LON, indexing="ij")


def hycom_dataset():
    tt, zz, yy, xx = grids()
    u, v = tidal(xx, yy, zz, tt)
    hours_since_2000 = (T0 - np.datetime64("2000-01-01", "ns")) / np.timedelta64(1, "h") + HOURS
    dims = ("time", "depth", "lat", "lon")
    return xr.Dataset(
        {"water_u": (dims, u, {"units": "m/s", "long_name": "Eastward Water Velocity"}),
         "water_v": (dims, v, {"units": "m/s"})},
        coords={"time": ("time", hours_since_2000, {"units": "hours since 2000-01-01 00:00:00",
                                                    "calendar": "gregorian"}),
                "depth": ("depth", DEPTH, {"units": "m", "positive": "down"}),
                "lat": ("lat", LAT, {"units": "degrees_north"}),
                "lon": ("lon", LON + 360.0, {"units": "degrees_east"})},
    )


def cmems_dataset():
    tt, zz, yy, xx = grids()
    u, v = tidal(xx, yy, zz, tt)
    dims = ("time", "depth", "latitude", "longitude")
    flip = slice(None, None, -1)  # latitudes north to south, as some products store them
    return xr.Dataset(
        {"uo": (dims, 100.0 * u[:, :, flip], {"units": "cm s-1",
                                              "standard_name": "eastward_sea_water_velocity"}),
         "vo": (dims, v[:, :, flip], {"units": "m s-1",
                                      "standard_name": "northward_sea_water_velocity"})},
        coords={"time": ("time", T0 + (HOURS * 3600).astype("timedelta64[s]")),
                "depth": ("depth", DEPTH, {"standard_name": "depth", "units": "m",
                                           "positive": "down"}),
                "latitude": ("latitude", LAT[flip], {"standard_name": "latitude",
                                                     "units": "degrees_north"}),
                "longitude": ("longitude", LON, {"standard_name": "longitude",
                                                 "units": "degrees_east"})},
    )


def metres_dataset(nt=3, nz=2, units="km"):
    scale = {"km": 1.0, "m": 1000.0}[units]
    x = np.linspace(0.0, 4.0, 9) * scale
    y = np.linspace(0.0, 3.0, 7) * scale
    shape = (nt, nz, y.size, x.size)
    dims = ("time", "depth", "y", "x")
    return xr.Dataset(
        {"u": (dims, np.full(shape, 0.3), {"units": "m s-1"}),
         "v": (dims, np.full(shape, -0.1), {"units": "m s-1"})},
        coords={"time": ("time", np.arange(nt) * 1800.0, {"units": "seconds since 2024-01-01"}),
                "depth": ("depth", np.arange(nz) * 20.0, {"units": "m", "positive": "down"}),
                "y": ("y", y, {"units": units, "axis": "Y"}),
                "x": ("x", x, {"units": units, "axis": "X"})},
    )


def write(ds, path):
    ds.to_netcdf(path, engine="netcdf4")
    return path


# ---------------------------------------------------------------- reading
def test_hycom_and_cmems_files_read_to_the_same_field(tmp_path):
    hy = open_current(write(hycom_dataset(), tmp_path / "hycom.nc"), frame=FRAME)
    cm = open_current(write(cmems_dataset(), tmp_path / "cmems.nc"), frame=FRAME)
    for name in ("x", "y", "z", "t"):
        np.testing.assert_allclose(getattr(hy, name), getattr(cm, name), rtol=0, atol=1e-6)
    for name in ("u", "v", "w"):
        np.testing.assert_allclose(getattr(hy, name), getattr(cm, name), rtol=1e-12, atol=1e-14)
    np.testing.assert_array_equal(hy.land, cm.land)
    assert hy.has_land and hy.land.sum() > 0
    assert hy.t.tolist() == [0.0, 3600.0, 7200.0, 10_800.0]  # mission time 0 = first step
    assert hy.time_variation is TimeVariation.CONTINUOUS
    assert "water_u" in hy.source and "uo" in cm.source
    # the data's west edge 0.02° east of the frame's: x0 > 0
    assert hy.x[0] == pytest.approx(0.02 * math.radians(1) * EARTH_RADIUS
                                    * math.cos(math.radians(FRAME.lat_centre)), rel=1e-9)
    # HYCOM's own packing: int16 with a scale factor, land as the fill value
    packed = {n: {"dtype": "int16", "scale_factor": 0.001, "_FillValue": -30000}
              for n in ("water_u", "water_v")}
    hycom_dataset().to_netcdf(tmp_path / "packed.nc", engine="netcdf4", encoding=packed)
    pk = open_current(tmp_path / "packed.nc", frame=FRAME)
    np.testing.assert_array_equal(pk.land, hy.land)
    np.testing.assert_allclose(pk.u, hy.u, rtol=0, atol=5e-4 + 1e-12)
    # without a frame both anchor at the data's south-west corner
    a, b = open_current(hycom_dataset()), open_current(cmems_dataset())
    assert a.x[0] == 0.0 and a.y[0] == 0.0
    np.testing.assert_allclose(a.x, b.x, atol=1e-6)
    assert a.frame.west == pytest.approx(LON[0]) and a.frame.south == pytest.approx(LAT[0])


def test_projection_equals_geowindow_project():
    g = open_current(hycom_dataset(), frame=FRAME)
    xy = FRAME.project(np.column_stack([LON, np.full(LON.size, LAT[0])]))
    assert np.abs(g.x - xy[:, 0]).max() < 1e-3
    xy = FRAME.project(np.column_stack([np.full(LAT.size, LON[0]), LAT]))
    assert np.abs(g.y - xy[:, 1]).max() < 1e-3


def test_dataset_in_km_is_taken_as_local_metres():
    g = open_current(metres_dataset(units="km"))
    np.testing.assert_allclose(g.x, np.linspace(0, 4000, 9))
    np.testing.assert_allclose(g.y, np.linspace(0, 3000, 7))
    assert g.frame is None and not g.has_land
    np.testing.assert_allclose(g.velocity([[1234.0, 567.0, 5.0]], 100.0), [[0.3, -0.1, 0.0]])


@pytest.mark.parametrize("units,factor", [
    ("m s-1", 1.0), ("m/s", 1.0), ("meter second-1", 1.0), ("meters/second", 1.0),
    ("m.s-1", 1.0), ("m s^-1", 1.0), ("cm/s", 0.01), ("centimeters per second", None),
    ("cm s-1", 0.01), ("knots", 0.514444), (None, 1.0),
])
def test_speed_units(units, factor):
    ds = metres_dataset()
    if units is None:
        del ds.u.attrs["units"]
    else:
        ds.u.attrs["units"] = units
    if factor is None:
        with pytest.raises(InputError, match=f"u: units '{units}' are not a speed"):
            open_current(ds)
        return
    g = open_current(ds)
    assert g.u.max() == pytest.approx(0.3 * factor, rel=1e-12)
    assert ("u: no units, assumed m/s" in g.source) == (units is None)


def test_tidal_field_with_land_three_depths_hourly():
    fc, truth = synthetic_pair((0, 6000, 0, 5000), seed=3)
    g = open_current(fc)
    assert g.u.shape == (5, 3, 30, 30) and g.time_variation is TimeVariation.CONTINUOUS
    assert g.has_land and g.land[0].sum() < g.land[-1].sum()  # the shelf at the deepest level
    # NaN cells give current 0 at their nodes
    iz, iy, ix = np.argwhere(g.land)[0]
    node = [g.x[ix], g.y[iy], g.z[iz]]
    assert np.all(g.velocity(node, 1800.0) == 0.0)
    assert g.land_at(np.array(node[:2]))
    # truth = forecast + a smooth error of the stated RMS
    gt = open_current(truth)
    wet = ~np.broadcast_to(g.land, g.u.shape)
    err = np.hypot(gt.u - g.u, gt.v - g.v)[wet]
    assert math.sqrt(np.mean(err**2)) == pytest.approx(0.15, rel=0.2)
    # same seed, same data; another seed, other data
    again, _ = synthetic_pair((0, 6000, 0, 5000), seed=3)
    other, _ = synthetic_pair((0, 6000, 0, 5000), seed=4)
    xr.testing.assert_identical(fc, again)
    assert not np.allclose(np.nan_to_num(fc.u.values), np.nan_to_num(other.u.values))


def test_explicit_names_and_cli_spec():
    ds = cmems_dataset().rename({"uo": "east", "vo": "north", "depth": "lvl",
                                 "longitude": "xx", "latitude": "yy"})
    for n in ("east", "north", "lvl", "xx", "yy"):
        ds[n].attrs.pop("standard_name", None)
    ds["lvl"].attrs.pop("positive")
    ds["xx"].attrs.pop("units")
    ds["yy"].attrs.pop("units")
    path, names = parse_current_spec("data/file.nc:u=east,v=north,depth=lvl,lon=xx,lat=yy")
    assert path == "data/file.nc"
    g = open_current(ds, variables=names, frame=FRAME)
    ref = open_current(cmems_dataset(), frame=FRAME)
    np.testing.assert_allclose(g.u, ref.u, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(g.x, ref.x)
    assert parse_current_spec("plain.nc") == ("plain.nc", {})


def test_start_time_and_non_standard_calendar():
    ds = hycom_dataset()
    ds["time"].attrs["calendar"] = "noleap"  # 2000-01-01 + N hours is another day there
    first = cftime.num2date(ds.time.values[0], ds.time.attrs["units"], "noleap")
    g = open_current(ds, start_time=first + datetime.timedelta(hours=1))
    assert g.t.tolist() == [-3600.0, 0.0, 3600.0, 7200.0]
    g = open_current(ds, start_time=first.isoformat())
    assert g.t.tolist() == [0.0, 3600.0, 7200.0, 10_800.0]
    g = open_current(cmems_dataset(), start_time=np.datetime64("2024-03-01T00:30"))
    assert g.t.tolist() == [-1800.0, 1800.0, 5400.0, 9000.0]
    # steady: the field at mission time 0, linear between the bracketing steps
    s = open_current(cmems_dataset(), start_time="2024-03-01T00:30:00", time_varying=False)
    assert s.time_variation is TimeVariation.STEADY and s.t.tolist() == [0.0]
    np.testing.assert_allclose(s.u[0], 0.5 * (g.u[0] + g.u[1]), rtol=1e-12, atol=1e-14)


def test_w_is_turned_positive_down():
    ds = metres_dataset(units="m")
    ds["wo"] = (ds.u.dims, np.full(ds.u.shape, 0.002),
                {"standard_name": "upward_sea_water_velocity", "units": "m s-1"})
    g = open_current(ds)
    assert np.all(g.w == -0.002)
    assert np.all(open_current(ds, variables={"w": None}).w == 0.0)


# ---------------------------------------------------------------- interpolation
def test_uniform_current_linear_in_time_is_exact():
    # u = a + b·t, v = c + d·t, w = e + f·t everywhere: linear interpolation is exact
    t = np.array([0.0, 1800.0, 5400.0, 7200.0])
    x, y, z = np.linspace(0, 3000, 7), np.linspace(-500, 2500, 5), np.array([0.0, 15.0, 80.0])
    shape = (t.size, z.size, y.size, x.size)
    tt = np.broadcast_to(t[:, None, None, None], shape)
    g = GriddedCurrent(x, y, z, t, 0.2 + 1e-5 * tt, -0.1 + 3e-5 * tt, 0.001 - 1e-7 * tt)
    rng = np.random.default_rng(0)
    pts = np.column_stack([rng.uniform(0, 3000, 500), rng.uniform(-500, 2500, 500),
                           rng.uniform(0, 80, 500)])
    ts = rng.uniform(0, 7200, 500)
    expect = np.column_stack([0.2 + 1e-5 * ts, -0.1 + 3e-5 * ts, 0.001 - 1e-7 * ts])
    np.testing.assert_allclose(g.velocity(pts, ts), expect, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(g._velocity_numpy(pts, ts), expect, rtol=1e-12, atol=1e-15)


def _random_field(rng, extrapolate="error"):
    x = np.cumsum(rng.uniform(50, 150, 12))
    y = np.cumsum(rng.uniform(50, 150, 9))
    z = np.array([0.5, 2.0, 8.0, 30.0, 100.0])  # non-uniform, as ocean models
    t = np.array([0.0, 3600.0, 5400.0, 10_800.0])
    shape = (t.size, z.size, y.size, x.size)
    u, v, w = (rng.normal(0, 0.3, shape) for _ in range(3))
    u[:, 1, 3, 4] = np.nan  # a land cell
    return GriddedCurrent(x, y, z, t, u, v, w, extrapolate=extrapolate)


def _points(rng, g, n=4000, pad=200.0):
    pts = np.column_stack([rng.uniform(g.x[0] - pad, g.x[-1] + pad, n),
                           rng.uniform(g.y[0] - pad, g.y[-1] + pad, n),
                           rng.uniform(-5, 130, n)])
    pts[:20] = np.column_stack([np.resize(g.x, 20), np.resize(g.y, 20), np.resize(g.z, 20)])
    return pts, rng.uniform(-900, 12_000, n)


@pytest.mark.skipif(not _kernels.enabled(), reason="numba not installed or switched off")
def test_compiled_sampler_matches_numpy_reference():
    rng = np.random.default_rng(1)
    g = _random_field(rng)
    pts, ts = _points(rng, g)  # inside, outside (held), and on nodes
    assert _kernels.enabled()
    fast = g.sample(pts, ts)
    ref = g._velocity_numpy(pts, ts)
    np.testing.assert_allclose(fast, ref, rtol=1e-12, atol=1e-12)
    grid = pts.reshape(40, 100, 3)
    np.testing.assert_allclose(g.sample(grid, 900.0),
                               g._velocity_numpy(grid, np.full((40, 100), 900.0)),
                               rtol=1e-12, atol=1e-12)
    # the scalar kernel as other kernels call it
    from armpa_opt.world._gridkernel import gridded_point

    u, v, w = gridded_point(*pts[5], ts[5], *g.kernel_tables())
    np.testing.assert_allclose([u, v, w], ref[5], rtol=1e-12, atol=1e-12)
    assert g.kernel_tables() is g.kernel_tables()


def test_numpy_reference_equals_scipy_interpolator():
    rng = np.random.default_rng(2)
    g = _random_field(rng)
    pts, ts = _points(rng, g)
    clipped = np.column_stack([np.clip(ts, g.t[0], g.t[-1]), np.clip(pts[:, 2], g.z[0], g.z[-1]),
                               np.clip(pts[:, 1], g.y[0], g.y[-1]),
                               np.clip(pts[:, 0], g.x[0], g.x[-1])])
    ref = g._velocity_numpy(pts, ts)
    for k, tab in enumerate((g.u, g.v, g.w)):
        rgi = RegularGridInterpolator((g.t, g.z, g.y, g.x), tab, method="linear")
        np.testing.assert_allclose(ref[:, k], rgi(clipped), rtol=1e-12, atol=1e-12)


def test_switch_off_gives_numpy(monkeypatch):
    rng = np.random.default_rng(3)
    g = _random_field(rng)
    pts, ts = _points(rng, g, 300)
    monkeypatch.setattr(_kernels, "ENABLED", False)
    np.testing.assert_array_equal(g.sample(pts, ts), g._velocity_numpy(pts, ts))


def test_velocity_refuses_outside_the_data_sample_holds():
    rng = np.random.default_rng(4)
    g = _random_field(rng)
    inside = [g.x[3] + 1.0, g.y[2], 5.0]
    with pytest.raises(InputError, match=r"current time 12000 s is outside the data's time "
                                         r"range \[0, 10800\] s \(set extrapolate = \"hold\""):
        g.velocity(inside, 12_000.0)
    with pytest.raises(InputError, match=r"current x .* outside the data's x range"):
        g.velocity([g.x[-1] + 10.0, g.y[2], 5.0], 0.0)
    with pytest.raises(InputError, match="current depth 150 m .* depth range"):
        g.velocity([g.x[3], g.y[2], 150.0], 0.0)
    g.velocity([g.x[3], g.y[2], 0.0], 0.0)  # above the top level (0.5 m): the top holds
    far = np.array([[g.x[-1] + 500.0, g.y[0] - 300.0, 150.0]])
    held = g.sample(far, 20_000.0)
    np.testing.assert_allclose(held, g.sample([[g.x[-1], g.y[0], 100.0]], 10_800.0))
    hold = _random_field(np.random.default_rng(4), extrapolate="hold")
    np.testing.assert_array_equal(hold.velocity(far, 20_000.0), held)
    # one level and one step hold at every depth and time
    one = GriddedCurrent([0.0, 1.0], [0.0, 1.0], [0.0], [0.0], np.ones((1, 1, 2, 2)),
                         np.zeros((1, 1, 2, 2)))
    assert one.time_variation is TimeVariation.STEADY
    np.testing.assert_allclose(one.velocity([0.5, 0.5, 300.0], -5e4), [1.0, 0.0, 0.0])


def test_check_covers():
    g = _random_field(np.random.default_rng(5))
    xmin, xmax, ymin, ymax = g.extent
    g.check_covers((xmin, xmax, ymin, ymax), (0.0, 100.0), (0.0, 10_800.0))
    with pytest.raises(InputError, match=r"leg: x range .* not covered .* x range"):
        g.check_covers((xmin - 1.0, xmax, ymin, ymax))
    with pytest.raises(InputError, match=r"the map: time range \[0, 20000\] s"):
        g.check_covers(times=(0.0, 20_000.0), what="the map")
    with pytest.raises(InputError, match="depth range"):
        g.check_covers(depths=(0.0, 120.0))
    hold = _random_field(np.random.default_rng(5), extrapolate="hold")
    hold.check_covers(depths=(0.0, 500.0), times=(-1e5, 1e5))
    g.check_covers(times=(0.0,))  # any number of values: their range counts
    with pytest.raises(InputError, match="y range"):
        hold.check_covers((xmin, xmax, ymin, ymax + 5.0))
    assert g.depth_range == (0.5, 100.0) and g.time_range == (0.0, 10_800.0)
    # the largest node speed is the interpolant's maximum
    speed = np.hypot(g.u, g.v)
    assert g.speed_max_estimate(depths=(0.0, 100.0), times=(0.0, 10_800.0)) == speed.max()
    assert g.speed_max_estimate(times=(0.0,), depths=(0.0,)) == speed[0, 0].max()


# ---------------------------------------------------------------- land
def test_land_mask_and_merge_land():
    x = np.arange(0.0, 1001.0, 100.0)  # nodes every 100 m: cells [x − 50, x + 50]
    y = np.arange(0.0, 801.0, 100.0)
    u = np.full((2, 2, y.size, x.size), 0.5)
    u[:, 1, 4, 6] = np.nan  # land at the deeper level only: still land for a path
    g = GriddedCurrent(x, y, [0.0, 20.0], [0.0, 600.0], u, np.zeros_like(u))
    assert g.has_land and g.land.sum() == 1
    assert g.land_at(np.array([[600.0, 400.0], [640.0, 440.0], [660.0, 400.0],
                               [2000.0, 400.0]])).tolist() == [True, True, False, False]
    # the current falls linearly to 0 at the land node, at every time
    np.testing.assert_allclose(g.velocity([[550.0, 400.0, 20.0]], 300.0), [[0.25, 0, 0]])
    grid = GridMap(np.ones((100, 120)), (-100.0, -100.0), 10.0)
    merged = g.merge_land(grid)
    land = merged.values == 0.0
    assert land.sum() == 100  # the 100 m × 100 m cell around (600, 400): 10 × 10 map cells
    rows, cols = np.nonzero(land)
    assert grid.x_centres[cols].min() == 555.0 and grid.x_centres[cols].max() == 645.0
    assert grid.values.min() == 1.0  # a copy
    lm = g.land_map((0.0, 1000.0, 0.0, 800.0), 50.0)
    assert lm.shape == (16, 20) and (lm.values == 0).sum() == 4
    assert not GriddedCurrent(x, y, [0.0], [0.0], u[:1, :1], u[:1, :1]).has_land


# ---------------------------------------------------------------- subsetting
def test_subsetting_loads_only_the_needed_part(tmp_path):
    ds = metres_dataset(nt=10, nz=2, units="m")  # x every 500 m on [0, 4000], t every 1800 s
    path = write(ds.assign(u=ds.u * 1.0), tmp_path / "big.nc")
    from armpa_opt.world._cfread import _open

    with _open(path) as lazy:
        assert lazy.u.chunks is not None  # dask-backed until the subset is loaded
    g = open_current(path, bounds=(1200.0, 2100.0, 0.0, 600.0), time_window=(4000.0, 5000.0))
    # x: nodes 1000 … 2500 bracket [1200, 2100], plus one each side: 500 … 3000
    assert g.x.tolist() == [500.0, 1000.0, 1500.0, 2000.0, 2500.0, 3000.0]
    assert g.y.tolist() == [0.0, 500.0, 1000.0, 1500.0]
    assert g.t.tolist() == [1800.0, 3600.0, 5400.0, 7200.0]
    assert g.u.shape == (4, 2, 4, 6)
    with pytest.raises(InputError, match=r"bounds: the x range \[9000, 9500\] m does not "
                                         r"overlap the data's x range \[0, 4000\] m"):
        open_current(path, bounds=(9000.0, 9500.0, 0.0, 600.0))
    deep = write(metres_dataset(nt=2, nz=6, units="m"), tmp_path / "deep.nc")  # every 20 m
    assert open_current(deep, depths=(0.0, 10.0)).z.tolist() == [0.0, 20.0, 40.0]
    assert open_current(deep, depths=(0.0, 10.0), extrapolate="hold",
                        time_window=(1e5, 2e5)).t.tolist() == [0.0, 1800.0]
    # longitudes wrapped onto the frame: a 0…360 file cut by the frame's bounds
    hy = open_current(write(hycom_dataset(), tmp_path / "h.nc"), frame=FRAME,
                      bounds=(5000.0, 6000.0, 2000.0, 3000.0))
    assert hy.x[0] < 5000.0 < 6000.0 < hy.x[-1] and hy.x.size == 6


# ---------------------------------------------------------------- export and round trip
def test_to_dataset_writes_cf_metadata():
    ds = to_dataset(UniformCurrent(0.1, 0.2, 0.01), bounds=(0, 1000, 0, 500), spacing=100.0,
                    depths=(0.0, 10.0), times=(0.0, 600.0), frame=FRAME,
                    start_time="2024-03-01T06:00:00")
    assert ds.attrs["Conventions"] == "CF-1.8"
    assert ds.u.attrs["standard_name"] == "eastward_sea_water_velocity"
    assert ds.w.attrs["standard_name"] == "upward_sea_water_velocity"
    assert np.all(ds.w.values == -0.01)
    assert ds.depth.attrs["positive"] == "down" and ds.depth.attrs["axis"] == "Z"
    assert ds.lon.attrs["units"] == "degrees_east" and ds.lat.attrs["axis"] == "Y"
    assert ds.time.attrs["units"] == "seconds since 2024-03-01T06:00:00"
    for name in ds.variables:
        assert {"standard_name", "units"} <= ds[name].attrs.keys(), name
    assert ds.lon.values[0] == pytest.approx(FRAME.west)
    back = open_current(ds)
    np.testing.assert_allclose(back.x, np.linspace(0, 1000, 11), atol=1e-6)
    np.testing.assert_allclose(back.velocity([[500.0, 250.0, 5.0]], 300.0),
                               [[0.1, 0.2, 0.01]], rtol=1e-12)


def _second_derivative_bound(field, bounds, h, depths, times, axis):
    """max |∂²f/∂axis²| by central differences on a grid of spacing h/4 (per component)."""
    xmin, xmax, ymin, ymax = bounds
    step = h / 4
    gx, gy = np.meshgrid(np.arange(xmin, xmax + step / 2, step),
                         np.arange(ymin, ymax + step / 2, step))
    e = np.zeros(3)
    e[axis] = step
    best = np.zeros(3)
    for t in times:
        for z in depths:
            p = np.stack([gx, gy, np.full_like(gx, z)], -1)
            d2 = (field.velocity(p + e, t) - 2 * field.velocity(p, t)
                  + field.velocity(p - e, t)) / step**2
            best = np.maximum(best, np.abs(d2).reshape(-1, 3).max(axis=0))
    return best


def test_vortex_round_trip_within_the_interpolation_bound(tmp_path):
    # A VortexCurrent is piecewise constant in time: samples are taken inside snapshots
    # (300, 900, 1500 s in snapshots 0, 1, 2), and it is linear in depth between its
    # layers (0, 50, 100 m), which are among the exported depths. So at the sample times
    # the error is the horizontal one only, bounded per component by
    # h²/8 · (max|∂²f/∂x²| + max|∂²f/∂y²|) (tensor-product linear interpolation); the
    # depth term is 0. Between sample times the gridded field blends the two snapshots
    # linearly: at the midpoint it is their mean, again within the horizontal bound.
    bounds, h = (0.0, 3000.0, 0.0, 3000.0), 50.0
    depths, times = (0.0, 25.0, 50.0, 75.0, 100.0), (300.0, 900.0, 1500.0)
    field = VortexCurrent.random(bounds, n_vortices=5, horizon=1800.0, update_period=600.0,
                                 seed=7)
    path = export_netcdf(field, tmp_path / "vortex.nc", bounds=bounds, spacing=h,
                         depths=depths, times=times, frame=FRAME, start_time="2024-03-01")
    g = open_current(path)  # lon/lat, projected back with the frame the file records
    assert g.frame == FRAME
    assert g.t.tolist() == list(times)  # mission time kept through the file
    np.testing.assert_allclose(g.x, np.arange(0.0, 3001.0, h), rtol=0, atol=1e-6)
    bound = sum(h**2 / 8 * _second_derivative_bound(field, bounds, h, depths, times, a)
                for a in (0, 1))
    bound = 1.2 * bound + 1e-9  # the finite-difference maximum samples a grid of h/4
    rng = np.random.default_rng(8)
    pts = np.column_stack([rng.uniform(0, 3000, 3000), rng.uniform(0, 3000, 3000),
                           rng.uniform(0, 100, 3000)])
    worst = np.zeros(3)
    for t in times:
        err = np.abs(g.velocity(pts, t) - field.velocity(pts, t)).max(axis=0)
        assert np.all(err <= bound), (t, err, bound)
        worst = np.maximum(worst, err)
    assert worst[0] > 1e-3 * bound[0]  # the test is not vacuous: interpolation does err
    mid = 0.5 * (field.velocity(pts, 300.0) + field.velocity(pts, 900.0))
    assert np.all(np.abs(g.velocity(pts, 600.0) - mid).max(axis=0) <= bound)


# ---------------------------------------------------------------- bad input
def _with(ds, change):
    return change(ds.copy(deep=True))


def _set(var, values):
    def fn(ds):
        ds[var].values[...] = values
        return ds
    return fn


def _attr(var, key, value):
    def fn(ds):
        ds[var].attrs[key] = value
        return ds
    return fn


BAD_DATASETS = {
    "all NaN": (lambda: _with(cmems_dataset(), _set("uo", np.nan)), InputError,
                "uo: every value is NaN"),
    "no velocity": (lambda: cmems_dataset().rename({"uo": "foo", "vo": "bar"}).pipe(
        lambda d: d.assign(foo=d.foo.drop_attrs(), bar=d.bar.drop_attrs())), InputError,
        "no current velocity found.*data variables: foo, bar"),
    "bad speed units": (lambda: _with(cmems_dataset(), _attr("vo", "units", "furlongs")),
                        InputError, "vo: units 'furlongs'"),
    "no horizontal dims": (lambda: cmems_dataset().isel(latitude=0, longitude=0), InputError,
                           "uo: has dims.*needs longitude and latitude"),
    "non-monotonic latitude": (lambda: cmems_dataset().isel(latitude=[0, 2, 1, 3, 4]),
                               InputError, "latitude: coordinate values are not strictly"),
    "duplicated longitude": (lambda: cmems_dataset().isel(longitude=[0, 1, 1, 2]), InputError,
                             "longitude: coordinate values"),
    "unknown dimension": (lambda: cmems_dataset().expand_dims(member=3), InputError,
                          "uo: dimension 'member' .size 3. is not recognised"),
    "bad time units": (lambda: _with(hycom_dataset(), _attr("time", "units", "fortnights")),
                       InputError, "time: units 'fortnights' are not CF time units"),
    "undecodable time": (lambda: _with(hycom_dataset(), _attr("time", "units",
                                                               "hours since yesterday")),
                         InputError, "time: cannot decode times"),
    "v on other dims": (lambda: cmems_dataset().assign(vo=lambda d: d.vo.isel(depth=0)),
                        InputError, "vo: dims .* differ from uo's"),
    "latitude out of range": (lambda: cmems_dataset().assign_coords(
        latitude=cmems_dataset().latitude + 60.0), InputError, "latitude: latitudes outside"),
    "curvilinear grid": (lambda: _curvilinear(), InputError, "nav_lon: a curvilinear grid"),
    "bad depth units": (lambda: _with(cmems_dataset(), _attr("depth", "units", "dbar")),
                        InputError, "depth: units 'dbar' are not a length"),
}


def _curvilinear():
    ds = cmems_dataset()
    lon2, lat2 = np.meshgrid(LON, LAT)
    lon2 = lon2 + 0.01 * (lat2 - 41.0)  # sheared: not separable
    ds = ds.rename({"longitude": "x", "latitude": "y"}).drop_vars(["x", "y"])
    return ds.assign_coords(nav_lon=(("y", "x"), lon2, {"units": "degrees_east"}),
                            nav_lat=(("y", "x"), lat2, {"units": "degrees_north"}))


@pytest.mark.parametrize("case", sorted(BAD_DATASETS))
def test_bad_datasets_are_named(case):
    make, error, message = BAD_DATASETS[case]
    with pytest.raises(error, match=message):
        open_current(make())


@pytest.mark.parametrize("options,error,message", [
    ({"variables": {"u": "nope", "v": "vo"}}, InputError, "u=nope: no such data variable"),
    ({"variables": {"u": "uo"}}, ConfigError, "variables: give both u and v"),
    ({"variables": {"speed": "uo"}}, ConfigError, "variables.speed: unknown name"),
    ({"variables": {"depth": "nope"}}, InputError, "depth=nope: no such variable"),
    ({"extrapolate": "maybe"}, ConfigError, "extrapolate: must be one of error, hold"),
    ({"start_time": "not a date"}, ConfigError, "start_time: cannot read 'not a date'"),
    ({"start_time": 12}, ConfigError, "start_time: expected a date-time"),
    ({"bounds": (0, 1, 2)}, ConfigError, "bounds: expected"),
    ({"frame": "whitsunday"}, ConfigError, "frame: must be a GeoWindow"),
])
def test_bad_options_are_named(options, error, message):
    with pytest.raises(error, match=message):
        open_current(cmems_dataset(), **options)


def test_single_step_cannot_be_time_varying():
    with pytest.raises(InputError, match="time: the dataset has one time step; a time-varying "
                                         "current needs at least two"):
        open_current(cmems_dataset().isel(time=[0]), time_varying=True)
    assert open_current(cmems_dataset().isel(time=[0])).time_variation is TimeVariation.STEADY


def test_files_that_are_missing_or_not_netcdf(tmp_path):
    with pytest.raises(InputError, match="nothing.nc: file does not exist"):
        open_current(tmp_path / "nothing.nc")
    junk = tmp_path / "junk.nc"
    junk.write_text("this is not a NetCDF file\n")
    with pytest.raises(InputError, match=r"junk.nc: not a NetCDF file \(netcdf4: "):
        open_current(junk)
    with pytest.raises(InputError, match="is a folder"):
        open_current(tmp_path)
    with pytest.raises(ConfigError, match="source: expected an xarray Dataset"):
        open_current(42)


@pytest.mark.parametrize("kwargs,field", [
    ({"x": [0.0, 0.0, 1.0]}, "x"),
    ({"y": [0.0]}, "y"),
    ({"t": [0.0, np.nan]}, "t"),
    ({"u": np.zeros((1, 1, 2, 3))}, "u"),
    ({"v": np.full((1, 1, 2, 2), np.inf)}, "v"),
    ({"land": np.zeros((1, 2, 2))}, "land"),
    ({"extrapolate": "clamp"}, "extrapolate"),
])
def test_constructor_validation_names_the_field(kwargs, field):
    base = {"x": [0.0, 1.0], "y": [0.0, 1.0], "z": [0.0], "t": [0.0],
            "u": np.zeros((1, 1, 2, 2)), "v": np.zeros((1, 1, 2, 2))}
    base |= kwargs
    if "t" in kwargs:
        base["u"] = base["v"] = np.zeros((2, 1, 2, 2))
    with pytest.raises(ConfigError, match=f"^{field}: "):
        GriddedCurrent(**base)
