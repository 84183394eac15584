"""Reading CF NetCDF currents into a :class:`~armpa_opt.world.gridded.GriddedCurrent` (private).

Finds the velocity variables and coordinates by their CF attributes or common
names, projects longitudes and latitudes onto the map's frame (pyproj), decodes
times and units, and cuts the data to what is needed before loading it.
"""

from __future__ import annotations

import datetime as _dt
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from armpa_opt.core.errors import ConfigError, InputError
from armpa_opt.world.coastline import EARTH_RADIUS, GeoWindow

if TYPE_CHECKING:  # xarray is imported where a dataset is read or written
    import xarray as xr

from armpa_opt.world._gridfield import (
    EXTRAPOLATE,
    GriddedCurrent,
    _cells,
    _check_bounds,
    _check_range_pair,
)

_VELOCITY_STANDARD_NAMES = (
    ("eastward_sea_water_velocity", "northward_sea_water_velocity"),
    ("surface_eastward_sea_water_velocity", "surface_northward_sea_water_velocity"),
    ("baroclinic_eastward_sea_water_velocity", "baroclinic_northward_sea_water_velocity"),
    ("barotropic_eastward_sea_water_velocity", "barotropic_northward_sea_water_velocity"),
    ("eastward_sea_water_velocity_due_to_tides", "northward_sea_water_velocity_due_to_tides"),
    ("eastward_sea_water_velocity_assuming_no_tide",
     "northward_sea_water_velocity_assuming_no_tide"),
)
_VELOCITY_NAMES = (("water_u", "water_v"), ("uo", "vo"), ("utotal", "vtotal"), ("u", "v"))
_W_STANDARD_NAME = "upward_sea_water_velocity"
_W_NAMES = ("wo", "water_w", "w")
COORDINATE_KEYS = ("time", "depth", "lon", "lat", "x", "y")
"""Coordinate keys of ``variables=`` (with ``u``, ``v``, ``w`` for the velocities)."""
_COORD_NAMES = {
    "time": ("time", "time_counter", "ocean_time", "t", "times"),
    "depth": ("depth", "lev", "level", "z", "deptht", "depthu", "depthv", "depthw", "s_rho"),
    "lon": ("lon", "longitude", "nav_lon", "long", "lons"),
    "lat": ("lat", "latitude", "nav_lat", "lats"),
    "x": ("x", "xc", "easting"),
    "y": ("y", "yc", "northing"),
}
_DEG_EAST = {"degrees_east", "degree_east", "degree_e", "degrees_e", "degreee", "degreese"}
_DEG_NORTH = {"degrees_north", "degree_north", "degree_n", "degrees_n", "degreen", "degreesn"}
_SPEEDS = {"m/s": 1.0, "ms-1": 1.0, "cm/s": 0.01, "cms-1": 0.01, "mm/s": 0.001, "mms-1": 0.001,
           "knots": 0.514444, "knot": 0.514444, "kt": 0.514444, "kts": 0.514444, "kn": 0.514444}
_LENGTHS = {"": 1.0, "m": 1.0, "km": 1000.0, "cm": 0.01}
_TIME_STEPS = {"s": 1.0, "sec": 1.0, "second": 1.0, "seconds": 1.0, "min": 60.0,
               "minute": 60.0, "minutes": 60.0, "h": 3600.0, "hr": 3600.0, "hour": 3600.0,
               "hours": 3600.0, "day": 86400.0, "days": 86400.0}
START_ATTRIBUTE = "mission_start_time"
"""Global attribute :func:`to_dataset` writes: the date-time of mission time 0."""
FRAME_ATTRIBUTES = ("frame_west", "frame_south", "frame_width", "frame_height")
"""Global attributes :func:`to_dataset` writes with a frame: its :class:`GeoWindow`."""


@dataclass(frozen=True)
class _Coord:
    """One axis of the velocity variables: its role, dimension and raw 1-D values."""

    role: str
    dim: str
    name: str
    values: np.ndarray
    attrs: Mapping


def open_current(source: object, **options: Any) -> GriddedCurrent:
    """Read a gridded current from an xarray Dataset or a NetCDF file (SPEC 6.2).

    Args:
        source: An ``xarray.Dataset`` or the path of a NetCDF file (opened lazily).
        **options: Keywords of :func:`read_dataset` (``variables``,
            ``frame``, ``start_time``, ``extrapolate``, ``bounds``, ``time_window``,
            ``depths``, ``time_varying``).

    Raises:
        InputError: If the file is missing or not NetCDF, or the data is unusable.
        ConfigError: If an option is invalid.
    """
    import xarray as xr

    if isinstance(source, xr.Dataset):
        return read_dataset(source, **options)
    if not isinstance(source, str | Path):
        raise ConfigError("source", f"expected an xarray Dataset or a NetCDF path, got "
                          f"{type(source).__name__}")
    path = Path(source)
    with _open(path) as ds:
        return read_dataset(ds, **options)


def parse_current_spec(spec: str) -> tuple[str, dict[str, str]]:
    """``"FILE.nc:u=NAME,v=NAME,depth=NAME"`` → ``("FILE.nc", {"u": NAME, ...})``.

    Raises:
        ConfigError: If a name is given twice, empty or not one of ``u, v, w`` and
            :data:`COORDINATE_KEYS`.
    """
    path, sep, tail = spec.rpartition(":")
    if not sep or "=" not in tail:
        return spec, {}
    names: dict[str, str] = {}
    for item in tail.split(","):
        key, eq, value = (s.strip() for s in item.partition("="))
        if not eq or not value or key in names:
            raise ConfigError("variables", f"expected KEY=NAME pairs separated by commas, got "
                              f"{tail!r}")
        names[key] = value
    _check_variables(names)
    return path, names


def _open(path: Path) -> xr.Dataset:
    """Open ``path`` lazily (dask-backed), times decoded with cftime where numpy cannot."""
    import xarray as xr

    if not path.exists():
        raise InputError(f"{path}: file does not exist")
    if not path.is_file():
        raise InputError(f"{path}: is a folder; give a NetCDF file")
    reasons = []
    for engine in ("netcdf4", "h5netcdf"):
        try:
            try:
                return xr.open_dataset(path, engine=engine, chunks={}, decode_timedelta=False,
                                       decode_times=xr.coders.CFDatetimeCoder(use_cftime=None))
            except ValueError:  # undecodable time units: read them as numbers, say why below
                return xr.open_dataset(path, engine=engine, chunks={}, decode_timedelta=False,
                                       decode_times=False)
        except (OSError, ValueError, ImportError) as exc:
            reasons.append(f"{engine}: {str(exc).splitlines()[0] if str(exc) else type(exc)}")
    raise InputError(f"{path}: not a NetCDF file ({'; '.join(reasons)})")


def read_dataset(
    ds: xr.Dataset, *, variables: Mapping[str, str | None] | None = None,
    frame: GeoWindow | None = None, start_time: object = None, extrapolate: str = "error",
    bounds: tuple[float, float, float, float] | None = None,
    time_window: tuple[float, float] | None = None,
    depths: tuple[float, float] | None = None, time_varying: bool | None = None,
) -> GriddedCurrent:
    """A gridded current from a CF dataset, only the part needed loaded.

    Args:
        ds: The dataset (lazy or in memory).
        variables: Names that are not found automatically: ``u``, ``v``, ``w`` (None:
            no vertical velocity) and the coordinates ``time``, ``depth``, ``lon``,
            ``lat``, ``x``, ``y``.
        frame: The map's geographic anchor; None: the dataset's ``frame_*``
            attributes (see :func:`to_dataset`), else a window on the data's
            south-west corner.
        start_time: Date-time of mission time 0 (string, ``datetime64``, datetime,
            cftime); default: the dataset's ``mission_start_time`` attribute, else
            its first time step.
        extrapolate: ``"error"`` or ``"hold"`` (see :class:`GriddedCurrent`).
        bounds: ``(xmin, xmax, ymin, ymax)`` local metres to load (plus one cell).
        time_window: ``(t0, t1)`` mission seconds to load (plus one step).
        depths: ``(zmin, zmax)`` metres to load (plus one level); the land mask is
            taken over the loaded levels only.
        time_varying: False: the steady current at mission time 0 (interpolated in
            time); True: refuse a single time step; None: as the data is.

    Raises:
        InputError: Naming the variable or coordinate that cannot be used.
        ConfigError: If an option is invalid.
    """
    names = _check_variables(variables or {})
    if extrapolate not in EXTRAPOLATE:
        raise ConfigError("extrapolate", f"must be one of {', '.join(EXTRAPOLATE)}, got "
                          f"{extrapolate!r}")
    if frame is not None and not isinstance(frame, GeoWindow):
        raise ConfigError("frame", f"must be a GeoWindow or None, got {type(frame).__name__}")
    if time_varying not in (None, True, False):
        raise ConfigError("time_varying", f"must be True, False or None, got {time_varying!r}")
    uname, vname, wname, notes = _find_velocity(ds, names)
    coords = _find_coords(ds, uname, [n for n in (vname, wname) if n], names)
    frame, axes = _local_axes(ds, coords, frame, start_time, time_varying)
    roles = {"x": "lon", "y": "lat"} if "lon" in coords else {"x": "x", "y": "y"}
    roles |= {"z": "depth", "t": "time"}

    # subset before loading: the nodes covering the windows, one more on each side
    windows = {}
    if bounds is not None:
        xmin, xmax, ymin, ymax = _check_bounds(bounds, "bounds")
        windows |= {"x": (xmin, xmax), "y": (ymin, ymax)}
    if depths is not None:
        windows["z"] = _check_range_pair(depths, "depths")
    if time_varying is False:
        windows["t"] = (0.0, 0.0)
    elif time_window is not None:
        windows["t"] = _check_range_pair(time_window, "time_window")
    select: dict[str, Any] = {}
    for a, v in axes.items():
        c = coords[roles[a]]
        idx = _sort_order(c, v)
        if a in windows:
            lo, hi = windows[a]
            if a == "z":  # above the top level holds: only the deep end can miss the data
                lo, hi = max(lo, v.min()), max(hi, v.min())
            # a single level or step holds everywhere; x, y must always overlap
            strict = v.size > 1 and (a in "xy" or extrapolate == "error")
            idx = idx[_window(v[idx], lo, hi, a, strict)]
        select[c.dim] = _indexer(idx)
        axes[a] = v[idx]
    dims = [coords[roles[a]].dim for a in ("t", "z", "y", "x") if a in axes]
    select |= {d: 0 for d in ds[uname].dims if d not in dims}  # size-1 extra dims: dropped

    tables = {}
    for comp, name in (("u", uname), ("v", vname), ("w", wname)):
        if name is not None:
            tables[comp] = _load(ds[name], select, dims, comp, notes, cut=bool(windows))
            if "t" not in axes:
                tables[comp] = tables[comp][None]
            if "z" not in axes:
                tables[comp] = tables[comp][:, None]
    t = axes.get("t", np.zeros(1))
    if time_varying is False and t.size > 1:
        tables, t = _at_time_zero(tables, t, extrapolate)
    desc = f"{ds.encoding.get('source') or 'dataset'}: u={uname}, v={vname}, w={wname or 'none'}"
    return GriddedCurrent(axes["x"], axes["y"], axes.get("z", np.zeros(1)), t, tables["u"],
                          tables["v"], tables.get("w"), extrapolate=extrapolate, frame=frame,
                          source="; ".join([desc, *notes]))


def _local_axes(ds: xr.Dataset, coords: dict[str, _Coord], frame: GeoWindow | None,
                start_time: object, time_varying: bool | None
                ) -> tuple[GeoWindow | None, dict[str, np.ndarray]]:
    """The frame and every axis in local units (metres, mission seconds), as in the data."""
    axes: dict[str, np.ndarray] = {}
    if "lon" in coords:
        frame, axes["x"], axes["y"] = _project(coords["lon"], coords["lat"],
                                               frame or _frame_attrs(ds))
    else:
        for role in ("x", "y"):
            axes[role] = _length(coords[role]) * coords[role].values.astype(float)
    if "depth" in coords:
        axes["z"] = _depth(coords["depth"])
    if "time" in coords:
        axes["t"] = _mission_seconds(coords["time"], start_time, ds.attrs.get(START_ATTRIBUTE))
    if time_varying and axes.get("t", np.zeros(1)).size < 2:
        raise InputError("time: the dataset has one time step; a time-varying current needs at "
                         "least two")
    return frame, axes


def _load(da: xr.DataArray, select: dict[str, Any], dims: list[str], comp: str,
          notes: list[str], cut: bool) -> np.ndarray:
    """The selected part of a velocity variable in m/s, ``dims`` order, w positive down."""
    factor, note = _speed_factor(str(da.name), da)
    if note:
        notes.append(note)
    arr = np.asarray(da.isel(select).transpose(*dims).values, dtype=float) * factor
    if np.isnan(arr).all():
        raise InputError(f"{da.name}: every value{' in the selected window' * cut} is NaN")
    if comp == "w" and str(da.attrs.get("positive", "")).lower() != "down":
        arr = -arr  # CF upward_sea_water_velocity (and the models' w): positive up
    return arr


def _check_variables(names: Mapping[str, str | None]) -> dict[str, str | None]:
    if not isinstance(names, Mapping):
        raise ConfigError("variables", f"expected a mapping such as {{'u': NAME, 'v': NAME}}, "
                          f"got {type(names).__name__}")
    allowed = ("u", "v", "w", *COORDINATE_KEYS)
    for key, value in names.items():
        if key not in allowed:
            raise ConfigError(f"variables.{key}", f"unknown name (known: {', '.join(allowed)})")
        if value is None and key == "w":
            continue
        if not isinstance(value, str) or not value.strip():
            raise ConfigError(f"variables.{key}", f"must name a variable of the dataset, got "
                              f"{value!r}")
    if ("u" in names) != ("v" in names):
        raise ConfigError("variables", "give both u and v (or neither)")
    return dict(names)


def _find_velocity(ds: xr.Dataset, names: Mapping[str, str | None]
                   ) -> tuple[str, str, str | None, list[str]]:
    """Names of the u, v and (optional) w variables, and notes for the description."""
    present = list(ds.data_vars)
    listing = ", ".join(map(str, present)) or "none"

    def by_standard_name(sn: str) -> str | None:
        return next((n for n in present if ds[n].attrs.get("standard_name") == sn), None)

    notes: list[str] = []
    if "u" in names:
        uname, vname = names["u"], names["v"]
        for key, name in (("u", uname), ("v", vname)):
            if name not in ds.data_vars:
                raise InputError(f"{key}={name}: no such data variable (data variables: "
                                 f"{listing})")
    else:
        pairs = [(by_standard_name(a), by_standard_name(b)) for a, b in _VELOCITY_STANDARD_NAMES]
        pairs += [(a, b) for a, b in _VELOCITY_NAMES if a in ds.data_vars and b in ds.data_vars]
        found = next(((a, b) for a, b in pairs if a and b), None)
        if found is None:
            tried = ", ".join(f"{a}/{b}" for a, b in _VELOCITY_NAMES)
            raise InputError(
                f"no current velocity found: tried the standard names "
                f"{_VELOCITY_STANDARD_NAMES[0][0]}/{_VELOCITY_STANDARD_NAMES[0][1]} (and their "
                f"surface_, baroclinic_, barotropic_ and tidal variants) and the names {tried}; "
                f"data variables: {listing} (name them with variables={{'u': ..., 'v': ...}})")
        uname, vname = found
    if "w" in names:
        wname = names["w"]
        if wname is not None and wname not in ds.data_vars:
            raise InputError(f"w={wname}: no such data variable (data variables: {listing})")
    else:
        wname = by_standard_name(_W_STANDARD_NAME) or next(
            (n for n in _W_NAMES if n in ds.data_vars and n not in (uname, vname)), None)
        if wname is not None and set(ds[wname].dims) != set(ds[uname].dims):
            notes.append(f"{wname} not used as w (dims {tuple(ds[wname].dims)} differ from "
                         f"{uname}'s)")
            wname = None
    for name in (uname, vname, wname):
        if name is not None and ds[name].dtype.kind not in "fiu":
            raise InputError(f"{name}: not numeric (dtype {ds[name].dtype})")
    return str(uname), str(vname), (None if wname is None else str(wname)), notes


def _role(name: str, da: xr.DataArray) -> str | None:
    """Which axis a coordinate variable is, from its CF attributes, dtype or name."""
    a = da.attrs
    sn = str(a.get("standard_name", "")).lower()
    units = str(a.get("units", "")).strip().lower()
    axis = str(a.get("axis", "")).upper()
    if (sn == "time" or " since " in units or da.dtype.kind in "Mm"
            or (da.dtype.kind == "O" and _is_cftime(da.values))):
        return "time"
    if sn in ("longitude", "grid_longitude") or units.replace(" ", "") in _DEG_EAST:
        return "lon"
    if sn in ("latitude", "grid_latitude") or units.replace(" ", "") in _DEG_NORTH:
        return "lat"
    if sn in ("depth", "altitude") or str(a.get("positive", "")).lower() in ("up", "down"):
        return "depth"
    if sn in ("projection_x_coordinate", "projection_y_coordinate"):
        return sn[11]
    if axis in ("X", "Y"):
        return ("lon" if axis == "X" else "lat") if "degree" in units else axis.lower()
    if axis in ("Z", "T"):
        return {"Z": "depth", "T": "time"}[axis]
    return next((r for r, ns in _COORD_NAMES.items() if name.lower() in ns), None)


def _is_cftime(values: np.ndarray) -> bool:
    if values.dtype != object or values.size == 0:
        return False
    import cftime

    return isinstance(values.flat[0], cftime.datetime)


def _find_coords(ds: xr.Dataset, uname: str, others: list[str],
                 names: Mapping[str, str | None]) -> dict[str, _Coord]:
    """The axes of ``uname`` by role; the other velocity variables must share its dims."""
    var = ds[uname]
    for name in others:
        if set(ds[name].dims) != set(var.dims):
            raise InputError(f"{name}: dims {tuple(ds[name].dims)} differ from {uname}'s "
                             f"{tuple(var.dims)}")
    found: dict[str, _Coord] = {}
    for role in COORDINATE_KEYS:
        if role in names:
            found[role] = _explicit_coord(ds, var, role, str(names[role]))
    taken = {c.dim for c in found.values()}
    for d in map(str, var.dims):
        if d in taken:
            continue
        c = _coord_of_dim(ds, var, d)
        if c is None:
            if var.sizes[d] == 1:
                continue  # an extra size-1 dimension, dropped
            raise InputError(
                f"{uname}: dimension {d!r} (size {var.sizes[d]}) is not recognised as time, "
                f"depth, longitude/latitude or x/y (name its coordinate with "
                f"variables={{'depth': ...}} etc.)")
        if c.role in found:
            raise InputError(f"{uname}: dimensions {found[c.role].dim!r} and {d!r} are both "
                             f"{c.role} coordinates")
        found[c.role] = c
    if not ({"lon", "lat"} <= found.keys() or {"x", "y"} <= found.keys()):
        raise InputError(f"{uname}: has dims {tuple(var.dims)}; it needs longitude and latitude "
                         f"(or projected x and y) dimensions")
    if {"lon", "lat"} <= found.keys():
        found.pop("x", None)
        found.pop("y", None)
    return found


def _explicit_coord(ds: xr.Dataset, var: xr.DataArray, role: str, name: str) -> _Coord:
    if name not in ds.variables:
        raise InputError(f"{role}={name}: no such variable or coordinate (coordinates: "
                         f"{', '.join(map(str, ds.coords)) or 'none'})")
    c = ds[name]
    if c.ndim == 1 and c.dims[0] in var.dims:
        return _Coord(role, str(c.dims[0]), name, np.asarray(c.values), c.attrs)
    if c.ndim == 2 and role in ("lon", "lat") and set(c.dims) <= set(var.dims):
        for d in map(str, c.dims):
            values = _separable(c, d)
            if values is not None:
                return _Coord(role, d, name, values, c.attrs)
    raise InputError(f"{role}={name}: has dims {tuple(c.dims)}, not one of "
                     f"{var.name}'s dims {tuple(var.dims)}")


def _coord_of_dim(ds: xr.Dataset, var: xr.DataArray, d: str) -> _Coord | None:
    """The coordinate along dimension ``d``: its own, another 1-D one, or a separable 2-D one."""
    one_d = [n for n in ds.variables if ds[n].dims == (d,)]
    one_d.sort(key=lambda n: (n != d, n not in ds.coords))
    for n in one_d:
        role = _role(str(n), ds[n])
        if role is not None:
            return _Coord(role, d, str(n), np.asarray(ds[n].values), ds[n].attrs)
    curvilinear = None
    for n in ds.variables:
        c = ds[n]
        if c.ndim != 2 or d not in c.dims or not set(c.dims) <= set(var.dims):
            continue
        if _role(str(n), c) not in ("lon", "lat"):
            continue
        values = _separable(c, d)
        if values is not None:
            return _Coord(_role(str(n), c), d, str(n), values, c.attrs)
        if _separable(c, next(o for o in map(str, c.dims) if o != d)) is None:
            curvilinear = n
    if curvilinear is not None:
        raise InputError(f"{curvilinear}: a curvilinear grid (2-D coordinates that vary along "
                         f"both dimensions) is not supported; regrid to a rectilinear grid")
    if var.sizes[d] > 1 and any(d.lower() in ns for ns in _COORD_NAMES.values()):
        raise InputError(f"{d}: dimension of {var.name} without coordinate values")
    return None


def _separable(c: xr.DataArray, d: str) -> np.ndarray | None:
    """The 1-D values of 2-D ``c`` along ``d`` if ``c`` varies along ``d`` only, else None."""
    vals = np.asarray(c.transpose(d, ...).values, dtype=float)
    if vals.shape[0] < 2 or not np.allclose(vals, vals[:, :1], rtol=0.0, atol=1e-9):
        return None
    return vals[:, 0]


def _sort_order(c: _Coord, local: np.ndarray) -> np.ndarray:
    """Indices sorting the axis ``local`` (local units), which must be strictly monotonic.

    A decreasing axis is flipped. Longitudes are checked as given, before they are
    wrapped onto the frame (where a 0…360 axis may turn round once).
    """
    ref = np.asarray(c.values, dtype=float) if c.role == "lon" else local
    d = np.diff(ref)
    if not np.all(np.isfinite(ref)) or not (np.all(d > 0) or np.all(d < 0)):
        raise InputError(f"{c.name}: coordinate values are not strictly monotonic "
                         f"(duplicated, out of order or not finite)")
    order = np.argsort(local, kind="stable")
    if np.any(np.diff(local[order]) <= 0):
        raise InputError(f"{c.name}: coordinate values are duplicated once wrapped onto the "
                         f"frame's longitudes")
    return order


def _window(a: np.ndarray, lo: float, hi: float, axis: str, strict: bool) -> slice:
    """Nodes covering ``[lo, hi]`` on the sorted axis ``a``, plus one node each side."""
    if strict and (hi < a[0] or lo > a[-1]):
        field, label, unit = {"x": ("bounds", "x", "m"), "y": ("bounds", "y", "m"),
                              "z": ("depths", "depth", "m"),
                              "t": ("time_window", "time", "s")}[axis]
        raise InputError(f"{field}: the {label} range [{lo:g}, {hi:g}] {unit} does not overlap "
                         f"the data's {label} range [{a[0]:g}, {a[-1]:g}] {unit}")
    i0 = int(np.searchsorted(a, lo, side="right")) - 2
    i1 = int(np.searchsorted(a, hi, side="left")) + 1
    i0 = min(max(i0, 0), a.size - 1)
    return slice(i0, max(min(i1, a.size - 1), i0) + 1)


def _indexer(idx: np.ndarray) -> slice | np.ndarray:
    """A slice where the indices run in steps of +1 or −1 (cheap on a lazy array)."""
    if idx.size == 1:
        return slice(int(idx[0]), int(idx[0]) + 1)
    step = np.diff(idx)
    if np.all(step == 1):
        return slice(int(idx[0]), int(idx[-1]) + 1)
    if np.all(step == -1):
        stop = int(idx[-1]) - 1
        return slice(int(idx[0]), None if stop < 0 else stop, -1)
    return idx


def _length(c: _Coord) -> float:
    units = str(c.attrs.get("units", "")).strip().lower()
    key = re.sub(r"^(metres|meters|metre|meter)$", "m", units)
    key = re.sub(r"^(kilometres|kilometers|kilometre|kilometer)$", "km", key)
    if key not in _LENGTHS:
        raise InputError(f"{c.name}: units {units!r} are not a length (allowed: m, km)")
    return _LENGTHS[key]


def _depth(c: _Coord) -> np.ndarray:
    """Depths in metres, positive down (``positive = "up"`` or all-negative values negated)."""
    z = _length(c) * np.asarray(c.values, dtype=float)
    positive = str(c.attrs.get("positive", "")).lower()
    up = positive == "up" or (str(c.attrs.get("standard_name", "")) == "altitude"
                              and positive != "down")
    if up or (not positive and np.all(z <= 0) and np.any(z < 0)):
        z = -z
    return z


def _speed_factor(name: str, da: xr.DataArray) -> tuple[float, str | None]:
    """Factor to m/s of a velocity variable's units, and a note if they were missing."""
    units = da.attrs.get("units")
    if units is None or not str(units).strip():
        return 1.0, f"{name}: no units, assumed m/s"
    key = str(units).strip().lower()
    key = re.sub(r"centi(metres|meters|metre|meter)", "cm", key)
    key = re.sub(r"milli(metres|meters|metre|meter)", "mm", key)
    key = re.sub(r"\b(metres|meters|metre|meter)\b", "m", key)
    key = re.sub(r"\b(seconds|second|secs|sec)\b", "s", key)
    key = re.sub(r"[\s.*^]", "", key)
    if key not in _SPEEDS:
        raise InputError(f"{name}: units {units!r} are not a speed this reader knows "
                         f"(m/s, cm/s, mm/s or knots, e.g. 'm s-1')")
    return _SPEEDS[key], None


# ---------------------------------------------------------------------- projection
def _frame_attrs(ds: xr.Dataset) -> GeoWindow | None:
    """The frame :func:`to_dataset` recorded in the dataset's attributes, if any."""
    if not all(k in ds.attrs for k in FRAME_ATTRIBUTES):
        return None
    try:
        return GeoWindow(*(float(ds.attrs[k]) for k in FRAME_ATTRIBUTES))
    except (TypeError, ValueError) as exc:
        raise InputError(f"{FRAME_ATTRIBUTES[0]}: the dataset's frame attributes are not a "
                         f"valid window ({exc})") from None


def _eqc(frame: GeoWindow):
    """The equirectangular projection (pyproj) about ``frame``'s central latitude."""
    from pyproj import Proj

    return Proj(f"+proj=eqc +lat_ts={frame.lat_centre!r} +lat_0=0 +lon_0={frame.west!r} "
                f"+x_0=0 +y_0=0 +R={EARTH_RADIUS!r} +units=m +over +no_defs")


def _project(lon: _Coord, lat: _Coord, frame: GeoWindow | None
             ) -> tuple[GeoWindow, np.ndarray, np.ndarray]:
    """Local metres of the longitude and latitude axes (south-west corner of ``frame`` at 0)."""
    lon_raw = np.asarray(lon.values, dtype=float)
    lat_v = np.asarray(lat.values, dtype=float)
    for c, v in ((lon, lon_raw), (lat, lat_v)):
        if v.size < 2 or not np.all(np.isfinite(v)):
            raise InputError(f"{c.name}: need at least two finite values along each "
                             f"horizontal axis")
    if np.abs(lat_v).max() > 90.0:
        raise InputError(f"{lat.name}: latitudes outside [-90, 90]")
    if frame is None:
        frame = _data_window(lon, lon_raw, lat_v)
    # longitudes of either convention, wrapped to [west − 180, west + 180)
    lon_v = frame.west + np.mod(lon_raw - frame.west + 180.0, 360.0) - 180.0
    p = _eqc(frame)
    x, _ = p(lon_v, np.full_like(lon_v, frame.lat_centre))
    _, y = p(np.full_like(lat_v, frame.west), lat_v)
    x0, y0 = p(frame.west, frame.south)
    return frame, np.asarray(x) - x0, np.asarray(y) - y0


def _data_window(lon: _Coord, lon_raw: np.ndarray, lat: np.ndarray) -> GeoWindow:
    """A window over the data's extent (west: after the largest gap around the circle)."""
    s = np.sort(np.mod(lon_raw, 360.0))
    gaps = np.diff(np.r_[s, s[0] + 360.0])
    k = int(np.argmax(gaps))
    west = float(s[(k + 1) % s.size])
    span = 360.0 - float(gaps[k])
    west = (west + 180.0) % 360.0 - 180.0
    south, north = float(lat.min()), float(lat.max())
    k_x = EARTH_RADIUS * math.cos(math.radians(0.5 * (south + north)))
    try:
        return GeoWindow(west, south, k_x * math.radians(span),
                         EARTH_RADIUS * math.radians(north - south))
    except ConfigError as exc:
        raise InputError(f"{lon.name}: the data's own extent cannot anchor the local frame "
                         f"({exc}); pass frame= (a GeoWindow) and bounds= to cut it") from None


# ---------------------------------------------------------------------- time
def _mission_seconds(c: _Coord, start_time: object, start_attr: object) -> np.ndarray:
    """Seconds since ``start_time`` (default: the ``start_attr``, else the first step)."""
    import cftime

    vals = np.asarray(c.values)
    start = start_time if start_time is not None else start_attr
    units = str(c.attrs.get("units", "")).strip()
    if vals.dtype.kind in "fiu":
        if " since " in units:
            calendar = str(c.attrs.get("calendar", "standard"))
            try:
                vals = np.asarray(cftime.num2date(vals, units, calendar), dtype=object)
            except (ValueError, TypeError) as exc:
                raise InputError(f"{c.name}: cannot decode times with units {units!r} and "
                                 f"calendar {calendar!r} ({exc})") from None
        elif units.lower() in _TIME_STEPS:
            if start_time is not None:
                raise ConfigError("start_time", f"{c.name} is relative ({units!r}, no "
                                  "reference date): start_time cannot be applied")
            sec = vals.astype(float) * _TIME_STEPS[units.lower()]
            return sec - sec.min()
        else:
            raise InputError(f"{c.name}: units {units!r} are not CF time units (e.g. 'hours "
                             f"since 2024-01-01 00:00:00')")
    if vals.dtype.kind == "m":
        if start_time is not None:
            raise ConfigError("start_time", f"{c.name} holds time offsets: start_time cannot "
                              "be applied")
        sec = vals.astype("timedelta64[ns]").astype(np.int64) * 1e-9
        return sec - sec.min()
    if vals.dtype.kind == "M":
        vals = vals.astype("datetime64[ns]")
        ref = vals.min() if start is None else np.datetime64(
            _start_date(start, "proleptic_gregorian").isoformat(), "ns")
        return (vals - ref).astype(np.int64) * 1e-9
    if not _is_cftime(vals):
        raise InputError(f"{c.name}: values are neither date-times nor numbers with CF units")
    calendar = vals.flat[0].calendar
    ref = min(vals) if start is None else _start_date(start, calendar)
    return np.asarray(cftime.date2num(vals, f"seconds since {ref.isoformat()}", calendar),
                      dtype=float)


def _start_iso(start: object) -> str:
    import cftime

    if isinstance(start, str):
        return start.strip()
    if isinstance(start, np.datetime64):
        return np.datetime_as_string(start.astype("datetime64[us]"), unit="us")
    if isinstance(start, _dt.datetime) and start.tzinfo is not None:
        start = start.astimezone(_dt.UTC).replace(tzinfo=None)
    if isinstance(start, _dt.date | cftime.datetime):
        return start.isoformat()
    raise ConfigError("start_time", f"expected a date-time string, numpy datetime64, datetime "
                      f"or cftime datetime, got {type(start).__name__}")


def _start_date(start: object, calendar: str):
    """``start`` as a cftime date-time of ``calendar``."""
    import cftime

    text = _start_iso(start)
    try:
        return cftime.num2date(0.0, f"seconds since {text}", calendar)
    except (ValueError, TypeError) as exc:
        raise ConfigError("start_time", f"cannot read {text!r} as a date-time ({exc})") from None


def _at_time_zero(tables: dict[str, np.ndarray], t: np.ndarray, extrapolate: str
                  ) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """The steady field at mission time 0 from the loaded steps (linear in time)."""
    if extrapolate == "error" and not t[0] <= 0.0 <= t[-1]:
        raise InputError(f"time: mission time 0 is outside the data's time range [{t[0]:g}, "
                         f"{t[-1]:g}] s (set extrapolate = \"hold\" to hold the edge values)")
    i0, i1, f = (v[0] for v in _cells(t, np.zeros(1)))
    return {k: ((1.0 - f) * a[i0] + f * a[i1])[None] for k, a in tables.items()}, np.zeros(1)
