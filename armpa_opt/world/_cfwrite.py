"""Writing any toolkit current as a CF-1.8 dataset; a synthetic forecast/truth pair (private)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from armpa_opt.core.errors import ConfigError, InputError
from armpa_opt.core.rng import as_generator
from armpa_opt.world.coastline import GeoWindow
from armpa_opt.world.current import CurrentField

if TYPE_CHECKING:  # xarray is imported where a dataset is read or written
    import xarray as xr

from armpa_opt.world._cfread import (
    FRAME_ATTRIBUTES,
    START_ATTRIBUTE,
    _eqc,
    _start_date,
)
from armpa_opt.world._gridfield import (
    _check_axis,
    _check_bounds,
)


def to_dataset(
    field: CurrentField, *, bounds: tuple[float, float, float, float],
    spacing: float | tuple[float, float], depths: object, times: object,
    frame: GeoWindow | None = None, start_time: object = None,
) -> xr.Dataset:
    """Sample any current field onto a grid, as a CF-1.8 dataset.

    Args:
        field: The field (``velocity`` is used, so a gridded field must cover the grid).
        bounds: ``(xmin, xmax, ymin, ymax)`` local metres; nodes on both edges.
        spacing: Largest node spacing, metres (or ``(dx, dy)``).
        depths: Depth levels, metres, increasing.
        times: Mission times, seconds, increasing.
        frame: With a frame: ``lon``/``lat`` degrees coordinates (the inverse projection)
            and the frame in the ``frame_*`` attributes; without: ``x``/``y`` metres.
        start_time: Date-time of mission time 0 (default 1970-01-01T00:00:00): the time
            coordinate is ``seconds since`` it, recorded in ``mission_start_time``.

    Returns:
        Variables ``u``, ``v`` (east, north) and ``w`` (CF upward, the negated toolkit
        w) on ``(time, depth, y, x)`` or ``(time, depth, lat, lon)``; land (a field's
        :meth:`~CurrentField.land_at`) is NaN.
    """
    if not isinstance(field, CurrentField):
        raise ConfigError("field", f"must be a CurrentField, got {type(field).__name__}")
    xmin, xmax, ymin, ymax = _check_bounds(bounds, "bounds")
    if not (xmax > xmin and ymax > ymin):
        raise ConfigError("bounds", f"need a positive area, got {bounds!r}")
    dx, dy = (spacing, spacing) if np.ndim(spacing) == 0 else tuple(spacing)  # type: ignore
    xs, ys = _nodes(xmin, xmax, dx, "spacing"), _nodes(ymin, ymax, dy, "spacing")
    zs = _check_axis("depths", depths, 1)
    ts = _check_axis("times", times, 1)
    gx, gy = np.meshgrid(xs, ys)
    pts = np.stack([np.broadcast_to(gx, (zs.size,) + gx.shape),
                    np.broadcast_to(gy, (zs.size,) + gx.shape),
                    np.broadcast_to(zs[:, None, None], (zs.size,) + gx.shape)], axis=-1)
    vel = np.stack([np.asarray(field.velocity(pts, float(t)), dtype=float) for t in ts])
    if field.has_land:
        vel[:, :, np.asarray(field.land_at(np.stack([gx, gy], axis=-1)))] = np.nan
    return _cf_dataset(xs, ys, zs, ts, vel[..., 0], vel[..., 1], vel[..., 2], frame=frame,
                       start_time=start_time, source=f"armpa_opt sample of {type(field).__name__}")


def export_netcdf(field: CurrentField, path: str | Path, **options: Any) -> Path:
    """Write :func:`to_dataset` of ``field`` to a NetCDF-4 file; the keywords of it."""
    ds = to_dataset(field, **options)
    out = Path(path)
    encoding = {n: {"_FillValue": None} for n in ds.coords}
    try:
        ds.to_netcdf(out, engine="netcdf4", encoding=encoding)
    except OSError as exc:
        raise InputError(f"{out}: cannot write ({exc})") from None
    return out


def _nodes(lo: float, hi: float, spacing: object, field: str) -> np.ndarray:
    try:
        h = float(spacing)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ConfigError(field, f"must be a spacing in metres, got {spacing!r}") from None
    if not (math.isfinite(h) and h > 0):
        raise ConfigError(field, f"must be > 0 metres, got {spacing!r}")
    return np.linspace(lo, hi, max(int(math.ceil((hi - lo) / h - 1e-9)) + 1, 2))


def _cf_dataset(xs, ys, zs, ts, u, v, w_down, *, frame: GeoWindow | None, start_time: object,
                source: str) -> xr.Dataset:
    """A CF-1.8 dataset of ``(nt, nz, ny, nx)`` velocities in the toolkit's frame."""
    import xarray as xr

    from armpa_opt.core.version import __version__

    start = "1970-01-01T00:00:00" if start_time is None else _start_date(
        start_time, "standard").isoformat()
    attrs = {"Conventions": "CF-1.8", "title": "ocean current", "source": source,
             "history": f"written by armpa_opt {__version__}", START_ATTRIBUTE: start}
    coords = {
        "time": ("time", np.asarray(ts, dtype=float),
                 {"standard_name": "time", "long_name": "time", "axis": "T",
                  "units": f"seconds since {start}", "calendar": "standard"}),
        "depth": ("depth", np.asarray(zs, dtype=float),
                  {"standard_name": "depth", "long_name": "depth below the sea surface",
                   "units": "m", "positive": "down", "axis": "Z"}),
    }
    if frame is None:
        hdims = ("y", "x")
        coords["y"] = ("y", ys, {"standard_name": "projection_y_coordinate", "axis": "Y",
                                 "long_name": "northing in the local frame", "units": "m"})
        coords["x"] = ("x", xs, {"standard_name": "projection_x_coordinate", "axis": "X",
                                 "long_name": "easting in the local frame", "units": "m"})
    else:
        if not isinstance(frame, GeoWindow):
            raise ConfigError("frame", f"must be a GeoWindow or None, got "
                              f"{type(frame).__name__}")
        p = _eqc(frame)
        x0, y0 = p(frame.west, frame.south)
        lon, _ = p(np.asarray(xs) + x0, np.full(len(xs), y0), inverse=True)
        _, lat = p(np.full(len(ys), x0), np.asarray(ys) + y0, inverse=True)
        hdims = ("lat", "lon")
        coords["lat"] = ("lat", np.asarray(lat), {"standard_name": "latitude", "axis": "Y",
                                                  "long_name": "latitude",
                                                  "units": "degrees_north"})
        coords["lon"] = ("lon", np.asarray(lon), {"standard_name": "longitude", "axis": "X",
                                                  "long_name": "longitude",
                                                  "units": "degrees_east"})
        attrs |= dict(zip(FRAME_ATTRIBUTES, map(float, (frame.west, frame.south, frame.width,
                                                        frame.height)), strict=True))
    dims = ("time", "depth", *hdims)
    data = {
        "u": (dims, u, {"standard_name": "eastward_sea_water_velocity",
                        "long_name": "eastward current", "units": "m s-1"}),
        "v": (dims, v, {"standard_name": "northward_sea_water_velocity",
                        "long_name": "northward current", "units": "m s-1"}),
    }
    if w_down is not None:
        data["w"] = (dims, -np.asarray(w_down), {"standard_name": "upward_sea_water_velocity",
                                                 "long_name": "upward current", "units": "m s-1"})
    return xr.Dataset(data, coords=coords, attrs=attrs)


# ====================================================================== synthetic data
M2_PERIOD = 44_714.0
"""Period of the principal lunar semi-diurnal tide M2, seconds (12.42 h)."""


def synthetic_pair(
    bounds: tuple[float, float, float, float] = (0.0, 10_000.0, 0.0, 10_000.0), *,
    depths: object = (0.0, 50.0, 100.0), times: object = tuple(range(0, 14_401, 3600)),
    seed: int | None = None, error_scale: float = 0.15, frame: GeoWindow | None = None,
    n: int = 30,
) -> tuple[xr.Dataset, xr.Dataset]:
    """A forecast and a "true" current over ``bounds``, as CF datasets (tests, demos).

    The forecast is an M2 tidal ellipse (0.4 m/s along-axis, weakening with depth)
    plus a steady Gaussian eddy (0.3 m/s peak, decaying with depth); an island
    (an ellipse near the middle) is NaN at every level and a shelf ring around it
    at the deepest level. The truth adds a smooth error: the flow of a
    streamfunction made of three seeded plane waves drifting slowly in time,
    scaled so that its RMS speed over the grid is ``error_scale`` m/s.

    Args:
        bounds: ``(xmin, xmax, ymin, ymax)`` local metres.
        depths: Depth levels, metres.
        times: Mission times, seconds.
        seed: Seed of the island, eddy and error field.
        error_scale: RMS speed of the forecast error, m/s.
        frame: Write ``lon``/``lat`` in this frame (see :func:`to_dataset`).
        n: Nodes per horizontal axis.
    """
    rng = as_generator(seed)
    xmin, xmax, ymin, ymax = _check_bounds(bounds, "bounds")
    if not (xmax > xmin and ymax > ymin):
        raise ConfigError("bounds", f"need a positive area, got {bounds!r}")
    if not (math.isfinite(error_scale) and error_scale >= 0):
        raise ConfigError("error_scale", f"must be >= 0 m/s, got {error_scale}")
    if int(n) < 2:
        raise ConfigError("n", f"need at least 2 nodes per axis, got {n}")
    zs, ts = _check_axis("depths", depths, 1), _check_axis("times", times, 1)
    xs, ys = np.linspace(xmin, xmax, int(n)), np.linspace(ymin, ymax, int(n))
    lx, ly = xmax - xmin, ymax - ymin
    T, Z, Y, X = np.meshgrid(ts, zs, ys, xs, indexing="ij")
    deep = max(float(zs[-1]), 1.0)

    # forecast: M2 tidal ellipse + a steady eddy (streamfunction ψ = Ψ e^{−r²/2σ²})
    phase = 2.0 * np.pi * T / M2_PERIOD + rng.uniform(0, 2 * np.pi)
    taper = (1.0 - 0.3 * Z / deep) * (1.0 + 0.2 * (X - xmin) / lx)
    u = 0.4 * taper * np.cos(phase)
    v = 0.15 * taper * np.sin(phase)
    ex, ey = xmin + rng.uniform(0.2, 0.4) * lx, ymin + rng.uniform(0.6, 0.8) * ly
    sigma = 0.15 * min(lx, ly)
    bump = 0.3 * math.exp(0.5) / sigma * np.exp(-((X - ex) ** 2 + (Y - ey) ** 2)
                                                / (2 * sigma**2) - Z / (2 * deep))
    u += bump * (Y - ey)
    v -= bump * (X - ex)

    # the error: curl of three drifting plane waves, RMS speed error_scale
    du, dv = np.zeros_like(u), np.zeros_like(u)
    for _ in range(3):
        k = 2 * np.pi * rng.uniform(0.5, 1.5, 2) / np.array([lx, ly]) * rng.choice([-1, 1], 2)
        arg = k[0] * X + k[1] * Y + rng.uniform(0, 2 * np.pi) + T * rng.normal(0, 2e-5)
        du -= k[1] * np.cos(arg)
        dv += k[0] * np.cos(arg)
    rms = math.sqrt(float(np.mean(du**2 + dv**2)))
    du, dv = du * (error_scale / rms), dv * (error_scale / rms)

    # land: an island at every level, a shelf ring around it at the deepest level
    cx, cy = xmin + rng.uniform(0.45, 0.65) * lx, ymin + rng.uniform(0.3, 0.5) * ly
    r = np.hypot((X - cx) / (0.12 * lx), (Y - cy) / (0.08 * ly))
    land = r < 1.0
    if zs.size > 1:
        land |= (r < 1.4) & (Z == zs[-1])
    out = []
    for a, b, label in ((u, v, "forecast"), (u + du, v + dv, "truth")):
        a, b = np.where(land, np.nan, a), np.where(land, np.nan, b)
        out.append(_cf_dataset(xs, ys, zs, ts, a, b, None, frame=frame, start_time=None,
                               source=f"armpa_opt synthetic_pair {label} (seed {seed})"))
    return out[0], out[1]
