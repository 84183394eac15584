"""Seeded procedural island maps for Monte Carlo variety.

White Gaussian noise is smoothed with ``scipy.ndimage.gaussian_filter`` (the
smoothing length sets the island size) and thresholded at the quantile that
gives the requested land fraction; the shallow band is added as for the real
coastline.
"""

from __future__ import annotations

import math

import numpy as np

from armpa_opt.core.errors import ConfigError
from armpa_opt.core.rng import as_generator
from armpa_opt.world.coastline import SHALLOW_BAND, values_from_land
from armpa_opt.world.grid import GridMap


def synthetic_map(width: float = 10_000.0, height: float = 10_000.0, *,
                  resolution: float = 10.0, land_fraction: float = 0.18,
                  smoothness: float = 400.0, shallow_band: float = SHALLOW_BAND,
                  seed: int | np.random.Generator | None = 0) -> GridMap:
    """A random archipelago.

    Args:
        width: East-west size, metres.
        height: North-south size, metres.
        resolution: Cell side, metres.
        land_fraction: Target fraction of land cells, in [0, 0.95].
        smoothness: Standard deviation of the Gaussian smoothing, metres (island scale).
        shallow_band: Width of the shallow band next to land, metres.
        seed: Seed or generator.

    Raises:
        ConfigError: If a size or fraction is out of range.
    """
    for name, value in (("width", width), ("height", height), ("resolution", resolution),
                        ("smoothness", smoothness)):
        if not (math.isfinite(value) and value > 0):
            raise ConfigError(name, f"must be > 0, got {value}")
    if not 0.0 <= land_fraction <= 0.95:
        raise ConfigError("land_fraction", f"must be in [0, 0.95], got {land_fraction}")
    nx = max(int(round(width / resolution)), 1)
    ny = max(int(round(height / resolution)), 1)
    rng = as_generator(seed)
    noise = rng.standard_normal((ny, nx))
    from scipy import ndimage  # (loaded when a synthetic map is drawn)

    field = ndimage.gaussian_filter(noise, sigma=smoothness / resolution, mode="reflect")
    if land_fraction <= 0.0:
        land = np.zeros((ny, nx), dtype=bool)
    else:
        land = field > np.quantile(field, 1.0 - land_fraction)
    return GridMap(values_from_land(land, resolution, shallow_band), (0.0, 0.0), resolution)
