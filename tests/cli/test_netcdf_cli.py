"""Ocean-model currents from the command line: ``--current FILE.nc`` and ``world current export``.

Legs are planned through the command in this process (:func:`in_process`: the same
parsing, error policy and JSON as the installed ``armpa``, without a new
interpreter, its imports and kernel loading per leg); the export and the whole
mission run through the installed ``armpa``, as ``tests/cli/test_bad_inputs.py``
runs every NetCDF error.
"""

from __future__ import annotations

import json
import math
import textwrap

import numpy as np
import pytest
from scipy.optimize import brentq

V = 2.5  # REMUS-100 and the point vehicle of --vehicle none, m/s


def armpa(*args, cwd=None):
    from armpa_opt.cli.testing import run_installed

    return run_installed(*args, cwd=cwd, timeout=300)


def in_process(*args) -> tuple[int, str, str]:
    """Exit status, stdout and stderr of ``armpa ARGS`` run in this process.

    The command's root callback routes the package's log records to the stderr of
    the moment and stops their propagation; both are put back afterwards, so that
    later tests see logging as pytest set it up.
    """
    import contextlib
    import io
    import logging

    from armpa_opt.cli.common import run_guarded
    from armpa_opt.cli.main import app

    log = logging.getLogger("armpa_opt")
    saved = (log.handlers[:], log.level, log.propagate)
    out, err = io.StringIO(), io.StringIO()
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = run_guarded(app, list(args))
    finally:
        log.handlers[:], log.level, log.propagate = saved
    return code, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def files(tmp_path_factory, ocean):
    """HYCOM west of Greenwich (longitudes 0…360), CMEMS on the Whitsunday map."""
    folder = tmp_path_factory.mktemp("ocean")
    return {
        # 70° W written as 289.9-290.02° E: the data's own frame, --map none
        "hycom": ocean.hycom(folder / "hycom.nc", lon=np.linspace(289.9, 290.02, 20)),
        "cmems": ocean.cmems(folder / "cmems.nc"),
    }


# ---------------------------------------------------------------- planning on a file

LEGS = {
    "hycom": (["--map", "none"], (1000.0, 1000.0, 20.0), (4000.0, 6000.0, 20.0)),
    "cmems": ([], (1000.0, 1000.0, 20.0), (4000.0, 6000.0, 20.0)),
}


@pytest.mark.parametrize("solver", ["de", "nlp-ipopt", "hybrid"])
@pytest.mark.parametrize("layout", ["hycom", "cmems"])
def test_plans_a_leg_in_an_ocean_model_file(layout, solver, files, ocean):
    extra, a, b = LEGS[layout]
    code, out, err = in_process("motion", "solve", "--solver", solver, "--current",
                                str(files[layout]), "--start", ",".join(map(str, a)),
                                "--goal", ",".join(map(str, b)), *extra, "--json")
    assert code == 0 and err == "", err
    row = json.loads(out)
    assert row["status"] in ("optimal", "feasible"), row["message"]
    assert row["collision_free"] is True
    # plausible: between the straight leg at V ± the data's peak speed (a detour allowed)
    u, v = ocean.flow(ocean.LON, ocean.LAT)
    peak = float(np.hypot(u, v).max())
    straight = math.dist(a[:2], b[:2])
    assert row["length"] >= straight - 1e-6
    assert straight / (V + peak) <= row["path_time"] <= 1.5 * straight / (V - peak)


def test_minimum_time_in_a_uniform_current_varying_in_time(tmp_path, ocean):
    # u(t) = a + b·t, v = c everywhere: the water moves the vehicle by W(T) = (aT + bT²/2, cT)
    # and the points it can reach at T form the disk |p − W(T)| <= V·T about W(T), so the
    # minimum time T* is the first root of |d − W(T)| = V·T (the heading is constant, the
    # track a parabola since x is quadratic and y linear in t). The file's linear-in-time
    # interpolation is exact for this current.
    a, b, c = 0.4, -1.5e-4, 0.3
    x, y, s = np.linspace(0, 6000, 5), np.linspace(0, 5000, 5), np.array([0.0, 3600, 7200])
    t = np.meshgrid(s, ocean.DEPTHS, y, x, indexing="ij")[0]
    path = ocean.metres(tmp_path / "linear.nc", a + b * t, np.full_like(t, c), x=x, y=y,
                        seconds=s)
    start, goal = np.array([500.0, 1000.0]), np.array([5000.0, 4000.0])
    d = goal - start

    def gap(T):
        return math.hypot(d[0] - (a * T + 0.5 * b * T * T), d[1] - c * T) - V * T

    grid = np.linspace(0.0, 7200.0, 721)
    first = int(np.argmax([gap(T) < 0 for T in grid]))
    t_star = brentq(gap, grid[first - 1], grid[first], xtol=1e-9)
    code, out, err = in_process("motion", "solve", "--solver", "de", "--vehicle", "none",
                                "--map", "none", "--current", str(path),
                                "--start", f"{start[0]},{start[1]},10",
                                "--goal", f"{goal[0]},{goal[1]},10", "--json")
    assert code == 0 and err == "", err
    row = json.loads(out)
    assert row["status"] == "feasible"
    # never below T* (beyond the rounding of the root and the sums), within 0.3 % above
    assert row["path_time"] >= t_star * (1 - 1e-9)
    assert row["path_time"] <= t_star * 1.003


# ---------------------------------------------------------------- export


def test_export_round_trip_matches_the_vortex_field(tmp_path):
    from armpa_opt.world import default_world
    from armpa_opt.world.gridded import open_current
    from armpa_opt.world.world import whitsunday_window

    out = tmp_path / "vortices.nc"
    h = 100.0
    times = (0.0, 600.0, 1200.0)
    proc = armpa("world", "current", "export", str(out), "--seed", "3", "--spacing", str(h),
                 "--depths", "0,50,100", "--times", ",".join(map(str, times)), "--json")
    assert proc.returncode == 0, proc.stderr
    facts = json.loads(proc.stdout)
    assert facts["coordinates"] == "lon/lat" and facts["times"] == list(times)
    truth = default_world(seed=3).current
    field = open_current(out, frame=whitsunday_window())
    assert field.extent == pytest.approx((0.0, 10_000.0, 0.0, 10_000.0), abs=1e-6)

    # at the nodes the file holds the field itself: only the lon/lat round trip differs
    nodes = np.arange(0.0, 10_000.0 + h / 2, h)
    gx, gy = np.meshgrid(nodes, nodes)
    for z in (0.0, 50.0, 100.0):
        pts = np.stack([gx, gy, np.full_like(gx, z)], axis=-1)
        for t in times:
            assert np.abs(field.velocity(pts, t) - truth.velocity(pts, t)).max() < 1e-9

    # between nodes: bilinear interpolation in x, y (exact in z and at the snapshot times,
    # where both fields are linear in depth and hold one snapshot) errs by at most
    # h²/8 · (max|f_xx| + max|f_yy|); the second derivatives are taken on an h/4 grid,
    # with 10 % for what that grid misses between its points
    rng = np.random.default_rng(0)
    pts = np.column_stack([rng.uniform(0, 10_000, 3000), rng.uniform(0, 10_000, 3000),
                           rng.uniform(0, 100, 3000)])
    e = h / 4
    fine = np.arange(0.0, 10_000.0 + e / 2, e)
    fx, fy = np.meshgrid(fine, fine)
    for t in times:
        bound = np.zeros(3)
        for z in (0.0, 50.0, 100.0):
            f = truth.velocity(np.stack([fx, fy, np.full_like(fx, z)], axis=-1), t)
            fxx = np.abs(f[:, 2:] - 2 * f[:, 1:-1] + f[:, :-2]).max(axis=(0, 1)) / e**2
            fyy = np.abs(f[2:] - 2 * f[1:-1] + f[:-2]).max(axis=(0, 1)) / e**2
            bound = np.maximum(bound, h * h / 8 * (fxx + fyy))
        err = np.abs(field.velocity(pts, t) - truth.velocity(pts, t)).max(axis=0)
        assert np.all(err <= 1.1 * bound + 1e-12), (t, err, bound)
        assert err[0] > 0.2 * bound[0]  # the bound is not vacuous


# ---------------------------------------------------------------- a whole mission

SMALL = textwrap.dedent(
    """
    seed = 4
    [network]
    nodes_min = 10
    nodes_max = 10
    n_tasks = 8
    budget = 9000.0
    [loop]
    samples = 40
    update_period = 300.0
    [solvers]
    mission = "de"
    motion = "de"
    [solvers.mission_options]
    pop_size = 20
    iterations = 15
    [solvers.motion_options]
    pop_size = 16
    iterations = 12
    [world.map]
    source = "none"
    width_km = 5.0
    height_km = 5.0
    [world.obstacles]
    n_static = 0
    n_buoyant = 0
    """
)


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    from armpa_opt.world.gridded import synthetic_pair

    folder = tmp_path_factory.mktemp("pair")
    forecast, truth = synthetic_pair((0.0, 5000.0, 0.0, 5000.0), seed=3, n=20,
                                     depths=(0.0, 100.0), times=(0.0, 3600.0, 7200.0, 10_800.0))
    forecast.to_netcdf(folder / "forecast.nc")
    truth.to_netcdf(folder / "truth.nc")
    (folder / "small.toml").write_text(SMALL)
    return folder


def test_run_flies_the_truth_and_plans_on_the_forecast(pair, tmp_path):
    from armpa_opt.cli.run import _with_currents
    from armpa_opt.synchron.config import read_config
    from armpa_opt.world import GriddedCurrent
    from armpa_opt.world.world import build_world

    truth, forecast = str(pair / "truth.nc"), str(pair / "forecast.nc")
    # what the options make of the configuration: the truth flown, the forecast planned on
    cfg = _with_currents(read_config(pair / "small.toml"), truth, forecast)
    world = build_world(cfg.world)
    assert isinstance(world.current, GriddedCurrent) and "truth.nc" in world.current.source
    assert isinstance(world.forecast, GriddedCurrent) and "forecast.nc" in world.forecast.source
    assert world.current.has_land and world.grid.land_fraction > 0  # the island, merged

    out = tmp_path / "run"
    proc = armpa("run", "--config", str(pair / "small.toml"), "--current", truth,
                 "--forecast-current", forecast, "--out", str(out), "--no-plot", "--json")
    assert "Traceback" not in proc.stderr, proc.stderr
    row = json.loads(proc.stdout)
    assert proc.returncode == (0 if row["success"] else 1), proc.stderr
    assert len(row["route"]) >= 2 and row["collisions"] == 0
    assert row["route_time"] <= row["budget"] or not row["success"]
    assert (out / "mission.json").is_file()


# ---------------------------------------------------------------- errors, in-process


@pytest.mark.parametrize(
    "args, needles",
    [
        (["--current", "{cmems}:colour=blue"], ("--current", "colour")),
        (["--current", "{cmems}:start=teatime"], ("--current", "start", "teatime")),
        (["--current", "shear:k=0.09"], ("--current", "k", "100 m/s")),
        (["--current", "vortices:speed=1e308"], ("--current", "speed")),
        (["--start", "1e300,0,10"], ("--start", "within")),
    ],
)
def test_motion_current_errors(args, needles, files):
    args = [a.format(cmems=files["cmems"]) for a in args]
    given = dict(zip(args[::2], args[1::2], strict=True))
    given.setdefault("--start", "1000,1000,50")
    code, _, err = in_process("motion", "solve", "--goal", "1000,9000,50",
                           *[x for kv in given.items() for x in kv])
    assert code == 2 and "Traceback" not in err
    for needle in needles:
        assert needle in err, err


def test_world_errors(files, tmp_path):
    code, _, err = in_process("world", "show", "--current", str(files["cmems"]), "--time", "1e6",
                           "--out", str(tmp_path / "w.png"))
    assert code == 2 and "--time" in err and "not covered" in err, err
    cfg = tmp_path / "open.toml"
    cfg.write_text('[map]\nsource = "none"\n[current]\nkind = "uniform"\nu = 0.2\n')
    code, _, err = in_process("world", "current", "export", str(tmp_path / "c.nc"), "--config",
                           str(cfg), "--lonlat")
    assert code == 2 and "--lonlat" in err and "anchor" in err, err


def test_world_show_draws_the_gridded_field(files, tmp_path):
    out = tmp_path / "w.png"
    code, _, err = in_process("world", "show", "--current", str(files["cmems"]), "--time", "1800",
                           "--depth", "20", "--out", str(out))
    assert code == 0, err
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_world_info_reports_the_dataset(files):
    code, out, err = in_process("world", "info", "--current", str(files["cmems"]), "--json")
    assert code == 0, err
    info = json.loads(out)
    assert info["current"] == "netcdf" and "cmems.nc" in info["current_source"]
    assert info["current_time_range"] == [0.0, 7200.0]
    assert info["current_depth_range"] == [0.0, 100.0]
    assert 0.2 < info["current_speed_max"] < 0.6


def test_current_values_parse(tmp_path):
    from armpa_opt.world.current_text import current_table

    f = tmp_path / "a:b.nc"
    f.write_bytes(b"")
    # a colon in the path and in an option's value
    table = current_table(f"{f}:u=uo,v=vo,start=2024-03-01T06:00,extrapolate=hold")
    assert table == {"kind": "netcdf", "path": str(f.resolve()), "variables": {"u": "uo",
                     "v": "vo"}, "start_time": "2024-03-01T06:00", "extrapolate": "hold"}
    assert current_table(str(f)) == {"kind": "netcdf", "path": str(f.resolve())}
    assert current_table("vortices:count=5", vortex_seed=0) == {
        "kind": "vortices", "count": 5, "seed": 0}
    assert current_table("uniform:u=0.3") == {"kind": "uniform", "u": 0.3}


@pytest.mark.parametrize("current", ["none", "uniform:u=0.3,v=-0.2", "shear:k=0.002",
                                     "vortices:seed=1,count=5", "cmems", "shear:k=1e308",
                                     "uniform:u=1e300", "shear:k=0.09", "vortices:speed=1e308"])
def test_no_floating_point_warning_leaks(current, files):
    import warnings

    value = str(files["cmems"]) if current == "cmems" else current
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a RuntimeWarning would end the command with it
        code, out, err = in_process("motion", "solve", "--start", "1000,1000,20", "--goal",
                                    "1000,6000,20", "--current", value, "--set", "pop_size=8",
                                    "--set", "iterations=3", "--json")
    if "1e3" in current or "0.09" in current:
        assert code == 2 and err.startswith("error: --current:") and len(err.splitlines()) == 1
    else:
        assert code == 0 and err == "", err
        assert json.loads(out)["status"] in ("feasible", "infeasible", "optimal")
