"""Small ocean-model files for the command-line tests, written with xarray.

They are laid out as the products users download: HYCOM (``water_u/water_v`` on
``time, depth, lat, lon``, longitudes 0…360), CMEMS (``uo/vo`` on ``time, depth,
latitude, longitude``) and a projected one (``u/v`` on ``x, y`` metres). The
lon/lat files cover the Whitsunday map (south-west corner 148.86° E, 20.32° S,
10 × 10 km) with a margin; 20 × 20 nodes, 2 depths, 3 hourly steps.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

WEST, SOUTH = 148.86, -20.32
LON = np.linspace(148.85, 148.97, 20)  # the map spans 148.860-148.956 E
LAT = np.linspace(-20.33, -20.22, 20)  # and 20.320-20.230 S
DEPTHS = np.array([0.0, 100.0])
HOURS = np.array([0.0, 1.0, 2.0])


def flow(lon: np.ndarray, lat: np.ndarray, hours: np.ndarray = HOURS,
         depths: np.ndarray = DEPTHS) -> tuple[np.ndarray, np.ndarray]:
    """A smooth current (0.2-0.5 m/s) on ``(time, depth, lat, lon)``."""
    t, z, la, lo = np.meshgrid(hours, depths, lat, lon, indexing="ij")
    sx = (lo - lo.min()) / np.ptp(lo)
    sy = (la - la.min()) / np.ptp(la)
    taper = 1.0 - 0.3 * z / 100.0
    u = taper * (0.3 + 0.1 * np.sin(2 * np.pi * sy) + 0.02 * t)
    v = taper * (0.1 * np.cos(2 * np.pi * sx) - 0.05 * t)
    return u, v


class Ocean:
    """Writers of the small datasets; each returns the file's path."""

    LON, LAT, DEPTHS, HOURS = LON, LAT, DEPTHS, HOURS
    flow = staticmethod(flow)

    @staticmethod
    def cmems(path: Path, *, lon: np.ndarray = LON, lat: np.ndarray = LAT,
              u: np.ndarray | None = None, v: np.ndarray | None = None,
              u_attrs: dict | None = None) -> Path:
        """CMEMS layout: ``uo/vo`` in m s-1 on ``time, depth, latitude, longitude``."""
        import xarray as xr

        uu, vv = flow(np.sort(lon), lat)
        uu = uu if u is None else u
        vv = vv if v is None else v
        attrs_u = {"standard_name": "eastward_sea_water_velocity", "units": "m s-1",
                   **(u_attrs or {})}
        dims = ("time", "depth", "latitude", "longitude")
        ds = xr.Dataset(
            {"uo": (dims, uu, attrs_u),
             "vo": (dims, vv, {"standard_name": "northward_sea_water_velocity",
                               "units": "m s-1"})},
            coords={
                "time": ("time", HOURS + 24 * 27_000.0,
                         {"units": "hours since 1950-01-01", "calendar": "standard",
                          "standard_name": "time", "axis": "T"}),
                "depth": ("depth", DEPTHS, {"units": "m", "positive": "down",
                                            "standard_name": "depth"}),
                "latitude": ("latitude", lat, {"units": "degrees_north",
                                               "standard_name": "latitude"}),
                "longitude": ("longitude", lon, {"units": "degrees_east",
                                                 "standard_name": "longitude"}),
            },
        )
        ds.to_netcdf(path)
        return path

    @staticmethod
    def hycom(path: Path, *, lon: np.ndarray = LON % 360.0, lat: np.ndarray = LAT) -> Path:
        """HYCOM layout: ``water_u/water_v`` in m/s on ``time, depth, lat, lon`` (0…360)."""
        import xarray as xr

        uu, vv = flow(lon, lat)
        dims = ("time", "depth", "lat", "lon")
        ds = xr.Dataset(
            {"water_u": (dims, uu, {"units": "m/s", "long_name": "Eastward Water Velocity"}),
             "water_v": (dims, vv, {"units": "m/s", "long_name": "Northward Water Velocity"})},
            coords={
                "time": ("time", HOURS + 210_000.0,
                         {"units": "hours since 2000-01-01 00:00:00", "calendar": "standard"}),
                "depth": ("depth", DEPTHS, {"units": "m", "positive": "down"}),
                "lat": ("lat", lat, {"units": "degrees_north"}),
                "lon": ("lon", lon, {"units": "degrees_east"}),
            },
        )
        ds.to_netcdf(path)
        return path

    @staticmethod
    def metres(path: Path, u, v, *, x: np.ndarray, y: np.ndarray, seconds: np.ndarray,
               depths: np.ndarray = DEPTHS) -> Path:
        """A projected dataset: ``u/v`` (``(time, depth, y, x)`` arrays) on x/y metres."""
        import xarray as xr

        dims = ("time", "depth", "y", "x")
        ds = xr.Dataset(
            {"u": (dims, u, {"standard_name": "eastward_sea_water_velocity", "units": "m s-1"}),
             "v": (dims, v, {"standard_name": "northward_sea_water_velocity",
                             "units": "m s-1"})},
            coords={
                "time": ("time", seconds, {"units": "seconds since 2024-01-01",
                                           "calendar": "standard"}),
                "depth": ("depth", depths, {"units": "m", "positive": "down"}),
                "y": ("y", y, {"units": "m", "standard_name": "projection_y_coordinate"}),
                "x": ("x", x, {"units": "m", "standard_name": "projection_x_coordinate"}),
            },
        )
        ds.to_netcdf(path)
        return path


@pytest.fixture(scope="session")
def ocean() -> type[Ocean]:
    """The dataset writers (:class:`Ocean`)."""
    return Ocean
