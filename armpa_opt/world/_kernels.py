"""Compiled point kernels of the world model (private).

The current field, obstacle clearance and map clearance evaluated one point at
a time, compiled with numba when it is installed (cached on disk, so a
process pays the compilation once per machine, not per run). Each kernel
evaluates the same formulas as the numpy code of
:mod:`armpa_opt.world.current`, :mod:`armpa_opt.world.obstacles` and
:mod:`armpa_opt.world.grid`, which stays the reference; results agree to
rounding (a multiplication by ``1/ℓ²`` in place of a division, sums in a
different order), and the tests hold them to 1e-12 relative.

One shortcut is exact rather than approximate: for ``x = r²/ℓ² > 38`` the
Lamb–Oseen factor ``expm1(−x)`` rounds to exactly ``−1`` in double precision
(``e^{−38} < 2^{−54}``), so it is not computed there, and the vertical bump
``sqrt(1 + expm1(−x))`` is exactly 0.

Set the environment variable ``ARMPA_OPT_NO_NUMBA=1`` (or :data:`ENABLED` to
False) to run the numpy reference code everywhere.
"""

from __future__ import annotations

import math
import os
import weakref

import numpy as np

try:  # numba is optional at import time; without it the numpy code runs
    import numba as _numba
except ImportError:  # pragma: no cover - exercised only where numba is missing
    _numba = None

AVAILABLE: bool = _numba is not None
"""numba could be imported."""

ENABLED: bool = AVAILABLE and os.environ.get("ARMPA_OPT_NO_NUMBA", "") not in ("1", "true", "yes")
"""Use the compiled kernels (False: the numpy reference code everywhere)."""

FAR = 38.0
"""Above this ``r²/ℓ²`` the Lamb–Oseen factor ``expm1(−r²/ℓ²)`` is exactly −1."""

_TINY = 1e-30  # as in armpa_opt.world.current
_TWO_PI = 2.0 * np.pi


def enabled() -> bool:
    """Whether the compiled kernels are used (numba installed and not switched off)."""
    return ENABLED and AVAILABLE


def jit(fn):
    """Compile ``fn`` with numba (no Python objects, cached on disk); identity without it."""
    if _numba is None:
        return fn
    return _numba.njit(cache=True, nogil=True, error_model="numpy")(fn)


# ---------------------------------------------------------------- vortex current
def vortex_tables(current) -> tuple:
    """Per-vortex constants of a :class:`~armpa_opt.world.current.VortexCurrent`.

    Returns:
        ``(depths, cx, cy, g2pi, inv_ell2, wfac, period)`` with the per-vortex
        arrays of shape ``(K, L, n)``: centre, ``ℑ/2π``, ``1/ℓ²`` and the vertical-profile
        factor ``γℑ/(2πℓ)`` — each computed with the expression the numpy code uses.
    """
    circ = np.asarray(current.circulation, dtype=float)
    rad = np.asarray(current.radius, dtype=float)
    ell2 = rad * rad
    g2pi = circ / (2.0 * np.pi)
    wfac = current.gamma * circ / (2.0 * np.pi * np.sqrt(ell2))
    cen = np.asarray(current.centres, dtype=float)
    return (
        np.ascontiguousarray(current.depths, dtype=float),
        np.ascontiguousarray(cen[..., 0]), np.ascontiguousarray(cen[..., 1]),
        np.ascontiguousarray(g2pi), np.ascontiguousarray(1.0 / ell2), np.ascontiguousarray(wfac),
        float(current.update_period),
    )


_VORTEX_TABLES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def cached_vortex_tables(current) -> tuple:
    """:func:`vortex_tables`, computed once per field object."""
    tab = _VORTEX_TABLES.get(current)
    if tab is None:
        tab = _VORTEX_TABLES[current] = vortex_tables(current)
    return tab


@jit
def _layer_sum(x, y, k, layer, cx, cy, g2pi, inv_ell2, wfac):
    """(6-2) one layer's Lamb–Oseen superposition at ``(x, y)`` in snapshot ``k``."""
    u = 0.0
    v = 0.0
    w = 0.0
    for j in range(cx.shape[2]):
        dx = x - cx[k, layer, j]
        dy = y - cy[k, layer, j]
        r2 = dx * dx + dy * dy + 1e-30
        q = r2 * inv_ell2[k, layer, j]
        if q > 38.0:  # expm1(-q) == -1.0 exactly
            f = g2pi[k, layer, j] / r2
            u -= dy * f
            v += dx * f
        else:
            em1 = math.expm1(-q)
            f = (-em1) * g2pi[k, layer, j] / r2
            u -= dy * f
            v += dx * f
            # (γ = 0: wfac = 0 and w stays exactly 0, as when numpy skips the term)
            w += wfac[k, layer, j] * math.sqrt(em1 + 1.0)
    return u, v, w


@jit
def vortex_point(x, y, z, k, depths, cx, cy, g2pi, inv_ell2, wfac):
    """Velocity ``(u, v, w)`` of snapshot ``k`` at one point, layers interpolated in depth."""
    n_layers = depths.shape[0]
    l0 = 0
    w0 = 1.0
    if n_layers > 1:
        zc = min(max(z, depths[0]), depths[n_layers - 1])
        # searchsorted(depths, zc, side="right") - 1, clipped to [0, L-2]
        while l0 + 1 < n_layers and depths[l0 + 1] <= zc:
            l0 += 1
        l0 = min(l0, n_layers - 2)
        w0 = (depths[l0 + 1] - zc) / (depths[l0 + 1] - depths[l0])
    u = 0.0
    v = 0.0
    w = 0.0
    # one call site (LLVM inlines it once); a layer of weight 0 adds exactly 0, as when
    # numpy evaluates it and multiplies by 0
    for s in range(2):
        wt = w0 if s == 0 else 1.0 - w0
        if wt != 0.0:
            a, b, c = _layer_sum(x, y, k, l0 + s, cx, cy, g2pi, inv_ell2, wfac)
            u += wt * a
            v += wt * b
            w += wt * c
    return u, v, w


@jit
def vortex_velocity(pts, kk, depths, cx, cy, g2pi, inv_ell2, wfac):
    """Velocities ``(N, 3)`` at points ``(N, 3)``, point ``i`` in snapshot ``kk[i]``."""
    n = pts.shape[0]
    out = np.empty((n, 3))
    for i in range(n):
        u, v, w = vortex_point(pts[i, 0], pts[i, 1], pts[i, 2], kk[i], depths, cx, cy,
                               g2pi, inv_ell2, wfac)
        out[i, 0] = u
        out[i, 1] = v
        out[i, 2] = w
    return out


# ---------------------------------------------------------------- obstacles
def obstacle_tables(obstacles) -> tuple:
    """Padded trajectory arrays of an :class:`~armpa_opt.world.obstacles.ObstacleSet`.

    Returns:
        ``(n_times, times, centres, radius, growth, t0)``: ``(n_obs,)`` sample counts,
        ``(n_obs, T)`` times, ``(n_obs, T, 3)`` centres (padded with the last sample) and
        the ``(n_obs,)`` boundary parameters.
    """
    n_obs = len(obstacles)
    t_max = max([len(o.times) for o in obstacles], default=1)
    n_times = np.zeros(n_obs, dtype=np.int64)
    times = np.zeros((n_obs, t_max))
    centres = np.zeros((n_obs, t_max, 3))
    radius = np.zeros(n_obs)
    growth = np.zeros(n_obs)
    t0 = np.zeros(n_obs)
    for i, o in enumerate(obstacles):
        n = len(o.times)
        n_times[i] = n
        times[i, :n] = o.times
        times[i, n:] = o.times[-1]
        centres[i, :n] = o.centres
        centres[i, n:] = o.centres[-1]
        radius[i], growth[i], t0[i] = o.radius, o.growth, o.t0
    return n_times, times, centres, radius, growth, t0


_OBSTACLE_TABLES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def cached_obstacle_tables(obstacles) -> tuple:
    """:func:`obstacle_tables`, computed once per obstacle-set object."""
    tab = _OBSTACLE_TABLES.get(obstacles)
    if tab is None:
        tab = _OBSTACLE_TABLES[obstacles] = obstacle_tables(obstacles)
    return tab


@jit
def obstacle_clearance_point(x, y, z, t, n_times, times, centres, radius, growth, t0):
    """(6-4, 6-5) signed distance to the nearest obstacle boundary at time ``t`` (+inf: none)."""
    best = np.inf
    for i in range(n_times.shape[0]):
        n = n_times[i]
        if n == 1:
            ox = centres[i, 0, 0]
            oy = centres[i, 0, 1]
            oz = centres[i, 0, 2]
        elif t < times[i, 0]:  # constant-velocity extrapolation before the track
            h = times[i, 1] - times[i, 0]
            s = t - times[i, 0]
            ox = centres[i, 0, 0] + s * ((centres[i, 1, 0] - centres[i, 0, 0]) / h)
            oy = centres[i, 0, 1] + s * ((centres[i, 1, 1] - centres[i, 0, 1]) / h)
            oz = centres[i, 0, 2] + s * ((centres[i, 1, 2] - centres[i, 0, 2]) / h)
        elif t > times[i, n - 1]:  # ... and after it
            h = times[i, n - 1] - times[i, n - 2]
            s = t - times[i, n - 1]
            ox = centres[i, n - 1, 0] + s * ((centres[i, n - 1, 0] - centres[i, n - 2, 0]) / h)
            oy = centres[i, n - 1, 1] + s * ((centres[i, n - 1, 1] - centres[i, n - 2, 1]) / h)
            oz = centres[i, n - 1, 2] + s * ((centres[i, n - 1, 2] - centres[i, n - 2, 2]) / h)
        elif t == times[i, n - 1]:
            ox = centres[i, n - 1, 0]
            oy = centres[i, n - 1, 1]
            oz = centres[i, n - 1, 2]
        else:  # np.interp: slope·(t − t_j) + c_j on [t_j, t_{j+1})
            lo = 0
            hi = n - 1
            while hi - lo > 1:
                mid = (lo + hi) >> 1
                if times[i, mid] <= t:
                    lo = mid
                else:
                    hi = mid
            h = times[i, lo + 1] - times[i, lo]
            s = t - times[i, lo]
            ox = (centres[i, lo + 1, 0] - centres[i, lo, 0]) / h * s + centres[i, lo, 0]
            oy = (centres[i, lo + 1, 1] - centres[i, lo, 1]) / h * s + centres[i, lo, 1]
            oz = (centres[i, lo + 1, 2] - centres[i, lo, 2]) / h * s + centres[i, lo, 2]
        dx = x - ox
        dy = y - oy
        dz = z - oz
        r = radius[i] + growth[i] * max(t - t0[i], 0.0)
        d = math.sqrt(dx * dx + dy * dy + dz * dz) - r
        if d < best:
            best = d
    return best


@jit
def obstacle_clearance(pts, tt, n_times, times, centres, radius, growth, t0):
    """Clearance ``(N,)`` of points ``(N, 3)`` reached at times ``(N,)``."""
    out = np.empty(pts.shape[0])
    for i in range(pts.shape[0]):
        out[i] = obstacle_clearance_point(pts[i, 0], pts[i, 1], pts[i, 2], tt[i], n_times,
                                          times, centres, radius, growth, t0)
    return out


# ---------------------------------------------------------------- map clearance
def grid_tables(grid) -> tuple:
    """``(clearance, ox, oy, res, xmin, xmax, ymin, ymax)`` of a :class:`GridMap`."""
    xmin, xmax, ymin, ymax = grid.extent
    return (np.ascontiguousarray(grid.clearance, dtype=float), float(grid.origin[0]),
            float(grid.origin[1]), float(grid.resolution), float(xmin), float(xmax),
            float(ymin), float(ymax))


@jit
def grid_clearance_point(x, y, clr, ox, oy, res, xmin, xmax, ymin, ymax):
    """Bilinear map clearance at ``(x, y)``, minus the distance outside the map."""
    ny = clr.shape[0]
    nx = clr.shape[1]
    fx = (x - ox) / res - 0.5
    fy = (y - oy) / res - 0.5
    fxc = min(max(fx, 0.0), nx - 1.0)
    fyc = min(max(fy, 0.0), ny - 1.0)
    i0 = min(int(math.floor(fxc)), max(nx - 2, 0))
    j0 = min(int(math.floor(fyc)), max(ny - 2, 0))
    i1 = min(i0 + 1, nx - 1)
    j1 = min(j0 + 1, ny - 1)
    tx = fxc - i0
    ty = fyc - j0
    val = (clr[j0, i0] * (1 - tx) * (1 - ty) + clr[j0, i1] * tx * (1 - ty)
           + clr[j1, i0] * (1 - tx) * ty + clr[j1, i1] * tx * ty)
    dx = max(xmin - x, x - xmax, 0.0)
    dy = max(ymin - y, y - ymax, 0.0)
    return val - math.hypot(dx, dy)
