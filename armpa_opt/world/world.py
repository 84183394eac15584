"""The World bundle: map + current + obstacles + vehicle, built from a validated config.

``load_world(path)`` reads a TOML file: either a file whose top level *is*
the world configuration (``formulations/whitsunday.toml``), or a larger
formulation with a ``[world]`` table (other top-level tables belong to other
layers and are ignored here). Relative image paths are resolved against the
TOML file's folder.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import ValidationError

from armpa_opt.core.config import read_model
from armpa_opt.core.rng import as_generator, spawn_seeds
from armpa_opt.world.coastline import whitsunday_map
from armpa_opt.world.config import WorldConfig, validation_to_config_error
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
    """

    grid: GridMap
    current: CurrentField
    obstacles: ObstacleSet
    vehicle: Vehicle
    sonar: Sonar
    config: WorldConfig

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
        return info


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


def _build_current(cfg: WorldConfig, grid: GridMap, seed: int) -> CurrentField:
    cc = cfg.current
    if cc.kind == "none":
        return NoCurrent()
    if cc.kind == "uniform":
        return UniformCurrent(cc.u, cc.v, cc.w)
    if cc.kind == "shear":
        return ShearCurrent(cc.k)
    return VortexCurrent.random(
        grid.extent, n_vortices=cc.count, n_layers=cc.layers,
        depth_max=cfg.vehicle.depth_max, horizon=cc.horizon, update_period=cc.update_period,
        noise=cc.noise, layer_noise=cc.layer_noise, speed_max=cc.speed_max,
        radius_range=(cc.radius_min, cc.radius_max), gamma=cc.gamma, seed=seed,
    )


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
        base_dir: Folder against which relative image paths are resolved.

    Raises:
        ConfigError: If a dict config has an unknown key or an out-of-range value.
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
    grid = _build_map(cfg, map_seed, Path(base_dir) if base_dir is not None else None)
    current = _build_current(cfg, grid, current_seed)
    obstacles = _build_fixed_obstacles(cfg, current)
    sonar = Sonar(cfg.obstacles.sonar_range, cfg.obstacles.sonar_noise)
    return World(grid, current, obstacles, cfg.vehicle, sonar, cfg)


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
        cfg = cfg.model_copy(update={"seed": _check_seed(seed)})
    return build_world(cfg, base_dir=Path(path).parent)


def default_world(seed: int = 0) -> World:
    """The Whitsunday mission world: shipped map, vortex current, REMUS-100."""
    return build_world(WorldConfig(seed=_check_seed(seed)))


def _check_seed(seed: int) -> int:
    from armpa_opt.core.errors import ConfigError

    if not isinstance(seed, int | np.integer) or seed < 0:
        raise ConfigError("seed", f"must be an integer >= 0, got {seed!r}")
    return int(seed)
