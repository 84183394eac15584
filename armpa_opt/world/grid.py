"""Occupancy-value grid maps of the operating field (book 6.1.1, 7.3.1).

A :class:`GridMap` stores one value in [0, 1] per 10 m cell: ``0`` coast or
land, ``(0, 0.8]`` uncertain/shallow water, ``1`` open water. Row 0 is the
southernmost row and column 0 the westernmost column; ``origin`` is the
south-west corner of cell (0, 0) in metres.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from armpa_opt.core.errors import ArmpaError, ConfigError, InputError
from armpa_opt.core.io import read_bytes
from armpa_opt.world._validate import as_points

WATER_MIN = 0.9
"""Cells with a value at least this large are open water (the "1" class)."""

UNCERTAIN_MAX = 0.8
"""Upper end of the uncertain/shallow class ``(0, UNCERTAIN_MAX]``."""

MAX_CELLS = 25_000_000
"""Largest number of cells a map read from a file or image may have (5000 × 5000)."""

LEG_WINDOW_SIZE = 3500.0
"""Side of the motion planner's square window around a leg (book: 3.5 km)."""


def leg_window_bounds(
    a: object, b: object, size: float = LEG_WINDOW_SIZE
) -> tuple[float, float, float, float]:
    """Operating window ``(xmin, xmax, ymin, ymax)`` of the leg ``a → b``, unclipped (SPEC 3.1).

    Per axis the larger of the ``size``-metre square centred on the leg's
    midpoint and the leg's bounding box grown by half the leg length on each
    side. :meth:`GridMap.leg_bounds` clips it to a map.
    """
    pa, pb = np.asarray(a, dtype=float)[:2], np.asarray(b, dtype=float)[:2]
    half_len = 0.5 * float(np.hypot(*(pb - pa)))
    mid = 0.5 * (pa + pb)
    lo = np.minimum(mid - 0.5 * size, np.minimum(pa, pb) - half_len)
    hi = np.maximum(mid + 0.5 * size, np.maximum(pa, pb) + half_len)
    return float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1])


@dataclass(frozen=True, eq=False)
class GridMap:
    """A 2-D value grid with its placement in the local metric frame.

    Attributes:
        values: Array of shape ``(ny, nx)`` with entries in [0, 1] (read-only copy).
        origin: ``(x0, y0)`` of the south-west map corner in metres.
        resolution: Cell side in metres.
    """

    values: np.ndarray
    origin: tuple[float, float] = (0.0, 0.0)
    resolution: float = 10.0

    def __post_init__(self) -> None:
        vals = np.array(self.values, dtype=float)
        if vals.ndim != 2 or vals.shape[0] < 1 or vals.shape[1] < 1:
            raise InputError(f"values: expected a non-empty 2-D array, got shape {vals.shape}")
        if not np.all(np.isfinite(vals)) or vals.min() < 0.0 or vals.max() > 1.0:
            raise InputError("values: every cell value must be a finite number in [0, 1]")
        if not (np.isfinite(self.resolution) and self.resolution > 0):
            raise ConfigError("resolution", f"must be > 0 metres, got {self.resolution}")
        ox, oy = (float(v) for v in self.origin)
        if not (np.isfinite(ox) and np.isfinite(oy)):
            raise ConfigError("origin", "must be two finite numbers (metres)")
        vals.setflags(write=False)
        object.__setattr__(self, "values", vals)
        object.__setattr__(self, "origin", (ox, oy))
        object.__setattr__(self, "resolution", float(self.resolution))

    # ------------------------------------------------------------------ geometry
    @property
    def shape(self) -> tuple[int, int]:
        """``(ny, nx)``: number of rows (south to north) and columns (west to east)."""
        return self.values.shape  # type: ignore[return-value]

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """``(xmin, xmax, ymin, ymax)`` of the map in metres."""
        ny, nx = self.shape
        x0, y0 = self.origin
        return (x0, x0 + nx * self.resolution, y0, y0 + ny * self.resolution)

    @property
    def x_centres(self) -> np.ndarray:
        """Cell-centre x coordinates (length ``nx``)."""
        return self.origin[0] + (np.arange(self.shape[1]) + 0.5) * self.resolution

    @property
    def y_centres(self) -> np.ndarray:
        """Cell-centre y coordinates (length ``ny``)."""
        return self.origin[1] + (np.arange(self.shape[0]) + 0.5) * self.resolution

    @property
    def land_fraction(self) -> float:
        """Fraction of cells in the coast/land class (value 0)."""
        return float(np.mean(self.values <= 0.0))

    @property
    def uncertain_fraction(self) -> float:
        """Fraction of cells in the uncertain/shallow class ``(0, WATER_MIN)``."""
        v = self.values
        return float(np.mean((v > 0.0) & (v < WATER_MIN)))

    @property
    def water_fraction(self) -> float:
        """Fraction of open-water cells (value >= ``WATER_MIN``)."""
        return float(np.mean(self.values >= WATER_MIN))

    # ------------------------------------------------------------------ lookups
    def _cell_index(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        x0, y0 = self.origin
        col = np.floor((xy[..., 0] - x0) / self.resolution).astype(np.int64)
        row = np.floor((xy[..., 1] - y0) / self.resolution).astype(np.int64)
        ny, nx = self.shape
        inside = (col >= 0) & (col < nx) & (row >= 0) & (row < ny)
        return row, col, inside

    def contains(self, xy: object) -> np.ndarray:
        """Whether each point of ``xy`` (shape ``(..., 2)``) lies inside the map."""
        pts = as_points(xy, 2, "xy")
        return self._cell_index(pts)[2]

    def value_at(self, xy: object) -> np.ndarray:
        """Cell value under each point of ``xy`` (shape ``(..., 2)``); 0 outside the map.

        Raises:
            InputError: If ``xy`` has the wrong shape or NaN coordinates.
        """
        pts = as_points(xy, 2, "xy")
        row, col, inside = self._cell_index(pts)
        out = np.zeros(pts.shape[:-1])
        out[inside] = self.values[row[inside], col[inside]]
        return out

    def is_water(self, xy: object) -> np.ndarray:
        """Whether each point of ``xy`` lies in an open-water cell (value >= ``WATER_MIN``)."""
        return self.value_at(xy) >= WATER_MIN

    # ------------------------------------------------------------------ clearance
    @cached_property
    def clearance(self) -> np.ndarray:
        """Signed distance (m) from each cell centre to the nearest non-water cell.

        Positive in open water, negative in uncertain and land cells; the zero
        level sits half a cell from the boundary cells' centres, so the field is
        roughly the distance to the cell edge between water and non-water. A map
        without any non-water cell gets the map diagonal everywhere. Computed
        once with an exact Euclidean distance transform (what
        ``scipy.ndimage.distance_transform_edt`` gives, bit for bit) and cached.
        """
        from armpa_opt.world._edt import distance_to_background

        water = self.values >= WATER_MIN
        half = 0.5 * self.resolution
        if water.all():
            xmin, xmax, ymin, ymax = self.extent
            out = np.full(self.shape, float(np.hypot(xmax - xmin, ymax - ymin)))
        elif not water.any():
            xmin, xmax, ymin, ymax = self.extent
            out = np.full(self.shape, -float(np.hypot(xmax - xmin, ymax - ymin)))
        else:
            d_in = distance_to_background(water) * self.resolution
            d_out = distance_to_background(~water) * self.resolution
            out = np.where(water, d_in - half, -(d_out - half))
        out.setflags(write=False)
        return out

    def clearance_at(self, xy: object) -> np.ndarray:
        """Bilinear interpolation of :attr:`clearance` at points ``xy`` (shape ``(..., 2)``).

        Between the outermost cell centres and the map edge the edge values are
        held; outside the map the distance to the map rectangle is subtracted,
        so the field stays continuous and turns negative away from the map.

        Raises:
            InputError: If ``xy`` has the wrong shape or NaN coordinates.
        """
        pts = as_points(xy, 2, "xy")
        ny, nx = self.shape
        res = self.resolution
        fx = (pts[..., 0] - self.origin[0]) / res - 0.5
        fy = (pts[..., 1] - self.origin[1]) / res - 0.5
        fxc = np.clip(fx, 0.0, nx - 1)
        fyc = np.clip(fy, 0.0, ny - 1)
        i0 = np.minimum(np.floor(fxc).astype(np.int64), max(nx - 2, 0))
        j0 = np.minimum(np.floor(fyc).astype(np.int64), max(ny - 2, 0))
        i1 = np.minimum(i0 + 1, nx - 1)
        j1 = np.minimum(j0 + 1, ny - 1)
        tx = fxc - i0
        ty = fyc - j0
        c = self.clearance
        out = (
            c[j0, i0] * (1 - tx) * (1 - ty)
            + c[j0, i1] * tx * (1 - ty)
            + c[j1, i0] * (1 - tx) * ty
            + c[j1, i1] * tx * ty
        )
        xmin, xmax, ymin, ymax = self.extent
        dx = np.maximum.reduce([xmin - pts[..., 0], pts[..., 0] - xmax, np.zeros(fx.shape)])
        dy = np.maximum.reduce([ymin - pts[..., 1], pts[..., 1] - ymax, np.zeros(fy.shape)])
        return out - np.hypot(dx, dy)

    # ------------------------------------------------------------------ windows
    def window(self, xmin: float, xmax: float, ymin: float, ymax: float) -> GridMap:
        """Sub-map covering the rectangle, snapped outward to whole cells and clipped.

        Raises:
            InputError: If the rectangle is empty, not finite, or misses the map.
        """
        bounds = np.array([xmin, xmax, ymin, ymax], dtype=float)
        if not np.all(np.isfinite(bounds)):
            raise InputError("window: bounds must be finite numbers")
        if xmax <= xmin or ymax <= ymin:
            raise InputError(
                f"window: need xmin < xmax and ymin < ymax, got x [{xmin}, {xmax}], "
                f"y [{ymin}, {ymax}]"
            )
        ny, nx = self.shape
        x0, y0 = self.origin
        res = self.resolution
        c0 = max(int(np.floor((xmin - x0) / res + 1e-9)), 0)
        c1 = min(int(np.ceil((xmax - x0) / res - 1e-9)), nx)
        r0 = max(int(np.floor((ymin - y0) / res + 1e-9)), 0)
        r1 = min(int(np.ceil((ymax - y0) / res - 1e-9)), ny)
        if c1 <= c0 or r1 <= r0:
            raise InputError(
                f"window: rectangle x [{xmin}, {xmax}], y [{ymin}, {ymax}] does not overlap "
                f"the map extent {self.extent}"
            )
        return GridMap(
            self.values[r0:r1, c0:c1], origin=(x0 + c0 * res, y0 + r0 * res), resolution=res
        )

    def leg_bounds(
        self, a: object, b: object, size: float = LEG_WINDOW_SIZE
    ) -> tuple[float, float, float, float]:
        """Operating window ``(xmin, xmax, ymin, ymax)`` of the leg ``a → b`` (SPEC 3.1).

        Per axis the window is the larger of (i) the ``size``-metre square centred on
        the leg's midpoint and (ii) the leg's bounding box grown by half the leg
        length on each side; it is then clipped to the map.

        Args:
            a: Start of the leg, ``(x, y)`` or ``(x, y, z)`` in metres.
            b: End of the leg, same form.
            size: Side of the square window in metres (book: 3500).
        """
        pa = as_points(np.asarray(a, dtype=float)[..., :2], 2, "a")
        pb = as_points(np.asarray(b, dtype=float)[..., :2], 2, "b")
        if pa.shape != (2,) or pb.shape != (2,):
            raise InputError("a, b: each leg end must be one point (x, y[, z])")
        if not (np.isfinite(size) and size > 0):
            raise ConfigError("size", f"must be > 0 metres, got {size}")
        lo0, hi0, lo1, hi1 = leg_window_bounds(pa, pb, size)
        xmin, xmax, ymin, ymax = self.extent
        return (max(lo0, xmin), min(hi0, xmax), max(lo1, ymin), min(hi1, ymax))

    def leg_window(self, a: object, b: object, size: float = LEG_WINDOW_SIZE) -> GridMap:
        """Sub-map of the leg ``a → b``'s operating window (see :meth:`leg_bounds`)."""
        return self.window(*self.leg_bounds(a, b, size))

    # ------------------------------------------------------------------ files
    def save(self, path: str | Path) -> None:
        """Write the map to a compressed ``.npz`` file (values as float32)."""
        np.savez_compressed(
            Path(path),
            values=self.values.astype(np.float32),
            origin=np.array(self.origin),
            resolution=np.array(self.resolution),
        )

    @classmethod
    def load(cls, path: str | Path) -> GridMap:
        """Read a map written by :meth:`save`.

        Raises:
            InputError: If the file is missing or not a map file.
        """
        import io
        import zipfile

        p = Path(path)
        raw = read_bytes(p)
        try:
            loaded = np.load(io.BytesIO(raw), allow_pickle=False)
            if not isinstance(loaded, np.lib.npyio.NpzFile):
                raise InputError(f"{p}: a single array, not a map file written by GridMap.save")
            with loaded as data:
                values, origin, res = data["values"], data["origin"], data["resolution"]
                for name, arr in (("values", values), ("origin", origin), ("resolution", res)):
                    if arr.dtype.kind not in "biuf":
                        raise InputError(f"{p}: {name} must be real numbers, not {arr.dtype}")
                if values.size > MAX_CELLS:
                    raise InputError(f"{p}: a map of {values.size:,} cells is larger than the "
                                     f"{MAX_CELLS:,} allowed")
                values = values.astype(float)
                origin = tuple(float(v) for v in origin)
                res = float(res)
        except InputError:
            raise
        # np.load reports a file of the wrong kind as OSError or ValueError (bad
        # header, pickled data), a damaged archive as BadZipFile or EOFError, a
        # missing array as KeyError and a non-numeric one as TypeError
        except (OSError, KeyError, ValueError, TypeError, EOFError, zipfile.BadZipFile) as exc:
            raise InputError(f"{p}: not a map file written by GridMap.save ({exc})") from None
        if len(origin) != 2:
            raise InputError(f"{p}: origin must be two numbers, got {len(origin)}")
        try:
            return cls(values, origin=origin, resolution=res)  # type: ignore[arg-type]
        except ArmpaError as exc:
            raise InputError(f"{p}: {exc}") from None

    @classmethod
    def all_water(
        cls, width: float = 10_000.0, height: float = 10_000.0, resolution: float = 10.0
    ) -> GridMap:
        """A map of open water only, ``width × height`` metres, origin at (0, 0)."""
        if not (width > 0 and height > 0):
            raise ConfigError("size", f"width and height must be > 0, got {width} × {height}")
        nx = max(int(round(width / resolution)), 1)
        ny = max(int(round(height / resolution)), 1)
        return cls(np.ones((ny, nx)), origin=(0.0, 0.0), resolution=resolution)

    def __repr__(self) -> str:
        ny, nx = self.shape
        return (
            f"GridMap({ny}×{nx} cells, res={self.resolution:g} m, origin={self.origin}, "
            f"land={self.land_fraction:.1%})"
        )
