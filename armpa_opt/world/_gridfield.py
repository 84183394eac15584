"""The gridded current itself (SPEC 6.2): a field on a rectilinear grid in local metres.

The CF reader (:mod:`._cfread`) and writer (:mod:`._cfwrite`) build and export it;
:mod:`armpa_opt.world.gridded` is the public face of all three.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from armpa_opt.core.errors import ConfigError, InputError
from armpa_opt.world import _gridkernel, _kernels
from armpa_opt.world._validate import as_points, as_times
from armpa_opt.world.coastline import GeoWindow
from armpa_opt.world.current import CurrentField, TimeVariation
from armpa_opt.world.grid import GridMap

if TYPE_CHECKING:  # xarray is imported where a dataset is read or written
    pass

EXTRAPOLATE = ("error", "hold")
"""What :meth:`GriddedCurrent.velocity` does outside the data: refuse, or hold the edges."""

_CHUNK = 16_384  # points per numpy evaluation chunk
_TOL = 1e-9  # relative slack of the range checks (rounding of the projection)


@dataclass(frozen=True, eq=False)
class GriddedCurrent(CurrentField):
    """A current on a rectilinear grid in local metres, linear in t, z, y, x.

    Attributes:
        x: ``(nx,)`` strictly increasing eastings, metres (``nx >= 2``).
        y: ``(ny,)`` strictly increasing northings, metres (``ny >= 2``).
        z: ``(nz,)`` strictly increasing depths, metres, positive down.
        t: ``(nt,)`` strictly increasing mission times, seconds.
        u: ``(nt, nz, ny, nx)`` eastward velocity, m/s (NaN: land).
        v: Northward velocity, same shape.
        w: Downward velocity, same shape (None: 0). A CF ``upward_sea_water_velocity``
            is negated by the reader.
        land: ``(nz, ny, nx)`` land cells (None: none given). Every cell NaN in
            ``u``, ``v`` or ``w`` at any time is added; land cells get current 0 at
            every time.
        extrapolate: ``"error"``: :meth:`velocity` refuses points outside the data;
            ``"hold"``: the edge values hold there.
        frame: The geographic anchor of the local frame (None: data given in metres).
        source: Where the data came from (file, variables, assumptions made).
    """

    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    t: np.ndarray
    u: np.ndarray
    v: np.ndarray
    w: np.ndarray | None = None
    land: np.ndarray | None = None
    extrapolate: str = "error"
    frame: GeoWindow | None = None
    source: str = ""

    def __post_init__(self) -> None:
        for name in ("x", "y", "z", "t"):
            object.__setattr__(self, name, _kernels.frozen(_check_axis(name, getattr(self, name),
                                                                      2 if name in "xy" else 1)))
        shape = (self.t.size, self.z.size, self.y.size, self.x.size)
        wet = np.ones(shape[1:], dtype=bool)
        tables = {}
        for name in ("u", "v", "w"):
            raw = getattr(self, name)
            arr = np.zeros(shape) if raw is None and name == "w" else _as_float(name, raw)
            if arr.shape != shape:
                raise ConfigError(name, f"expected shape (nt, nz, ny, nx) = {shape}, got "
                                  f"{arr.shape}")
            if np.isinf(arr).any():
                raise ConfigError(name, "contains infinite velocities")
            wet &= ~np.isnan(arr).any(axis=0)
            tables[name] = arr
        if self.land is not None:
            given = np.asarray(self.land)
            if given.shape != shape[1:] or given.dtype != bool:
                raise ConfigError("land", f"expected a bool array of shape (nz, ny, nx) = "
                                  f"{shape[1:]}, got {given.dtype} {given.shape}")
            wet &= ~given
        for name, arr in tables.items():
            # land is 0 at every time: the interpolation then goes smoothly to 0 at a coast
            object.__setattr__(self, name, _kernels.frozen(np.where(wet, arr, 0.0)))
        land = ~wet
        land.setflags(write=False)
        object.__setattr__(self, "land", land)
        if self.extrapolate not in EXTRAPOLATE:
            raise ConfigError("extrapolate", f"must be one of {', '.join(EXTRAPOLATE)}, got "
                              f"{self.extrapolate!r}")
        if self.frame is not None and not isinstance(self.frame, GeoWindow):
            raise ConfigError("frame", f"must be a GeoWindow or None, got "
                              f"{type(self.frame).__name__}")
        object.__setattr__(self, "source", str(self.source))

    # ------------------------------------------------------------------ structure
    @property
    def time_variation(self) -> TimeVariation:  # type: ignore[override]
        """STEADY for a single time step, else CONTINUOUS (linear between steps)."""
        return TimeVariation.STEADY if self.t.size == 1 else TimeVariation.CONTINUOUS

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """``(xmin, xmax, ymin, ymax)`` of the grid nodes, metres."""
        return float(self.x[0]), float(self.x[-1]), float(self.y[0]), float(self.y[-1])

    def issued_pattern(self, t: float) -> tuple[int, float]:
        """The data's time step in force at ``t`` and its time (a persistence pattern)."""
        k = int(np.clip(np.searchsorted(self.t, float(t), side="right") - 1, 0, self.t.size - 1))
        return k, float(self.t[k]) if self.t.size > 1 else 0.0

    @property
    def data_extent(self) -> tuple[float, float, float, float]:
        """The area the data covers (the leg windows of planners are cut to it)."""
        return self.extent

    @property
    def depth_range(self) -> tuple[float, float]:
        """Shallowest and deepest level, metres."""
        return float(self.z[0]), float(self.z[-1])

    @property
    def time_range(self) -> tuple[float, float]:
        """First and last time step, seconds of mission time."""
        return float(self.t[0]), float(self.t[-1])

    @property
    def has_land(self) -> bool:
        """Whether any data cell is land (NaN)."""
        return bool(self.land.any())

    @cached_property
    def land_columns(self) -> np.ndarray:
        """``(ny, nx)``: cells that are land at any depth (what :meth:`land_at` reports)."""
        out = self.land.any(axis=0)
        out.setflags(write=False)
        return out

    def kernel_tables(self) -> tuple:
        """``(xs, ys, zs, ts, U, V, W)``: the frozen arrays ``gridded_point`` takes, in order."""
        return _gridkernel.cached_tables(self)

    # ------------------------------------------------------------------ evaluation
    def _velocity(self, pts: np.ndarray, t: np.ndarray) -> np.ndarray:
        if self.extrapolate == "error":
            self._check_range(pts, t)
        return self._interpolate(pts, t)

    def sample(self, points: object, t: object = 0.0) -> np.ndarray:
        """The velocity with the edge values held outside the data (no range check)."""
        pts = as_points(points, 3, "points")
        return self._interpolate(pts, as_times(t, pts.shape[:-1], "t"))

    def _interpolate(self, pts: np.ndarray, t: np.ndarray) -> np.ndarray:
        if _kernels.enabled():
            shape = pts.shape[:-1]
            flat = _kernels.frozen(pts.reshape(-1, 3))
            tt = _kernels.frozen(t.reshape(-1))
            out = _gridkernel.gridded_velocity(flat, tt, *self.kernel_tables())
            return out.reshape(shape + (3,))
        return self._velocity_numpy(pts, t)

    def _velocity_numpy(self, pts: np.ndarray, t: np.ndarray) -> np.ndarray:
        """The numpy reference (what the compiled kernel must equal), edges held."""
        shape = pts.shape[:-1]
        flat = pts.reshape(-1, 3)
        tt = np.broadcast_to(t, shape).reshape(-1)
        out = np.empty(flat.shape)
        for s in range(0, flat.shape[0], _CHUNK):
            p = flat[s:s + _CHUNK]
            cells = (_cells(self.t, tt[s:s + _CHUNK]), _cells(self.z, p[:, 2]),
                     _cells(self.y, p[:, 1]), _cells(self.x, p[:, 0]))
            for k, tab in enumerate((self.u, self.v, self.w)):
                out[s:s + _CHUNK, k] = _blend(tab, *cells)
        return out.reshape(shape + (3,))

    def speed_max_estimate(
        self, extent: tuple[float, float, float, float] | None = None,
        depths: tuple[float, ...] = (0.0, 50.0, 100.0),
        times: tuple[float, ...] = (0.0,),
        n: int = 80,
    ) -> float:
        """Largest horizontal speed of the data nodes around ``extent``, depths and times.

        Exact for the interpolant (a convex combination of the nodes of its cell):
        the nodes of every cell the ranges touch are searched. ``n`` is unused.
        """
        ext = self.extent if extent is None else extent
        ix = _span(self.x, ext[0], ext[1])
        iy = _span(self.y, ext[2], ext[3])
        iz = _span(self.z, min(depths), max(depths))
        it = _span(self.t, min(times), max(times))
        u = self.u[it, iz, iy, ix]
        v = self.v[it, iz, iy, ix]
        return float(np.sqrt(u * u + v * v).max())

    # ------------------------------------------------------------------ coverage
    def _limits(self) -> list[tuple[str, float, float, str]]:
        """``(axis, lo, hi, unit)`` a point must lie within in "error" mode.

        Above the top level always holds (its low end is −∞); a single level or a
        single time step holds everywhere (not listed).
        """
        out = [("x", self.x[0], self.x[-1], "m"), ("y", self.y[0], self.y[-1], "m")]
        if self.z.size > 1:
            out.append(("depth", -math.inf, self.z[-1], "m"))
        if self.t.size > 1:
            out.append(("time", self.t[0], self.t[-1], "s"))
        return out

    def _data_range(self, label: str) -> str:
        axis = {"x": self.x, "y": self.y, "depth": self.z, "time": self.t}[label]
        unit = "s" if label == "time" else "m"
        return f"{label} range [{axis[0]:g}, {axis[-1]:g}] {unit}"

    def _check_range(self, pts: np.ndarray, t: np.ndarray) -> None:
        values = {"x": pts[..., 0], "y": pts[..., 1], "depth": pts[..., 2], "time": t}
        for label, lo, hi, unit in self._limits():
            vals = np.asarray(values[label]).reshape(-1)
            slo, shi = _slack(lo, hi)
            bad = vals[(vals < slo) | (vals > shi)]
            if bad.size:
                worst = bad[np.argmax(np.maximum(lo - bad, bad - hi))]
                raise InputError(
                    f"current {label} {worst:g} {unit} is outside the data's "
                    f"{self._data_range(label)} (set extrapolate = \"hold\" to hold the edge "
                    f"values)")

    def check_covers(
        self, bounds: tuple[float, float, float, float] | None = None,
        depths: tuple[float, float] | None = None, times: tuple[float, float] | None = None,
        what: str = "leg",
    ) -> None:
        """Refuse an area, depth range or time span the data does not cover.

        The area must always lie within the data's nodes; depths (deeper than the
        deepest of several levels) and times (outside several steps) only unless
        ``extrapolate = "hold"``. Shallower than the top level is always covered.

        Args:
            bounds: ``(xmin, xmax, ymin, ymax)`` metres.
            depths: Depths used, metres (their range counts: e.g. shallowest, deepest).
            times: Mission times used, seconds (their range counts).
            what: How the area is named in the error (``"leg"``, ``"the map"``).

        Raises:
            InputError: Naming what is not covered and the data's range.
        """
        given: dict[str, tuple[float, float]] = {}
        if bounds is not None:
            xmin, xmax, ymin, ymax = _check_bounds(bounds, "bounds")
            given |= {"x": (xmin, xmax), "y": (ymin, ymax)}
        if depths is not None:
            given["depth"] = _check_range_pair(depths, "depths")
        if times is not None:
            given["time"] = _check_range_pair(times, "times")
        for label, lo, hi, unit in self._limits():
            if label not in given or (label in ("depth", "time") and self.extrapolate == "hold"):
                continue
            a, b = given[label]
            slo, shi = _slack(lo, hi)
            if a < slo or b > shi:
                raise InputError(
                    f"{what}: {label} range [{a:g}, {b:g}] {unit} is not covered by the "
                    f"current data's {self._data_range(label)} ({self.source})")

    # ------------------------------------------------------------------ land
    def land_at(self, xy: object) -> np.ndarray:
        """Whether the data cell around each point is land at any depth (bool, ``xy.shape[:-1]``).

        A point lies in the cell of its nearest node (the cell reaches half way to the
        neighbouring nodes, and half a spacing beyond the outermost ones); a cell is
        land when it is NaN at any level and time — conservative: no path crosses a
        column with land at any depth of the data. Points outside every cell: False
        (no data there; coverage is :meth:`check_covers`' business).
        """
        pts = as_points(xy, 2, "xy")
        ix, inx = _nearest(self.x, pts[..., 0])
        iy, iny = _nearest(self.y, pts[..., 1])
        return self.land_columns[iy, ix] & inx & iny

    def merge_land(self, grid: GridMap) -> GridMap:
        """A copy of ``grid`` with every cell whose centre lies in a land cell set to 0."""
        if not isinstance(grid, GridMap):
            raise ConfigError("grid", f"must be a GridMap, got {type(grid).__name__}")
        ix, inx = _nearest(self.x, grid.x_centres)
        iy, iny = _nearest(self.y, grid.y_centres)
        mask = self.land_columns[np.ix_(iy, ix)] & iny[:, None] & inx[None, :]
        return GridMap(np.where(mask, 0.0, grid.values), grid.origin, grid.resolution)

    def land_map(self, bounds: tuple[float, float, float, float] | None = None,
                 resolution: float = 10.0) -> GridMap:
        """A map of water (1) and the data's land (0) over ``bounds`` (default: the data)."""
        xmin, xmax, ymin, ymax = _check_bounds(self.extent if bounds is None else bounds,
                                               "bounds")
        if not (math.isfinite(resolution) and resolution > 0):
            raise ConfigError("resolution", f"must be > 0 metres, got {resolution}")
        nx = max(int(round((xmax - xmin) / resolution)), 1)
        ny = max(int(round((ymax - ymin) / resolution)), 1)
        return self.merge_land(GridMap(np.ones((ny, nx)), (xmin, ymin), resolution))



# ---------------------------------------------------------------------- interpolation
def _cells(a: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(i0, i1, f)`` of coordinates ``x`` on axis ``a``, held at the ends (as the kernel)."""
    n = a.size
    if n == 1:
        zero = np.zeros(x.shape, dtype=np.int64)
        return zero, zero, np.zeros(x.shape)
    xc = np.clip(x, a[0], a[-1])
    i0 = np.clip(np.searchsorted(a, xc, side="right") - 1, 0, n - 2)
    return i0, i0 + 1, (xc - a[i0]) / (a[i0 + 1] - a[i0])


def _blend(tab, tc, zc, yc, xc) -> np.ndarray:
    """Nested linear blends, x first, then y, z, t (the order of ``_gridkernel._blend``)."""
    (t0, t1, ft), (z0, z1, fz), (y0, y1, fy), (x0, x1, fx) = tc, zc, yc, xc
    gx, gy, gz = 1.0 - fx, 1.0 - fy, 1.0 - fz

    def along_x(ti, zi, yi):
        return gx * tab[ti, zi, yi, x0] + fx * tab[ti, zi, yi, x1]

    a0 = gy * along_x(t0, z0, y0) + fy * along_x(t0, z0, y1)
    a1 = gy * along_x(t0, z1, y0) + fy * along_x(t0, z1, y1)
    b0 = gy * along_x(t1, z0, y0) + fy * along_x(t1, z0, y1)
    b1 = gy * along_x(t1, z1, y0) + fy * along_x(t1, z1, y1)
    return (1.0 - ft) * (gz * a0 + fz * a1) + ft * (gz * b0 + fz * b1)


def _nearest(a: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Index of the nearest node of ``a`` to each ``v`` and whether ``v`` lies in its cell."""
    mid = 0.5 * (a[1:] + a[:-1])
    idx = np.searchsorted(mid, v)
    lo = a[0] - 0.5 * (a[1] - a[0])
    hi = a[-1] + 0.5 * (a[-1] - a[-2])
    return idx, (v >= lo) & (v <= hi)


def _span(a: np.ndarray, lo: float, hi: float) -> slice:
    """Slice of the nodes of every cell of ``a`` that ``[lo, hi]`` touches (edges held)."""
    i0 = max(int(np.searchsorted(a, lo, side="right")) - 1, 0)
    i1 = min(int(np.searchsorted(a, hi, side="left")), a.size - 1)
    return slice(min(i0, a.size - 1), max(i1, i0) + 1)


def _slack(lo: float, hi: float) -> tuple[float, float]:
    """``[lo, hi]`` widened by the rounding of the coordinates (the projection's)."""
    tol = _TOL * max(hi - lo if math.isfinite(lo) else abs(hi), 1.0)
    return lo - tol, hi + tol


# ---------------------------------------------------------------------- validation
def _as_float(name: str, value: object) -> np.ndarray:
    try:
        return np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ConfigError(name, f"not a numeric array ({exc})") from None


def _check_axis(name: str, value: object, min_size: int) -> np.ndarray:
    a = _as_float(name, value)
    if a.ndim != 1 or a.size < min_size:
        raise ConfigError(name, f"expected a 1-D axis of at least {min_size} values, got shape "
                          f"{a.shape}")
    if not np.all(np.isfinite(a)):
        raise ConfigError(name, "contains NaN or infinite coordinates")
    if np.any(np.diff(a) <= 0):
        raise ConfigError(name, "must be strictly increasing")
    return a


def _check_bounds(bounds: object, field: str) -> tuple[float, float, float, float]:
    try:
        b = tuple(float(v) for v in bounds)  # type: ignore[union-attr]
    except (TypeError, ValueError):
        raise ConfigError(field, f"expected (xmin, xmax, ymin, ymax) in metres, got "
                          f"{bounds!r}") from None
    if len(b) != 4 or not all(math.isfinite(v) for v in b) or b[1] < b[0] or b[3] < b[2]:
        raise ConfigError(field, f"expected finite (xmin, xmax, ymin, ymax) with xmin <= xmax "
                          f"and ymin <= ymax, got {bounds!r}")
    return b  # type: ignore[return-value]


def _check_range_pair(values: object, field: str) -> tuple[float, float]:
    """``(min, max)`` of one or more finite numbers (a range, or the values used)."""
    try:
        vals = [float(v) for v in np.atleast_1d(np.asarray(values, dtype=float))]
    except (TypeError, ValueError):
        vals = []
    if not vals or not all(math.isfinite(v) for v in vals):
        raise ConfigError(field, f"expected finite numbers such as (first, last), got "
                          f"{values!r}")
    return min(vals), max(vals)

