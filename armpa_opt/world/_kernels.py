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

The fused path cost evaluates the field for runs of points with
:func:`vortex_layer_add`, a loop over points that the compiler turns into SIMD
code; it needs an ``expm1`` without library calls or branches,
:func:`expm1_neg` (within an ulp of the library's, and rounded once where the
result is next to −1, where ``sqrt(1 + expm1(−x))`` is most sensitive).

numba's disk cache checks only the file a function is defined in, so a kernel
would keep the compiled code of a helper from another module after that module
changed (a stale kernel in an editable install or a checkout that was pulled).
:func:`jit` therefore binds each cached function to a digest of every source
file of the package that defines compiled code (:func:`kernel_sources_digest`):
when any of them changes, every kernel is compiled again.

Set the environment variable ``ARMPA_OPT_NO_NUMBA=1`` (or :data:`ENABLED` to
False) to run the numpy reference code everywhere.
"""

from __future__ import annotations

import functools
import hashlib
import math
import os
import re
import warnings
import weakref
from collections.abc import Callable
from typing import Any, TypeVar

import numpy as np

T = TypeVar("T")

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


def frozen(a, dtype=np.float64) -> np.ndarray:
    """``a`` as a C-contiguous read-only view: the form every kernel takes its arrays in.

    numba compiles (and caches) a kernel once per combination of argument types, and a
    read-only array is a type of its own: passing each array sometimes writable and
    sometimes read-only would compile the same kernel again, in the middle of a run.
    """
    v = np.ascontiguousarray(a, dtype=dtype).view()
    v.setflags(write=False)
    return v


def jit(fn=None, *, inline="never"):
    """Compile ``fn`` with numba (no Python objects, cached on disk); identity without it.

    ``@jit(inline="always")`` compiles the body into each caller instead (numba's
    IR inlining, under the caller's options): for small helpers in hot loops.

    Two things keep compiled helpers cheap: a helper that takes arrays must not
    call another compiled function or the library, nor return early, nor call an
    inlined helper under a condition — else numba keeps a reference-count
    update (an atomic operation) per array argument and call; and loops meant
    for SIMD code run ``for i in range(n)`` over whole arrays with no offset in
    the index.
    """
    if fn is None:
        return lambda f: jit(f, inline=inline)
    if _numba is None:
        return fn
    dispatcher = _numba.njit(cache=True, nogil=True, error_model="numpy", inline=inline)(fn)
    bind_cache(dispatcher, kernel_sources_digest())
    return dispatcher


_KERNEL_MARK = re.compile(rb"^\s*@(?:K\.)?(?:jit|_inline)\b|=\s*K\.jit\(", re.MULTILINE)


def kernel_sources_digest(root: str | os.PathLike | None = None) -> str:
    """Digest of the package's source files that define compiled code.

    A file counts when it decorates a function with ``@jit``, ``@K.jit`` or
    ``@_inline`` (or makes such a decorator with ``= K.jit(``); the digest covers
    their relative paths and bytes, in path order, so it is the same in every
    process whatever was imported first. ``root``: the package directory
    (default: this package's; computed once per process then).
    """
    if root is None:
        return _package_digest()
    from pathlib import Path

    base = Path(root)
    h = hashlib.blake2b(digest_size=16)
    for path in sorted(base.rglob("*.py")):
        data = path.read_bytes()
        if (b"jit" in data or b"_inline" in data) and _KERNEL_MARK.search(data):
            h.update(path.relative_to(base).as_posix().encode() + b"\0")
            h.update(len(data).to_bytes(8, "little") + data)
    return h.hexdigest()


@functools.cache
def _package_digest() -> str:
    from pathlib import Path

    return kernel_sources_digest(Path(__file__).resolve().parents[1])


def bind_cache(dispatcher, digest: str) -> bool:
    """Make ``dispatcher``'s disk cache stale whenever ``digest`` changes.

    numba stores a function's source stamp (its file's time and size) in the
    cache index and discards the index when the stamp differs; the stamp becomes
    ``(numba's stamp, digest)``. Returns False (with a warning) if this numba
    keeps its cache otherwise, in which case only numba's own check applies.
    """
    cache_file = getattr(getattr(dispatcher, "_cache", None), "_cache_file", None)
    stamp = getattr(cache_file, "_source_stamp", None)
    if stamp is None:
        warnings.warn("this numba version keeps its disk cache in an unknown layout: a "
                      "compiled kernel is recompiled only when its own file changes, not "
                      "when a helper in another module does", RuntimeWarning, stacklevel=3)
        return False
    cache_file._source_stamp = (stamp, digest)
    return True


def per_object(fn: Callable[[Any], T]) -> Callable[[Any], T]:
    """``fn(obj)`` computed once per object, forgotten with the object (weakly keyed)."""
    memo: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()

    @functools.wraps(fn)
    def cached(obj: Any) -> T:
        value = memo.get(obj)
        if value is None:
            value = memo[obj] = fn(obj)
        return value

    return cached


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
        frozen(current.depths), frozen(cen[..., 0]), frozen(cen[..., 1]), frozen(g2pi),
        frozen(1.0 / ell2), frozen(wfac), float(current.update_period),
    )


cached_vortex_tables = per_object(vortex_tables)
"""(function) :func:`vortex_tables`, computed once per field object."""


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


@jit(inline="always")
def depth_layer(z, depths):
    """Lower layer ``l0`` of depth ``z`` and its weight ``w0`` (the upper one has ``1 − w0``).

    ``l0 = searchsorted(depths, zc, side="right") − 1`` clipped to ``[0, L−2]`` (``zc``:
    ``z`` clipped to the layers), counted without an exit from the loop and without a
    branch on the number of layers (one layer: ``l0 = 0, w0 = 1``): an inlined helper
    with branches keeps reference-count updates of its arrays in the caller's loop.
    """
    top = depths.shape[0] - 1
    zc = min(max(z, depths[0]), depths[top])
    l0 = 0
    for i in range(1, top):
        l0 += 1 if depths[i] <= zc else 0
    hi = min(l0 + 1, top)
    span = depths[hi] - depths[l0]
    w0 = (depths[hi] - zc) / span if span > 0.0 else 1.0
    return l0, w0


@jit
def vortex_point(x, y, z, k, depths, cx, cy, g2pi, inv_ell2, wfac):
    """Velocity ``(u, v, w)`` of snapshot ``k`` at one point, layers interpolated in depth."""
    l0, w0 = depth_layer(z, depths)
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


@jit
def vortex_drift(x0, vs, times, kk, depths, cx, cy, g2pi, inv_ell2, wfac, z_lo, z_hi):
    """Heun drift of objects carried by the vortex field, as ``obstacles.drift_trajectory``.

    ``x0, vs``: ``(m, 3)`` starts and self velocities; ``times`` ``(n+1,)`` and ``kk``
    their snapshot indices. Returns ``(m, n+1, 3)``: the same arithmetic, step by step,
    as the numpy integration with :func:`vortex_velocity` for the current.
    """
    m = x0.shape[0]
    n = times.shape[0] - 1
    out = np.empty((m, n + 1, 3))
    for j in range(m):
        x, y, z = x0[j, 0], x0[j, 1], x0[j, 2]
        out[j, 0, 0] = x
        out[j, 0, 1] = y
        out[j, 0, 2] = z
        for i in range(n):
            h = times[i + 1] - times[i]
            u1, v1, w1 = vortex_point(x, y, z, kk[i], depths, cx, cy, g2pi, inv_ell2, wfac)
            u1 += vs[j, 0]
            v1 += vs[j, 1]
            w1 += vs[j, 2]
            u2, v2, w2 = vortex_point(x + h * u1, y + h * v1, z + h * w1, kk[i + 1], depths,
                                      cx, cy, g2pi, inv_ell2, wfac)
            u2 += vs[j, 0]
            v2 += vs[j, 1]
            w2 += vs[j, 2]
            half = 0.5 * h
            x = x + half * (u1 + u2)
            y = y + half * (v1 + v2)
            z = min(max(z + half * (w1 + w2), z_lo), z_hi)
            out[j, i + 1, 0] = x
            out[j, i + 1, 1] = y
            out[j, i + 1, 2] = z
    return out


# expm1 of a negative argument, branch-free: e^{−q} = 2^{−n}·e^{s} with n = round(q/ln 2),
# s = n·ln 2 − q in [−ln2/2, ln2/2] (Cody–Waite: n·LN2_HI is exact), e^{s} − 1 by its Taylor
# series to s^13 (truncation below 2e-17 relative)
_LN2_HI = 6.93147180369123816490e-01
_LN2_LO = 1.90821492927058770002e-10
_INV_LN2 = 1.44269504088896338700e+00
_E2, _E3, _E4, _E5, _E6, _E7, _E8, _E9, _E10, _E11, _E12, _E13 = (
    1.0 / math.factorial(k) for k in range(2, 14))
Q_MAX = 40.0
"""Largest argument of :func:`expm1_neg` (callers clamp ``r²/ℓ²`` to it; beyond 38 the
value is −1 exactly either way)."""


if _numba is not None:
    from llvmlite import ir as _ir
    from numba.core import types as _types
    from numba.extending import intrinsic as _intrinsic

    @_intrinsic
    def _pow2_neg(typingctx, n):
        """``2^−n`` for ``0 <= n <= 1022`` from its IEEE-754 bits (exact, no branch)."""

        def codegen(context, builder, signature, args):
            i64 = _ir.IntType(64)
            bits = builder.shl(builder.sub(_ir.Constant(i64, 1023), args[0]),
                               _ir.Constant(i64, 52))
            return builder.bitcast(bits, _ir.DoubleType())

        return _types.float64(_types.int64), codegen
else:  # pragma: no cover - exercised only where numba is missing
    def _pow2_neg(n):
        return 2.0 ** -n


@jit(inline="always")
def expm1_neg(q):
    """``expm1(−q)`` for ``0 ≤ q ≤ Q_MAX`` without branches or library calls."""
    n = int(q * _INV_LN2 + 0.5)
    s = (n * _LN2_HI - q) + n * _LN2_LO
    p = s * (1.0 + s * (_E2 + s * (_E3 + s * (_E4 + s * (_E5 + s * (_E6 + s * (
        _E7 + s * (_E8 + s * (_E9 + s * (_E10 + s * (_E11 + s * (_E12 + s * _E13))))))))))))
    sc = _pow2_neg(n)
    near_zero = (sc - 1.0) + sc * p  # 2^−n − 1 is exact for n <= 53: one rounding
    near_minus_one = (sc + sc * p) - 1.0  # 2^−n − 1 would round first: round once here
    return near_zero if n <= 53 else near_minus_one


@jit(inline="always")
def vortex_layer_add(xs, ys, n, box, k, layer, cx, cy, g2pi, inv_ell2, wfac, acc, s):
    """(6-2) add layer ``layer`` of snapshot ``k`` to ``acc[s, 0:3, :n]`` at the points ``[:n]``.

    ``cx, cy, g2pi, inv_ell2, wfac`` are the ``(K, L, n_vortices)`` tables of
    :func:`vortex_tables`; the sums run over the vortices in order, as in
    :func:`vortex_point`. The loops over points have no branches, so they are
    compiled to SIMD code. ``box = (xmin, xmax, ymin, ymax)`` bounds the points: a
    vortex with ``r²/ℓ² > FAR`` at the whole box adds the exact far field (``expm1 = −1``,
    no vertical term) without the exponential. (Whole tables and indices rather than
    row views: a view costs two reference-count updates.)
    """
    for j in range(cx.shape[2]):
        cxj = cx[k, layer, j]
        cyj = cy[k, layer, j]
        gj = g2pi[k, layer, j]
        ij = inv_ell2[k, layer, j]
        wj = wfac[k, layer, j]
        gx = max(box[0] - cxj, cxj - box[1], 0.0)
        gy = max(box[2] - cyj, cyj - box[3], 0.0)
        # (room for the rounding of the box distance and of r² at every point)
        far = (gx * gx + gy * gy) * ij > FAR * (1.0 + 1e-12)
        for p in range(n if far else 0):
            dx = xs[p] - cxj
            dy = ys[p] - cyj
            r2 = dx * dx + dy * dy + 1e-30
            f = gj / r2  # (−expm1)·ℑ/2π with expm1 = −1 exactly
            acc[s, 0, p] -= dy * f
            acc[s, 1, p] += dx * f
        for p in range(0 if far else n):
            dx = xs[p] - cxj
            dy = ys[p] - cyj
            r2 = dx * dx + dy * dy + 1e-30
            em1 = expm1_neg(min(r2 * ij, Q_MAX))
            f = (-em1) * gj / r2
            acc[s, 0, p] -= dy * f
            acc[s, 1, p] += dx * f
            # (γ = 0: wfac = 0 and w stays exactly 0, as when numpy skips the term)
            acc[s, 2, p] += wj * math.sqrt(em1 + 1.0)


# ---------------------------------------------------------------- obstacles
@jit(inline="always")
def _bracket(times, i, n, t):
    """The ``j`` with ``times[i, j] <= t < times[i, j + 1]`` (bisection, ``t`` in the track)."""
    lo = 0
    hi = n - 1
    while hi - lo > 1:
        mid = (lo + hi) >> 1
        if times[i, mid] <= t:
            lo = mid
        else:
            hi = mid
    return lo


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
    return (frozen(n_times, np.int64), frozen(times), frozen(centres), frozen(radius),
            frozen(growth), frozen(t0))


cached_obstacle_tables = per_object(obstacle_tables)
"""(function) :func:`obstacle_tables`, computed once per obstacle-set object."""


@per_object
def cached_obstacle_slopes(obstacles) -> np.ndarray:
    """:func:`obstacle_slopes` of an obstacle set's tables, once per object."""
    return obstacle_slopes(*cached_obstacle_tables(obstacles)[:3])


def obstacle_slopes(n_times, times, centres) -> np.ndarray:
    """``(n_obs, max(T−1, 1), 3)`` velocity of every track segment, ``Δc / Δt``.

    The divisions of the tracks' interpolation, done once (0 for a fixed obstacle
    and past a track's last sample).
    """
    n_obs, t_max = times.shape[:2]
    out = np.zeros((n_obs, max(t_max - 1, 1), 3))
    for i in range(n_obs):
        n = int(n_times[i])
        if n > 1:
            h = times[i, 1:n] - times[i, :n - 1]
            out[i, :n - 1] = (centres[i, 1:n] - centres[i, :n - 1]) / h[:, None]
    return frozen(out)


@jit(inline="always")
def obstacle_distance_one(x, y, z, t, i, n, times, centres, slopes, radius, growth, t0):
    """Signed distance to obstacle ``i`` (track of ``n`` samples) at time ``t``.

    The track is interpolated as ``np.interp`` does and extrapolated at constant
    velocity before and after it; its slopes are :func:`obstacle_slopes`'.
    """
    if n == 1:
        ox = centres[i, 0, 0]
        oy = centres[i, 0, 1]
        oz = centres[i, 0, 2]
    elif t < times[i, 0]:  # constant-velocity extrapolation before the track
        s = t - times[i, 0]
        ox = centres[i, 0, 0] + s * slopes[i, 0, 0]
        oy = centres[i, 0, 1] + s * slopes[i, 0, 1]
        oz = centres[i, 0, 2] + s * slopes[i, 0, 2]
    elif t > times[i, n - 1]:  # ... and after it
        s = t - times[i, n - 1]
        ox = centres[i, n - 1, 0] + s * slopes[i, n - 2, 0]
        oy = centres[i, n - 1, 1] + s * slopes[i, n - 2, 1]
        oz = centres[i, n - 1, 2] + s * slopes[i, n - 2, 2]
    elif t == times[i, n - 1]:
        ox = centres[i, n - 1, 0]
        oy = centres[i, n - 1, 1]
        oz = centres[i, n - 1, 2]
    else:  # np.interp: slope·(t − t_j) + c_j on [t_j, t_{j+1})
        lo = _bracket(times, i, n, t)
        s = t - times[i, lo]
        ox = slopes[i, lo, 0] * s + centres[i, lo, 0]
        oy = slopes[i, lo, 1] * s + centres[i, lo, 1]
        oz = slopes[i, lo, 2] * s + centres[i, lo, 2]
    dx = x - ox
    dy = y - oy
    dz = z - oz
    r = radius + growth * max(t - t0, 0.0)
    return math.sqrt(dx * dx + dy * dy + dz * dz) - r


@jit
def obstacle_clearance(pts, tt, n_times, times, centres, radius, growth, t0, slopes):
    """(6-4, 6-5) clearance ``(N,)`` of points ``(N, 3)`` reached at times ``(N,)``.

    The signed distance to the nearest obstacle boundary (+inf: no obstacle),
    with the tracks' ``slopes`` of :func:`obstacle_slopes`.
    """
    out = np.empty(pts.shape[0])
    for p in range(pts.shape[0]):
        best = np.inf
        for i in range(n_times.shape[0]):
            d = obstacle_distance_one(pts[p, 0], pts[p, 1], pts[p, 2], tt[p], i, n_times[i],
                                      times, centres, slopes, radius[i], growth[i], t0[i])
            if d < best:
                best = d
        out[p] = best
    return out


# ---------------------------------------------------------------- map clearance
def grid_tables(grid) -> tuple:
    """``(clearance, ox, oy, res, xmin, xmax, ymin, ymax)`` of a :class:`GridMap`."""
    xmin, xmax, ymin, ymax = grid.extent
    return (frozen(grid.clearance), float(grid.origin[0]),
            float(grid.origin[1]), float(grid.resolution), float(xmin), float(xmax),
            float(ymin), float(ymax))


@jit(inline="always")
def grid_axis(xs, n, origin, res, size, idx, frac):
    """Cell index and fraction along one axis of the bilinear lookup, points ``[:n]``.

    The steps of :meth:`~armpa_opt.world.grid.GridMap.clearance_at`; no branches,
    so the loop is compiled to SIMD code.
    """
    top = size - 1.0
    last = max(size - 2, 0)
    for k in range(n):
        f = (xs[k] - origin) / res - 0.5
        fc = min(max(f, 0.0), top)
        i0 = min(int(math.floor(fc)), last)
        idx[k] = i0
        frac[k] = fc - i0


@jit(inline="always")
def grid_value(clr, i0, j0, tx, ty):
    """Bilinear value in cell ``(i0, j0)`` at fractions ``(tx, ty)`` (see :func:`grid_axis`)."""
    i1 = min(i0 + 1, clr.shape[1] - 1)
    j1 = min(j0 + 1, clr.shape[0] - 1)
    return (clr[j0, i0] * (1 - tx) * (1 - ty) + clr[j0, i1] * tx * (1 - ty)
            + clr[j1, i0] * (1 - tx) * ty + clr[j1, i1] * tx * ty)


@jit(inline="always")
def outside_distance(x, y, xmin, xmax, ymin, ymax):
    """Distance of ``(x, y)`` from the map rectangle (0 inside)."""
    dx = max(xmin - x, x - xmax, 0.0)
    dy = max(ymin - y, y - ymax, 0.0)
    # hypot(d, 0) is d exactly; inside the map both are 0
    return dx if dy == 0.0 else (dy if dx == 0.0 else math.hypot(dx, dy))
