"""The World bundle: map + current + obstacles + vehicle, built from a validated config.

``load_world(path)`` reads a TOML file: either a file whose top level *is*
the world configuration (``formulations/whitsunday.toml``), or a larger
formulation with a ``[world]`` table (other top-level tables belong to other
layers and are ignored here). Relative image paths are resolved against the
TOML file's folder, and so are the paths of a ``kind = "netcdf"`` current.

A gridded current (SPEC 6.2) is read in the map's frame: on the Whitsunday map
its longitudes and latitudes are projected about the map's own south-west
corner (:data:`~armpa_opt.world.coastline.WHITSUNDAY`), so the current and
the coastline share one local frame; on a synthetic, open-water or image map
there is no geographic anchor and the data's south-west corner is the origin.
The current's land (its NaN cells) is merged into the map.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import ValidationError

from armpa_opt.core.config import read_model
from armpa_opt.core.errors import ConfigError, InputError
from armpa_opt.core.rng import as_generator, check_seed, spawn_seeds
from armpa_opt.world.coastline import WHITSUNDAY, GeoWindow, whitsunday_map
from armpa_opt.world.config import (
    CurrentConfig,
    MapConfig,
    WorldConfig,
    start_instant,
    validation_to_config_error,
)
from armpa_opt.world.current import (
    CurrentField,
    NoCurrent,
    ShearCurrent,
    UniformCurrent,
    VortexCurrent,
)
from armpa_opt.world.grid import GridMap
from armpa_opt.world.obstacles import (
    Obstacle,
    ObstacleSet,
    Sonar,
    drift_trajectory,
    generate_leg_obstacles,
)
from armpa_opt.world.vehicle import Vehicle


@dataclass(frozen=True, eq=False)
class World:
    """Everything the planners know about the operating field.

    Attributes:
        grid: The map (whole mission area).
        current: The ocean current (a pure function of points and time).
        obstacles: Obstacles present from the start (hand-placed ones).
        vehicle: Vehicle limits.
        sonar: The vehicle's obstacle sensor.
        config: The validated configuration the world was built from.
    forecast: A forecast of the current the planners plan on while the world
        flies :attr:`current` (``[current] forecast`` of a NetCDF world), or None.
    """

    grid: GridMap
    current: CurrentField
    obstacles: ObstacleSet
    vehicle: Vehicle
    sonar: Sonar
    config: WorldConfig
    forecast: CurrentField | None = None

    def leg_obstacles(self, a: object, b: object,
                      rng: int | np.random.Generator | None = None,
                      t0: float = 0.0) -> ObstacleSet:
        """Draw the configured uncertain obstacles for a leg ``a → b`` (6-4, 6-5).

        Args:
            a: Leg start ``(x, y, z)``.
            b: Leg end ``(x, y, z)``.
            rng: Seed or generator (default: derived from the world's seed).
            t0: Time the leg starts, seconds.
        """
        oc = self.config.obstacles
        if rng is None:
            rng = _component_seeds(self.config)[2]
        return generate_leg_obstacles(
            a, b, self.current, oc.n_static, oc.n_buoyant, as_generator(rng),
            grid=self.grid, t0=t0, horizon=oc.horizon,
            radius_range=(oc.radius_min, oc.radius_max),
            radius_sigma_max=oc.radius_sigma_max, growth_max=oc.growth_max,
            self_speed_sigma=oc.self_speed_sigma,
        )

    def summary(self) -> dict[str, Any]:
        """Scalar facts for ``armpa world info`` and reports."""
        xmin, xmax, ymin, ymax = self.grid.extent
        info: dict[str, Any] = {
            "map_source": self.config.map.source,
            "cells": list(self.grid.shape),
            "resolution": self.grid.resolution,
            "extent": [xmin, xmax, ymin, ymax],
            "land_fraction": round(self.grid.land_fraction, 4),
            "uncertain_fraction": round(self.grid.uncertain_fraction, 4),
            "water_fraction": round(self.grid.water_fraction, 4),
            "current": self.config.current.kind,
            "current_speed_max": round(self.current.speed_max_estimate(
                self.grid.extent, n=60), 3),
            "obstacles_fixed": len(self.obstacles),
            "obstacles_per_leg": [self.config.obstacles.n_static,
                                  self.config.obstacles.n_buoyant],
            "vehicle": self.vehicle.name,
            "vehicle_speed": self.vehicle.speed,
            "seed": self.config.seed,
        }
        if isinstance(self.current, VortexCurrent):
            info["vortices"] = self.current.n_vortices
            info["layers"] = self.current.n_layers
            info["snapshots"] = self.current.n_snapshots
            info["update_period"] = self.current.update_period
        if self.config.current.kind == "netcdf":
            info.update(_dataset_facts("current", self.current))
            if self.forecast is not None:
                info.update(_dataset_facts("forecast", self.forecast))
        return info


def _dataset_facts(prefix: str, field: Any) -> dict[str, Any]:
    """Where a gridded field comes from and what it covers (for :meth:`World.summary`)."""
    def rounded(values: Any) -> list[float]:
        return [round(float(v), 3) for v in values]

    return {
        f"{prefix}_source": str(field.source),
        f"{prefix}_extent": rounded(field.extent),
        f"{prefix}_depth_range": rounded(field.depth_range),
        f"{prefix}_time_range": rounded(field.time_range),
        f"{prefix}_land": bool(field.has_land),
    }


def _component_seeds(cfg: WorldConfig) -> tuple[int, int, int]:
    derived = spawn_seeds(cfg.seed, 3)
    return (
        cfg.map.seed if cfg.map.seed is not None else derived[0],
        cfg.current.seed if cfg.current.seed is not None else derived[1],
        cfg.obstacles.seed if cfg.obstacles.seed is not None else derived[2],
    )


def _build_map(cfg: WorldConfig, seed: int, base: Path | None) -> GridMap:
    from armpa_opt.world.imagemap import map_from_image
    from armpa_opt.world.synthetic import synthetic_map

    mc = cfg.map
    image = mc.image_path
    if image is not None:
        p = Path(image)
        if not p.is_absolute() and base is not None:
            p = base / p
        return map_from_image(p, mc.resolution, mc.origin, seed)
    if mc.source == "whitsunday":
        return whitsunday_map()
    if mc.source == "synthetic":
        return synthetic_map(mc.width_km * 1e3, mc.height_km * 1e3, resolution=mc.resolution,
                             land_fraction=mc.land_fraction, smoothness=mc.smoothness,
                             shallow_band=mc.shallow_band, seed=seed)
    return GridMap.all_water(mc.width_km * 1e3, mc.height_km * 1e3, mc.resolution)


MAX_CURRENT_SPEED = 100.0
"""Largest current speed a field may reach over the area it is used in, m/s.

Forty times the vehicle's speed and some twenty times the strongest ocean
currents: a field past it is a mistake (a shear rate in the wrong unit, a
fill value read as data), and far past it the planners' arithmetic overflows.
"""

_PEAK_PARAMETER = {"uniform": "u, v, w", "shear": "k", "vortices": "speed_max",
                   "netcdf": "path"}


def map_frame(map_config: MapConfig) -> GeoWindow | None:
    """The lon/lat window a map's local frame is anchored to (None without an anchor).

    Only the shipped Whitsunday map has one (:data:`~armpa_opt.world.coastline.WHITSUNDAY`);
    synthetic, open-water and image maps have their south-west corner at (0, 0)
    and no geographic position.
    """
    if map_config.source != "whitsunday":
        return None
    return whitsunday_window()


def whitsunday_window() -> GeoWindow:
    """The Whitsunday map's window as a :class:`~armpa_opt.world.coastline.GeoWindow`."""
    if isinstance(WHITSUNDAY, GeoWindow):
        return WHITSUNDAY
    w = WHITSUNDAY
    return GeoWindow(w["west"], w["south"], w["width_km"] * 1e3, w["height_km"] * 1e3)


def resolve_path(path: str | Path, base_dir: Path | None) -> Path:
    """``path``, resolved against ``base_dir`` when it is relative (as image paths are)."""
    p = Path(path).expanduser()
    if not p.is_absolute() and base_dir is not None:
        p = base_dir / p
    return p


def _setting(settings: str, key: str) -> str:
    """How a setting is named in errors: ``current.path`` in a file, ``--current`` on a CLI."""
    return settings if settings.startswith("-") else f"{settings}.{key}"


def is_netcdf(path: Path) -> bool:
    """Whether ``path`` starts like a NetCDF file: classic (``CDF`` + version 1, 2, 5) or HDF5.

    An HDF5 (NetCDF-4) signature may follow a user block of 512, 1024, 2048, … bytes.
    """
    hdf5 = b"\x89HDF\r\n\x1a\n"
    size = path.stat().st_size
    with open(path, "rb") as fh:
        head = fh.read(8)
        if head[:3] == b"CDF" and head[3:4] in (b"\x01", b"\x02", b"\x05"):
            return True
        offset = 0
        while offset + 8 <= size:
            fh.seek(offset)
            if fh.read(8) == hdf5:
                return True
            offset = 512 if offset == 0 else offset * 2
    return False


def open_dataset_current(
    path: str | Path, cc: CurrentConfig, *, frame: GeoWindow | None,
    bounds: tuple[float, float, float, float], depths: tuple[float, float],
    settings: str = "current", key: str = "path", base_dir: Path | None = None,
) -> CurrentField:
    """A gridded current read for ``bounds`` (SPEC 6.2); whether it covers them is the caller's.

    Args:
        path: The NetCDF file (relative: against ``base_dir``).
        cc: The ``[current]`` table (variable names, start time, extrapolation).
        frame: The map's geographic anchor (:func:`map_frame`), or None.
        bounds: ``(xmin, xmax, ymin, ymax)`` the field is read for, local metres.
        depths: Shallowest and deepest depth used, metres (the levels read, and so the
            land mask, are those around this range).
        settings: Name of the current's settings in errors: ``current`` (a TOML table,
            whose ``key`` holds the file) or a CLI option such as ``--current``.
        key: The table's key holding the file (``path`` or ``forecast``).
        base_dir: Folder of the TOML file the path came from.

    Raises:
        InputError: If the file is missing, not NetCDF or unusable.
        ConfigError: If a variable name or another setting is invalid.
    """
    from armpa_opt.world.gridded import open_current

    p = resolve_path(path, base_dir)
    if not p.exists():
        raise InputError(f"{_setting(settings, key)} {p}: file does not exist")
    if not p.is_file():
        raise InputError(f"{_setting(settings, key)} {p}: is a folder; give a NetCDF file")
    if not is_netcdf(p):
        raise InputError(f"{_setting(settings, key)} {p}: not a NetCDF file (no NetCDF-3 or "
                         f"NetCDF-4/HDF5 signature at its start)")
    start = (start_instant(cc.start_time, _setting(settings, "start_time"))
             if cc.start_time else None)
    try:
        current = open_current(p, variables=dict(cc.variables) or None, frame=frame,
                               start_time=start, extrapolate=cc.extrapolate, bounds=bounds,
                               depths=depths, time_varying=cc.time_varying)
    except ConfigError as exc:
        if settings.startswith("-"):
            raise ConfigError(settings, str(exc)) from None
        raise ConfigError(f"{settings}.{exc.field}",
                          str(exc).removeprefix(f"{exc.field}: ")) from None
    return current


def build_current(
    cc: CurrentConfig, *, extent: tuple[float, float, float, float],
    depths: tuple[float, float] = (0.0, 100.0), seed: int | None = None,
    frame: GeoWindow | None = None, base_dir: Path | None = None,
) -> CurrentField:
    """The current field a ``[current]`` table describes, for ``extent``.

    Args:
        cc: The validated ``[current]`` table.
        extent: ``(xmin, xmax, ymin, ymax)`` the field is used over (the map, or a
            leg's window): vortices are placed in it, a dataset is read for it.
            Whether a dataset covers it is :meth:`CurrentField.check_covers`' business,
            and :func:`check_current_speed` checks the field's speed over it.
        depths: Shallowest and deepest depth used, metres (vortex layers span
            ``[0, depths[1]]``).
        seed: Seed of a vortex field's draw.
        frame: The map's geographic anchor, for a dataset in lon/lat.
        base_dir: Folder against which a relative dataset path is resolved.

    Raises:
        InputError: If a dataset is missing or unreadable.
    """
    if cc.kind == "none":
        return NoCurrent()
    if cc.kind == "uniform":
        return UniformCurrent(cc.u, cc.v, cc.w)
    if cc.kind == "shear":
        return ShearCurrent(cc.k)
    if cc.kind == "netcdf":
        assert cc.path is not None  # the config refuses a netcdf current without a path
        return open_dataset_current(cc.path, cc, frame=frame, bounds=extent, depths=depths,
                                    base_dir=base_dir)
    return VortexCurrent.random(
        extent, n_vortices=cc.count, n_layers=cc.layers, depth_max=depths[1],
        horizon=cc.horizon, update_period=cc.update_period, noise=cc.noise,
        layer_noise=cc.layer_noise, speed_max=cc.speed_max,
        radius_range=(cc.radius_min, cc.radius_max), gamma=cc.gamma, seed=seed,
    )


def check_current_speed(current: CurrentField, extent: tuple[float, float, float, float],
                        depths: tuple[float, float], *, kind: str, field: str = "current",
                        what: str = "the map", n: int = 9) -> float:
    """Refuse a field faster than :data:`MAX_CURRENT_SPEED` anywhere over ``extent``.

    The field is sampled on an ``n × n`` grid over ``extent`` (its edges included,
    where a linear shear peaks) at both depths and t = 0, with floating-point
    warnings silenced: an overflow there is exactly what this reports, as one error
    instead of warnings from deep inside the planners.

    Returns:
        The largest horizontal speed found, m/s.

    Raises:
        ConfigError: Naming ``field`` and the parameter that sets the speed.
    """
    xmin, xmax, ymin, ymax = extent
    gx, gy = np.meshgrid(np.linspace(xmin, xmax, n), np.linspace(ymin, ymax, n))
    pts = np.concatenate([np.stack([gx, gy, np.full_like(gx, z)], -1).reshape(-1, 3)
                          for z in sorted(set(depths))])
    with np.errstate(all="ignore"):
        vel = np.asarray(current.sample(pts, 0.0), dtype=float)
        speed = np.sqrt(vel[:, 0] ** 2 + vel[:, 1] ** 2 + vel[:, 2] ** 2)
    peak = float(np.max(speed)) if np.all(np.isfinite(speed)) else math.inf
    if peak > MAX_CURRENT_SPEED:
        param = _PEAK_PARAMETER.get(kind, kind)
        name = f"{field}.{param.split(',')[0]}" if field == "current" else field
        shown = "overflows" if not math.isfinite(peak) else f"reaches {peak:.3g} m/s"
        raise ConfigError(
            name, f"the {kind} current ({param}) {shown} over {what} "
            f"x [{xmin:g}, {xmax:g}], y [{ymin:g}, {ymax:g}] m; at most "
            f"{MAX_CURRENT_SPEED:g} m/s is allowed")
    return peak


def _build_current(cfg: WorldConfig, grid: GridMap, seed: int, base_dir: Path | None
                   ) -> tuple[CurrentField, CurrentField | None]:
    """The world's current and, for a dataset with a ``forecast``, the forecast field.

    Both must cover the whole map at every depth the vehicle may dive to, from t = 0.
    """
    cc = cfg.current
    frame = map_frame(cfg.map)
    depths = (cfg.vehicle.depth_min, cfg.vehicle.depth_max)
    current = build_current(cc, extent=grid.extent, depths=depths, seed=seed, frame=frame,
                            base_dir=base_dir)
    forecast = None
    if cc.kind == "netcdf" and cc.forecast is not None:
        forecast = open_dataset_current(cc.forecast, cc, frame=frame, bounds=grid.extent,
                                        depths=depths, key="forecast", base_dir=base_dir)
    for name, field in (("current", current), ("current.forecast", forecast)):
        if field is not None:
            field.check_covers(grid.extent, depths, (0.0, 0.0), "the map")
            check_current_speed(field, grid.extent, depths, kind=cc.kind, field=name)
    return current, forecast


def _build_fixed_obstacles(cfg: WorldConfig, current: CurrentField) -> ObstacleSet:
    out = []
    for f in cfg.obstacles.fixed:
        if f.kind == "static":
            out.append(Obstacle.static(f.centre, f.radius, f.growth))
        else:
            times, centres = drift_trajectory(f.centre, current, 0.0, cfg.obstacles.horizon,
                                              f.velocity)
            out.append(Obstacle("buoyant", times, centres, f.radius, f.growth, 0.0))
    return ObstacleSet(out)


def build_world(config: WorldConfig | dict[str, Any] | None = None, *,
                base_dir: str | Path | None = None) -> World:
    """Build a :class:`World` from a validated config (or a plain dict of one).

    Args:
        config: The configuration; a dict is validated first, None means defaults.
        base_dir: Folder against which relative image and dataset paths are resolved.

    Raises:
        ConfigError: If a dict config has an unknown key or an out-of-range value, or
            the current is faster than :data:`MAX_CURRENT_SPEED` over the map.
        InputError: If a current dataset is missing, unreadable or does not cover
            the map.
    """
    if config is None:
        cfg = WorldConfig()
    elif isinstance(config, WorldConfig):
        cfg = config
    else:
        try:
            cfg = WorldConfig.model_validate(config)
        except ValidationError as exc:
            raise validation_to_config_error(exc, WorldConfig) from None
    map_seed, current_seed, _ = _component_seeds(cfg)
    base = Path(base_dir) if base_dir is not None else None
    grid = _build_map(cfg, map_seed, base)
    current, forecast = _build_current(cfg, grid, current_seed, base)
    if current.has_land:
        grid = current.merge_land(grid)  # no path may cross the current's NaN cells
    obstacles = _build_fixed_obstacles(cfg, current)
    sonar = Sonar(cfg.obstacles.sonar_range, cfg.obstacles.sonar_noise)
    return World(grid, current, obstacles, cfg.vehicle, sonar, cfg, forecast)


def read_world_config(path: str | Path) -> WorldConfig:
    """Read and validate the world configuration in a TOML file.

    Raises:
        InputError: If the file is missing or not valid TOML.
        ConfigError: If a key is unknown or a value out of range.
    """
    return read_model(path, WorldConfig, table="world")


def load_world(path: str | Path, seed: int | None = None) -> World:
    """Build the world described by a TOML file.

    Args:
        path: The TOML file (world keys at top level, or under ``[world]``).
        seed: Overrides the file's root ``seed`` when given.
    """
    cfg = read_world_config(path)
    if seed is not None:
        cfg = cfg.model_copy(update={"seed": check_seed(seed)})
    return build_world(cfg, base_dir=Path(path).parent)


def default_world(seed: int = 0) -> World:
    """The Whitsunday mission world: shipped map, vortex current, REMUS-100."""
    return build_world(WorldConfig(seed=check_seed(seed)))
