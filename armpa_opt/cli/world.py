"""`armpa world` commands: inspect, draw and build maps and worlds."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any

import typer

from armpa_opt.cli.common import (
    CURRENT_HELP,
    JsonOpt,
    check_out_path,
    command_group,
    option_names,
    print_json,
)
from armpa_opt.core.errors import InputError

app = command_group("Maps, currents, obstacles and the vehicle.")

ConfigOpt = Annotated[
    str | None,
    typer.Option("--config", "-c", help="World formulation: a built-in name (whitsunday) or "
                 "a TOML file; default: the built-in Whitsunday world."),
]
SeedOpt = Annotated[int | None, typer.Option("--seed", help="Root seed (overrides the file).")]
MapOutOpt = Annotated[Path, typer.Option("--out", "-o", help="Map file (.npz) to write.")]


CurrentOpt = Annotated[
    str | None,
    typer.Option("--current", help="Replace the world's current: " + CURRENT_HELP),
]


def _world(config: str | None, seed: int | None, current: str | None = None):
    """The world of ``--config`` (default: Whitsunday), ``--seed`` and ``--current``."""
    from armpa_opt._api import load_world
    from armpa_opt.core.resources import formulation_path
    from armpa_opt.core.rng import check_seed
    from armpa_opt.world.current_text import current_config, named_by_options

    check_seed(seed, "--seed", optional=True)
    path = formulation_path(config) if config is not None else None
    cc = current_config(current) if current is not None else None
    with named_by_options(current):
        return load_world(path, seed=seed, current=cc)


def _wrote(path: Path, as_json: bool, text: str = "", **facts) -> None:
    if as_json:
        print_json({"out": str(path), **facts})
    else:
        typer.echo(f"wrote {path}{': ' + text if text else ''}")


def _write_map(out: Path, as_json: bool, band: str, build: Callable[[], Any]) -> None:
    """Check ``out``, ``build`` the map, save it there and say so (size, land, ``band``)."""
    path = _out_path(out)
    grid = build()
    grid.save(path)
    _wrote(path, as_json, f"{grid.shape[0]}×{grid.shape[1]} cells, land "
           f"{grid.land_fraction:.1%}, {band} {grid.uncertain_fraction:.1%}",
           shape=list(grid.shape), land_fraction=grid.land_fraction,
           uncertain_fraction=grid.uncertain_fraction)


_out_path = check_out_path


@app.command()
def info(
    config: ConfigOpt = None,
    seed: SeedOpt = None,
    current: CurrentOpt = None,
    json: JsonOpt = False,
) -> None:
    """Print facts about a world: map size, land fraction, current, vehicle."""
    summary = _world(config, seed, current).summary()
    if json:
        print_json(summary)
        return
    width = max(len(k) for k in summary)
    for key, value in summary.items():
        typer.echo(f"{key:<{width}}  {value}")


@app.command()
def show(
    config: ConfigOpt = None,
    time: Annotated[float, typer.Option("--time", "-t", help="Time, seconds.")] = 0.0,
    seed: SeedOpt = None,
    depth: Annotated[float, typer.Option("--depth", help="Depth of the current slice, m.")] = 0.0,
    current: CurrentOpt = None,
    out: Annotated[Path, typer.Option("--out", "-o", help="Image file to write.")] = Path(
        "armpa-out/world.png"
    ),
    json: JsonOpt = False,
) -> None:
    """Draw the map, the current and a few demo obstacles (book Figs 6.1, 6.7)."""
    import math

    import matplotlib.pyplot as plt

    from armpa_opt.world.plot import demo_leg, plot_world

    if not math.isfinite(time) or time < 0:
        raise InputError(f"--time must be a finite number of seconds >= 0, got {time}")
    if not (math.isfinite(depth) and 0 <= depth <= 6000):
        raise InputError(f"--depth must be a depth in [0, 6000] m, got {depth}")
    path = _out_path(out)
    world = _world(config, seed, current)
    world.current.check_covers(world.grid.extent, (depth, depth), (time, time),
                               f"the map at --time {time:g} s, --depth {depth:g} m")
    a, b = demo_leg(world, seed=world.config.seed)
    obstacles = world.leg_obstacles(a, b)
    ax = plot_world(world, time, obstacles=obstacles, leg=(a, b), depth=depth)
    ax.figure.savefig(path, dpi=130)
    plt.close(ax.figure)
    _wrote(path, json)


@app.command()
def extract(
    west: Annotated[float, typer.Option(help="Longitude of the south-west corner, °E.")] = 148.86,
    south: Annotated[float, typer.Option(help="Latitude of the south-west corner, °N.")] = -20.32,
    width_km: Annotated[float, typer.Option("--width-km", help="East-west size, km.")] = 10.0,
    height_km: Annotated[float, typer.Option("--height-km", help="North-south size, km.")] = 10.0,
    resolution: Annotated[float, typer.Option(help="Cell size, metres.")] = 10.0,
    shallow_band: Annotated[float, typer.Option(help="Shallow band width, metres.")] = 40.0,
    out: MapOutOpt = Path("armpa-out/map.npz"),
    json: JsonOpt = False,
) -> None:
    """Rasterise the GSHHG coastline of a lon/lat window (needs the maps extra)."""
    from armpa_opt._api import extract_map

    _write_map(out, json, "shallow", lambda: extract_map(
        west, south, width_km=width_km, height_km=height_km, resolution=resolution,
        shallow_band=shallow_band))


@app.command("render-image")
def render_image(
    config: ConfigOpt = None,
    seed: SeedOpt = None,
    noise: Annotated[float, typer.Option(help="Pixel noise, RGB units.")] = 10.0,
    out: Annotated[Path, typer.Option("--out", "-o", help="PNG/JPEG to write.")] = Path(
        "armpa-out/map.png"
    ),
    json: JsonOpt = False,
) -> None:
    """Render a world's map as a colour image (input for the k-means pipeline)."""
    import math

    from armpa_opt.world.imagemap import render_map_image

    if not (math.isfinite(noise) and noise >= 0):
        raise InputError(f"--noise must be a finite number >= 0 (RGB units), got {noise}")
    path = _out_path(out)
    world = _world(config, seed)
    render_map_image(world.grid, path, noise=noise, seed=world.config.seed)
    _wrote(path, json)


@app.command("from-image")
def from_image(
    image: Annotated[Path, typer.Argument(help="PNG/JPEG map; one pixel per cell.")],
    resolution: Annotated[float, typer.Option(help="Metres per pixel.")] = 10.0,
    seed: Annotated[int, typer.Option(help="k-means seed.")] = 0,
    out: MapOutOpt = Path("armpa-out/map.npz"),
    json: JsonOpt = False,
) -> None:
    """Cluster a map image into coast / uncertain / water with k-means (book 6.1.1)."""
    from armpa_opt._api import cluster_map_image

    _write_map(out, json, "uncertain",
               lambda: cluster_map_image(image, resolution=resolution, seed=seed))


# ---------------------------------------------------------------- world current

current_app = command_group("The world's ocean current as a dataset.")
app.add_typer(current_app, name="current")

EXPORT_OPTIONS = option_names("format", "spacing", "depths", "times", "horizon", "step",
                              "lonlat", "metres")
"""What :func:`armpa_opt.export_current`'s errors call its arguments here: the options."""


@current_app.command("export")
def export_current(
    out: Annotated[Path, typer.Argument(help="File to write (e.g. current.nc).")],
    config: ConfigOpt = None,
    seed: SeedOpt = None,
    current: CurrentOpt = None,
    fmt: Annotated[str, typer.Option("--format", help="File format: netcdf.")] = "netcdf",
    spacing: Annotated[float, typer.Option("--spacing", help="Grid spacing, m.")] = 100.0,
    depths: Annotated[
        str | None,
        typer.Option("--depths", help="Depths, m, e.g. 0,50,100 (default: the vortex "
                     "layers, or the vehicle's depth range)."),
    ] = None,
    times: Annotated[
        str | None, typer.Option("--times", help="Times, s, e.g. 0,600,1200.")
    ] = None,
    horizon: Annotated[
        float | None,
        typer.Option("--horizon", help="Last time, s (default: the vortex field's horizon)."),
    ] = None,
    step: Annotated[
        float | None,
        typer.Option("--step", help="Time step, s (default: the vortex update period)."),
    ] = None,
    lonlat: Annotated[
        bool | None,
        typer.Option("--lonlat/--metres", help="Coordinates: lon/lat (needs a map with a "
                     "geographic anchor, the Whitsunday map) or x/y metres (default: lon/lat "
                     "where the map has an anchor)."),
    ] = None,
    json: JsonOpt = False,
) -> None:
    """Write the world's current on a regular grid as a CF NetCDF file (SPEC 6.2)."""
    from armpa_opt import _api

    path = _out_path(out, "OUT")
    world = _world(config, seed, current)
    done = _api.export_current(world, path, format=fmt, spacing=spacing, depths=depths,
                               times=times, horizon=horizon, step=step, lonlat=lonlat,
                               names=EXPORT_OPTIONS)
    _wrote(path, json, f"{world.config.current.kind} current, {done.coordinates}, "
           f"{len(done.depths)} depths, {len(done.times)} times", coordinates=done.coordinates,
           depths=list(done.depths), times=list(done.times), spacing=spacing, nodes=done.nodes)
