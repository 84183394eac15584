"""A catalogue of bad inputs, tried as a user would: the installed ``armpa``, one per case.

Every case must end with exit status 2, a short message on stderr that names
the offending option, field or file, and no traceback. The cases run from a
temporary working folder holding the bad files they refer to.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest


def _armpa() -> list[str]:
    exe = Path(sys.executable).with_name("armpa")
    if exe.is_file():
        return [str(exe)]
    found = shutil.which("armpa")
    if found:
        return [found]
    return [sys.executable, "-m", "armpa_opt.cli.main"]


ARMPA = _armpa()

# land and open water on the default (Whitsunday) map, metres
LAND = "7765,4635,50"
WATER = "1000,1000,50"
WATER_2 = "1000,9000,50"

NETWORK = {
    "nodes": [[1000, 1000, 10], [2000, 1000, 10], [2000, 2000, 10], [1000, 2000, 10]],
    "edges": [{"u": 0, "v": 1}, {"u": 1, "v": 2}, {"u": 2, "v": 3}, {"u": 0, "v": 3}],
    "start": 0,
    "end": 2,
    "budget": 10_000.0,
}


def _png(width: int = 24, height: int = 24) -> bytes:
    """A small valid map image: water, a shallow band, land."""
    import io

    import numpy as np
    from PIL import Image

    img = np.zeros((height, width, 3), dtype=np.uint8)
    img[:, :] = (30, 90, 200)
    img[:, width // 2 :] = (150, 110, 60)
    img[:, width // 2 - 2 : width // 2] = (120, 180, 230)
    buf = io.BytesIO()
    Image.fromarray(img, mode="RGB").save(buf, format="PNG")
    return buf.getvalue()


BINARY = bytes(range(256)) * 4


def _files() -> dict[str, bytes]:
    png = _png()
    disconnected = dict(NETWORK, edges=[{"u": 0, "v": 1}, {"u": 2, "v": 3}], end=3)
    no_end = {k: v for k, v in NETWORK.items() if k != "end"}
    nan_task = dict(NETWORK)
    nan_task["edges"] = [*NETWORK["edges"][:-1],
                         {"u": 0, "v": 3, "task": {"priority": "NaNVALUE", "risk": 10,
                                                   "duration": 30}}]
    nan_text = json.dumps(nan_task).replace('"NaNVALUE"', "NaN")
    wrong_type = dict(NETWORK, nodes="four waypoints")
    return {
        # network JSON
        "net.json": json.dumps(NETWORK).encode(),
        "empty.json": b"",
        "malformed.json": b'{"nodes": [[0, 0, 0], [1, 1, 1]], "edges": [{"u": 0 "v": 1}]}',
        "truncated.json": json.dumps(NETWORK).encode()[:60],
        "binary.json": BINARY,
        "disconnected.json": json.dumps(disconnected).encode(),
        "no_end.json": json.dumps(no_end).encode(),
        "nan_task.json": nan_text.encode(),
        "wrong_type.json": json.dumps(wrong_type).encode(),
        # orienteering text
        "op.txt": b"20 3\n0 0 0\n1 1 5\n2 0 0\n",
        "empty_op.txt": b"",
        "short_line_op.txt": b"20 3\n0 0 0\n1 1\n2 0 0\n",
        "binary_op.txt": BINARY,
        # TOML
        "empty.toml": b"",
        "malformed.toml": b"seed = = 3\n",
        "truncated.toml": b'[map]\nsource = "whitsun',
        "binary.toml": BINARY,
        "world_misspelt.toml": b'[map]\nsorce = "whitsunday"\n',
        "world_wrong_type.toml": b'seed = "zero"\n',
        "world_negative_speed.toml": b"[vehicle]\nspeed = -2.5\n",
        "world_nan_speed.toml": b"[vehicle]\nspeed = nan\n",
        "world_depths.toml": b"[vehicle]\ndepth_min = 80.0\ndepth_max = 10.0\n",
        "world_huge.toml": b'[map]\nsource = "none"\nresolution = 0.01\n',
        "world_image.toml": b'[map]\nsource = "image"\nimage = "no_such_map.png"\n',
        "run_misspelt.toml": b'[loop]\nobjectiv = "book"\n',
        "run_wrong_type.toml": b'[network]\nbudget = "four hours"\n',
        "run_budget_zero.toml": b"[network]\nbudget = 0\n",
        "run_nodes.toml": b"[network]\nnodes_min = 40\nnodes_max = 30\n",
        "run_iterations.toml": b"[loop]\nreplan_iterations = 0\n",
        "run_world_speed.toml": b"[world.vehicle]\nspeed = -1.0\n",
        "run_solver.toml": b'[solvers]\nmission = "no-such-solver"\n',
        "settings_misspelt.toml": b"pop_sise = 40\n",
        "settings_zero_pop.toml": b"pop_size = 0\n",
        # images and map files
        "map.png": png,
        "empty.png": b"",
        "binary.png": BINARY,
        "truncated.png": png[: len(png) // 3],
        "bad.npz": BINARY,
        # a regular file where a folder is expected
        "somefile": b"I am a file\n",
        # currents
        "binary.nc": BINARY,
        "world_netcdf_no_path.toml": b'[current]\nkind = "netcdf"\n',
    }


def _netcdf_files(folder: Path, ocean) -> None:
    """The bad (and one good) NetCDF currents of the catalogue, CMEMS layout on the map."""
    import numpy as np

    lon, lat = ocean.LON, ocean.LAT
    u, v = ocean.flow(lon, lat)
    ocean.cmems(folder / "good.nc")
    shuffled = lon.copy()
    shuffled[[4, 5]] = shuffled[[5, 4]]
    ocean.cmems(folder / "lon_unsorted.nc", lon=shuffled)
    ocean.cmems(folder / "all_nan.nc", u=np.full_like(u, np.nan), v=np.full_like(v, np.nan))
    ocean.cmems(folder / "furlongs.nc", u_attrs={"units": "furlongs per fortnight"})
    # NaN (land) around the south-west corner of the map, where WATER lies
    land = np.zeros(u.shape, dtype=bool)
    land[..., : 5, : 4] = True
    ocean.cmems(folder / "land_at_start.nc", u=np.where(land, np.nan, u),
                v=np.where(land, np.nan, v))
    ocean.cmems(folder / "south_half.nc", lat=lat[:8], u=u[..., :8, :], v=v[..., :8, :])
    import xarray as xr

    xr.Dataset({"thetao": (("latitude", "longitude"), np.zeros((lat.size, lon.size)))},
               coords={"latitude": lat, "longitude": lon}).to_netcdf(folder / "no_uv.nc")
    with xr.open_dataset(folder / "good.nc") as good:
        good.isel(time=[0]).load().to_netcdf(folder / "one_step.nc")



@dataclass(frozen=True)
class Case:
    """One bad input: the arguments and what the message must mention."""

    id: str
    args: tuple[str, ...]
    needles: tuple[str, ...]


def case(id: str, args: str | list[str], *needles: str, marks: tuple = ()) -> pytest.param:
    argv = tuple(args.split()) if isinstance(args, str) else tuple(args)
    return pytest.param(Case(id, argv, needles), id=id, marks=marks)


not_root = pytest.mark.skipif(
    hasattr(os, "geteuid") and os.geteuid() == 0, reason="root may write into read-only folders"
)

CASES = [
    # ---------------------------------------------------------------- world
    case("world-info-missing-toml", "world info --config no_such.toml",
         "no_such.toml", "does not exist"),
    case("world-info-empty-toml", "world info --config empty.toml", "empty.toml", "empty"),
    case("world-info-malformed-toml", "world info --config malformed.toml",
         "malformed.toml", "TOML"),
    case("world-info-truncated-toml", "world info --config truncated.toml",
         "truncated.toml", "TOML"),
    case("world-info-binary-toml", "world info --config binary.toml", "binary.toml"),
    case("world-info-folder-config", "world info --config .", "folder"),
    case("world-info-misspelt-key", "world info --config world_misspelt.toml",
         "map.sorce", "unknown key"),
    case("world-info-wrong-type", "world info --config world_wrong_type.toml", "seed"),
    case("world-info-negative-speed", "world info --config world_negative_speed.toml",
         "vehicle.speed"),
    case("world-info-nan-speed", "world info --config world_nan_speed.toml", "vehicle.speed"),
    case("world-info-inverted-depths", "world info --config world_depths.toml",
         "depth_max", "depth_min"),
    case("world-info-huge-map", "world info --config world_huge.toml", "map", "cells"),
    case("world-info-missing-image", "world info --config world_image.toml",
         "no_such_map.png", "does not exist"),
    case("world-info-negative-seed", "world info --seed -1", "seed"),
    case("world-info-unknown-option", "world info --colour", "--colour"),
    case("world-show-nan-time", "world show --time nan", "--time"),
    case("world-show-out-under-file", "world show --out somefile/world.png",
         "--out", "somefile"),
    case("world-show-out-read-only", "world show --out locked/world.png", "--out", "locked",
         marks=(not_root,)),
    case("world-extract-negative-width", "world extract --width-km -1", "width"),
    case("world-render-nan-noise", "world render-image --noise nan", "noise"),
    case("world-from-image-missing", "world from-image no_such.png",
         "no_such.png", "does not exist"),
    case("world-from-image-empty", "world from-image empty.png", "empty.png"),
    case("world-from-image-binary", "world from-image binary.png", "binary.png"),
    case("world-from-image-truncated", "world from-image truncated.png", "truncated.png"),
    case("world-from-image-zero-resolution", "world from-image map.png --resolution 0",
         "resolution"),
    # ---------------------------------------------------------------- mission
    case("mission-network-missing", "mission solve --network no_such.json",
         "no_such.json", "does not exist"),
    case("mission-network-empty", "mission solve --network empty.json", "empty.json"),
    case("mission-network-malformed", "mission solve --network malformed.json",
         "malformed.json", "JSON"),
    case("mission-network-truncated", "mission solve --network truncated.json",
         "truncated.json", "JSON"),
    case("mission-network-binary", "mission solve --network binary.json", "binary.json"),
    case("mission-network-no-end", "mission solve --network no_end.json", "no_end.json", "end"),
    case("mission-network-wrong-type", "mission solve --network wrong_type.json",
         "wrong_type.json", "nodes"),
    case("mission-network-nan-priority", "mission solve --network nan_task.json",
         "nan_task.json", "priority"),
    case("mission-unreachable-destination", "mission solve --network disconnected.json",
         "disconnected.json", "not connected"),
    case("mission-orienteering-missing", "mission solve --orienteering no_such_op.txt",
         "no_such_op", "does not exist"),
    case("mission-orienteering-empty", "mission solve --orienteering empty_op.txt",
         "empty_op.txt", "empty"),
    case("mission-orienteering-short-line", "mission solve --orienteering short_line_op.txt",
         "short_line_op.txt", "line 3"),
    case("mission-orienteering-binary", "mission solve --orienteering binary_op.txt",
         "binary_op.txt"),
    case("mission-orienteering-bad-endpoints",
         "mission solve --orienteering op.txt --endpoints sideways", "endpoints"),
    case("mission-budget-zero", "mission solve --nodes 12 --budget 0", "--budget"),
    case("mission-budget-negative", "mission solve --nodes 12 --budget -5", "--budget"),
    case("mission-budget-nan", "mission solve --nodes 12 --budget nan", "--budget"),
    case("mission-budget-not-a-number", "mission solve --budget abc", "--budget"),
    case("mission-unknown-solver", "mission solve --solver no-such-solver --nodes 12",
         "--solver", "no-such-solver"),
    case("mission-unknown-objective", "mission solve --objective happiness --nodes 12",
         "--objective", "happiness"),
    case("mission-brute-force-too-large", "mission solve --solver brute-force --nodes 40",
         "brute-force", "40"),
    case("mission-too-few-nodes", "mission solve --nodes 1", "nodes"),
    case("mission-negative-seed", "mission solve --nodes 12 --seed -1", "--seed"),
    case("mission-negative-time-limit", "mission solve --nodes 12 --time-limit -1",
         "--time-limit"),
    case("mission-two-sources", "mission solve --network net.json --nodes 12",
         "--network", "--nodes"),
    case("mission-plot-under-file",
         "mission solve --solver brute-force --network net.json --plot somefile/route.png",
         "--plot", "somefile"),
    case("mission-generate-out-under-file", "mission generate --out somefile/net.json",
         "--out", "somefile"),
    case("mission-generate-out-read-only", "mission generate --out locked/net.json",
         "--out", "locked", marks=(not_root,)),
    case("mission-generate-missing-out", "mission generate", "--out"),
    case("mission-generate-zero-nodes", "mission generate --nodes 0 --out n.json", "nodes"),
    case("mission-set-zero-population", "mission solve --nodes 12 --set pop_size=0",
         "pop_size"),
    case("mission-set-unknown-key", "mission solve --nodes 12 --set pop_sise=40", "pop_sise"),
    case("mission-config-missing", "mission solve --nodes 12 --config no_such.toml",
         "no_such.toml", "does not exist"),
    case("mission-config-misspelt", "mission solve --nodes 12 --config settings_misspelt.toml",
         "pop_sise"),
    case("mission-network-seed-negative", "mission solve --nodes 12 --network-seed -3",
         "--network-seed"),
    case("mission-unknown-builtin-instance", "mission solve --orienteering tsiligirides_99",
         "tsiligirides_99"),
    case("mission-solvers-extra-argument", "mission solvers extra", "extra"),
    # ---------------------------------------------------------------- motion
    case("motion-start-infinite", ["motion", "solve", "--start", "inf,0,50", "--goal", WATER],
         "--start"),
    case("motion-goal-not-numbers", ["motion", "solve", "--start", WATER, "--goal", "north"],
         "--goal"),
    case("motion-missing-goal", ["motion", "solve", "--start", WATER], "--goal"),
    case("motion-start-on-land", ["motion", "solve", "--start", LAND, "--goal", WATER],
         "start", "coast"),
    case("motion-goal-outside-map", ["motion", "solve", "--start", WATER,
                                     "--goal", "50000,50000,50"], "goal", "outside"),
    case("motion-start-below-depth-limit", ["motion", "solve", "--start", "1000,1000,150",
                                            "--goal", WATER_2], "start", "depth"),
    case("motion-negative-speed", ["motion", "solve", "--start", WATER, "--goal", WATER_2,
                                   "--speed", "-1"], "--speed"),
    case("motion-nan-speed", ["motion", "solve", "--start", WATER, "--goal", WATER_2,
                              "--speed", "nan"], "--speed"),
    case("motion-unknown-solver", "motion solve --scenario ch6-s1 --solver no-such-solver",
         "--solver", "no-such-solver"),
    case("motion-unknown-scenario", "motion solve --scenario ch9-s7", "--scenario", "ch9-s7"),
    case("motion-unknown-kinematics", "motion solve --scenario ch6-s1 --kinematics bicycle",
         "--kinematics", "bicycle"),
    case("motion-negative-seed", "motion solve --scenario ch6-s1 --seed -1", "seed"),
    case("motion-unknown-current", ["motion", "solve", "--start", WATER, "--goal", WATER_2,
                                    "--current", "warp:k=1"], "--current"),
    case("motion-map-missing", ["motion", "solve", "--start", WATER, "--goal", WATER_2,
                                "--map", "no_such.npz"], "no_such.npz", "does not exist"),
    case("motion-map-binary", ["motion", "solve", "--start", WATER, "--goal", WATER_2,
                               "--map", "bad.npz"], "bad.npz"),
    case("motion-set-inverted-depths", "motion solve --scenario ch6-s1 "
         "--set vehicle.depth_min=80 --set vehicle.depth_max=10", "depth_max", "depth_min"),
    case("motion-set-zero-population", "motion solve --scenario ch6-s1 --set pop_size=0",
         "pop_size"),
    case("motion-set-unknown-key", "motion solve --scenario ch6-s1 --set pop_sise=40",
         "pop_sise"),
    case("motion-config-zero-population",
         "motion solve --scenario ch6-s1 --config settings_zero_pop.toml", "pop_size"),
    # ---------------------------------------------------------------- currents
    case("motion-current-shear-overflow", ["motion", "solve", "--start", WATER, "--goal", WATER_2,
                                           "--current", "shear:k=1e308"], "--current", "k"),
    case("motion-netcdf-missing", ["motion", "solve", "--start", WATER, "--goal", WATER_2,
                                   "--current", "no_such.nc"], "no_such.nc", "does not exist"),
    case("motion-netcdf-not-netcdf", ["motion", "solve", "--start", WATER, "--goal", WATER_2,
                                      "--current", "binary.nc"], "binary.nc", "not a NetCDF"),
    case("motion-netcdf-no-velocity", ["motion", "solve", "--start", WATER, "--goal", WATER_2,
                                       "--current", "no_uv.nc"], "velocity", "thetao"),
    case("motion-netcdf-lon-unsorted", ["motion", "solve", "--start", WATER, "--goal", WATER_2,
                                        "--current", "lon_unsorted.nc"],
         "longitude", "monotonic"),
    case("motion-netcdf-all-nan", ["motion", "solve", "--start", WATER, "--goal", WATER_2,
                                   "--current", "all_nan.nc"], "uo", "NaN"),
    case("motion-netcdf-unknown-units", ["motion", "solve", "--start", WATER, "--goal", WATER_2,
                                         "--current", "furlongs.nc"], "uo", "furlongs"),
    case("motion-netcdf-start-on-land", ["motion", "solve", "--start", WATER, "--goal", WATER_2,
                                         "--current", "land_at_start.nc"],
         "start", "land of the current"),
    case("motion-netcdf-not-covering", ["motion", "solve", "--start", WATER, "--goal", WATER_2,
                                        "--current", "south_half.nc"],
         "leg", "9000", "not covered", "south_half.nc"),
    case("motion-netcdf-missing-variable", ["motion", "solve", "--start", WATER, "--goal",
                                            WATER_2, "--current", "good.nc:u=nope,v=vo"],
         "nope", "no such"),
    case("motion-netcdf-one-step-varying", ["motion", "solve", "--start", WATER, "--goal",
                                            WATER_2, "--current",
                                            "one_step.nc:time_varying=true"],
         "time", "one time step"),
    case("world-info-netcdf-no-path", "world info --config world_netcdf_no_path.toml",
         "current.path"),
    case("world-current-export-format", "world current export out.zarr --format zarr",
         "--format", "zarr"),
    case("run-forecast-without-netcdf", "run --forecast-current good.nc --no-plot",
         "--forecast-current", "NetCDF"),
    # ---------------------------------------------------------------- run
    case("run-config-missing", "run --config no_such.toml", "no_such.toml", "does not exist"),
    case("run-misspelt-key", "run --config run_misspelt.toml", "loop.objectiv", "unknown key"),
    case("run-wrong-type", "run --config run_wrong_type.toml", "network.budget"),
    case("run-budget-zero", "run --config run_budget_zero.toml", "network.budget"),
    case("run-inverted-node-range", "run --config run_nodes.toml", "nodes_max"),
    case("run-zero-iterations", "run --config run_iterations.toml", "loop.replan_iterations"),
    case("run-negative-vehicle-speed", "run --config run_world_speed.toml",
         "world.vehicle.speed"),
    case("run-unknown-solver-in-config", "run --config run_solver.toml", "no-such-solver"),
    case("run-unknown-mission-solver", "run --mission-solver no-such-solver --no-plot",
         "no-such-solver"),
    case("run-negative-seed", "run --seed -1 --no-plot", "seed"),
    case("run-out-is-file", "run --out somefile --no-plot", "--out", "somefile"),
    case("run-out-read-only", "run --out locked/run --no-plot", "--out", "locked",
         marks=(not_root,)),
    case("run-unknown-builtin-config", "run --config armpa_ch99", "armpa_ch99"),
    # ---------------------------------------------------------------- root
    case("root-unknown-command", "frobnicate", "frobnicate"),
]


@pytest.fixture(scope="module")
def netcdf_folder(tmp_path_factory, ocean) -> Path:
    """The catalogue's NetCDF files, written once."""
    folder = tmp_path_factory.mktemp("netcdf")
    _netcdf_files(folder, ocean)
    return folder


@pytest.fixture
def workdir(tmp_path, monkeypatch, netcdf_folder):
    """A working folder holding every bad file of the catalogue."""
    for name, data in _files().items():
        (tmp_path / name).write_bytes(data)
    for f in netcdf_folder.iterdir():
        shutil.copy(f, tmp_path / f.name)
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o555)
    monkeypatch.chdir(tmp_path)
    yield tmp_path
    locked.chmod(0o755)


def run_armpa(args: tuple[str, ...], cwd: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, COLUMNS="200", MPLBACKEND="Agg", NO_COLOR="1", TERM="dumb")
    return subprocess.run([*ARMPA, *args], cwd=cwd, capture_output=True, text=True,
                          timeout=300, env=env)


def test_catalogue_is_large():
    assert len(CASES) >= 40
    ids = [p.id for p in CASES]
    assert len(ids) == len(set(ids))
    commands = {p.values[0].args[0] for p in CASES}
    assert commands >= {"world", "mission", "motion", "run"}


@pytest.mark.parametrize("bad", CASES)
def test_bad_input_is_a_clear_error(bad: Case, workdir: Path):
    p = run_armpa(bad.args, workdir)
    out = p.stdout + p.stderr
    assert "Traceback" not in out, out
    assert p.returncode == 2, f"exit {p.returncode}\n{out}"
    message = p.stderr.strip()
    assert message, "nothing on stderr"
    assert "error" in message.lower(), message
    assert "[Errno" not in message, message
    assert len(message.splitlines()) <= 12, message
    for needle in bad.needles:
        assert needle in message, f"{needle!r} not in:\n{message}"


def test_debug_shows_the_traceback(workdir: Path):
    p = run_armpa(("--debug", "mission", "solve", "--network", "empty.json"), workdir)
    assert p.returncode != 0
    assert "Traceback" in p.stderr
