"""`armpa world` commands: inspect, draw and build maps and worlds."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from armpa_opt.core.errors import InputError

app = typer.Typer(help="Maps, currents, obstacles and the vehicle.", no_args_is_help=True)

ConfigOpt = Annotated[
    Path | None,
    typer.Option("--config", "-c", help="World TOML (default: the built-in Whitsunday world)."),
]
SeedOpt = Annotated[int | None, typer.Option("--seed", help="Root seed (overrides the file).")]


def _world(config: Path | None, seed: int | None):
    from armpa_opt.world.world import default_world, load_world

    if config is not None:
        return load_world(config, seed=seed)
    return default_world(seed=0 if seed is None else seed)


def _out_path(out: Path) -> Path:
    parent = out.parent
    if parent and not parent.exists():
        parent.mkdir(parents=True, exist_ok=True)
    if out.is_dir():
        raise InputError(f"--out {out} is a folder; give a file name")
    return out


@app.command()
def info(
    config: ConfigOpt = None,
    seed: SeedOpt = None,
    json: Annotated[bool, typer.Option("--json", help="One JSON object on stdout.")] = False,
) -> None:
    """Print facts about a world: map size, land fraction, current, vehicle."""
    from armpa_opt.cli.common import print_json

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
) -> None:
    """Draw the map, the current and a few demo obstacles (book Figs 6.1, 6.7)."""
    import math

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from armpa_opt.world.plot import demo_leg, plot_world

    if not math.isfinite(time) or time < 0:
        raise InputError(f"--time must be a finite number >= 0, got {time}")
    world = _world(config, seed)
    a, b = demo_leg(world, seed=world.config.seed)
    obstacles = world.leg_obstacles(a, b)
    ax = plot_world(world, time, obstacles=obstacles, leg=(a, b), depth=depth)
    path = _out_path(out)
    ax.figure.savefig(path, dpi=130)
    plt.close(ax.figure)
    typer.echo(f"wrote {path}")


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
) -> None:
    """Rasterise the GSHHG coastline of a lon/lat window (needs the maps extra)."""
    from armpa_opt.world.coastline import extract_gshhg

    grid = extract_gshhg(west, south, width_km, height_km, resolution, shallow_band)
    path = _out_path(out)
    grid.save(path)
    typer.echo(f"wrote {path}: {grid.shape[0]}×{grid.shape[1]} cells, "
               f"land {grid.land_fraction:.1%}, shallow {grid.uncertain_fraction:.1%}")


@app.command("render-image")
def render_image(
    config: ConfigOpt = None,
    seed: SeedOpt = None,
    noise: Annotated[float, typer.Option(help="Pixel noise, RGB units.")] = 10.0,
    out: Annotated[Path, typer.Option("--out", "-o", help="PNG/JPEG to write.")] = Path(
        "armpa-out/map.png"
    ),
) -> None:
    """Render a world's map as a colour image (input for the k-means pipeline)."""
    from armpa_opt.world.imagemap import render_map_image

    world = _world(config, seed)
    path = _out_path(out)
    render_map_image(world.grid, path, noise=noise, seed=world.config.seed)
    typer.echo(f"wrote {path}")


@app.command("from-image")
def from_image(
    image: Annotated[Path, typer.Argument(help="PNG/JPEG map; one pixel per cell.")],
    resolution: Annotated[float, typer.Option(help="Metres per pixel.")] = 10.0,
    seed: Annotated[int, typer.Option(help="k-means seed.")] = 0,
    out: Annotated[Path, typer.Option("--out", "-o", help="Map file (.npz) to write.")] = Path(
        "armpa-out/map.npz"
    ),
) -> None:
    """Cluster a map image into coast / uncertain / water with k-means (book 6.1.1)."""
    from armpa_opt.world.imagemap import map_from_image

    grid = map_from_image(image, resolution=resolution, seed=seed)
    path = _out_path(out)
    grid.save(path)
    typer.echo(f"wrote {path}: {grid.shape[0]}×{grid.shape[1]} cells, "
               f"land {grid.land_fraction:.1%}, uncertain {grid.uncertain_fraction:.1%}")
