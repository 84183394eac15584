"""`armpa world` commands: inspect, draw and build maps and worlds."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from armpa_opt.cli.common import check_out_path, print_json
from armpa_opt.core.errors import ConfigError, InputError

app = typer.Typer(help="Maps, currents, obstacles and the vehicle.", no_args_is_help=True)

ConfigOpt = Annotated[
    str | None,
    typer.Option("--config", "-c", help="World formulation: a built-in name (whitsunday) or "
                 "a TOML file; default: the built-in Whitsunday world."),
]
SeedOpt = Annotated[int | None, typer.Option("--seed", help="Root seed (overrides the file).")]
JsonOpt = Annotated[bool, typer.Option("--json", help="Print one JSON object on stdout.")]


def _world(config: str | None, seed: int | None):
    from armpa_opt.core.resources import formulation_path
    from armpa_opt.world.world import default_world, load_world

    if seed is not None and not 0 <= seed < 2**32:
        raise ConfigError("--seed", f"must be an integer in [0, 2^32), got {seed}")
    if config is not None:
        return load_world(formulation_path(config), seed=seed)
    return default_world(seed=0 if seed is None else seed)


def _wrote(path: Path, as_json: bool, text: str = "", **facts) -> None:
    if as_json:
        print_json({"out": str(path), **facts})
    else:
        typer.echo(f"wrote {path}{': ' + text if text else ''}")


_out_path = check_out_path


@app.command()
def info(
    config: ConfigOpt = None,
    seed: SeedOpt = None,
    json: JsonOpt = False,
) -> None:
    """Print facts about a world: map size, land fraction, current, vehicle."""
    summary = _world(config, seed).summary()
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
    world = _world(config, seed)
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
    out: Annotated[Path, typer.Option("--out", "-o", help="Map file (.npz) to write.")] = Path(
        "armpa-out/map.npz"
    ),
    json: JsonOpt = False,
) -> None:
    """Rasterise the GSHHG coastline of a lon/lat window (needs the maps extra)."""
    from armpa_opt.world.coastline import extract_gshhg

    path = _out_path(out)
    grid = extract_gshhg(west, south, width_km, height_km, resolution, shallow_band)
    grid.save(path)
    _wrote(path, json, f"{grid.shape[0]}×{grid.shape[1]} cells, land "
           f"{grid.land_fraction:.1%}, shallow {grid.uncertain_fraction:.1%}",
           shape=list(grid.shape), land_fraction=grid.land_fraction,
           uncertain_fraction=grid.uncertain_fraction)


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
    out: Annotated[Path, typer.Option("--out", "-o", help="Map file (.npz) to write.")] = Path(
        "armpa-out/map.npz"
    ),
    json: JsonOpt = False,
) -> None:
    """Cluster a map image into coast / uncertain / water with k-means (book 6.1.1)."""
    from armpa_opt.world.imagemap import map_from_image

    path = _out_path(out)
    grid = map_from_image(image, resolution=resolution, seed=seed)
    grid.save(path)
    _wrote(path, json, f"{grid.shape[0]}×{grid.shape[1]} cells, land "
           f"{grid.land_fraction:.1%}, uncertain {grid.uncertain_fraction:.1%}",
           shape=list(grid.shape), land_fraction=grid.land_fraction,
           uncertain_fraction=grid.uncertain_fraction)
