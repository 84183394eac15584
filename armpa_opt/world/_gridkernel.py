"""Compiled sampler of a gridded current (private).

Quadrilinear interpolation in ``(t, z, y, x)`` of the ``(nt, nz, ny, nx)`` tables
of a :class:`~armpa_opt.world.gridded.GriddedCurrent`, holding the edge values
beyond each axis, compiled with numba through :func:`armpa_opt.world._kernels.jit`.
The numpy code of :mod:`armpa_opt.world._gridfield` stays the reference: the
same cell is chosen (the last node at or below the clipped coordinate, the
last cell at the upper end), the same fractions and the same nested
``(1 − f)·a + f·b`` blends, x first, then y, z and t; results agree to rounding.

Axes may be non-uniform. The cell is first guessed as if the axis were uniform
(exact for a uniform axis, one comparison) and found by bisection only when the
guess is wrong, so uniform axes take the fast path without a flag.
"""

from __future__ import annotations

import math
import weakref

import numpy as np

from armpa_opt.world._kernels import jit


@jit
def _bisect(a, xc):
    """The largest ``lo`` in ``[0, n − 2]`` with ``a[lo] <= xc`` (``a`` increasing, ``n >= 2``)."""
    lo = 0
    hi = a.shape[0] - 1
    while hi - lo > 1:
        mid = (lo + hi) >> 1
        if a[mid] <= xc:
            lo = mid
        else:
            hi = mid
    return lo


@jit(inline="always")
def grid_axis(a, x):
    """Cell ``(i0, i1, f)`` of coordinate ``x`` on axis ``a``, held at the axis ends.

    ``i0`` is the last node with ``a[i0] <= x`` (clipped to ``[0, n − 2]``), ``i1 = i0 + 1``
    and ``f`` the fraction in the cell; a one-node axis gives ``(0, 0, 0.0)``. The
    cell is guessed as on an evenly spaced axis and checked; a wrong guess (an uneven
    axis) is corrected by bisection (:func:`_bisect`, a call of its own: the inlined
    body has no loop or branch around array reads, which would keep reference-count
    updates of ``a`` in the caller's loop).
    """
    n = a.shape[0]
    last = n - 1
    xc = min(max(x, a[0]), a[last])
    span = a[last] - a[0]
    g = (xc - a[0]) / span * last if span > 0.0 else 0.0
    lo = min(max(int(math.floor(g)), 0), max(n - 2, 0))
    hi = min(lo + 1, last)
    if not (a[lo] <= xc and (lo >= n - 2 or xc < a[hi])):
        lo = _bisect(a, xc)
        hi = lo + 1
    f = (xc - a[lo]) / (a[hi] - a[lo]) if hi > lo else 0.0
    return lo, hi, f


@jit(inline="always")
def spatial_value(tab, ti, z0, z1, fz, y0, y1, fy, x0, x1, fx):
    """Trilinear value of time level ``ti`` of ``tab`` (x first, then y, then z).

    :func:`_blend` blends two of them in time, so a caller that moves only in time
    re-uses the spatial part and gets :func:`_blend`'s value to the last bit.
    """
    gx = 1.0 - fx
    gy = 1.0 - fy
    gz = 1.0 - fz
    a00 = gx * tab[ti, z0, y0, x0] + fx * tab[ti, z0, y0, x1]
    a01 = gx * tab[ti, z0, y1, x0] + fx * tab[ti, z0, y1, x1]
    a10 = gx * tab[ti, z1, y0, x0] + fx * tab[ti, z1, y0, x1]
    a11 = gx * tab[ti, z1, y1, x0] + fx * tab[ti, z1, y1, x1]
    return gz * (gy * a00 + fy * a01) + fz * (gy * a10 + fy * a11)


@jit(inline="always")
def _blend(tab, t0, t1, ft, z0, z1, fz, y0, y1, fy, x0, x1, fx):
    """Quadrilinear value of ``tab`` in the cell found by :func:`grid_axis` on each axis."""
    a = spatial_value(tab, t0, z0, z1, fz, y0, y1, fy, x0, x1, fx)
    b = spatial_value(tab, t1, z0, z1, fz, y0, y1, fy, x0, x1, fx)
    return (1.0 - ft) * a + ft * b


@jit
def gridded_point(x, y, z, t, xs, ys, zs, ts, U, V, W):
    """Velocity ``(u, v, w)`` at one point and time, linear in t, z, y, x, edges held.

    ``xs, ys, zs, ts`` are the increasing axes and ``U, V, W`` the ``(nt, nz, ny, nx)``
    tables (land cells 0), as :meth:`GriddedCurrent.kernel_tables` gives them.
    """
    t0, t1, ft = grid_axis(ts, t)
    z0, z1, fz = grid_axis(zs, z)
    y0, y1, fy = grid_axis(ys, y)
    x0, x1, fx = grid_axis(xs, x)
    u = _blend(U, t0, t1, ft, z0, z1, fz, y0, y1, fy, x0, x1, fx)
    v = _blend(V, t0, t1, ft, z0, z1, fz, y0, y1, fy, x0, x1, fx)
    w = _blend(W, t0, t1, ft, z0, z1, fz, y0, y1, fy, x0, x1, fx)
    return u, v, w


@jit
def gridded_velocity(pts, tt, xs, ys, zs, ts, U, V, W):
    """Velocities ``(N, 3)`` at points ``(N, 3)`` reached at times ``(N,)``."""
    n = pts.shape[0]
    out = np.empty((n, 3))
    for i in range(n):
        u, v, w = gridded_point(pts[i, 0], pts[i, 1], pts[i, 2], tt[i], xs, ys, zs, ts,
                                U, V, W)
        out[i, 0] = u
        out[i, 1] = v
        out[i, 2] = w
    return out


_TABLES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def cached_tables(field) -> tuple:
    """``(xs, ys, zs, ts, U, V, W)`` of a gridded field, built once per field object.

    The field's arrays are already C-contiguous read-only float64 (the form
    every kernel takes), so this only fixes their order.
    """
    tab = _TABLES.get(field)
    if tab is None:
        tab = _TABLES[field] = (field.x, field.y, field.z, field.t, field.u, field.v, field.w)
    return tab
