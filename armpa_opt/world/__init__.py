"""The operating field: maps, ocean currents, obstacles with sensing, and the vehicle."""

from armpa_opt.world.coastline import (
    WHITSUNDAY,
    GeoWindow,
    MapDataUnavailableError,
    extract_gshhg,
    whitsunday_map,
)
from armpa_opt.world.config import (
    CurrentConfig,
    FixedObstacle,
    MapConfig,
    ObstacleConfig,
    WorldConfig,
)
from armpa_opt.world.current import (
    CurrentField,
    ForecastCurrent,
    NoCurrent,
    ShearCurrent,
    UniformCurrent,
    VortexCurrent,
    VortexLayers,
    lamb_oseen,
)
from armpa_opt.world.grid import LEG_WINDOW_SIZE, UNCERTAIN_MAX, WATER_MIN, GridMap
from armpa_opt.world.gridded import (
    GriddedCurrent,
    export_netcdf,
    open_current,
    synthetic_pair,
    to_dataset,
)
from armpa_opt.world.imagemap import map_from_image, render_map_image
from armpa_opt.world.obstacles import (
    Z98,
    Obstacle,
    ObstacleSet,
    Sonar,
    drift_trajectory,
    generate_leg_obstacles,
)
from armpa_opt.world.synthetic import synthetic_map
from armpa_opt.world.vehicle import REMUS_100, Vehicle
from armpa_opt.world.world import (
    World,
    build_world,
    default_world,
    load_world,
    read_world_config,
)

__all__ = [
    "LEG_WINDOW_SIZE",
    "REMUS_100",
    "UNCERTAIN_MAX",
    "WATER_MIN",
    "WHITSUNDAY",
    "Z98",
    "CurrentConfig",
    "CurrentField",
    "ForecastCurrent",
    "FixedObstacle",
    "GeoWindow",
    "GridMap",
    "GriddedCurrent",
    "MapConfig",
    "MapDataUnavailableError",
    "NoCurrent",
    "Obstacle",
    "ObstacleConfig",
    "ObstacleSet",
    "ShearCurrent",
    "Sonar",
    "UniformCurrent",
    "Vehicle",
    "VortexCurrent",
    "VortexLayers",
    "World",
    "WorldConfig",
    "build_world",
    "default_world",
    "drift_trajectory",
    "export_netcdf",
    "extract_gshhg",
    "generate_leg_obstacles",
    "lamb_oseen",
    "load_world",
    "map_from_image",
    "open_current",
    "read_world_config",
    "render_map_image",
    "synthetic_map",
    "synthetic_pair",
    "to_dataset",
    "whitsunday_map",
]
