from pathlib import Path

import numpy as np
import pytest

from armpa_opt.core.errors import ConfigError, InputError
from armpa_opt.world import (
    GridMap,
    NoCurrent,
    ShearCurrent,
    UniformCurrent,
    VortexCurrent,
    build_world,
    default_world,
    load_world,
    render_map_image,
)

FORMULATION = Path(__file__).resolve().parents[2] / "formulations" / "whitsunday.toml"


def write(tmp_path, text, name="w.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_formulation_file_builds_book_world():
    w = load_world(FORMULATION)
    assert w.grid.shape == (1000, 1000)
    assert 0.15 <= w.grid.land_fraction <= 0.25
    assert isinstance(w.current, VortexCurrent) and w.current.n_vortices == 6
    assert w.vehicle.speed == 2.5 and w.sonar.range_m == 300.0
    info = w.summary()
    assert info["land_fraction"] == pytest.approx(w.grid.land_fraction, abs=1e-4)
    assert 0.5 < info["current_speed_max"] <= 1.05


def test_default_world_deterministic_by_seed():
    a, b, c = default_world(seed=1), default_world(seed=1), default_world(seed=2)
    p = np.array([[2000.0, 3000.0, 10.0]])
    assert np.array_equal(a.current.velocity(p, 900.0), b.current.velocity(p, 900.0))
    assert not np.allclose(a.current.velocity(p, 900.0), c.current.velocity(p, 900.0))
    leg = ((1000.0, 1000.0, 20.0), (4000.0, 6000.0, 20.0))
    assert np.array_equal(a.leg_obstacles(*leg).centres_at(0.0),
                          b.leg_obstacles(*leg).centres_at(0.0))
    obs = a.leg_obstacles(*leg, rng=5)
    assert len(obs) == 4 and a.grid.is_water(obs.centres_at(0.0)[:, :2]).all()


def test_map_and_current_options(tmp_path):
    w = build_world({"map": {"source": "none", "width_km": 3, "height_km": 2},
                     "current": {"kind": "uniform", "u": 0.2}})
    assert w.grid.shape == (200, 300) and w.grid.water_fraction == 1.0
    assert isinstance(w.current, UniformCurrent) and w.current.u == 0.2
    w = build_world({"map": {"source": "synthetic", "width_km": 2, "height_km": 2,
                             "land_fraction": 0.3}, "current": {"kind": "shear", "k": 0.002}})
    assert w.grid.land_fraction == pytest.approx(0.3, abs=0.01)
    assert isinstance(w.current, ShearCurrent)
    assert isinstance(build_world({"current": {"kind": "none"}}).current, NoCurrent)
    # an image path, relative to the TOML file
    v = np.ones((40, 60))
    v[:10] = 0.0
    render_map_image(GridMap(v), tmp_path / "isle.png", seed=0)
    cfg = write(tmp_path, 'seed = 3\n[map]\nsource = "isle.png"\n[current]\nkind = "none"\n')
    w = load_world(cfg)
    assert w.grid.shape == (40, 60) and w.grid.land_fraction == pytest.approx(0.25)
    cfg = write(tmp_path, '[map]\nsource = "image"\nimage = "isle.png"\n[current]\nkind="none"\n',
                "w2.toml")
    assert load_world(cfg).grid.shape == (40, 60)


def test_world_table_inside_larger_formulation(tmp_path):
    cfg = write(tmp_path, '[mission]\nnodes = 30\n[world]\nseed = 4\n[world.current]\n'
                          'kind = "uniform"\nv = -0.1\n')
    w = load_world(cfg)
    assert w.config.seed == 4 and w.current.v == -0.1
    assert load_world(cfg, seed=9).config.seed == 9


def test_fixed_obstacles(tmp_path):
    cfg = write(tmp_path, '[current]\nkind = "uniform"\nu = 0.5\n'
                          '[[obstacles.fixed]]\ncentre = [1000.0, 1000.0, 10.0]\nradius = 50.0\n'
                          '[[obstacles.fixed]]\nkind = "buoyant"\n'
                          'centre = [2000.0, 1000.0, 10.0]\nradius = 30.0\ngrowth = 0.01\n')
    w = load_world(cfg)
    assert len(w.obstacles) == 2
    assert np.allclose(w.obstacles[1].centre_at(100.0), [2050.0, 1000.0, 10.0])


@pytest.mark.parametrize(
    ("text", "needles"),
    [
        ("[vehicle]\nspede = 2.5\n", ["vehicle.spede", "unknown key", "speed"]),
        ("[vehicle]\nspeed = -1.0\n", ["vehicle.speed", "0 < value <= 10", "-1"]),
        ("[vehicle]\ndepth_min = 60.0\ndepth_max = 20.0\n", ["vehicle", "depth_max"]),
        ("[current]\ncount = 0\n", ["current.count", "1 <= value <= 50"]),
        ('[current]\nkind = "tidal"\n', ["current.kind"]),
        ("[mapp]\nsource = 'none'\n", ["mapp", "unknown key"]),
        ("[map]\nland_fraction = 2.0\n", ["map.land_fraction", "0.95"]),
        ('[map]\nsource = "image"\n', ["map", "image"]),
        ("[[obstacles.fixed]]\ncentre = [0, 0, 0]\nradius = -3\n", ["obstacles.fixed.0.radius"]),
        ('[current]\nkind = "netcdf"\n', ["current.path", "needs"]),
        ('[current]\npath = "a.nc"\n', ["current.path", "netcdf", "vortices"]),
        ('[current]\nkind = "netcdf"\npath = "a.nc"\n[current.variables]\nspeed = "s"\n',
         ["current.variables.speed", "unknown name"]),
        ('[current]\nkind = "netcdf"\npath = "a.nc"\nstart_time = "noon"\n',
         ["current.start_time", "ISO"]),
        ('[current]\nkind = "netcdf"\npath = "a.nc"\nextrapolate = "clip"\n',
         ["current.extrapolate", "hold"]),
        ('[map]\nsource = "none"\nwidth_km = 100\nheight_km = 100\nresolution = 100\n'
         '[current]\nkind = "shear"\nk = 0.002\n', ["current.k", "200 m/s", "100 m/s"]),
    ],
)
def test_bad_config_names_field_and_range(tmp_path, text, needles):
    with pytest.raises(ConfigError) as info:
        load_world(write(tmp_path, text))
    for needle in needles:
        assert needle in str(info.value)


def test_bad_files(tmp_path):
    with pytest.raises(InputError, match="missing.toml: file does not exist"):
        load_world(tmp_path / "missing.toml")
    with pytest.raises(InputError, match="TOML"):
        load_world(write(tmp_path, "this is = = not toml"))
    with pytest.raises(InputError, match="does not exist"):
        load_world(write(tmp_path, '[map]\nsource = "nowhere.png"\n'))
    with pytest.raises(ConfigError, match="seed"):
        default_world(seed=-1)


# ---------------------------------------------------------------- gridded currents


@pytest.fixture(scope="module")
def pair_files(tmp_path_factory):
    """A forecast/truth pair over the Whitsunday map (lon/lat) and one in metres (5 km)."""
    from armpa_opt.world.gridded import synthetic_pair
    from armpa_opt.world.world import whitsunday_window

    folder = tmp_path_factory.mktemp("pair")
    kw = {"depths": (0.0, 100.0), "times": (0.0, 3600.0, 7200.0), "n": 20}
    f, t = synthetic_pair((0.0, 10_000.0, 0.0, 10_000.0), seed=1, frame=whitsunday_window(),
                          **kw)
    f.to_netcdf(folder / "forecast.nc")
    t.to_netcdf(folder / "truth.nc")
    f, t = synthetic_pair((0.0, 5000.0, 0.0, 5000.0), seed=2, **kw)
    t.to_netcdf(folder / "small.nc")
    return folder


def test_netcdf_world_on_the_whitsunday_map(pair_files):
    from armpa_opt.world import GriddedCurrent, whitsunday_map
    from armpa_opt.world.world import whitsunday_window

    cfg = write(pair_files, '[current]\nkind = "netcdf"\npath = "truth.nc"\n'
                            'forecast = "forecast.nc"\n')
    w = load_world(cfg)  # paths relative to the TOML file
    assert isinstance(w.current, GriddedCurrent) and isinstance(w.forecast, GriddedCurrent)
    assert w.current.frame == whitsunday_window()  # the coastline's frame
    assert w.current.extent == pytest.approx((0.0, 10_000.0, 0.0, 10_000.0), abs=1e-6)
    # the current's island is land of the map, on top of the coastline
    coast = whitsunday_map()
    assert w.current.has_land and w.grid.land_fraction > coast.land_fraction
    assert np.all(w.grid.values <= coast.values)
    info = w.summary()
    assert info["current"] == "netcdf" and "truth.nc" in info["current_source"]
    assert "forecast.nc" in info["forecast_source"]
    assert info["current_time_range"] == [0.0, 7200.0]
    assert info["current_depth_range"] == [0.0, 100.0]
    assert info["current_land"] is True
    assert default_world().forecast is None and "current_source" not in default_world().summary()


def test_netcdf_world_must_cover_the_map(pair_files):
    with pytest.raises(InputError, match="the map: x range .* not covered"):
        build_world({"current": {"kind": "netcdf", "path": str(pair_files / "small.nc")}})
    # a 5 km open-water map has no geographic anchor: the data's own corner is the origin
    w = build_world({"map": {"source": "none", "width_km": 5, "height_km": 5},
                     "current": {"kind": "netcdf", "path": str(pair_files / "small.nc")}})
    assert w.current.frame is None and w.grid.land_fraction > 0
    # a vehicle diving deeper than the data: refused, unless the edge values hold
    deep = {"map": {"source": "none", "width_km": 5, "height_km": 5},
            "current": {"kind": "netcdf", "path": str(pair_files / "small.nc")},
            "vehicle": {"depth_max": 200.0}}
    with pytest.raises(InputError, match="depth range"):
        build_world(deep)
    deep["current"]["extrapolate"] = "hold"
    assert build_world(deep).current.extrapolate == "hold"


def test_netcdf_world_file_errors(tmp_path):
    cfg = write(tmp_path, '[current]\nkind = "netcdf"\npath = "nowhere.nc"\n')
    with pytest.raises(InputError, match="current.path .*nowhere.nc: file does not exist"):
        load_world(cfg)
    (tmp_path / "text.nc").write_text("not a dataset\n")
    cfg = write(tmp_path, '[current]\nkind = "netcdf"\npath = "text.nc"\n')
    with pytest.raises(InputError, match="text.nc: not a NetCDF file"):
        load_world(cfg)


def test_current_speed_check_refuses_overflow_without_warnings():
    import warnings

    from armpa_opt.world.world import MAX_CURRENT_SPEED, check_current_speed

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ConfigError, match="--current: the shear current .* overflows"):
            check_current_speed(ShearCurrent(1e308), (0.0, 1e4, 0.0, 1e4), (0.0, 100.0),
                                kind="shear", field="--current")
        with pytest.raises(ConfigError, match="current.u"):
            check_current_speed(UniformCurrent(150.0), (0.0, 1e4, 0.0, 1e4), (0.0, 100.0),
                                kind="uniform")
        peak = check_current_speed(ShearCurrent(0.002), (0.0, 1e4, 0.0, 1e4), (0.0, 100.0),
                                   kind="shear")
    assert peak == pytest.approx(20.0) and peak < MAX_CURRENT_SPEED
