"""Validated configuration of a world (the ``[world]`` part of a formulation TOML).

Every model forbids unknown keys and bounds its numbers, so a misspelt key
or an out-of-range value fails with the field's dotted path and its allowed
range (:func:`armpa_opt.core.config.validation_to_config_error`). The
world schema's defaults are the book's Whitsunday world, written out in
``formulations/whitsunday.toml``.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from armpa_opt.core.config import StrictModel, validation_to_config_error
from armpa_opt.core.errors import ConfigError
from armpa_opt.world.grid import MAX_CELLS
from armpa_opt.world.vehicle import Vehicle

MAP_KEYWORDS = ("whitsunday", "synthetic", "none", "image")

MAX_SNAPSHOTS = 10_000
"""Largest number of time snapshots of a vortex current (horizon / update period)."""


__all__ = [
    "CurrentConfig",
    "FixedObstacle",
    "MapConfig",
    "ObstacleConfig",
    "WorldConfig",
    "validation_to_config_error",  # the one loader's error conversion, re-exported
]

_Strict = StrictModel


class MapConfig(_Strict):
    """Where the map comes from.

    ``source`` is ``"whitsunday"`` (shipped GSHHG map), ``"synthetic"`` (seeded
    islands), ``"none"`` (open water of ``width_km × height_km``), ``"image"``
    (k-means pipeline on ``image``), or directly a path to an image file.
    """

    source: str = "whitsunday"
    image: str | None = None
    width_km: float = Field(10.0, gt=0.0, le=200.0)
    height_km: float = Field(10.0, gt=0.0, le=200.0)
    resolution: float = Field(10.0, gt=0.0, le=1000.0)
    land_fraction: float = Field(0.18, ge=0.0, le=0.95)
    smoothness: float = Field(400.0, gt=0.0, le=50_000.0)
    shallow_band: float = Field(40.0, ge=0.0, le=1000.0)
    origin: tuple[float, float] = (0.0, 0.0)
    seed: int | None = Field(None, ge=0)

    @model_validator(mode="after")
    def _image_given(self) -> MapConfig:
        if self.source == "image" and not self.image:
            raise ValueError("source = 'image' needs the key image = 'path/to/map.png'")
        if self.source == "" or self.source.isspace():
            raise ValueError(f"source must be one of {MAP_KEYWORDS} or an image path")
        if self.source in ("synthetic", "none"):
            cells = (self.width_km * 1e3 / self.resolution) * (self.height_km * 1e3
                                                               / self.resolution)
            if cells > MAX_CELLS:
                raise ValueError(
                    f"width_km × height_km at resolution {self.resolution:g} m makes "
                    f"{cells:,.0f} cells; at most {MAX_CELLS:,} are allowed"
                )
        return self

    @property
    def image_path(self) -> str | None:
        """The image to cluster, if the map comes from one."""
        if self.source == "image":
            return self.image
        return None if self.source in MAP_KEYWORDS else self.source


DATASET_NAMES = ("u", "v", "w", "depth", "time", "lon", "lat", "x", "y")
"""Keys of ``[current.variables]``: names of a dataset's velocity variables and coordinates."""

_NETCDF_KEYS = ("path", "variables", "start_time", "forecast", "time_varying")


class CurrentConfig(_Strict):
    """Which current field to build (``kind``) and its parameters.

    ``kind = "netcdf"`` reads an ocean-model dataset (SPEC 6.2): ``path`` (relative
    paths are resolved against the TOML file's folder), ``variables`` (names of the
    file's velocity variables and coordinates when they are not the CF ones the
    reader recognises), ``start_time`` (the dataset time of mission time 0; default:
    the data's first time), ``extrapolate`` (``"error"`` or ``"hold"`` the edge
    values outside the data), ``forecast`` (a second dataset of the same layout
    the planners plan on, while the world flies ``path``) and ``time_varying``
    (true: refuse a dataset of one time step; false: the steady current at mission
    time 0; default: as the data is).
    """

    kind: Literal["none", "uniform", "shear", "vortices", "netcdf"] = "vortices"
    u: float = Field(0.0, ge=-5.0, le=5.0)
    v: float = Field(0.0, ge=-5.0, le=5.0)
    w: float = Field(0.0, ge=-1.0, le=1.0)
    k: float = Field(0.001, ge=-0.1, le=0.1)
    count: int = Field(6, ge=1, le=50)
    layers: int = Field(3, ge=1, le=20)
    noise: float = Field(0.3, ge=0.0, le=5.0)
    layer_noise: float = Field(0.3, ge=0.0, le=5.0)
    update_period: float = Field(600.0, gt=0.0, le=86_400.0)
    horizon: float = Field(14_400.0, ge=0.0, le=864_000.0)
    speed_max: float = Field(1.0, gt=0.0, le=5.0)
    gamma: float = Field(0.02, ge=0.0, le=1.0)
    radius_min: float = Field(0.05, gt=0.0, le=1.0)
    radius_max: float = Field(0.15, gt=0.0, le=1.0)
    seed: int | None = Field(None, ge=0)
    path: str | None = None
    variables: dict[str, str] = Field(default_factory=dict)
    start_time: str | None = None
    extrapolate: Literal["error", "hold"] = "error"
    forecast: str | None = None
    time_varying: bool | None = None

    @model_validator(mode="after")
    def _radius_order(self) -> CurrentConfig:
        if self.radius_max < self.radius_min:
            raise ValueError(
                f"radius_max ({self.radius_max}) must be >= radius_min ({self.radius_min})"
            )
        if self.kind == "vortices" and self.horizon / self.update_period > MAX_SNAPSHOTS:
            raise ValueError(
                f"horizon / update_period makes {self.horizon / self.update_period:,.0f} "
                f"current snapshots; at most {MAX_SNAPSHOTS:,} are allowed"
            )
        self._check_dataset_keys()
        return self

    def _check_dataset_keys(self) -> None:
        """The NetCDF keys: given with ``kind = "netcdf"`` only, ``path`` required there."""
        if self.kind != "netcdf":
            given = [k for k in (*_NETCDF_KEYS, "extrapolate") if k in self.model_fields_set]
            if given:
                raise ConfigError(given[0], f"is a key of kind = 'netcdf' only (kind is "
                                  f"{self.kind!r})")
            return
        for key in ("path", "forecast"):
            value = getattr(self, key)
            if value is not None and not value.strip():
                raise ConfigError(key, "must be the path of a NetCDF file, got ''")
        if self.path is None:
            raise ConfigError("path", "kind = 'netcdf' needs the dataset's file, e.g. "
                              "path = 'hycom.nc'")
        for name, value in self.variables.items():
            if name not in DATASET_NAMES:
                raise ConfigError(f"variables.{name}", f"unknown name (known: "
                                  f"{', '.join(DATASET_NAMES)})")
            if not value.strip():
                raise ConfigError(f"variables.{name}", "must name a variable of the file")
        if self.start_time is not None:
            start_instant(self.start_time, "start_time")


def start_instant(text: str, field: str) -> np.datetime64:
    """An ISO-8601 date-time (``2024-03-01T06:00``; a zone offset is taken to UTC).

    Returns:
        The instant as ``datetime64[s]`` (UTC, as CF times are read).

    Raises:
        ConfigError: Naming ``field`` if ``text`` is not such a date-time.
    """
    from datetime import UTC, datetime

    try:
        value = datetime.fromisoformat(text.strip())
    except ValueError:
        raise ConfigError(field, f"expected an ISO date-time such as 2024-03-01T06:00, "
                          f"got {text!r}") from None
    if value.tzinfo is not None:
        value = value.astimezone(UTC).replace(tzinfo=None)
    return np.datetime64(value, "s")


class FixedObstacle(_Strict):
    """An obstacle placed by hand (static, or buoyant drifting from ``centre``)."""

    kind: Literal["static", "buoyant"] = "static"
    centre: tuple[float, float, float]
    radius: float = Field(gt=0.0, le=10_000.0)
    growth: float = Field(0.0, ge=0.0, le=10.0)
    velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)


class ObstacleConfig(_Strict):
    """Obstacles drawn per leg (6-4, 6-5), hand-placed ones, and the sonar."""

    n_static: int = Field(2, ge=0, le=100)
    n_buoyant: int = Field(2, ge=0, le=100)
    radius_min: float = Field(40.0, gt=0.0, le=5000.0)
    radius_max: float = Field(120.0, gt=0.0, le=5000.0)
    radius_sigma_max: float = Field(20.0, ge=0.0, le=1000.0)
    growth_max: float = Field(0.02, ge=0.0, le=10.0)
    self_speed_sigma: float = Field(0.3, ge=0.0, le=3.0)
    horizon: float = Field(3600.0, ge=0.0, le=864_000.0)
    sonar_range: float = Field(300.0, gt=0.0, le=20_000.0)
    sonar_noise: float = Field(5.0, ge=0.0, le=1000.0)
    fixed: list[FixedObstacle] = Field(default_factory=list)
    seed: int | None = Field(None, ge=0)

    @model_validator(mode="after")
    def _radius_order(self) -> ObstacleConfig:
        if self.radius_max < self.radius_min:
            raise ValueError(
                f"radius_max ({self.radius_max}) must be >= radius_min ({self.radius_min})"
            )
        return self


class WorldConfig(_Strict):
    """A whole world: map, current, obstacles, vehicle, and the root seed.

    Component seeds left unset are derived from ``seed`` with
    ``SeedSequence(seed).spawn(3)`` (map, current, obstacles).
    """

    seed: int = Field(0, ge=0)
    map: MapConfig = Field(default_factory=MapConfig)
    current: CurrentConfig = Field(default_factory=CurrentConfig)
    obstacles: ObstacleConfig = Field(default_factory=ObstacleConfig)
    vehicle: Vehicle = Field(default_factory=Vehicle)
